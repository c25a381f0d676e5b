/* The FMI 2.0 layer: Co-Simulation (fmi2DoStep and the status functions). */
#include "fmi2.h"

/* ------------------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    BEGIN("fmi2SetRealInputDerivatives", S_ANY);
    if (nvr == 0) return fmi2OK;
    ship_log(inst, fmi2Error, "fmi2SetRealInputDerivatives: inputs are held over a step (canInterpolateInputs = false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    BEGIN("fmi2GetRealOutputDerivatives", S_ANY);
    if (nvr == 0) return fmi2OK;
    ship_log(inst, fmi2Error, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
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
    uint64_t key = ship_fnv1a(k, sizeof k);
    inst->terminated = 1;
    if (inst->repeats && key == inst->refusal) {
        if (++inst->repeats < REPEATS_MAX) return fmi2Discard;
        if (inst->repeats == REPEATS_MAX)
            ship_log(inst, fmi2Error, "fmi2DoStep: the step from t = %s s was refused %d times with the same inputs "
                  "(fmi2Terminated is true after the first): fmi2Error, the run cannot go on from here",
                  ship_py_repr(t, a, sizeof a), REPEATS_MAX);
        else
            inst->repeats = REPEATS_MAX + 1; /* one line only, and no overflow */
        return fmi2Error;
    }
    inst->refusal = key;
    inst->repeats = 1;
    ship_emit(inst, fmi2Error, text);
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
    if (!ship_inputs_ok_now(inst)) ship_input_errors(inst->values, errs, sizeof errs);
    if (!(H > 0.0) || !isfinite(H)) {
        snprintf(m, sizeof m, "communicationStepSize = %s s must be finite and > 0", ship_py_repr(H, a, sizeof a));
        ship_append(errs, sizeof errs, m);
    } else if (!(fabs((inst->time + H) - inst->time - H) <= 1e-3 * H)) { /* the clock would not move by H */
        snprintf(m, sizeof m, "communicationStepSize = %s s is below the clock's resolution at t = %s s",
                 ship_py_repr(H, a, sizeof a), ship_py_repr(inst->time, b, sizeof b));
        ship_append(errs, sizeof errs, m);
    } else if (!(inst->time + H <= inst->stop_time + 1e-9 * ship_py_max(1.0, fabs(inst->stop_time)))) {
        snprintf(m, sizeof m, "the step to %s s goes past stopTime = %s s", ship_py_repr(inst->time + H, a, sizeof a),
                 ship_py_repr(inst->stop_time, b, sizeof b));
        ship_append(errs, sizeof errs, m);
    }
    if (!(fabs(t - inst->time) <= 1e-9 * ship_py_max(1.0, fabs(inst->time)))) {
        snprintf(m, sizeof m, "currentCommunicationPoint = %s s does not match the FMU time %s s",
                 ship_py_repr(t, a, sizeof a), ship_py_repr(inst->time, b, sizeof b));
        ship_append(errs, sizeof errs, m);
    }
    if (errs[0]) {
        snprintf(text, sizeof text, "step rejected, state kept: %s", errs);
        return refuse_step(inst, t, H, text);
    }
    /* a refused step changes nothing: also the inputs held (the outputs depend on them) */
    Simulator *sim = &inst->sim;
    double held[3 + N_LOADS + 4 + N_ENV], held_wave_factor = sim->wave_factor;
    held[0] = sim->rudder; held[1] = sim->rpm; held[2] = sim->GM;
    memcpy(held + 3, sim->loads, sizeof sim->loads);
    memcpy(held + 3 + N_LOADS, sim->env_inputs, sizeof sim->env_inputs);
    memcpy(held + 3 + N_LOADS + 4, sim->env, sizeof sim->env);
    ship_hold_inputs(inst);
    int warnings;
    sim->t = t; /* the waves' clock is the FMU's (equal but for a restored state) */
    if (ship_simulator_advance(sim, H, &warnings, m, sizeof m) != SIM_OK) {
        sim->rudder = held[0]; sim->rpm = held[1]; sim->GM = held[2];
        memcpy(sim->loads, held + 3, sizeof sim->loads);
        memcpy(sim->env_inputs, held + 3 + N_LOADS, sizeof sim->env_inputs);
        memcpy(sim->env, held + 3 + N_LOADS + 4, sizeof sim->env);
        sim->wave_factor = held_wave_factor;
        snprintf(text, sizeof text, "step from t = %s s rejected: %s", ship_py_repr(t, a, sizeof a), m);
        return refuse_step(inst, t, H, text);
    }
    for (int w = WARN_U_MIN; w <= WARN_RPM_MAX; w <<= 1) {
        if (warnings & w) {
            ship_simulator_warning(&inst->sim, w, m, sizeof m);
            ship_log(inst, fmi2Warning, "t = %.6g s: %s", t + H, m);
        }
    }
    inst->time = t + H;
    sim->t = inst->time;
    inst->terminated = 0;
    inst->repeats = 0;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN("fmi2CancelStep", S_ANY);
    ship_log(inst, fmi2Error, "fmi2CancelStep: steps are synchronous (canRunAsynchronuously = false)");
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
