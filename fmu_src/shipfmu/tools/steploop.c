/* The trial drivers' step loops in C, for shipfmu.tools.fastrun (host code, not part of any FMU).
 *
 * A Python loop spends 5-50 us per communication step in ctypes calls and bookkeeping, against the native
 * FMU's 1.5-2 us doStep: these loops make the same FMI calls in the same order with the same arguments as
 * the Python drivers they replace, so a run's values are the same to the last bit, at the FMU's speed.
 * They call the FMU through the function pointers the caller resolved from the FMU's binary (any FMI 2.0
 * co-simulation FMU) and record into caller-owned arrays. Nothing here allocates or prints.
 *
 *   shipfmu_record  the loop of fmpy.simulation.simulateCS (fmpy 0.3.x) for an FMU without inputs: the
 *                   communication points t0 + k * interval, the step sizes their differences, the stop
 *                   tests with math.isclose, a sample (getReal of vr[]) at t0 and after every step;
 *   shipfmu_zigzag  shipfmu.tools.drivers.simulate_zigzag: the rudder reversed after the first
 *                   communication step at which the heading has passed +-A; optionally in strides
 *                   (several communication steps as one doStep) where no reversal and no kink of the
 *                   steering gear can fall inside the stride (see shipfmu_zigzag).
 *
 * Each call makes at most `budget` doSteps and then returns PAUSED, to be called again with the same Result:
 * the caller's Python gets control every few milliseconds, so that Ctrl-C is not held up by a long run.
 * Compiled with -O2 -ffp-contract=off: the time arithmetic rounds as Python's does.
 */
#include <math.h>
#include <stddef.h>

typedef void *Component;
typedef int (*DoStepF)(Component, double, double, int);
typedef int (*GetRealF)(Component, const unsigned *, size_t, double *);
typedef int (*SetRealF)(Component, const unsigned *, size_t, const double *);
typedef int (*GetBooleanStatusF)(Component, int, int *);
typedef int (*GetRealStatusF)(Component, int, double *);

enum { OK = 0, DISCARD = 2 };
enum { LAST_SUCCESSFUL_TIME = 2, TERMINATED = 3 }; /* fmi2StatusKind */
/* which call ended a loop early (Result.function) */
enum { F_NONE = 0, F_DOSTEP = 1, F_GETREAL = 2, F_SETREAL = 3 };
/* Result.outcome */
enum { DONE = 0, REFUSED = 1, STRIDE_MISSED = 2, FULL = 3, PAUSED = 4 };

typedef struct {
    long rows;        /* rows written to out */
    long steps;       /* doSteps that returned fmi2OK */
    double t_end;     /* the last communication point reached [s] */
    int outcome;      /* DONE, REFUSED (status/function say which call), STRIDE_MISSED, FULL (out too small) */
    int status;       /* the FMI status of the call that ended the loop (0 when DONE) */
    int function;     /* F_* of that call */
    int terminated;   /* fmi2Terminated after a discarded doStep */
    long reversals;   /* shipfmu_zigzag: reversal times written */
    long strides;     /* shipfmu_zigzag: doSteps that covered more than one communication step */
    /* where a PAUSED loop goes on from: the caller passes the same Result again (started = 0 the first time) */
    int started;
    long k;           /* communication steps done (shipfmu_record: fmpy's n_steps) */
    double time;      /* shipfmu_record: the communication point reached */
    double cmd;       /* shipfmu_zigzag: the rudder order now */
} Result;

/* math.isclose(a, b) with its defaults (rel_tol 1e-9, abs_tol 0), as CPython computes it */
static int isclose(double a, double b) {
    if (a == b) return 1;
    if (isinf(a) || isinf(b)) return 0;
    double diff = fabs(b - a);
    return diff <= fabs(1e-9 * b) || diff <= fabs(1e-9 * a);
}

/* the loop ends on a refused call: which, and its status */
static void refused(Result *res, int status, int function) {
    res->outcome = REFUSED;
    res->status = status;
    res->function = function;
}

static int sample(GetRealF getReal, Component c, double t, const unsigned *vr, size_t nvr, double *out, long max_rows,
                  Result *res) {
    if (res->rows >= max_rows) {
        res->outcome = FULL;
        return -1;
    }
    double *row = out + (size_t)res->rows * (nvr + 1);
    row[0] = t;
    int st = getReal(c, vr, nvr, row + 1);
    if (st > 1) { /* fmi2Warning is a value */
        refused(res, st, F_GETREAL);
        return -1;
    }
    res->rows++;
    return 0;
}

/* simulateCS's loop (no inputs, no step_finished): returns res->outcome. A discarded step: fmi2Terminated
   is asked; when true the run ends at fmi2LastSuccessfulTime (sampled there, as fmpy does), else the
   loop ends at the refused point (fmpy would retry the same step; shipfmu's drivers stop there). */
int shipfmu_record(DoStepF doStep, GetRealF getReal, GetBooleanStatusF getBooleanStatus,
                   GetRealStatusF getRealStatus, Component c, double t0, double stop, double interval,
                   int variable_step, const unsigned *vr, size_t nvr, double *out, long max_rows, long budget,
                   Result *res) {
    if (!res->started) {
        res->rows = res->steps = res->reversals = res->strides = res->k = 0;
        res->status = res->function = res->terminated = 0;
        res->time = res->t_end = t0;
        res->started = 1;
        res->outcome = DONE;
        if (sample(getReal, c, res->time, vr, nvr, out, max_rows, res)) return res->outcome;
    }
    res->outcome = DONE;
    double time = res->time;
    long n_steps = res->k, made = 0;
    for (;;) {
        if (time > stop || isclose(time, stop)) break;
        if (made++ >= budget) {
            res->outcome = PAUSED;
            break;
        }
        double next_regular = t0 + (double)(n_steps + 1) * interval;
        double next = next_regular;
        if (next > stop && !isclose(next, stop)) {
            if (variable_step) next = stop;
            else break;
        }
        int st = doStep(c, time, next - time, 1);
        if (st != OK && st != 1) {
            refused(res, st, F_DOSTEP);
            if (st == DISCARD) {
                int term = 0;
                double last = time;
                if (getBooleanStatus(c, TERMINATED, &term) == OK && term) {
                    res->terminated = 1;
                    if (getRealStatus(c, LAST_SUCCESSFUL_TIME, &last) == OK) {
                        time = last;
                        sample(getReal, c, time, vr, nvr, out, max_rows, res); /* fmpy's last row */
                        refused(res, st, F_DOSTEP); /* whatever the sample found: the step's refusal ends the run */
                    }
                }
            }
            res->t_end = time;
            break;
        }
        res->steps++;
        time = next;
        res->t_end = time;
        if (sample(getReal, c, time, vr, nvr, out, max_rows, res)) break;
        if (isclose(time, next_regular)) n_steps++;
    }
    res->time = time;
    res->k = n_steps;
    return res->outcome;
}

/* one communication step (or a stride of m of them) from point k: doStep(k * step, m * step) as the Python
   Stepper calls it (its clock is k * step, the step its size times m) */
static int step_from(DoStepF doStep, Component c, long k, long m, double step, Result *res) {
    int st = doStep(c, (double)k * step, m == 1 ? step : (double)m * step, 1);
    if (st != OK && st != 1) {
        refused(res, st, F_DOSTEP);
        return -1;
    }
    res->steps++;
    if (m > 1) res->strides++;
    return 0;
}

/* simulate_zigzag's loop from its first rudder order `order` (= first * A, set by the caller; row 0 is
 * sampled here) over n steps of `step`, a row every
 * `record_every` steps. vr[] are the recorded outputs; v[i_psi] is the heading [rad]. After every step the
 * heading alone is read (vr_psi); a reversal sets vr_rudder and writes its time to reversals[].
 *
 * Strides (stride_steps > 1): from a recorded point, up to stride_steps communication steps (never past the
 * next recorded point) are taken as one doStep when neither a reversal nor the steering gear's kink can fall
 * inside: the heading is more than 3 |r| S + margin from the switching heading (S the stride's length
 * [s]; v[i_r] = r), and the gap |sat(order, delta_max) - delta| (v[i_delta] = delta) is not between
 * rate_max and rate_max (1 + S) (delta' = sat(gap, rate_max) with unit gain: during the rate-limited swing
 * the gap closes at rate_max, and the rate limit ends where it reaches rate_max: RK4 across that kink
 * loses its order, and the run would differ from the step-by-step one by 1e-6, not 1e-9). The other
 * non-smooth parts of the right-hand side are not crossed by a zigzag at a steady rpm above the shaft's
 * 0.3 rev/s switch and a speed above U_min: the caller disables strides otherwise. Should a stride still
 * end past the switching heading, or a stride be refused (the refusal of a step-by-step run comes at another
 * time), the loop stops with STRIDE_MISSED (the caller reruns without strides). */
int shipfmu_zigzag(DoStepF doStep, GetRealF getReal, SetRealF setReal, Component c, double step, long n,
                   long record_every, const unsigned *vr, size_t nvr, size_t i_psi, size_t i_r, size_t i_delta,
                   unsigned vr_psi, unsigned vr_rudder, double A, double order, long stride_steps, double margin,
                   double delta_max, double rate_max, double *out, long max_rows, double *reversals,
                   long max_reversals, long budget, Result *res) {
    if (!res->started) {
        res->rows = res->steps = res->reversals = res->strides = res->k = 0;
        res->status = res->function = res->terminated = 0;
        res->t_end = res->time = 0.0;
        res->cmd = order;
        res->started = 1;
        res->outcome = DONE;
        if (sample(getReal, c, 0.0, vr, nvr, out, max_rows, res)) return res->outcome;
    }
    res->outcome = DONE;
    double cmd = res->cmd, psi = 0.0;
    long k = res->k, made = 0;
    /* the last recorded row: [t, v...] */
    const double *last = out + (size_t)(res->rows - 1) * (nvr + 1);
    while (k < n) {
        if (made++ >= budget) {
            res->outcome = PAUSED;
            break;
        }
        long m = 1;
        if (stride_steps > 1 && k % record_every == 0) {
            long to_record = record_every, left = n - k;
            m = stride_steps < to_record ? stride_steps : to_record;
            if (m > left) m = left;
            if (m > 1) {
                double S = (double)m * step;
                double p = last[1 + i_psi], r = last[1 + i_r], d = last[1 + i_delta];
                double gap = cmd > 0.0 ? A - p : p + A;
                double sat = cmd > delta_max ? delta_max : (cmd < -delta_max ? -delta_max : cmd);
                double g = fabs(sat - d);
                int kink = g >= rate_max * (1.0 - 1e-6) && g <= rate_max * (1.0 + S) * (1.0 + 1e-6);
                if (!(gap > 3.0 * fabs(r) * S + margin) || kink) m = 1;
            }
        }
        if (step_from(doStep, c, k, m, step, res)) {
            if (m > 1) res->outcome = STRIDE_MISSED; /* a refused stride: the caller reruns step by step */
            break;
        }
        k += m;
        double t = (double)k * step;
        res->t_end = t;
        if (k % record_every == 0) {
            if (sample(getReal, c, t, vr, nvr, out, max_rows, res)) break;
            last = out + (size_t)(res->rows - 1) * (nvr + 1);
            psi = last[1 + i_psi];
        } else {
            int st = getReal(c, &vr_psi, 1, &psi);
            if (st > 1) {
                refused(res, st, F_GETREAL);
                break;
            }
        }
        if ((cmd > 0.0 && psi >= A) || (cmd < 0.0 && psi <= -A)) {
            if (m > 1) {
                res->outcome = STRIDE_MISSED;
                break;
            }
            cmd = -cmd;
            int st = setReal(c, &vr_rudder, 1, &cmd);
            if (st > 1) {
                refused(res, st, F_SETREAL);
                break;
            }
            if (res->reversals >= max_reversals) {
                res->outcome = FULL;
                break;
            }
            reversals[res->reversals++] = t;
        }
    }
    res->k = k;
    res->cmd = cmd;
    return res->outcome;
}
