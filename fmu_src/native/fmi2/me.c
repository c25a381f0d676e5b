/* The FMI 2.0 layer: Model Exchange. */
#include "fmi2.h"

/* ------------------------------------------------------------------------------ Model Exchange */

static fmi2Status me_only(Instance *inst, const char *fn) {
    ship_log(inst, fmi2Error, "%s is a Model Exchange function; this instance is Co-Simulation", fn);
    return fmi2Error;
}
#define BEGIN_ME(fn, mask) BEGIN(fn, S_ANY); if (inst->type != fmi2ModelExchange) return me_only(inst, fn); \
    if (!(inst->state & (mask))) return ship_bad_state(inst, fn)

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
    if (!inst->failed && !ship_inputs_ok_now(inst)) {
        char m[MSG] = "", a[40];
        ship_input_errors(inst->values, m, sizeof m);
        ship_log(inst, fmi2Error, "fmi2NewDiscreteStates: event at t = %s s refused, state kept: %s",
              ship_py_repr(inst->time, a, sizeof a), m);
        return fmi2Error;
    }
    if (!inst->failed) ship_hold_inputs(inst);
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
    double U = finite ? ship_py_hypot(inst->sim.state[0], inst->sim.state[1]) : 0.0;
    double root = sqrt(inst->sim.model.P.g * inst->sim.model.P.L);
    if (!finite || fabs(inst->sim.state[7]) > lim->phi_capsize || U > lim->Fn_max * root) {
        char why[160];
        if (!finite) snprintf(why, sizeof why, "the state became non-finite");
        else if (U > lim->Fn_max * root)
            snprintf(why, sizeof why, "speed U = %.3g m/s (Fn %.3g) beyond Fn %g, far outside the model's data", U,
                     U / root, lim->Fn_max);
        else snprintf(why, sizeof why, "roll |phi| = %.1f deg: the ship capsizes", fabs(inst->sim.state[7]) * (180.0 / SHIP_PI));
        ship_log(inst, fmi2Error, "t = %.6g s: %s: simulation terminated", inst->time, why);
        *terminateSimulation = fmi2True;
        return fmi2OK;
    }
    if (!inst->failed && !ship_inputs_ok_now(inst)) { /* as fmi2NewDiscreteStates: never hold a bad input */
        char e[MSG] = "", a[40];
        ship_input_errors(inst->values, e, sizeof e);
        ship_log(inst, fmi2Error, "fmi2CompletedIntegratorStep: at t = %s s refused, the inputs last accepted kept: %s",
                 ship_py_repr(inst->time, a, sizeof a), e);
        return fmi2Error;
    }
    ship_hold_inputs(inst);
    int w = ship_simulator_check_validity(&inst->sim);
    for (int k = WARN_U_MIN; k <= WARN_RPM_MAX; k <<= 1) {
        if (w & k) {
            ship_simulator_warning(&inst->sim, k, m, sizeof m);
            ship_log(inst, fmi2Warning, "t = %.6g s: %s", inst->time, m);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    BEGIN_ME("fmi2SetTime", S_EVENT | S_CONTINUOUS);
    if (!(fabs(time) <= TIME_MAX)) {
        char r[40];
        ship_log(inst, fmi2Error, "fmi2SetTime: time = %s s must be finite and within +-%g s", ship_py_repr(time, r, sizeof r),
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
        ship_log(inst, fmi2Error, "fmi2SetContinuousStates: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    /* an integrator's trial state (ship_state_bound: u, v and phi to ten times their bounds, the others at
       them), nothing that is not finite */
    static const char *const name[N_STATES] = {"u", "v", "r", "x", "y", "psi", "p", "phi", "rudder_angle",
                                               "shaft_rpm"};
    for (size_t i = 0; i < N_STATES; i++) {
        double bound = ship_state_bound((int)i, inst->values[VR_rudder_max], 1);
        if (!(fabs(x[i]) <= bound)) { /* NaN fails too */
            char r[40], b[40];
            ship_log(inst, fmi2Error, "fmi2SetContinuousStates: state %zu (%s) = %s beyond %s: refused, state kept", i,
                  name[i], ship_py_repr(x[i], r, sizeof r), ship_py_repr(bound, b, sizeof b));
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
        ship_log(inst, fmi2Error, "fmi2GetDerivatives: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    double dx[N_STATES];
    if (ship_rhs(inst, "fmi2GetDerivatives", dx) != 0) return fmi2Error;
    memcpy(derivatives_, dx, sizeof dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    BEGIN_ME("fmi2GetEventIndicators", S_EVENT | S_CONTINUOUS | S_TERMINATED);
    if (ni != 0) {
        ship_log(inst, fmi2Error, "fmi2GetEventIndicators: ni = %zu, this FMU has no event indicators", ni);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    BEGIN_ME("fmi2GetContinuousStates", S_EVENT | S_CONTINUOUS | S_TERMINATED);
    NEED(x != NULL, "fmi2GetContinuousStates", "x is NULL");
    if (nx != N_STATES) {
        ship_log(inst, fmi2Error, "fmi2GetContinuousStates: nx = %zu, this FMU has %d states", nx, N_STATES);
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
        ship_log(inst, fmi2Error, "fmi2GetNominalsOfContinuousStates: nx = %zu, this FMU has %d states", nx, N_STATES);
        return fmi2Error;
    }
    memcpy(x_nominal, nominal, sizeof nominal);
    return fmi2OK;
}

