/* The FMI 2.0 layer: directional derivatives (FMI 2.0.4 §2.1.9 fmi2GetDirectionalDerivative; docs/NATIVE.md
 * "Directional derivatives"). ship_directional and ship_adjoint are instance-level and FMI-version neutral (value
 * references, a seed, a result), so that an FMI 3 layer's fmi3GetDirectionalDerivative / fmi3GetAdjointDerivative
 * can call them too.
 *
 * Unknowns: the state derivatives der(x) and the outputs; knowns: the states (Model Exchange only) and the Real
 * inputs. The core computes ẋ and the outputs with their derivative along the seed (ship_simulator_jvp: dual
 * numbers through the physics, central differences through the seaway) at the current state, the current inputs
 * and the current time, as fmi2GetDerivatives and fmi2GetReal evaluate them. In Co-Simulation the outputs at a
 * communication point are those of the step that led there and do not move with an input set since (no direct
 * feedthrough; fmi2GetReal shows the same): their derivatives with respect to the inputs are 0; der(x) follows the
 * current inputs, as fmi2GetReal of der(x) does.
 */
#include "fmi2.h"

#define S_DERIV (S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS | S_TERMINATED)

static const int STATE_VR[N_STATES] = {VR_u, VR_v, VR_r, VR_x, VR_y, VR_psi, VR_p, VR_phi, VR_rudder_angle, VR_shaft_rpm};
static const int INPUT_VR[N_KNOWNS - N_STATES] = {VR_rudder, VR_rpm, VR_GM, VR_X_ext, VR_Y_ext, VR_K_ext, VR_N_ext,
                                                  VR_current_speed, VR_current_direction, VR_wind_speed,
                                                  VR_wind_direction, VR_wave_height_factor};

/* the KN_* index of a known's value reference, or -1 (logged) */
static int known_index(const Instance *inst, const char *fn, unsigned vr) {
    for (int i = 0; i < N_KNOWNS - N_STATES; i++)
        if ((unsigned)INPUT_VR[i] == vr) return N_STATES + i;
    for (int i = 0; i < N_STATES; i++) {
        if ((unsigned)STATE_VR[i] != vr) continue;
        if (inst->type == fmi2ModelExchange) return i;
        ship_log(inst, fmi2Error, "%s: known %s (value reference %u) is a state: in Co-Simulation the knowns are the "
                 "Real inputs (a host does not set the states)", fn, VARIABLES[vr].name, vr);
        return -1;
    }
    if (vr < (unsigned)N_VARIABLES)
        ship_log(inst, fmi2Error, "%s: known %s (value reference %u) is neither a state nor a Real input", fn,
                 VARIABLES[vr].name, vr);
    else
        ship_log(inst, fmi2Error, "%s: known value reference %u is not a state or an input of this FMU", fn, vr);
    return -1;
}

/* an unknown as an index: 0..N_STATES-1 der(x), N_STATES + OUT_* an output; -1 (logged) */
static int unknown_index(const Instance *inst, const char *fn, unsigned vr) {
    if (vr >= (unsigned)VR_DER0 && vr < (unsigned)(VR_DER0 + N_STATES)) return (int)(vr - VR_DER0);
    if (vr < (unsigned)N_VARIABLES && VARIABLES[vr].output) return N_STATES + VARIABLES[vr].output - 1;
    if (vr < (unsigned)N_VARIABLES)
        ship_log(inst, fmi2Error, "%s: unknown %s (value reference %u) is neither an output nor a state derivative",
                 fn, VARIABLES[vr].name, vr);
    else
        ship_log(inst, fmi2Error, "%s: unknown value reference %u is not a variable of this FMU (0..%d with the "
                 "state derivatives)", fn, vr, VR_DER0 + N_STATES - 1);
    return -1;
}

/* the checks every call shares: state, arrays, references, the instance's inputs */
static int check_call(Instance *inst, const char *fn, const unsigned vr_unknown[], size_t nU, const unsigned vr_known[],
                      size_t nK, const double seed[], const double sens[], int *iu, int *ik) {
    char errs[MSG] = "", r[40];
    if (!(inst->state & S_DERIV)) {
        ship_log(inst, fmi2Error, "%s: not before fmi2ExitInitializationMode (the derivatives are of the simulator's "
                 "current state and inputs)", fn);
        return -1;
    }
    if ((nU > 0 && (vr_unknown == NULL || sens == NULL)) || (nK > 0 && (vr_known == NULL || seed == NULL))) {
        ship_log(inst, fmi2Error, "%s: NULL array with nUnknown = %zu, nKnown = %zu", fn, nU, nK);
        return -1;
    }
    if (inst->failed) {
        ship_log(inst, fmi2Error, "%s: cannot evaluate the derivatives: %s", fn, inst->failed_msg);
        return -1;
    }
    for (size_t i = 0; i < nU; i++)
        if ((iu[i] = unknown_index(inst, fn, vr_unknown[i])) < 0) return -1;
    for (size_t j = 0; j < nK; j++) {
        if ((ik[j] = known_index(inst, fn, vr_known[j])) < 0) return -1;
        for (size_t q = 0; q < j; q++) {
            if (ik[q] == ik[j]) {
                ship_log(inst, fmi2Error, "%s: known value reference %u given twice", fn, vr_known[j]);
                return -1;
            }
        }
    }
    if (!ship_inputs_ok_now(inst)) ship_input_errors(inst->values, errs, sizeof errs);
    if (errs[0]) {
        ship_log(inst, fmi2Error, "%s: derivatives refused: %s", fn, errs);
        return -1;
    }
    (void)r;
    return 0;
}

/* the instance's simulator with the current inputs held, at the current time (a copy: nothing of the instance
   changes; the seaway's storage is shared, of which only the scratch is written) */
static void current(const Instance *inst, Simulator *s) {
    const double *v = inst->values;
    *s = inst->sim;
    s->rudder = v[VR_rudder];
    s->rpm = v[VR_rpm];
    s->GM = v[VR_GM];
    s->loads[0] = v[VR_X_ext];
    s->loads[1] = v[VR_Y_ext];
    s->loads[2] = v[VR_K_ext];
    s->loads[3] = v[VR_N_ext];
    ship_simulator_set_environment(s, v[VR_current_speed], v[VR_current_direction], v[VR_wind_speed],
                                   v[VR_wind_direction]);
    s->wave_factor = v[VR_wave_height_factor];
    s->t = inst->time;
}

/* the column J kd of every unknown (der(x), then the outputs): 0, or -1 (logged) when one is not finite */
static int column(Instance *inst, const char *fn, const Simulator *s, const double kd[N_KNOWNS],
                  double col[N_STATES + N_OUTPUTS]) {
    double dx[N_STATES], out[N_OUTPUTS];
    ship_simulator_jvp(s, kd, dx, col, out, col + N_STATES);
    if (inst->type == fmi2CoSimulation) /* the outputs are held from the last step: no feedthrough of an input */
        for (int i = 0; i < N_OUTPUTS; i++) col[N_STATES + i] = 0.0;
    for (int i = 0; i < N_STATES + N_OUTPUTS; i++) {
        if (!isfinite(col[i])) {
            ship_log(inst, fmi2Error, "%s: the derivative of %s along this seed is not finite (an infinite "
                     "slope at a kink, or a seed so large that the product overflows)", fn, i < N_STATES ? "a state derivative" : "an output");
            return -1;
        }
    }
    return 0;
}

int ship_directional(Instance *inst, const char *fn, const unsigned vr_unknown[], size_t nU, const unsigned vr_known[],
                     size_t nK, const double seed[], double sens[]) {
    int iu[N_STATES + N_OUTPUTS + 64], ik[N_KNOWNS];
    double kd[N_KNOWNS] = {0.0}, col[N_STATES + N_OUTPUTS];
    char r[40];
    if (nU > sizeof iu / sizeof iu[0] || nK > N_KNOWNS) {
        ship_log(inst, fmi2Error, "%s: nUnknown = %zu, nKnown = %zu: more than the FMU's %d unknowns and %d knowns "
                 "(or a known twice)", fn, nU, nK, N_STATES + N_OUTPUTS, N_KNOWNS);
        return -1;
    }
    if (check_call(inst, fn, vr_unknown, nU, vr_known, nK, seed, sens, iu, ik) != 0) return -1;
    for (size_t j = 0; j < nK; j++) {
        if (!isfinite(seed[j])) {
            ship_log(inst, fmi2Error, "%s: seed %zu (of %s) = %s is not finite", fn, j, VARIABLES[vr_known[j]].name,
                     ship_py_repr(seed[j], r, sizeof r));
            return -1;
        }
        kd[ik[j]] = seed[j];
    }
    Simulator s;
    current(inst, &s);
    if (column(inst, fn, &s, kd, col) != 0) return -1;
    for (size_t i = 0; i < nU; i++) sens[i] = col[iu[i]];
    return 0;
}

/* vᵀJ: sens[j] = Σ_i seed[i] ∂unknown_i/∂known_j, by one forward column per known */
int ship_adjoint(Instance *inst, const char *fn, const unsigned vr_unknown[], size_t nU, const unsigned vr_known[],
                 size_t nK, const double seed[], double sens[]) {
    int iu[N_STATES + N_OUTPUTS + 64], ik[N_KNOWNS];
    double col[N_STATES + N_OUTPUTS];
    char r[40];
    if (nU > sizeof iu / sizeof iu[0] || nK > N_KNOWNS) {
        ship_log(inst, fmi2Error, "%s: nUnknown = %zu, nKnown = %zu: more than the FMU's %d unknowns and %d knowns "
                 "(or a known twice)", fn, nU, nK, N_STATES + N_OUTPUTS, N_KNOWNS);
        return -1;
    }
    /* here the seed runs over the unknowns and the result over the knowns: check_call's known-side array is sens,
       its unknown-side array the seed */
    if (check_call(inst, fn, vr_unknown, nU, vr_known, nK, sens, seed, iu, ik) != 0) return -1;
    for (size_t i = 0; i < nU; i++) {
        if (!isfinite(seed[i])) {
            ship_log(inst, fmi2Error, "%s: seed %zu (of unknown value reference %u) = %s is not finite", fn, i,
                     vr_unknown[i], ship_py_repr(seed[i], r, sizeof r));
            return -1;
        }
    }
    Simulator s;
    current(inst, &s);
    for (size_t j = 0; j < nK; j++) {
        double kd[N_KNOWNS] = {0.0}, acc = 0.0;
        kd[ik[j]] = 1.0;
        if (column(inst, fn, &s, kd, col) != 0) return -1;
        for (size_t i = 0; i < nU; i++) acc += seed[i] * col[iu[i]];
        sens[j] = acc;
    }
    return 0;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    BEGIN("fmi2GetDirectionalDerivative", S_ANY);
    return ship_directional(inst, "fmi2GetDirectionalDerivative", vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown,
                            dvUnknown) == 0 ? fmi2OK : fmi2Error;
}
