/* The FMI 2.0 layer: the values of the variables, their checks (variables.py value_errors), the outputs
 * and the state derivatives, and fmi2Get/fmi2Set of every type. */
#include "fmi2.h"

/* ------------------------------------------------------------------------- values and checks */

const char *ship_type_name(int t) {
    static const char *const names[] = {"Real", "Integer", "Boolean", "Enumeration"};
    return names[t];
}

void ship_reset_values(Instance *inst) {
    for (int i = 0; i < N_VARIABLES; i++) inst->values[i] = VARIABLES[i].start;
    ship_values_written(inst);
}

Setup ship_setup_of(const double *v) {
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
    s.restoring = (int)v[VR_restoring];
    s.wave_spectrum = (int)v[VR_wave_spectrum];
    s.wave_Hs = v[VR_wave_Hs];
    s.wave_Tp = v[VR_wave_Tp];
    s.wave_gamma = v[VR_wave_gamma];
    s.wave_direction = v[VR_wave_direction];
    s.wave_spreading = v[VR_wave_spreading];
    s.wave_seed = (long)v[VR_wave_seed];
    s.wave_components = (int)v[VR_wave_components];
    s.wave_restoring = (int)v[VR_wave_restoring];
    return s;
}

static int in_range(const VarInfo *vi, double x) {
    int lo = vi->lo_open ? x > vi->lo : x >= vi->lo;
    int hi = vi->hi_open ? x < vi->hi : x <= vi->hi;
    return lo && hi;
}

/* ship_value_errors() of shipfmu/fmu/variables.py, the same texts: the range of every variable of the given
   causality (parameters, then inputs: the order of the Python names), then the rules that tie one
   variable to another: |rudder0| <= rudder_max, 0 < GM <= GM_MAX unless roll is frozen. */
void ship_value_errors(const double *v, int params, int inputs, char *errs, size_t size) {
    char m[768], r[40], a[40];
    for (int k = 0; k < N_VARIABLES * 2; k++) {
        int causality = k < N_VARIABLES ? VC_PARAMETER : VC_INPUT, i = k % N_VARIABLES;
        const VarInfo *vi = &VARIABLES[i];
        const char *kind = causality == VC_PARAMETER ? "parameter" : "input";
        if (vi->causality != causality || !(causality == VC_PARAMETER ? params : inputs)) continue;
        if (vi->type == VT_REAL && !isfinite(v[i])) {
            snprintf(m, sizeof m, "%s %s = %s is not finite", kind, vi->name, ship_py_repr(v[i], r, sizeof r));
            ship_append(errs, size, m);
        } else if (vi->type == VT_INTEGER && vi->has_range && !in_range(vi, v[i])) {
            snprintf(m, sizeof m, "%s %s = %d%s", kind, vi->name, (int)v[i], vi->interval);
            ship_append(errs, size, m);
        } else if (vi->type == VT_REAL && vi->has_range && !in_range(vi, v[i])) {
            snprintf(m, sizeof m, "%s %s = %s%s%s%s", kind, vi->name, ship_py_repr(v[i], r, sizeof r), vi->unit[0] ? " " : "",
                     vi->unit, vi->interval);
            ship_append(errs, size, m);
        }
    }
    double d0 = v[VR_rudder0], dmax = v[VR_rudder_max];
    if (params && isfinite(d0) && isfinite(dmax) && fabs(d0) > dmax) {
        snprintf(m, sizeof m, "parameter rudder0 = %s rad must be within +-rudder_max = %s rad",
                 ship_py_repr(d0, r, sizeof r), ship_py_repr(dmax, a, sizeof a));
        ship_append(errs, size, m);
    }
    if (inputs && (int)v[VR_roll_model] != FROZEN_ROLL && isfinite(v[VR_GM]) && !(v[VR_GM] > 0.0 && v[VR_GM] <= GM_MAX)) {
        /* The restoring moment is linear, W*GM*phi: with GM <= 0 there is no righting arm at any heel */
        snprintf(m, sizeof m, "input GM = %s m must be in (0, %g] m with roll (a lolling ship is outside the linear "
                 "restoring model; use roll_model 3 frozen_roll to ignore roll)", ship_py_repr(v[VR_GM], r, sizeof r), GM_MAX);
        ship_append(errs, size, m);
    }
    if (params) {
        /* variables.steepness_error: steeper than linear waves can be */
        int sp = (int)v[VR_wave_spectrum];
        double Hs = v[VR_wave_Hs], Tp = v[VR_wave_Tp];
        if (sp >= 0 && sp <= 2 && isfinite(Hs) && isfinite(Tp) && Hs > 0.0 && Hs <= 20.0 && Tp >= 3.0 && Tp <= 30.0) {
            double S = 2.0 * SHIP_PI * Hs / (9.81 * Tp * Tp), lim;
            if (sp == 0) lim = 1.0 / 7.0;
            else if (Tp <= 8.0) lim = 1.0 / 15.0;
            else if (Tp >= 15.0) lim = 1.0 / 25.0;
            else lim = 1.0 / 15.0 + (Tp - 8.0) / 7.0 * (1.0 / 25.0 - 1.0 / 15.0);
            if (!(S <= lim)) {
                snprintf(m, sizeof m, "parameter wave_Hs = %s m with wave_Tp = %s s is steeper than waves can be: %s = %.3g "
                         "above %.3g (%s)", ship_py_repr(Hs, r, sizeof r), ship_py_repr(Tp, a, sizeof a),
                         sp == 0 ? "H/lambda" : "2 pi Hs/(g Tp^2)", S, lim,
                         sp == 0 ? "regular waves break at 1/7" : "DNV-RP-C205 3.5.5.4");
                ship_append(errs, size, m);
            }
        }
    }
}

/* the per-step check as plain bounds (value_errors words the message only when one fails) */
int ship_inputs_ok(const double *v) {
    for (int i = 0; i < N_VARIABLES; i++) {
        const VarInfo *vi = &VARIABLES[i];
        if (vi->causality == VC_INPUT && (!isfinite(v[i]) || (vi->has_range && !in_range(vi, v[i])))) return 0;
    }
    return (int)v[VR_roll_model] == FROZEN_ROLL || (v[VR_GM] > 0.0 && v[VR_GM] <= GM_MAX);
}

/* The inputs are checked once after they change, not at every doStep (the check was 5 % of a calm doStep): only
   a pass is remembered, so a bad input is found again at every call that asks */
int ship_inputs_ok_now(Instance *inst) {
    if (!inst->inputs_ok) inst->inputs_ok = ship_inputs_ok(inst->values);
    return inst->inputs_ok;
}

void ship_values_written(Instance *inst) { inst->inputs_ok = 0; }

void ship_parameter_errors(const double *v, char *errs, size_t size) { ship_value_errors(v, 1, 0, errs, size); }
void ship_input_errors(const double *v, char *errs, size_t size) { ship_value_errors(v, 0, 1, errs, size); }

/* the simulator of the current values (initialisation; the steady start speed is found here) */
int ship_make_simulator(Instance *inst, const double *v, Simulator *sim, int which) {
    Setup s = ship_setup_of(v);
    Waves *store = NULL;
    if (s.wave_Hs != 0.0 && (store = ship_waves(inst, which)) == NULL) return -1;
    if (ship_simulator_init(sim, &s, v[VR_rpm], v[VR_rudder], v[VR_GM], store) != 0) return -1;
    /* the outputs at initialisation see the environment's start values (the wind loads, sog, cog) */
    ship_simulator_set_environment(sim, v[VR_current_speed], v[VR_current_direction], v[VR_wind_speed], v[VR_wind_direction]);
    sim->wave_factor = v[VR_wave_height_factor];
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
    ship_simulator_set_environment(sim, inst->values[VR_current_speed], inst->values[VR_current_direction],
                              inst->values[VR_wind_speed], inst->values[VR_wind_direction]);
    sim->wave_factor = inst->values[VR_wave_height_factor];
}

void ship_hold_inputs(Instance *inst) { hold_inputs_into(inst, &inst->sim); }

/* the inputs a Simulator holds over a step, and its clock: saved and restored around an evaluation of the current
   inputs on the instance's own simulator (a copy of it would cost its 50 KB of wave components every call) */
typedef struct {
    double rudder, rpm, GM, loads[N_LOADS], env_inputs[4], env[N_ENV], t, wave_factor;
} Held;

static void save_held(const Simulator *s, Held *h) {
    h->rudder = s->rudder;
    h->rpm = s->rpm;
    h->GM = s->GM;
    memcpy(h->loads, s->loads, sizeof h->loads);
    memcpy(h->env_inputs, s->env_inputs, sizeof h->env_inputs);
    memcpy(h->env, s->env, sizeof h->env);
    h->t = s->t;
    h->wave_factor = s->wave_factor;
}

static void restore_held(Simulator *s, const Held *h) {
    s->rudder = h->rudder;
    s->rpm = h->rpm;
    s->GM = h->GM;
    memcpy(s->loads, h->loads, sizeof h->loads);
    memcpy(s->env_inputs, h->env_inputs, sizeof h->env_inputs);
    memcpy(s->env, h->env, sizeof h->env);
    s->t = h->t;
    s->wave_factor = h->wave_factor;
}

/* outputs; in initialization mode those of the values set so far (when they are valid). Model Exchange: of the
   current states and the current inputs (an input set, or states set, since the last event or completed
   integrator step shows at the next fmi2GetReal: the wind and current outputs depend on the inputs directly, as
   the ModelStructure declares); while an input is out of range, of the inputs last accepted. Co-Simulation: of
   the state at the communication point and the inputs held over the step that led there. */
static void outputs(Instance *inst, double out[N_OUTPUTS], int waves) {
    if (inst->type == fmi2ModelExchange && (inst->state & S_POST_INIT) && !inst->failed && ship_inputs_ok_now(inst)) {
        Held held;
        save_held(&inst->sim, &held);
        hold_inputs_into(inst, &inst->sim);
        inst->sim.t = inst->time;
        ship_simulator_outputs(&inst->sim, out, waves ? 2 : 0);
        restore_held(&inst->sim, &held);
        return;
    }
    if (inst->state & (S_INSTANTIATED | S_INIT)) {
        char errs[MSG] = "";
        Simulator preview;
        ship_value_errors(inst->values, 1, 1, errs, sizeof errs);
        if (!errs[0] && ship_make_simulator(inst, inst->values, &preview, 1) == 0) {
            preview.t = inst->time;
            ship_simulator_outputs(&preview, out, waves);
            return;
        }
    }
    inst->sim.t = inst->time;
    ship_simulator_outputs(&inst->sim, out, waves);
}

/* the derivatives of simulator s with the instance's current inputs at its time, the wave loads exact there
   (Simulator.loads_now); the free-surface factors at the current Fn (continuous in the state; the 2e-5 dead band
   of the Co-Simulation stepping is a property of its fixed-step loop) */
static void derivatives_of(Instance *inst, Simulator *s, double dx[N_STATES]) {
    double loads[N_LOADS];
    hold_inputs_into(inst, s);
    s->t = inst->time;
    if (s->w)
        ship_simulator_loads_now(s, loads);
    else
        memcpy(loads, s->loads, sizeof loads);
    ship_derivatives(&s->model, s->state, s->rudder, s->rpm, s->GM, loads, NULL, s->env, dx);
}

/* the state derivatives at the current state and inputs (during initialisation: of the values set so
   far), checked like any output: 0, or -1 with the reason logged. Nothing of the instance changes. */
int ship_rhs(Instance *inst, const char *fn, double dx[N_STATES]) {
    char errs[MSG] = "";
    if (inst->failed) {
        ship_log(inst, fmi2Error, "%s: cannot evaluate the derivatives: %s", fn, inst->failed_msg);
        return -1;
    }
    if (inst->state & (S_INSTANTIATED | S_INIT)) {
        Simulator s;
        ship_value_errors(inst->values, 1, 1, errs, sizeof errs);
        if (!errs[0] && ship_make_simulator(inst, inst->values, &s, 1) != 0)
            snprintf(errs, sizeof errs, "no model for these values (or no memory for the sea)");
        if (!errs[0]) derivatives_of(inst, &s, dx);
    } else {
        if (!ship_inputs_ok_now(inst)) ship_input_errors(inst->values, errs, sizeof errs);
        if (!errs[0]) {
            Held held;
            save_held(&inst->sim, &held);
            derivatives_of(inst, &inst->sim, dx);
            restore_held(&inst->sim, &held);
        }
    }
    if (errs[0]) {
        ship_log(inst, fmi2Error, "%s: derivatives refused: %s", fn, errs);
        return -1;
    }
    for (int i = 0; i < N_STATES; i++) {
        if (!isfinite(dx[i])) {
            ship_log(inst, fmi2Error, "%s: the derivatives are not finite at this state", fn);
            return -1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------------ get and set */

#define S_GET (S_INIT | S_POST_INIT)
#define S_SET (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS)

/* a value as its type writes it: 7 for an Integer (not 7.0), true/false for a Boolean */
static const char *show(int type, double x, char *buf, size_t size) {
    if (type == VT_REAL) return ship_py_repr(x, buf, size);
    if (type == VT_BOOLEAN) return x != 0.0 ? "true" : "false";
    snprintf(buf, size, "%.0f", x);
    return buf;
}

/* Check one value reference for a get/set of `type`; 0 when it is fine, else the message is logged. */
static int check_vr(Instance *inst, const char *fn, fmi2ValueReference vr, int want, int set, double value) {
    char r[40];
    if (vr >= (fmi2ValueReference)N_VARIABLES) {
        if (want == VT_REAL && !set && vr < (fmi2ValueReference)(VR_DER0 + N_STATES)) return 0; /* der(x) */
        ship_log(inst, fmi2Error, "%s: value reference %u is not a variable of this FMU (0..%d%s)", fn, vr,
              want == VT_REAL && !set ? VR_DER0 + N_STATES - 1 : N_VARIABLES - 1,
              want == VT_REAL && !set ? " with the state derivatives" : "");
        return -1;
    }
    const VarInfo *vi = &VARIABLES[vr];
    int t = vi->type == VT_ENUMERATION ? VT_INTEGER : vi->type;
    if (t != want) {
        ship_log(inst, fmi2Error, "%s: variable %s (value reference %u) is %s %s, not %s %s", fn, vi->name, vr,
              vi->type == VT_INTEGER || vi->type == VT_ENUMERATION ? "an" : "a", ship_type_name(vi->type),
              want == VT_INTEGER ? "an" : "a", ship_type_name(want));
        return -1;
    }
    if (!set) return 0;
    if (vi->causality == VC_OUTPUT) {
        ship_log(inst, fmi2Error, "%s: variable %s (value reference %u) is an output and cannot be set (value %s refused)",
              fn, vi->name, vr, show(want, value, r, sizeof r));
        return -1;
    }
    if (vi->causality == VC_PARAMETER && !(inst->state & (S_INSTANTIATED | S_INIT))) {
        char old[40];
        ship_log(inst, fmi2Error, "%s: parameter %s (value reference %u) is fixed: it can be set only before "
              "fmi2ExitInitializationMode; value %s refused, %s kept", fn, vi->name, vr, show(want, value, r, sizeof r),
              show(want, inst->values[vr], old, sizeof old));
        return -1;
    }
    return 0;
}

/* whether vr[] asks for a wave output (wave_elevation ... pitch): only then are they computed */
static int wants_waves(const fmi2ValueReference vr[], size_t nvr) {
    for (size_t i = 0; i < nvr; i++) {
        int o = vr[i] < N_VARIABLES ? VARIABLES[vr[i]].output : 0;
        if (o - 1 >= OUT_wave_elevation && o - 1 <= OUT_GZ_wave) return 1;
    }
    return 0;
}

/* the state behind each output that is a state (OUT_x .. OUT_shaft_rpm, as ship_calm_outputs copies them) */
static const int STATE_OF_OUTPUT[OUT_shaft_rpm + 1] = {3, 4, 5, 7, 0, 1, 2, 6, 8, 9};

static fmi2Status get_values(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr, int type,
                             double *out) {
    double o[N_OUTPUTS], dx[N_STATES];
    int have_o = 0, have_dx = 0;
    /* after initialisation every output is of inst->sim's state (outputs()): the states are read from it, the other
       outputs (atan2s, hypots, wind loads: most of a getReal) computed only when one of them is asked for */
    const int from_state = !(inst->state & (S_INSTANTIATED | S_INIT));
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, fn, vr[i], type, 0, 0.0)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)N_VARIABLES) {
            if (!have_dx) {
                if (ship_rhs(inst, fn, dx) != 0) return fmi2Error;
                have_dx = 1;
            }
            out[i] = dx[vr[i] - VR_DER0];
        } else if (VARIABLES[vr[i]].output) {
            int k = VARIABLES[vr[i]].output - 1;
            if (from_state && k <= OUT_shaft_rpm) {
                out[i] = inst->sim.state[STATE_OF_OUTPUT[k]];
                continue;
            }
            if (!have_o) { outputs(inst, o, wants_waves(vr, nvr)); have_o = 1; }
            out[i] = o[k];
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
        ship_log(inst, fmi2Error, "fmi2GetString: this FMU has no String variables (value reference %u)", vr ? vr[0] : 0u);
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
    ship_values_written(inst);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    BEGIN("fmi2SetInteger", S_SET);
    NEED(nvr == 0 || (vr && value), "fmi2SetInteger", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2SetInteger", vr[i], VT_INTEGER, 1, (double)value[i])) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) inst->values[vr[i]] = (double)value[i];
    ship_values_written(inst);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    BEGIN("fmi2SetBoolean", S_SET);
    NEED(nvr == 0 || (vr && value), "fmi2SetBoolean", "vr or value is NULL");
    for (size_t i = 0; i < nvr; i++)
        if (check_vr(inst, "fmi2SetBoolean", vr[i], VT_BOOLEAN, 1, value[i] ? 1.0 : 0.0)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) inst->values[vr[i]] = value[i] != fmi2False ? 1.0 : 0.0;
    ship_values_written(inst);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    BEGIN("fmi2SetString", S_SET);
    (void)value;
    if (nvr > 0) {
        ship_log(inst, fmi2Error, "fmi2SetString: this FMU has no String variables (value reference %u)", vr ? vr[0] : 0u);
        return fmi2Error;
    }
    return fmi2OK;
}
