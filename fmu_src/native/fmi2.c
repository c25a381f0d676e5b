/* The FMI 2.0 layer of the native FMU (Co-Simulation and Model Exchange): the C counterpart of
 * shipfmu/fmu_slave.py, over the C core (simulator.c). The only file that knows about FMI.
 *
 * - A state machine: every function checks the component pointer and the instance's state and
 *   returns fmi2Error with a logged message when called out of order.
 * - Value references, types and causalities from variables.h (generated from shipfmu/variables.py);
 *   a set of several values is checked whole before any is applied.
 * - The hardening rules of the slave (ranges at fmi2ExitInitializationMode, inputs at every step,
 *   the substep cap, capsize and non-finite states refused with the state kept), the same messages.
 * - A refused fmi2DoStep returns fmi2Discard and changes nothing. The same step with the same inputs would
 *   be refused again, so fmi2GetBooleanStatus(fmi2Terminated) is then true (fmi2LastSuccessfulTime the time
 *   the state was kept at) and a host that follows the standard ends the run there (fmpy retries a Discard
 *   for ever otherwise). The instance stays usable: a step with other inputs, a shorter step or a restored
 *   state goes on. The reason is logged once; a host that retries the same refused step REPEATS_MAX times
 *   gets fmi2Error, so that no host retries for ever.
 * - FMU states are serialized blobs (magic, version, size, GUID, FNV-1a checksum), validated on
 *   restore like any input: a foreign or corrupted blob is refused and the current state kept.
 * - Messages of status fmi2Discard and worse always reach the logger; warnings and information
 *   only with logging on (and their category enabled).
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "ship.h"
#include "variables.h"

/* what a state the FMU can reach may hold: fmu_slave._STATE_BOUNDS (0: rudder_max). A Model Exchange
   integrator overshoots the rudder and shaft limits by a little (CVode: 2e-5 relative), hence state_bound. */
static const double STATE_BOUNDS[N_STATES] = {25.0, 25.0, 2.0, 1e9, 1e9, 1e7, 5.0, SHIP_PI / 2, 0.0, 160.0};

static double state_bound(int i, double rudder_max) {
    double b = STATE_BOUNDS[i] > 0.0 ? STATE_BOUNDS[i] : rudder_max;
    return (i == 8 || i == 9) ? b * 1.01 : b * (1.0 + 1e-9);
}

/* ------------------------------------------------------------------------------------ instance */

typedef enum {
    S_INSTANTIATED = 1 << 0, S_INIT = 1 << 1, S_STEP_COMPLETE = 1 << 2, S_EVENT = 1 << 3,
    S_CONTINUOUS = 1 << 4, S_TERMINATED = 1 << 5
} MachineState;
#define S_POST_INIT (S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS | S_TERMINATED)
#define S_ANY (S_INSTANTIATED | S_INIT | S_POST_INIT)

/* the categories of the modelDescription (modeldescription.LOG_CATEGORIES): warnings and refusals */
enum { CAT_WARNING = 1, CAT_ERROR = 2, CAT_ALL = 3 };
static const char *const CATEGORIES[] = {"logStatusWarning", "logStatusError"};
#define MSG 2048

/* what a live instance and a live FMU state hold in their first word, and what they hold once freed */
#define TAG_INSTANCE 0x53484950494e5354ULL /* "SHIPINST" */
#define TAG_STATE 0x5348495053544154ULL    /* "SHIPSTAT" */
#define TAG_FREED 0x4652454544454144ULL    /* "FREEDEAD" */
#define REPEATS_MAX 100 /* identical refused doSteps before fmi2Error */

/* an FMU state: the serialized blob, in a list of the instance's states (what fmi2FreeFMUstate may free) */
typedef struct StateBox {
    uint64_t tag;
    struct StateBox *next;
    unsigned char blob[];
} StateBox;

typedef struct {
    uint64_t tag;
    fmi2Type type;
    char *name;
    fmi2CallbackFunctions cb;
    int host_alloc;             /* the host gave allocateMemory and freeMemory: use both, else neither */
    int logging_on, categories;
    MachineState state;
    double values[N_VARIABLES]; /* inputs and parameters (outputs are computed from the state) */
    double time, stop_time;     /* stop_time: HUGE_VAL when fmi2SetupExperiment gave none */
    int failed;                 /* a parameter or start value was refused at initialisation */
    char failed_msg[1024];
    int terminated;             /* the last doStep was refused: fmi2Terminated */
    uint64_t refusal;           /* the refused step (time, size, inputs) and how often it came again */
    unsigned repeats;
    StateBox *states;
    Simulator sim;
} Instance;

static const char *state_name(MachineState s) {
    switch (s) {
    case S_INSTANTIATED: return "instantiated";
    case S_INIT: return "initialization mode";
    case S_STEP_COMPLETE: return "step complete";
    case S_EVENT: return "event mode";
    case S_CONTINUOUS: return "continuous-time mode";
    case S_TERMINATED: return "terminated";
    }
    return "?";
}

/* the host's allocator when it gave both functions, else the C library's: never one of each */
static void *alloc(const Instance *inst, size_t n) {
    return inst->host_alloc ? inst->cb.allocateMemory(n, 1) : calloc(n, 1);
}
static void release(const Instance *inst, void *p) {
    if (!p) return;
    if (inst->host_alloc) inst->cb.freeMemory(p);
    else free(p);
}

static uint64_t fnv1a(const unsigned char *p, size_t n) {
    uint64_t h = 1469598103934665603ULL;
    for (size_t i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ULL; }
    return h;
}

/* the logger is printf-like: our text goes in as the format, so '%' is doubled */
static void emit(const Instance *inst, fmi2Status status, const char *text) {
    static const int cat_of[] = {CAT_WARNING, CAT_WARNING, CAT_ERROR, CAT_ERROR, CAT_ERROR};
    static const char *const name_of[] = {"logStatusWarning", "logStatusWarning", "logStatusError",
                                          "logStatusError", "logStatusError"};
    if (!inst->cb.logger || status > fmi2Fatal) return;
    if (status < fmi2Discard && !(inst->logging_on && (inst->categories & cat_of[status]))) return;
    char esc[2 * MSG];
    size_t o = 0;
    for (const char *p = text; *p && o + 2 < sizeof esc; p++) {
        if (*p == '%') esc[o++] = '%';
        esc[o++] = *p;
    }
    esc[o] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, name_of[status], esc);
}

static void logf_(const Instance *inst, fmi2Status status, const char *fmt, ...) {
    char text[MSG];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    emit(inst, status, text);
}

static fmi2Status bad_state(const Instance *inst, const char *fn) {
    logf_(inst, fmi2Error, "%s called in state %s: not allowed there (FMI 2.0 state machine)", fn,
          state_name(inst->state));
    return fmi2Error;
}

/* a NULL or freed instance (its tag cleared before release) cannot log: fmi2Error, nothing done */
#define BEGIN(fn, mask)                                                       \
    Instance *inst = (Instance *)c;                                           \
    if (inst == NULL || inst->tag != TAG_INSTANCE) return fmi2Error;          \
    if (!(inst->state & (mask))) return bad_state(inst, fn)

#define NEED(cond, fn, what)                                                  \
    do {                                                                      \
        if (!(cond)) {                                                        \
            logf_(inst, fmi2Error, "%s: %s", fn, what);                       \
            return fmi2Error;                                                 \
        }                                                                     \
    } while (0)

static void append(char *buf, size_t size, const char *text) {
    size_t n = strlen(buf);
    if (n && n + 2 < size) { strcat(buf, "; "); n += 2; }
    snprintf(buf + n, size - n, "%s", text);
}

/* ------------------------------------------------------------------------- values and checks */

static const char *type_name(int t) {
    static const char *const names[] = {"Real", "Integer", "Boolean", "Enumeration"};
    return names[t];
}

static void reset_values(Instance *inst) {
    for (int i = 0; i < N_VARIABLES; i++) inst->values[i] = VARIABLES[i].start;
}

static Setup setup_of(const double *v) {
    Setup s;
    s.roll_model = (int)v[VR_roll_model];
    s.rudder_max = v[VR_rudder_max];
    s.rudder_rate_max = v[VR_rudder_rate_max];
    s.h_max = v[VR_h_max];
    s.U_min = v[VR_U_min];
    s.x0 = v[VR_x0];
    s.y0 = v[VR_y0];
    s.psi0 = v[VR_psi0];
    s.start_steady = v[VR_start_steady] != 0.0;
    s.u0 = v[VR_u0];
    s.rudder0 = v[VR_rudder0];
    s.Y_vphi = v[VR_Y_vphi];
    s.Y_rphi = v[VR_Y_rphi];
    s.N_vphi = v[VR_N_vphi];
    s.N_rphi = v[VR_N_rphi];
    s.free_surface = v[VR_free_surface] != 0.0;
    s.Fn_ref = v[VR_Fn_ref];
    s.A_F_wind = v[VR_A_F_wind];
    s.A_L_wind = v[VR_A_L_wind];
    s.s_L_wind = v[VR_s_L_wind];
    s.s_H_wind = v[VR_s_H_wind];
    s.L_oa = v[VR_L_oa];
    return s;
}

static int in_range(const VarInfo *vi, double x) {
    int lo = vi->lo_open ? x > vi->lo : x >= vi->lo;
    int hi = vi->hi_open ? x < vi->hi : x <= vi->hi;
    return lo && hi;
}

/* value_errors() of shipfmu/variables.py, the same texts: the range of every variable of the given
   causality (parameters, then inputs: the order of the Python names), then the rules that tie one
   variable to another: |rudder0| <= rudder_max, 0 < GM <= GM_MAX unless roll is frozen. */
static void value_errors(const double *v, int params, int inputs, char *errs, size_t size) {
    char m[768], r[40], a[40];
    for (int k = 0; k < N_VARIABLES * 2; k++) {
        int causality = k < N_VARIABLES ? VC_PARAMETER : VC_INPUT, i = k % N_VARIABLES;
        const VarInfo *vi = &VARIABLES[i];
        const char *kind = causality == VC_PARAMETER ? "parameter" : "input";
        if (vi->causality != causality || !(causality == VC_PARAMETER ? params : inputs)) continue;
        if (vi->type == VT_REAL && !isfinite(v[i])) {
            snprintf(m, sizeof m, "%s %s = %s is not finite", kind, vi->name, py_repr(v[i], r, sizeof r));
            append(errs, size, m);
        } else if (vi->type == VT_INTEGER && vi->has_range && !in_range(vi, v[i])) {
            snprintf(m, sizeof m, "%s %s = %d%s", kind, vi->name, (int)v[i], vi->interval);
            append(errs, size, m);
        } else if (vi->type == VT_REAL && vi->has_range && !in_range(vi, v[i])) {
            snprintf(m, sizeof m, "%s %s = %s%s%s%s", kind, vi->name, py_repr(v[i], r, sizeof r), vi->unit[0] ? " " : "",
                     vi->unit, vi->interval);
            append(errs, size, m);
        }
    }
    double d0 = v[VR_rudder0], dmax = v[VR_rudder_max];
    if (params && isfinite(d0) && isfinite(dmax) && fabs(d0) > dmax) {
        snprintf(m, sizeof m, "parameter rudder0 = %s rad must be within +-rudder_max = %s rad",
                 py_repr(d0, r, sizeof r), py_repr(dmax, a, sizeof a));
        append(errs, size, m);
    }
    if (inputs && (int)v[VR_roll_model] != FROZEN_ROLL && isfinite(v[VR_GM]) && !(v[VR_GM] > 0.0 && v[VR_GM] <= GM_MAX)) {
        /* The restoring moment is linear, W*GM*phi: with GM <= 0 there is no righting arm at any heel */
        snprintf(m, sizeof m, "input GM = %s m must be in (0, %g] m with roll (a lolling ship is outside the linear "
                 "restoring model; use roll_model 3 frozen_roll to ignore roll)", py_repr(v[VR_GM], r, sizeof r), GM_MAX);
        append(errs, size, m);
    }
}

/* the per-step check as plain bounds (value_errors words the message only when one fails) */
static int inputs_ok(const double *v) {
    for (int i = 0; i < N_VARIABLES; i++) {
        const VarInfo *vi = &VARIABLES[i];
        if (vi->causality == VC_INPUT && (!isfinite(v[i]) || (vi->has_range && !in_range(vi, v[i])))) return 0;
    }
    return (int)v[VR_roll_model] == FROZEN_ROLL || (v[VR_GM] > 0.0 && v[VR_GM] <= GM_MAX);
}

static void parameter_errors(const double *v, char *errs, size_t size) { value_errors(v, 1, 0, errs, size); }
static void input_errors(const double *v, char *errs, size_t size) { value_errors(v, 0, 1, errs, size); }

/* the simulator of the current values (initialisation; the steady start speed is found here) */
static int make_simulator(const double *v, Simulator *sim) {
    Setup s = setup_of(v);
    if (simulator_init(sim, &s, v[VR_rpm], v[VR_rudder], v[VR_GM]) != 0) return -1;
    /* the outputs at initialisation see the environment's start values (the wind loads, sog, cog) */
    simulator_set_environment(sim, v[VR_current_speed], v[VR_current_direction], v[VR_wind_speed], v[VR_wind_direction]);
    return 0;
}

static void hold_inputs_into(const Instance *inst, Simulator *sim) {
    sim->rudder = inst->values[VR_rudder];
    sim->rpm = inst->values[VR_rpm];
    sim->GM = inst->values[VR_GM];
    sim->loads[0] = inst->values[VR_X_ext];
    sim->loads[1] = inst->values[VR_Y_ext];
    sim->loads[2] = inst->values[VR_K_ext];
    sim->loads[3] = inst->values[VR_N_ext];
    simulator_set_environment(sim, inst->values[VR_current_speed], inst->values[VR_current_direction],
                              inst->values[VR_wind_speed], inst->values[VR_wind_direction]);
}

static void hold_inputs(Instance *inst) { hold_inputs_into(inst, &inst->sim); }

/* outputs; in initialization mode those of the values set so far (when they are valid) */
static void outputs(Instance *inst, double out[N_OUTPUTS]) {
    if (inst->state & (S_INSTANTIATED | S_INIT)) {
        char errs[MSG] = "";
        Simulator preview;
        value_errors(inst->values, 1, 1, errs, sizeof errs);
        if (!errs[0] && make_simulator(inst->values, &preview) == 0) {
            simulator_outputs(&preview, out);
            return;
        }
    }
    simulator_outputs(&inst->sim, out);
}

/* the state derivatives at the current state and inputs (during initialisation: of the values set so
   far), checked like any output: 0, or -1 with the reason logged. Nothing of the instance changes. */
static int rhs(Instance *inst, const char *fn, double dx[N_STATES]) {
    char errs[MSG] = "";
    Simulator s = inst->sim;
    if (inst->failed) {
        logf_(inst, fmi2Error, "%s: cannot evaluate the derivatives: %s", fn, inst->failed_msg);
        return -1;
    }
    if (inst->state & (S_INSTANTIATED | S_INIT)) {
        value_errors(inst->values, 1, 1, errs, sizeof errs);
        if (!errs[0] && make_simulator(inst->values, &s) != 0) snprintf(errs, sizeof errs, "no model for these values");
    } else {
        input_errors(inst->values, errs, sizeof errs);
    }
    if (errs[0]) {
        logf_(inst, fmi2Error, "%s: derivatives refused: %s", fn, errs);
        return -1;
    }
    hold_inputs_into(inst, &s);
    /* Model Exchange: the free-surface factors at the current Fn (continuous in the state); the
       2e-5 dead band of the Co-Simulation stepping is a property of its fixed-step loop */
    derivatives(&s.model, s.state, s.rudder, s.rpm, s.GM, s.loads, NULL, s.env, dx);
    for (int i = 0; i < N_STATES; i++) {
        if (!isfinite(dx[i])) {
            logf_(inst, fmi2Error, "%s: the derivatives are not finite at this state", fn);
            return -1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------------ FMU basics */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    BEGIN("fmi2SetDebugLogging", S_ANY);
    int mask = 0;
    NEED(nCategories == 0 || categories != NULL, "fmi2SetDebugLogging", "categories is NULL");
    for (size_t i = 0; i < nCategories; i++) {
        int k, found = 0;
        for (k = 0; k < 2; k++) {
            if (categories[i] && strcmp(categories[i], CATEGORIES[k]) == 0) {
                mask |= 1 << k;
                found = 1;
            }
        }
        if (!found) {
            logf_(inst, fmi2Error, "fmi2SetDebugLogging: unknown log category %s (known: logStatusWarning, "
                  "logStatusError)", categories[i] ? categories[i] : "NULL");
            return fmi2Error;
        }
    }
    inst->logging_on = loggingOn != fmi2False;
    inst->categories = nCategories ? mask : CAT_ALL;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; /* nothing to load: the free-surface table is compiled in */
    (void)visible;
    if (functions == NULL) return NULL;
    Instance tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.host_alloc = functions->allocateMemory != NULL && functions->freeMemory != NULL;
    tmp.name = (char *)(instanceName ? instanceName : "ShipNative");
    if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) {
        logf_(&tmp, fmi2Error, "fmi2Instantiate: fmuType = %d is neither fmi2ModelExchange nor fmi2CoSimulation",
              (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, SHIP_GUID) != 0) {
        logf_(&tmp, fmi2Error, "fmi2Instantiate: GUID %s does not match this FMU's %s (modelDescription.xml and "
              "binary from different builds?)", fmuGUID ? fmuGUID : "NULL", SHIP_GUID);
        return NULL;
    }
    Instance *inst = (Instance *)alloc(&tmp, sizeof(Instance));
    if (!inst) return NULL;
    memset(inst, 0, sizeof *inst);
    inst->cb = *functions;
    inst->host_alloc = tmp.host_alloc;
    size_t n = strlen(tmp.name) + 1;
    inst->name = (char *)alloc(inst, n);
    if (!inst->name) { release(inst, inst); return NULL; }
    memcpy(inst->name, tmp.name, n);
    inst->tag = TAG_INSTANCE;
    inst->type = fmuType;
    inst->logging_on = loggingOn != fmi2False;
    inst->categories = CAT_ALL;
    inst->state = S_INSTANTIATED;
    inst->stop_time = HUGE_VAL;
    reset_values(inst);
    make_simulator(inst->values, &inst->sim);
    return inst;
}

static void free_state(const Instance *inst, StateBox *box) {
    box->tag = TAG_FREED; /* a host that uses the handle again is refused, not served stale data */
    release(inst, box);
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst || inst->tag != TAG_INSTANCE) return; /* NULL, or freed already */
    for (StateBox *b = inst->states, *next; b; b = next) { /* the states the host did not free */
        next = b->next;
        free_state(inst, b);
    }
    inst->tag = TAG_FREED;
    release(inst, inst->name);
    release(inst, inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance;
    BEGIN("fmi2SetupExperiment", S_INSTANTIATED);
    char r[40], a[40];
    if (!isfinite(startTime)) {
        logf_(inst, fmi2Error, "fmi2SetupExperiment: startTime = %s s is not finite", py_repr(startTime, r, sizeof r));
        return fmi2Error;
    }
    if (!(fabs(startTime) <= TIME_MAX)) { /* a step would not advance the clock (1e300 + 0.1 == 1e300) */
        logf_(inst, fmi2Error, "fmi2SetupExperiment: startTime = %s s is beyond +-%g s", py_repr(startTime, r, sizeof r),
              TIME_MAX);
        return fmi2Error;
    }
    if (stopTimeDefined && !(startTime <= stopTime && stopTime <= TIME_MAX)) {
        logf_(inst, fmi2Error, "fmi2SetupExperiment: stopTime = %s s must be >= startTime = %s s and at most %g s",
              py_repr(stopTime, r, sizeof r), py_repr(startTime, a, sizeof a), TIME_MAX);
        return fmi2Error;
    }
    inst->time = startTime;
    inst->stop_time = stopTimeDefined ? stopTime : HUGE_VAL;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN("fmi2EnterInitializationMode", S_INSTANTIATED);
    inst->state = S_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    BEGIN("fmi2ExitInitializationMode", S_INIT);
    char errs[MSG] = "";
    value_errors(inst->values, 1, 1, errs, sizeof errs);
    inst->state = inst->type == fmi2CoSimulation ? S_STEP_COMPLETE : S_EVENT;
    if (errs[0]) {
        inst->failed = 1;
        snprintf(inst->failed_msg, sizeof inst->failed_msg, "%s", errs);
        logf_(inst, fmi2Error, "initialisation refused, every doStep will be refused: %s", errs);
        return fmi2Error; /* every fmi2DoStep is then refused; fix the values after fmi2Reset */
    }
    inst->failed = 0;
    inst->failed_msg[0] = '\0';
    make_simulator(inst->values, &inst->sim);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN("fmi2Terminate", S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS);
    inst->state = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN("fmi2Reset", S_ANY);
    inst->state = S_INSTANTIATED;
    inst->time = 0.0;
    inst->stop_time = HUGE_VAL;
    inst->failed = 0;
    inst->failed_msg[0] = '\0';
    inst->terminated = 0;
    inst->repeats = 0;
    reset_values(inst);
    make_simulator(inst->values, &inst->sim);
    return fmi2OK;
}

/* ------------------------------------------------------------------------------ get and set */

#define S_GET (S_INIT | S_POST_INIT)
#define S_SET (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS)

/* a value as its type writes it: 7 for an Integer (not 7.0), true/false for a Boolean */
static const char *show(int type, double x, char *buf, size_t size) {
    if (type == VT_REAL) return py_repr(x, buf, size);
    if (type == VT_BOOLEAN) return x != 0.0 ? "true" : "false";
    snprintf(buf, size, "%.0f", x);
    return buf;
}

/* Check one value reference for a get/set of `type`; 0 when it is fine, else the message is logged. */
static int check_vr(Instance *inst, const char *fn, fmi2ValueReference vr, int want, int set, double value) {
    char r[40];
    if (vr >= (fmi2ValueReference)N_VARIABLES) {
        if (want == VT_REAL && !set && vr < (fmi2ValueReference)(VR_DER0 + N_STATES)) return 0; /* der(x) */
        logf_(inst, fmi2Error, "%s: value reference %u is not a variable of this FMU (0..%d%s)", fn, vr,
              want == VT_REAL && !set ? VR_DER0 + N_STATES - 1 : N_VARIABLES - 1,
              want == VT_REAL && !set ? " with the state derivatives" : "");
        return -1;
    }
    const VarInfo *vi = &VARIABLES[vr];
    int t = vi->type == VT_ENUMERATION ? VT_INTEGER : vi->type;
    if (t != want) {
        logf_(inst, fmi2Error, "%s: variable %s (value reference %u) is %s %s, not %s %s", fn, vi->name, vr,
              vi->type == VT_INTEGER || vi->type == VT_ENUMERATION ? "an" : "a", type_name(vi->type),
              want == VT_INTEGER ? "an" : "a", type_name(want));
        return -1;
    }
    if (!set) return 0;
    if (vi->causality == VC_OUTPUT) {
        logf_(inst, fmi2Error, "%s: variable %s (value reference %u) is an output and cannot be set (value %s refused)",
              fn, vi->name, vr, show(want, value, r, sizeof r));
        return -1;
    }
    if (vi->causality == VC_PARAMETER && !(inst->state & (S_INSTANTIATED | S_INIT))) {
        char old[40];
        logf_(inst, fmi2Error, "%s: parameter %s (value reference %u) is fixed: it can be set only before "
              "fmi2ExitInitializationMode; value %s refused, %s kept", fn, vi->name, vr, show(want, value, r, sizeof r),
              show(want, inst->values[vr], old, sizeof old));
        return -1;
    }
    return 0;
}

static fmi2Status get_values(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr, int type,
                             double *out) {
    double o[N_OUTPUTS], dx[N_STATES];
    int have_o = 0, have_dx = 0;
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, fn, vr[i], type, 0, 0.0)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)N_VARIABLES) {
            if (!have_dx) {
                if (rhs(inst, fn, dx) != 0) return fmi2Error;
                have_dx = 1;
            }
            out[i] = dx[vr[i] - VR_DER0];
        } else if (VARIABLES[vr[i]].output) {
            if (!have_o) { outputs(inst, o); have_o = 1; }
            out[i] = o[VARIABLES[vr[i]].output - 1];
        } else {
            out[i] = inst->values[vr[i]];
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    BEGIN("fmi2GetReal", S_GET);
    NEED(nvr == 0 || (vr && value), "fmi2GetReal", "vr or value is NULL");
    return get_values(inst, "fmi2GetReal", vr, nvr, VT_REAL, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    BEGIN("fmi2GetInteger", S_GET);
    NEED(nvr == 0 || (vr && value), "fmi2GetInteger", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2GetInteger", vr[i], VT_INTEGER, 0, 0.0)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = (fmi2Integer)inst->values[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    BEGIN("fmi2GetBoolean", S_GET);
    NEED(nvr == 0 || (vr && value), "fmi2GetBoolean", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2GetBoolean", vr[i], VT_BOOLEAN, 0, 0.0)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = inst->values[vr[i]] != 0.0 ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    BEGIN("fmi2GetString", S_GET);
    (void)value;
    if (nvr > 0) {
        logf_(inst, fmi2Error, "fmi2GetString: this FMU has no String variables (value reference %u)", vr ? vr[0] : 0u);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    BEGIN("fmi2SetReal", S_SET);
    NEED(nvr == 0 || (vr && value), "fmi2SetReal", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2SetReal", vr[i], VT_REAL, 1, value[i])) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) inst->values[vr[i]] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    BEGIN("fmi2SetInteger", S_SET);
    NEED(nvr == 0 || (vr && value), "fmi2SetInteger", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2SetInteger", vr[i], VT_INTEGER, 1, (double)value[i])) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) inst->values[vr[i]] = (double)value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    BEGIN("fmi2SetBoolean", S_SET);
    NEED(nvr == 0 || (vr && value), "fmi2SetBoolean", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2SetBoolean", vr[i], VT_BOOLEAN, 1, value[i] ? 1.0 : 0.0)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) inst->values[vr[i]] = value[i] != fmi2False ? 1.0 : 0.0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    BEGIN("fmi2SetString", S_SET);
    (void)value;
    if (nvr > 0) {
        logf_(inst, fmi2Error, "fmi2SetString: this FMU has no String variables (value reference %u)", vr ? vr[0] : 0u);
        return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------ FMU state */

/* Layout (version 4, little-endian): magic "SHIPFMUN", u32 version, u32 total size, char guid[40],
   u32 N_VARIABLES, f64 values[N_VARIABLES], f64 time, f64 stop time, i32 machine state, i32 failed,
   char msg[1024], f64 state[10], rudder, rpm, GM, loads[4], i32 warned, f64 Fn_lin, env_inputs[4],
   u64 FNV-1a of all before. The free-surface factors are recomputed from Fn_lin (as the Python slave), never
   read. (Version 3 also held the current the state was relative to: gone with the current's impulse.) */
#define BLOB_MAGIC "SHIPFMUN"
#define BLOB_VERSION 4u
#define BLOB_GUID 40
#define BLOB_SIZE (8 + 4 + 4 + BLOB_GUID + 4 + 8 * N_VARIABLES + 8 + 8 + 4 + 4 + 1024 \
                   + 8 * (N_STATES + 3 + N_LOADS) + 4 + 8 + 8 * 4 + 8)


typedef struct { unsigned char *p; size_t o; } Cursor;

static void put_u32(Cursor *c, uint32_t v) { for (int i = 0; i < 4; i++) c->p[c->o++] = (unsigned char)(v >> (8 * i)); }
static void put_u64(Cursor *c, uint64_t v) { for (int i = 0; i < 8; i++) c->p[c->o++] = (unsigned char)(v >> (8 * i)); }
static void put_f64(Cursor *c, double x) { uint64_t v; memcpy(&v, &x, 8); put_u64(c, v); }
static void put_raw(Cursor *c, const void *s, size_t n) { memcpy(c->p + c->o, s, n); c->o += n; }
static uint32_t get_u32(Cursor *c) { uint32_t v = 0; for (int i = 0; i < 4; i++) v |= (uint32_t)c->p[c->o++] << (8 * i); return v; }
static uint64_t get_u64(Cursor *c) { uint64_t v = 0; for (int i = 0; i < 8; i++) v |= (uint64_t)c->p[c->o++] << (8 * i); return v; }
static double get_f64(Cursor *c) { uint64_t v = get_u64(c); double x; memcpy(&x, &v, 8); return x; }
static void get_raw(Cursor *c, void *d, size_t n) { memcpy(d, c->p + c->o, n); c->o += n; }

static void serialize(const Instance *inst, unsigned char *buf) {
    Cursor c = {buf, 0};
    char g[BLOB_GUID] = {0};
    const Simulator *s = &inst->sim;
    put_raw(&c, BLOB_MAGIC, 8);
    put_u32(&c, BLOB_VERSION);
    put_u32(&c, (uint32_t)BLOB_SIZE);
    snprintf(g, sizeof g, "%s", SHIP_GUID);
    put_raw(&c, g, BLOB_GUID);
    put_u32(&c, N_VARIABLES);
    for (int i = 0; i < N_VARIABLES; i++) put_f64(&c, inst->values[i]);
    put_f64(&c, inst->time);
    put_f64(&c, inst->stop_time);
    put_u32(&c, (uint32_t)inst->state);
    put_u32(&c, (uint32_t)inst->failed);
    put_raw(&c, inst->failed_msg, sizeof inst->failed_msg);
    for (int i = 0; i < N_STATES; i++) put_f64(&c, s->state[i]);
    put_f64(&c, s->rudder);
    put_f64(&c, s->rpm);
    put_f64(&c, s->GM);
    for (int i = 0; i < N_LOADS; i++) put_f64(&c, s->loads[i]);
    put_u32(&c, (uint32_t)s->warned);
    put_f64(&c, s->Fn_lin);
    for (int i = 0; i < 4; i++) put_f64(&c, s->env_inputs[i]);
    put_u64(&c, fnv1a(buf, c.o));
}

/* Check a blob and decode it into `out` (values, time, failed, sim); the machine state into *mstate.
   Returns 0, or -1 with the reason logged. Nothing of `inst` changes. */
static int deserialize(Instance *inst, const char *fn, const unsigned char *buf, size_t size, Instance *out,
                       MachineState *mstate) {
    char why[MSG] = "", r[40];
    Cursor c = {(unsigned char *)buf, 0};
    if (buf == NULL) { logf_(inst, fmi2Error, "%s: the FMU state is NULL", fn); return -1; }
    if (size < 16 || memcmp(buf, BLOB_MAGIC, 8) != 0) {
        logf_(inst, fmi2Error, "%s: not an FMU state of %s (no %s header): refused, current state kept", fn,
              SHIP_MODEL_IDENTIFIER, BLOB_MAGIC);
        return -1;
    }
    c.o = 8;
    uint32_t version = get_u32(&c), total = get_u32(&c);
    if (version != BLOB_VERSION || total != (uint32_t)BLOB_SIZE || size < (size_t)BLOB_SIZE) {
        logf_(inst, fmi2Error, "%s: FMU state layout version %u of %u bytes (%zu given); this FMU reads version %u of "
              "%d bytes: refused, current state kept", fn, version, total, size, BLOB_VERSION, (int)BLOB_SIZE);
        return -1;
    }
    if (fnv1a(buf, BLOB_SIZE - 8) != (c.o = BLOB_SIZE - 8, get_u64(&c))) {
        logf_(inst, fmi2Error, "%s: FMU state checksum mismatch (corrupted): refused, current state kept", fn);
        return -1;
    }
    c.o = 16;
    char g[BLOB_GUID + 1] = {0};
    get_raw(&c, g, BLOB_GUID);
    if (strcmp(g, SHIP_GUID) != 0) {
        logf_(inst, fmi2Error, "%s: FMU state of another model (GUID %s, this is %s): refused, current state kept",
              fn, g, SHIP_GUID);
        return -1;
    }
    if (get_u32(&c) != N_VARIABLES) {
        logf_(inst, fmi2Error, "%s: FMU state with another number of variables: refused", fn);
        return -1;
    }
    *out = *inst;
    for (int i = 0; i < N_VARIABLES; i++) out->values[i] = get_f64(&c);
    out->time = get_f64(&c);
    out->stop_time = get_f64(&c);
    *mstate = (MachineState)get_u32(&c);
    out->failed = (int)get_u32(&c);
    get_raw(&c, out->failed_msg, sizeof out->failed_msg);
    Simulator *s = &out->sim;
    for (int i = 0; i < N_STATES; i++) s->state[i] = get_f64(&c);
    s->rudder = get_f64(&c);
    s->rpm = get_f64(&c);
    s->GM = get_f64(&c);
    for (int i = 0; i < N_LOADS; i++) s->loads[i] = get_f64(&c);
    s->warned = (int)get_u32(&c);
    s->Fn_lin = get_f64(&c);
    double env_in[4];
    for (int i = 0; i < 4; i++) env_in[i] = get_f64(&c);

    /* validated like any input: a crafted blob with a good checksum is still checked */
    for (int i = 0; i < N_VARIABLES; i++) {
        const VarInfo *vi = &VARIABLES[i];
        double v = out->values[i];
        if ((vi->type == VT_BOOLEAN && v != 0.0 && v != 1.0) ||
            ((vi->type == VT_INTEGER || vi->type == VT_ENUMERATION) && !(v == floor(v) && fabs(v) < 2147483648.0))) {
            char m[256];
            snprintf(m, sizeof m, "%s %s = %s", type_name(vi->type), vi->name, py_repr(v, r, sizeof r));
            append(why, sizeof why, m);
        }
    }
    if (*mstate != S_INIT && !(*mstate & S_POST_INIT && (*mstate & (*mstate - 1)) == 0))
        append(why, sizeof why, "unknown instance state");
    if (out->failed != 0 && out->failed != 1) append(why, sizeof why, "bad failed flag");
    if (memchr(out->failed_msg, '\0', sizeof out->failed_msg) == NULL) append(why, sizeof why, "unterminated message");
    else if (out->failed && !out->failed_msg[0]) append(why, sizeof why, "failed without a reason");
    /* a clock beyond TIME_MAX would not advance by a step (1e300 + 0.1 == 1e300) */
    if (!(fabs(out->time) <= TIME_MAX) || !(out->stop_time >= out->time) ||
        !(out->stop_time <= TIME_MAX || out->stop_time == HUGE_VAL)) {
        char m[160], b[40];
        snprintf(m, sizeof m, "time = %s s, stop time = %s s (at most %g s)", py_repr(out->time, r, sizeof r),
                 py_repr(out->stop_time, b, sizeof b), TIME_MAX);
        append(why, sizeof why, m);
    }
    if (!why[0] && !out->failed && *mstate != S_INIT) parameter_errors(out->values, why, sizeof why);
    int finite = isfinite(s->rudder) && isfinite(s->rpm) && isfinite(s->GM) && isfinite(s->Fn_lin);
    for (int i = 0; i < N_STATES; i++) finite = finite && isfinite(s->state[i]);
    for (int i = 0; i < N_LOADS; i++) finite = finite && isfinite(s->loads[i]);
    for (int i = 0; i < 4; i++) finite = finite && isfinite(env_in[i]);
    if (!finite) append(why, sizeof why, "non-finite simulator state");
    else {
        /* the inputs held over the last step (rudder, rpm, GM, loads, environment) must be ones the inputs may
           hold: the outputs are computed from them (a held GM of 1e308 gave K_wind = -inf) */
        double held[N_VARIABLES];
        char herr[MSG] = "";
        memcpy(held, out->values, sizeof held);
        held[VR_rudder] = s->rudder; held[VR_rpm] = s->rpm; held[VR_GM] = s->GM;
        held[VR_X_ext] = s->loads[0]; held[VR_Y_ext] = s->loads[1]; held[VR_K_ext] = s->loads[2];
        held[VR_N_ext] = s->loads[3];
        held[VR_current_speed] = env_in[0]; held[VR_current_direction] = env_in[1];
        held[VR_wind_speed] = env_in[2]; held[VR_wind_direction] = env_in[3];
        input_errors(held, herr, sizeof herr);
        if (herr[0]) { append(why, sizeof why, "held inputs: "); append(why, sizeof why, herr); }
    }
    if (finite && *mstate != S_INIT) {
        for (int i = 0; i < N_STATES; i++) {
            double bound = state_bound(i, out->failed ? SHIP_PI / 2 : out->values[VR_rudder_max]);
            if (!(fabs(s->state[i]) <= bound)) {
                char m[128], b[40];
                snprintf(m, sizeof m, "state %d = %s beyond %s", i, py_repr(s->state[i], r, sizeof r),
                         py_repr(bound, b, sizeof b));
                append(why, sizeof why, m);
                break;
            }
        }
        if (!(s->Fn_lin == -1.0 || (out->values[VR_free_surface] != 0.0 && s->Fn_lin >= 0.0 && s->Fn_lin <= 1.0)))
            append(why, sizeof why, "free-surface Froude number out of range");
        /* a state no step could leave, also under a failed initialisation (its outputs are still read) */
        char m[SIM_MSG];
        if (!why[0] && simulator_state_error(s, s->state, m, sizeof m) != SIM_OK) append(why, sizeof why, m);
    }
    if (s->warned & ~(WARN_U_MIN | WARN_PHI | WARN_REVERSE | WARN_RPM_MAX)) append(why, sizeof why, "bad warning flags");
    if (why[0]) {
        logf_(inst, fmi2Error, "%s: FMU state refused, current state kept: %s", fn, why);
        return -1;
    }
    /* the model (coefficients, limits, mass matrix, free-surface reference) from the restored values */
    if (!out->failed && *mstate != S_INIT) {
        Setup st = setup_of(out->values);
        Simulator fresh;
        double keep[N_STATES + 3 + N_LOADS + 1];
        int warned = s->warned;
        memcpy(keep, s->state, sizeof(double) * N_STATES);
        keep[N_STATES] = s->rudder; keep[N_STATES + 1] = s->rpm; keep[N_STATES + 2] = s->GM;
        memcpy(keep + N_STATES + 3, s->loads, sizeof(double) * N_LOADS);
        keep[N_STATES + 3 + N_LOADS] = s->Fn_lin;
        st.start_steady = 0; /* the state is restored: no steady-speed search */
        simulator_init(&fresh, &st, keep[N_STATES + 1], keep[N_STATES], keep[N_STATES + 2]);
        memcpy(fresh.state, keep, sizeof(double) * N_STATES);
        memcpy(fresh.loads, keep + N_STATES + 3, sizeof(double) * N_LOADS);
        fresh.Fn_lin = keep[N_STATES + 3 + N_LOADS];
        /* the factors are a function of the Froude number they were taken at: recompute, bit for bit */
        if (fresh.Fn_lin == -1.0) memcpy(fresh.lin, fresh.model.base_linear, sizeof fresh.lin);
        else model_linear(&fresh.model, fresh.Fn_lin, fresh.lin);
        fresh.warned = warned;
        fresh.setup = setup_of(out->values);
        simulator_set_environment(&fresh, env_in[0], env_in[1], env_in[2], env_in[3]);
        *s = fresh;
    }
    return 0;
}

static fmi2Status restore(Instance *inst, const char *fn, const unsigned char *buf, size_t size) {
    Instance tmp;
    MachineState ms;
    if (deserialize(inst, fn, buf, size, &tmp, &ms) != 0) return fmi2Error;
    int pre_blob = ms == S_INIT, pre_now = (inst->state & (S_INSTANTIATED | S_INIT)) != 0;
    if (pre_blob != pre_now) {
        logf_(inst, fmi2Error, "%s: an FMU state taken %s initialisation cannot be restored %s it: refused, current "
              "state kept", fn, pre_blob ? "during" : "after", pre_now ? "before the end of" : "after");
        return fmi2Error;
    }
    if (!pre_now) inst->sim = tmp.sim;
    memcpy(inst->values, tmp.values, sizeof inst->values);
    inst->time = tmp.time;
    inst->stop_time = tmp.stop_time;
    inst->failed = tmp.failed;
    memcpy(inst->failed_msg, tmp.failed_msg, sizeof inst->failed_msg);
    if (inst->state == S_TERMINATED) inst->state = inst->type == fmi2CoSimulation ? S_STEP_COMPLETE : S_EVENT;
    inst->terminated = 0; /* another state: a step from it may go on */
    inst->repeats = 0;
    return fmi2OK;
}

#define S_STATE (S_INIT | S_POST_INIT)

/* The FMU states this instance made and has not freed: a handle is looked up by its address, so a NULL,
   freed, uninitialised or foreign handle is refused without reading the memory it points to. A state moves
   to another instance by fmi2SerializeFMUstate / fmi2DeSerializeFMUstate. */
static StateBox *own_state(const Instance *inst, fmi2FMUstate s) {
    for (StateBox *b = inst->states; b; b = b->next)
        if ((void *)b == s) return b;
    return NULL;
}

static StateBox *new_state(Instance *inst, const char *fn) {
    StateBox *b = (StateBox *)alloc(inst, sizeof(StateBox) + BLOB_SIZE);
    if (!b) { logf_(inst, fmi2Error, "%s: out of memory", fn); return NULL; }
    b->tag = TAG_STATE;
    b->next = inst->states;
    inst->states = b;
    return b;
}

static StateBox *state_of(Instance *inst, const char *fn, fmi2FMUstate s) {
    StateBox *b = own_state(inst, s);
    if (!b) logf_(inst, fmi2Error, "%s: %s is not an FMU state of this instance (%s): refused, nothing changed", fn,
                  s ? "the handle" : "NULL", s ? "freed, never returned by fmi2GetFMUstate or "
                  "fmi2DeSerializeFMUstate here, or another instance's: move states with fmi2SerializeFMUstate" : "no state");
    return b;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2GetFMUstate", S_STATE);
    NEED(FMUstate != NULL, "fmi2GetFMUstate", "FMUstate is NULL");
    /* *FMUstate != NULL: a state returned before, to be reused (FMI 2.0 2.1.8); anything else gets a new one */
    StateBox *box = *FMUstate ? own_state(inst, *FMUstate) : NULL;
    if (!box && !(box = new_state(inst, "fmi2GetFMUstate"))) return fmi2Error;
    serialize(inst, box->blob);
    *FMUstate = box;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    BEGIN("fmi2SetFMUstate", S_STATE);
    StateBox *box = state_of(inst, "fmi2SetFMUstate", FMUstate);
    if (!box) return fmi2Error;
    return restore(inst, "fmi2SetFMUstate", box->blob, BLOB_SIZE);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2FreeFMUstate", S_ANY);
    NEED(FMUstate != NULL, "fmi2FreeFMUstate", "FMUstate is NULL");
    if (*FMUstate == NULL) return fmi2OK; /* nothing to free, as free(NULL) */
    StateBox *box = state_of(inst, "fmi2FreeFMUstate", *FMUstate);
    if (!box) return fmi2Error;
    for (StateBox **p = &inst->states; *p; p = &(*p)->next) {
        if (*p == box) { *p = box->next; break; }
    }
    free_state(inst, box);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    BEGIN("fmi2SerializedFMUstateSize", S_ANY);
    NEED(size != NULL, "fmi2SerializedFMUstateSize", "size is NULL");
    if (!state_of(inst, "fmi2SerializedFMUstateSize", FMUstate)) return fmi2Error;
    *size = BLOB_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    BEGIN("fmi2SerializeFMUstate", S_ANY);
    NEED(serializedState != NULL, "fmi2SerializeFMUstate", "the buffer is NULL");
    StateBox *box = state_of(inst, "fmi2SerializeFMUstate", FMUstate);
    if (!box) return fmi2Error;
    if (size < (size_t)BLOB_SIZE) {
        logf_(inst, fmi2Error, "fmi2SerializeFMUstate: buffer of %zu bytes, %d needed", size, (int)BLOB_SIZE);
        return fmi2Error;
    }
    memcpy(serializedState, box->blob, BLOB_SIZE);
    return fmi2OK;
}

/* *FMUstate is an output (FMI 2.0 2.1.8): it is written, never read; a new state every time */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    BEGIN("fmi2DeSerializeFMUstate", S_ANY);
    NEED(FMUstate != NULL, "fmi2DeSerializeFMUstate", "FMUstate is NULL");
    Instance tmp;
    MachineState ms;
    if (deserialize(inst, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, &tmp, &ms) != 0)
        return fmi2Error;
    StateBox *box = new_state(inst, "fmi2DeSerializeFMUstate");
    if (!box) return fmi2Error;
    memcpy(box->blob, serializedState, BLOB_SIZE);
    *FMUstate = box;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    BEGIN("fmi2GetDirectionalDerivative", S_ANY);
    logf_(inst, fmi2Error, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false)");
    return fmi2Error;
}

/* ------------------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    BEGIN("fmi2SetRealInputDerivatives", S_ANY);
    if (nvr == 0) return fmi2OK;
    logf_(inst, fmi2Error, "fmi2SetRealInputDerivatives: inputs are held over a step (canInterpolateInputs = false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    BEGIN("fmi2GetRealOutputDerivatives", S_ANY);
    if (nvr == 0) return fmi2OK;
    logf_(inst, fmi2Error, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

/* A refused doStep. The same step with the same inputs would be refused again: fmi2Terminated is true. The
   reason is logged once however often the same step comes again; the REPEATS_MAX-th identical retry (a host
   that does not read fmi2Terminated) is answered fmi2Error, so that no host retries for ever. */
static fmi2Status refuse_step(Instance *inst, double t, double H, const char *text) {
    unsigned char k[8 * (2 + N_VARIABLES)];
    char a[40];
    memcpy(k, &t, 8);
    memcpy(k + 8, &H, 8);
    memcpy(k + 16, inst->values, sizeof inst->values);
    uint64_t key = fnv1a(k, sizeof k);
    inst->terminated = 1;
    if (inst->repeats && key == inst->refusal) {
        if (++inst->repeats < REPEATS_MAX) return fmi2Discard;
        if (inst->repeats == REPEATS_MAX)
            logf_(inst, fmi2Error, "fmi2DoStep: the step from t = %s s was refused %d times with the same inputs "
                  "(fmi2Terminated is true after the first): fmi2Error, the run cannot go on from here",
                  py_repr(t, a, sizeof a), REPEATS_MAX);
        else
            inst->repeats = REPEATS_MAX + 1; /* one line only, and no overflow */
        return fmi2Error;
    }
    inst->refusal = key;
    inst->repeats = 1;
    emit(inst, fmi2Error, text);
    return fmi2Discard;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN("fmi2DoStep", S_STEP_COMPLETE);
    char errs[MSG], m[512], a[40], b[40], text[MSG + 64];
    errs[0] = '\0'; /* (not = "": that would clear all MSG bytes at every step) */
    double t = currentCommunicationPoint, H = communicationStepSize;
    if (inst->failed) {
        snprintf(text, sizeof text, "step refused: %s", inst->failed_msg);
        return refuse_step(inst, t, H, text);
    }
    if (!inputs_ok(inst->values)) input_errors(inst->values, errs, sizeof errs);
    if (!(H > 0.0) || !isfinite(H)) {
        snprintf(m, sizeof m, "communicationStepSize = %s s must be finite and > 0", py_repr(H, a, sizeof a));
        append(errs, sizeof errs, m);
    } else if (!(fabs((inst->time + H) - inst->time - H) <= 1e-3 * H)) { /* the clock would not move by H */
        snprintf(m, sizeof m, "communicationStepSize = %s s is below the clock's resolution at t = %s s",
                 py_repr(H, a, sizeof a), py_repr(inst->time, b, sizeof b));
        append(errs, sizeof errs, m);
    } else if (!(inst->time + H <= inst->stop_time + 1e-9 * py_max(1.0, fabs(inst->stop_time)))) {
        snprintf(m, sizeof m, "the step to %s s goes past stopTime = %s s", py_repr(inst->time + H, a, sizeof a),
                 py_repr(inst->stop_time, b, sizeof b));
        append(errs, sizeof errs, m);
    }
    if (!(fabs(t - inst->time) <= 1e-9 * py_max(1.0, fabs(inst->time)))) {
        snprintf(m, sizeof m, "currentCommunicationPoint = %s s does not match the FMU time %s s",
                 py_repr(t, a, sizeof a), py_repr(inst->time, b, sizeof b));
        append(errs, sizeof errs, m);
    }
    if (errs[0]) {
        snprintf(text, sizeof text, "step rejected, state kept: %s", errs);
        return refuse_step(inst, t, H, text);
    }
    /* a refused step changes nothing: also the inputs held (the outputs depend on them) */
    Simulator *sim = &inst->sim;
    double held[3 + N_LOADS + 4 + N_ENV];
    held[0] = sim->rudder; held[1] = sim->rpm; held[2] = sim->GM;
    memcpy(held + 3, sim->loads, sizeof sim->loads);
    memcpy(held + 3 + N_LOADS, sim->env_inputs, sizeof sim->env_inputs);
    memcpy(held + 3 + N_LOADS + 4, sim->env, sizeof sim->env);
    hold_inputs(inst);
    int warnings;
    if (simulator_advance(sim, H, &warnings, m, sizeof m) != SIM_OK) {
        sim->rudder = held[0]; sim->rpm = held[1]; sim->GM = held[2];
        memcpy(sim->loads, held + 3, sizeof sim->loads);
        memcpy(sim->env_inputs, held + 3 + N_LOADS, sizeof sim->env_inputs);
        memcpy(sim->env, held + 3 + N_LOADS + 4, sizeof sim->env);
        snprintf(text, sizeof text, "step from t = %s s rejected: %s", py_repr(t, a, sizeof a), m);
        return refuse_step(inst, t, H, text);
    }
    for (int w = WARN_U_MIN; w <= WARN_RPM_MAX; w <<= 1) {
        if (warnings & w) {
            simulator_warning(&inst->sim, w, m, sizeof m);
            logf_(inst, fmi2Warning, "t = %.6g s: %s", t + H, m);
        }
    }
    inst->time = t + H;
    inst->terminated = 0;
    inst->repeats = 0;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN("fmi2CancelStep", S_ANY);
    logf_(inst, fmi2Error, "fmi2CancelStep: steps are synchronous (canRunAsynchronuously = false)");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    BEGIN("fmi2GetStatus", S_POST_INIT);
    return fmi2Discard; /* fmi2DoStepStatus: only after fmi2Pending, which this FMU never returns */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    BEGIN("fmi2GetRealStatus", S_POST_INIT);
    NEED(value != NULL, "fmi2GetRealStatus", "value is NULL");
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    BEGIN("fmi2GetIntegerStatus", S_POST_INIT);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    BEGIN("fmi2GetBooleanStatus", S_POST_INIT);
    NEED(value != NULL, "fmi2GetBooleanStatus", "value is NULL");
    if (s != fmi2Terminated) return fmi2Discard;
    *value = inst->terminated ? fmi2True : fmi2False; /* see refuse_step */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    BEGIN("fmi2GetStringStatus", S_POST_INIT);
    if (value) *value = "";
    return fmi2Discard;
}

/* ------------------------------------------------------------------------------ Model Exchange */

static fmi2Status me_only(Instance *inst, const char *fn) {
    logf_(inst, fmi2Error, "%s is a Model Exchange function; this instance is Co-Simulation", fn);
    return fmi2Error;
}
#define BEGIN_ME(fn, mask) BEGIN(fn, S_ANY); if (inst->type != fmi2ModelExchange) return me_only(inst, fn); \
    if (!(inst->state & (mask))) return bad_state(inst, fn)

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    BEGIN_ME("fmi2EnterEventMode", S_CONTINUOUS);
    inst->state = S_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    BEGIN_ME("fmi2NewDiscreteStates", S_EVENT);
    NEED(info != NULL, "fmi2NewDiscreteStates", "fmi2EventInfo is NULL");
    /* no discrete states and no events: the saturations and the rate limiter are inside the rhs, and the
       states never jump (a changed current enters the kinematics only: docs/MODEL.md §13). The inputs set at
       this event are checked as a doStep checks them. */
    if (!inst->failed && !inputs_ok(inst->values)) {
        char m[MSG] = "", a[40];
        input_errors(inst->values, m, sizeof m);
        logf_(inst, fmi2Error, "fmi2NewDiscreteStates: event at t = %s s refused, state kept: %s",
              py_repr(inst->time, a, sizeof a), m);
        return fmi2Error;
    }
    if (!inst->failed) hold_inputs(inst);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    BEGIN_ME("fmi2EnterContinuousTimeMode", S_EVENT);
    inst->state = S_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN_ME("fmi2CompletedIntegratorStep", S_CONTINUOUS);
    NEED(enterEventMode != NULL && terminateSimulation != NULL, "fmi2CompletedIntegratorStep", "NULL argument");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    char m[512];
    int finite = 1;
    for (int i = 0; i < N_STATES; i++) finite = finite && isfinite(inst->sim.state[i]);
    const Limits *lim = &inst->sim.model.lim;
    double U = finite ? py_hypot(inst->sim.state[0], inst->sim.state[1]) : 0.0;
    double root = sqrt(inst->sim.model.P.g * inst->sim.model.P.L);
    if (!finite || fabs(inst->sim.state[7]) > lim->phi_capsize || U > lim->Fn_max * root) {
        char why[160];
        if (!finite) snprintf(why, sizeof why, "the state became non-finite");
        else if (U > lim->Fn_max * root)
            snprintf(why, sizeof why, "speed U = %.3g m/s (Fn %.3g) beyond Fn %g, far outside the model's data", U,
                     U / root, lim->Fn_max);
        else snprintf(why, sizeof why, "roll |phi| = %.1f deg: the ship capsizes", fabs(inst->sim.state[7]) * (180.0 / SHIP_PI));
        logf_(inst, fmi2Error, "t = %.6g s: %s: simulation terminated", inst->time, why);
        *terminateSimulation = fmi2True;
        return fmi2OK;
    }
    hold_inputs(inst);
    int w = simulator_check_validity(&inst->sim);
    for (int k = WARN_U_MIN; k <= WARN_RPM_MAX; k <<= 1) {
        if (w & k) {
            simulator_warning(&inst->sim, k, m, sizeof m);
            logf_(inst, fmi2Warning, "t = %.6g s: %s", inst->time, m);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    BEGIN_ME("fmi2SetTime", S_EVENT | S_CONTINUOUS);
    if (!(fabs(time) <= TIME_MAX)) {
        char r[40];
        logf_(inst, fmi2Error, "fmi2SetTime: time = %s s must be finite and within +-%g s", py_repr(time, r, sizeof r),
              TIME_MAX);
        return fmi2Error;
    }
    inst->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    BEGIN_ME("fmi2SetContinuousStates", S_CONTINUOUS);
    NEED(x != NULL, "fmi2SetContinuousStates", "x is NULL");
    if (nx != N_STATES) {
        logf_(inst, fmi2Error, "fmi2SetContinuousStates: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    /* An integrator's trial state may pass the model's domain (capsize, Fn 0.6) on the way to a step that
       fmi2CompletedIntegratorStep then ends with terminateSimulation, as a doStep refuses it: so u, v and phi
       are refused here only at ten times their bounds (no integrator gets there), the others (the rudder and
       shaft, held by their saturations) at their bounds, and nothing that is not finite. */
    for (size_t i = 0; i < N_STATES; i++) {
        double bound = state_bound((int)i, inst->values[VR_rudder_max]) * (i == 0 || i == 1 || i == 7 ? 10.0 : 1.0);
        if (!(fabs(x[i]) <= bound)) { /* NaN fails too */
            char r[40], b[40];
            logf_(inst, fmi2Error, "fmi2SetContinuousStates: state %zu = %s beyond %s: refused, state kept", i,
                  py_repr(x[i], r, sizeof r), py_repr(bound, b, sizeof b));
            return fmi2Error;
        }
    }
    memcpy(inst->sim.state, x, sizeof inst->sim.state);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives_[], size_t nx) {
    BEGIN_ME("fmi2GetDerivatives", S_EVENT | S_CONTINUOUS | S_TERMINATED);
    NEED(derivatives_ != NULL, "fmi2GetDerivatives", "derivatives is NULL");
    if (nx != N_STATES) {
        logf_(inst, fmi2Error, "fmi2GetDerivatives: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    double dx[N_STATES];
    if (rhs(inst, "fmi2GetDerivatives", dx) != 0) return fmi2Error;
    memcpy(derivatives_, dx, sizeof dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    BEGIN_ME("fmi2GetEventIndicators", S_EVENT | S_CONTINUOUS | S_TERMINATED);
    if (ni != 0) {
        logf_(inst, fmi2Error, "fmi2GetEventIndicators: ni = %zu, this FMU has no event indicators", ni);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    BEGIN_ME("fmi2GetContinuousStates", S_EVENT | S_CONTINUOUS | S_TERMINATED);
    NEED(x != NULL, "fmi2GetContinuousStates", "x is NULL");
    if (nx != N_STATES) {
        logf_(inst, fmi2Error, "fmi2GetContinuousStates: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    memcpy(x, inst->sim.state, sizeof inst->sim.state);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    BEGIN_ME("fmi2GetNominalsOfContinuousStates", S_ANY);
    /* u, v, r, x, y, psi, p, phi, delta, n: the scale of each in a manoeuvre */
    static const double nominal[N_STATES] = {10.0, 1.0, 0.01, 1000.0, 1000.0, 1.0, 0.01, 0.1, 0.1, 100.0};
    NEED(x_nominal != NULL, "fmi2GetNominalsOfContinuousStates", "x_nominal is NULL");
    if (nx != N_STATES) {
        logf_(inst, fmi2Error, "fmi2GetNominalsOfContinuousStates: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    memcpy(x_nominal, nominal, sizeof nominal);
    return fmi2OK;
}
