/* A stateful, FMI-free simulation core: shipfmu/model/simulator.py.
 *
 * The state, the held inputs, fixed-step RK4 between communication points, the output
 * quantities and the validity warnings of docs/MODEL.md §9 (each issued once per run).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ship.h"

void ship_setup_defaults(Setup *s) {
    const Limits lim = SHIP_DEFAULT_LIMITS;
    s->roll_model = 1;
    s->rudder_max = lim.rudder_max;
    s->rudder_rate_max = lim.rudder_rate_max;
    s->h_max = 0.05;
    s->U_min = lim.U_min;
    s->x0 = 0.0;
    s->y0 = 0.0;
    s->psi0 = 0.0;
    s->start_steady = 1;
    s->u0 = 7.3;
    s->rudder0 = 0.0;
    s->Y_vphi = SR108_COEFFICIENTS.Y_vphi;
    s->Y_rphi = SR108_COEFFICIENTS.Y_rphi;
    s->N_vphi = SR108_COEFFICIENTS.N_vphi;
    s->N_rphi = SR108_COEFFICIENTS.N_rphi;
    s->free_surface = 0;
    s->Fn_ref = 0.177;
    {
        const Windage W = SHIP_SR108_WINDAGE;
        s->A_F_wind = W.A_F;
        s->A_L_wind = W.A_L;
        s->s_L_wind = W.s_L;
        s->s_H_wind = W.s_H;
        s->L_oa = W.L_oa;
    }
    s->restoring = RESTORING_LINEAR;
    s->wave_spectrum = SPECTRUM_JONSWAP;
    s->wave_Hs = 0.0;
    s->wave_Tp = 10.0;
    s->wave_gamma = 3.3;
    s->wave_direction = 0.0;
    s->wave_spreading = 0.0;
    s->wave_seed = 1;
    s->wave_components = 200;
    s->wave_restoring = 1;
}

/* Setup.model(): the coefficients and limits with the setup's values replaced */
static int setup_model(const Setup *s, ShipModel *m) {
    Coefficients c = SR108_COEFFICIENTS;
    Limits lim = SHIP_DEFAULT_LIMITS;
    c.Y_vphi = s->Y_vphi;
    c.Y_rphi = s->Y_rphi;
    c.N_vphi = s->N_vphi;
    c.N_rphi = s->N_rphi;
    lim.rudder_max = s->rudder_max;
    lim.rudder_rate_max = s->rudder_rate_max;
    lim.U_min = s->U_min;
    if (s->restoring < RESTORING_LINEAR || s->restoring > RESTORING_CROSS_CURVES) return -1;
    /* Setup.restoring_used: in waves with the restoring in waves, the hull's cross curves (plus dKN) */
    int restoring = s->restoring;
    if (s->wave_Hs != 0.0 && s->wave_restoring == 1 && s->roll_model != FROZEN_ROLL) restoring = RESTORING_CROSS_CURVES;
    lim.phi_valid = ship_restoring_phi_valid(restoring, lim.phi_valid);
    if (ship_model_init(m, s->roll_model, &c, &lim, s->free_surface, s->Fn_ref) != 0) return -1;
    m->restoring = restoring;
    m->W.A_F = s->A_F_wind;
    m->W.A_L = s->A_L_wind;
    m->W.s_L = s->s_L_wind;
    m->W.s_H = s->s_H_wind;
    m->W.L_oa = s->L_oa;
    return 0;
}

/* initial state from the setup: steady straight running at rpm when start_steady, else u0 */
int ship_simulator_init(Simulator *sim, const Setup *setup, double rpm, double rudder, double GM, Waves *waves) {
    memset(sim, 0, sizeof *sim);
    sim->setup = *setup;
    if (setup_model(setup, &sim->model) != 0) return -1;
    double n0 = ship_sat(rpm, sim->model.lim.n_max_rpm); /* the shaft starts where the governor would hold it */
    double u0 = setup->start_steady ? ship_steady_straight_speed(&sim->model, n0) : setup->u0;
    double x[N_STATES] = {u0, 0.0, 0.0, setup->x0, setup->y0, setup->psi0, 0.0, 0.0, setup->rudder0, n0};
    memcpy(sim->state, x, sizeof x);
    sim->rudder = rudder;
    sim->rpm = rpm;
    sim->GM = GM;
    sim->warned = 0;
    memcpy(sim->lin, sim->model.base_linear, sizeof sim->lin);
    sim->Fn_lin = -1.0;
    sim->t = 0.0;
    sim->w = NULL;
    sim->wave_factor = 1.0;
    sim->sub_H = sim->sub_h_max = NAN;
    sim->cs_delta_of = NAN;
    sim->W_fk = (sim->model.P.rho * sim->model.P.g) * sim->model.P.nabla;
    if (setup->wave_restoring < 0 || setup->wave_restoring > 1) return -1;
    if (setup->wave_Hs != 0.0) {
        if (!waves) return -1;
        waves->rot_h = -1.0;
        waves->H_psi = NAN;
        waves->G_psi = NAN;
        sim->fk = setup->wave_restoring == 1 && sim->model.roll_model != FROZEN_ROLL;
        if (ship_sea_components(&waves->sea, setup->wave_spectrum, setup->wave_Hs, setup->wave_Tp, setup->wave_gamma,
                                setup->wave_direction, setup->wave_spreading, setup->wave_seed, setup->wave_components,
                                sim->model.P.g) != 0)
            return -1;
        sim->w = waves;
    }
    return 0;
}

/* the RK4 stages' nodes as indices into stage_loads: a substep's start, middle (twice), end */
static const int STAGE_NODE[4] = {0, 1, 1, 2};

void ship_simulator_rhs(void *ctx, const double x[N_STATES], double dx[N_STATES]) {
    Simulator *sim = (Simulator *)ctx;
    const double *loads = sim->loads;
    double fk[N_LOADS];
    if (sim->w) {
        int node = STAGE_NODE[sim->stage++];
        loads = sim->stage_loads[node]; /* this RK stage's, waves included */
        if (sim->fk) { /* the righting lever in the effective wave at this stage's heel (docs/MODEL.md 14.6) */
            const double *g = sim->stage_gz[node];
            fk[0] = loads[0];
            fk[1] = loads[1];
            fk[2] = loads[2] - sim->W_fk * ship_dKN(x[7], g[0], g[1], g[2]);
            fk[3] = loads[3];
            loads = fk;
        }
    }
    if (memcmp(&x[8], &sim->cs_delta_of, sizeof(double)) != 0) { /* the rudder moved (bits: -0.0 is not 0.0) */
        sim->cs_delta_of = x[8];
        sim->cs_delta[0] = cos(x[8]);
        sim->cs_delta[1] = sin(x[8]);
    }
    ship_derivatives_cs(&sim->model, x, sim->rudder, sim->rpm, sim->GM, loads, sim->lin, sim->env, sim->cs_delta, dx);
}

double ship_simulator_wave_arm(const Simulator *sim) { return (sim->model.P.KM - sim->GM) - sim->model.P.d; }

/* Simulator.loads_now: the external loads plus the wave loads at the state's time and place, exactly (the
   quantities at the exact heading in the scratch Hx, the phasors in A: neither is kept) */
void ship_simulator_loads_now(const Simulator *sim, double loads[N_LOADS]) {
    Waves *w = sim->w;
    double F[4], D[3], K;
    const double *s = sim->state, f = sim->wave_factor, f2 = f * f;
    ship_wave_rows(&w->sea, s[5], ship_simulator_wave_arm(sim), w->Hx);
    ship_wave_phasors(&w->sea, sim->t, s[3], s[4], w->A);
    ship_wave_sum(&w->sea, (const double (*)[2])w->A, ship_simulator_wave_arm(sim), (const double (*)[WAVE_NL])w->Hx, F);
    ship_wave_drift(&w->sea, (const double (*)[WAVE_NL])w->Hx, D);
    K = sim->loads[2] + f * F[2];
    if (sim->fk) {
        double gram[4], S[3], Hw, xi;
        double lam = ship_grim_fit(&w->sea, s[5], sim->model.P.L, sim->model.P.B, w->Gx, gram);
        ship_grim_sums(&w->sea, (const double (*)[2])w->A, (const double (*)[3])w->Gx, S);
        ship_effective_wave(S, gram, f, &Hw, &xi);
        K = K - sim->W_fk * ship_dKN(s[7], lam, Hw, xi);
    }
    loads[0] = sim->loads[0] + (f * F[0] + f2 * D[0]);
    loads[1] = sim->loads[1] + (f * F[1] + f2 * D[1]);
    loads[2] = K;
    loads[3] = sim->loads[3] + (f * F[3] + f2 * D[2]);
}

/* Simulator._fit: ship_grim_fit at psi rounded to WAVE_PSI_QUANTUM (a pure cache) */
static void fit(const Simulator *sim, double psi) {
    Waves *w = sim->w;
    double q = ship_wave_quantized(psi);
    if (!(w->G_psi == q)) {
        w->G_lam = ship_grim_fit(&w->sea, q, sim->model.P.L, sim->model.P.B, w->G, w->gram);
        w->G_psi = q;
    }
}

/* Simulator._rows: the components' quantities and their drift at psi rounded to WAVE_PSI_QUANTUM (a pure cache) */
static const double (*rows(const Simulator *sim, double psi))[WAVE_NL] {
    Waves *w = sim->w;
    double q = ship_wave_quantized(psi), arm = ship_simulator_wave_arm(sim);
    if (!(w->H_psi == q && w->H_arm == arm)) {
        ship_wave_rows(&w->sea, q, arm, w->H);
        ship_wave_drift(&w->sea, (const double (*)[WAVE_NL])w->H, w->D);
        w->H_psi = q;
        w->H_arm = arm;
    }
    return (const double (*)[WAVE_NL])w->H;
}

/* Simulator._wave_stages (with the phasors a substep on when `advance`, Simulator.advance): the loads at t, t + h/2,
   t + h of a substep from x, position and heading held */
static void wave_stages(Simulator *sim, const double x[N_STATES], int advance, double dx, double dy, double t) {
    Waves *w = sim->w;
    double F[12], S[9];
    const double (*H)[WAVE_NL] = rows(sim, x[5]);
    if (sim->fk) fit(sim, x[5]);
    ship_wave_stage_sums(&w->sea, w->A, advance, dx, dy, t, x[3], x[4], ship_simulator_wave_arm(sim),
                         (const double (*)[2])w->rot_half, (const double (*)[2])w->rot_full, H, F,
                         sim->fk ? (const double (*)[3])w->G : NULL, S);
    const double f = sim->wave_factor, f2 = f * f;
    for (int k = 0; k < 3; k++) {
        sim->stage_loads[k][0] = sim->loads[0] + (f * F[4 * k] + f2 * w->D[0]);
        sim->stage_loads[k][1] = sim->loads[1] + (f * F[4 * k + 1] + f2 * w->D[1]);
        sim->stage_loads[k][2] = sim->loads[2] + f * F[4 * k + 2];
        sim->stage_loads[k][3] = sim->loads[3] + (f * F[4 * k + 3] + f2 * w->D[2]);
    }
    if (sim->fk) {
        for (int k = 0; k < 3; k++) {
            sim->stage_gz[k][0] = w->G_lam;
            ship_effective_wave(S + 3 * k, w->gram, f, &sim->stage_gz[k][1], &sim->stage_gz[k][2]);
        }
    }
    sim->stage = 0;
}

/* hold current [m/s, rad towards] and wind [m/s, rad from] for the next steps */
void ship_simulator_set_environment(Simulator *sim, double current_speed, double current_direction, double wind_speed,
                               double wind_direction) {
    double in[4] = {current_speed, current_direction, wind_speed, wind_direction};
    if (memcmp(in, sim->env_inputs, sizeof in) != 0) {
        memcpy(sim->env_inputs, in, sizeof in);
        ship_environment(current_speed, current_direction, wind_speed, wind_direction, sim->env);
    }
}

/* ship_py_hypot(u, v) < U_min (CPython's exact hypot, simulator.py) decided from u² + v² where its few roundings
   (< 1e-15 relative) cannot change the answer, the exact hypot within 1e-9 of U_min (the hypot was 2.5 % of a
   doStep); the plain test when U_min² is too small for the margin to hold (not an input's range) */
static int below_U_min(double u, double v, double U_min) {
    double s = u * u + v * v, m = U_min * U_min;
    if (m > 1e-250 && s > m * (1.0 + 1e-9)) return 0;
    if (m > 1e-250 && s < m * (1.0 - 1e-9)) return 1;
    return ship_py_hypot(u, v) < U_min;
}

int ship_simulator_check_validity(Simulator *sim) {
    const double *s = sim->state;
    double u = s[0], v = s[1], phi = s[7];
    const Limits *lim = &sim->model.lim;
    int bad = 0, fresh;
    if (below_U_min(u, v, lim->U_min)) bad |= WARN_U_MIN;
    if (fabs(phi) > lim->phi_valid) bad |= WARN_PHI;
    if (u < 0.0) bad |= WARN_REVERSE; /* sternway: the hull's lateral data end (astern thrust is in the model) */
    if (fabs(sim->rpm) > lim->n_max_rpm) bad |= WARN_RPM_MAX;
    fresh = bad & ~sim->warned;
    sim->warned |= fresh;
    return fresh;
}

/* the texts of simulator.py's _check_validity */
void ship_simulator_warning(const Simulator *sim, int which, char *buf, size_t size) {
    const double *s = sim->state;
    const Limits *lim = &sim->model.lim;
    char a[40];
    if (which == WARN_U_MIN)
        snprintf(buf, size, "speed U = %.4f m/s fell below U_min = %s m/s: outside the manoeuvring model's data "
                 "(U floored in the non-dimensionalisation)", ship_py_hypot(s[0], s[1]), ship_py_repr(lim->U_min, a, sizeof a));
    else if (which == WARN_PHI && sim->model.restoring == RESTORING_WALL_SIDED)
        snprintf(buf, size, "roll |phi| = %.1f deg beyond %.1f deg: the deck edge immerses (the wall-sided GZ of "
                 "restoring 2 is above the hull's from about 20 deg, where the bilge emerges); outside the model's validity",
                 fabs(s[7]) * (180.0 / SHIP_PI), lim->phi_valid * (180.0 / SHIP_PI));
    else if (which == WARN_PHI && sim->model.restoring == RESTORING_CROSS_CURVES)
        snprintf(buf, size, "roll |phi| = %.1f deg beyond %.0f deg: outside the manoeuvring coefficients' validity "
                 "(the GZ curve of restoring 3 goes on, on the hull's topsides extrapolated above 11 m)",
                 fabs(s[7]) * (180.0 / SHIP_PI), lim->phi_valid * (180.0 / SHIP_PI));
    else if (which == WARN_PHI)
        snprintf(buf, size, "roll |phi| = %.1f deg beyond %.0f deg: outside the model's validity",
                 fabs(s[7]) * (180.0 / SHIP_PI), lim->phi_valid * (180.0 / SHIP_PI));
    else if (which == WARN_REVERSE)
        snprintf(buf, size, "sternway (u = %.2f m/s): the hull's sway and yaw data (Son & Nomoto) are for headway; "
                 "astern the model has the four-quadrant propeller, the rudder and the resistance only", s[0]);
    else
        snprintf(buf, size, "commanded rpm = %g saturated at %g rpm", sim->rpm, lim->n_max_rpm);
}

/* _refuse_invalid of simulator.py: why an internal step ended where the model has no meaning */
static int refuse_invalid(const Simulator *sim, const double x[N_STATES], char *msg, size_t msg_size) {
    const Limits *lim = &sim->model.lim;
    if (!(isfinite(x[7]) && isfinite(x[0]) && isfinite(x[1]))) {
        snprintf(msg, msg_size, "the state became non-finite; state kept");
        return SIM_NONFINITE;
    }
    double U = ship_py_hypot(x[0], x[1]), root = sim->model.sqrt_gL;
    if (U > lim->Fn_max * root)
        snprintf(msg, msg_size, "speed U = %.3g m/s (Fn %.3g) beyond Fn %g, far outside the model's data; state kept",
                 U, U / root, lim->Fn_max);
    else
        snprintf(msg, msg_size, "roll |phi| = %.1f deg: the ship capsizes (beyond %.0f deg the model has no "
                 "meaning); state kept", fabs(x[7]) * (180.0 / SHIP_PI), lim->phi_capsize * (180.0 / SHIP_PI));
    return SIM_INVALID;
}

/* state_error of simulator.py: 0 when a step can start from x, else SIM_NONFINITE / SIM_INVALID with msg
   (a restored or host-set state is held to what simulator_advance refuses to end in) */
int ship_simulator_state_error(const Simulator *sim, const double x[N_STATES], char *msg, size_t msg_size) {
    const Limits *lim = &sim->model.lim;
    const MainParticulars *P = &sim->model.P;
    for (int i = 0; i < N_STATES; i++) {
        if (!isfinite(x[i])) {
            snprintf(msg, msg_size, "the state is not finite");
            return SIM_NONFINITE;
        }
    }
    if (fabs(x[7]) <= lim->phi_capsize && x[0] * x[0] + x[1] * x[1] <= (lim->Fn_max * P->g) * P->L * lim->Fn_max)
        return SIM_OK;
    return refuse_invalid(sim, x, msg, msg_size);
}

int ship_simulator_advance(Simulator *sim, double H, int *new_warnings, char *msg, size_t msg_size) {
    long n, i;
    double h, x[N_STATES], y[N_STATES];
    char a[40], b[40];
    const double h_max = sim->setup.h_max, cap = sim->model.lim.phi_capsize;
    const double U2_max = (sim->model.lim.Fn_max * sim->model.P.g) * sim->model.P.L * sim->model.lim.Fn_max;
    *new_warnings = 0;
    /* the split of the last step of this size (not for H = ±0, whose h keeps the sign of its zero) */
    if (H > 0.0 && H == sim->sub_H && h_max == sim->sub_h_max) {
        n = sim->sub_n;
        h = sim->sub_h;
    } else {
        if (!(H / h_max <= (double)MAX_SUBSTEPS) || ship_substeps(H, h_max, MAX_SUBSTEPS, &n, &h) != 0) {
            snprintf(msg, msg_size, "communicationStepSize = %s s needs %.3g internal steps of h_max = %s s, more "
                     "than the %ld allowed per doStep; use shorter communication steps", ship_py_repr(H, a, sizeof a),
                     H / h_max, ship_py_repr(h_max, b, sizeof b), MAX_SUBSTEPS);
            return SIM_TOO_MANY_STEPS;
        }
        sim->sub_H = H;
        sim->sub_h_max = h_max;
        sim->sub_n = n;
        sim->sub_h = h;
    }
    memcpy(x, sim->state, sizeof x);
    const double t0 = sim->t;
    if (sim->w) {
        Waves *w = sim->w;
        double px = 0.0, py = 0.0;
        if (w->rot_h != h) {
            w->rot_h = h;
            ship_wave_rotations(&w->sea, 0.5 * h, w->rot_half);
            ship_wave_rotations(&w->sea, h, w->rot_full);
        }
        ship_wave_phasors(&w->sea, t0, x[3], x[4], w->A);
        for (i = 0; i < n; i++) {
            if (sim->model.free_surface) {
                double Fn = ship_froude(&sim->model, x);
                if (fabs(Fn - sim->Fn_lin) > FN_DEADBAND) {
                    ship_model_linear(&sim->model, Fn, sim->lin);
                    sim->Fn_lin = Fn;
                }
            }
            /* the phasors a substep on, at the new place, from the second substep */
            wave_stages(sim, x, i != 0, x[3] - px, x[4] - py, t0 + (double)i * h);
            px = x[3];
            py = x[4];
            ship_rk_step(ship_simulator_rhs, sim, x, h, y);
            memcpy(x, y, sizeof x);
            if (!(fabs(x[7]) <= cap && x[0] * x[0] + x[1] * x[1] <= U2_max)) return refuse_invalid(sim, x, msg, msg_size);
        }
    } else if (!sim->model.free_surface) {
        for (i = 0; i < n; i++) {
            ship_rk_step(ship_simulator_rhs, sim, x, h, y);
            memcpy(x, y, sizeof x);
            if (!(fabs(x[7]) <= cap && x[0] * x[0] + x[1] * x[1] <= U2_max)) return refuse_invalid(sim, x, msg, msg_size);
        }
    } else {
        /* free-surface factors at the start of an internal step, only when Fn has moved by more than
           FN_DEADBAND (as the Python: they stay updated even when the step is then refused) */
        for (i = 0; i < n; i++) {
            double Fn = ship_froude(&sim->model, x);
            if (fabs(Fn - sim->Fn_lin) > FN_DEADBAND) {
                ship_model_linear(&sim->model, Fn, sim->lin);
                sim->Fn_lin = Fn;
            }
            ship_rk_step(ship_simulator_rhs, sim, x, h, y);
            memcpy(x, y, sizeof x);
            if (!(fabs(x[7]) <= cap && x[0] * x[0] + x[1] * x[1] <= U2_max)) return refuse_invalid(sim, x, msg, msg_size);
        }
    }
    for (i = 0; i < N_STATES; i++) {
        if (!isfinite(x[i])) {
            snprintf(msg, msg_size, "the state became non-finite within the step of %s s; state kept",
                     ship_py_repr(H, a, sizeof a));
            return SIM_NONFINITE;
        }
    }
    memcpy(sim->state, x, sizeof x);
    sim->t = t0 + H;
    *new_warnings = ship_simulator_check_validity(sim);
    return SIM_OK;
}

void ship_simulator_outputs(const Simulator *sim, double out[N_OUTPUTS], int waves) {
    const double *s = sim->state;
    const double psi = s[5], phi = s[7];
    ship_calm_outputs(&sim->model, s, sim->GM, sim->env, out);
    for (int k = OUT_wave_elevation; k <= OUT_GZ_wave; k++) out[k] = 0.0;
    if (sim->w && waves) { /* at the state's time and place (heave, pitch: the RAOs over the calm 0) */
        Waves *w = sim->w;
        double F[4], M[3], Dx[3];
        const double *D = w->D;
        const double (*H)[WAVE_NL];
        if (waves == 2) { /* Model Exchange: the quantities at the exact heading, as its derivatives */
            ship_wave_rows(&w->sea, psi, ship_simulator_wave_arm(sim), w->Hx);
            H = (const double (*)[WAVE_NL])w->Hx;
            ship_wave_drift(&w->sea, H, Dx);
            D = Dx;
        } else {
            H = rows(sim, psi);
        }
        ship_wave_motions(&w->sea, sim->t, s[3], s[4], psi, M, ship_simulator_wave_arm(sim), H, F);
        const double f = sim->wave_factor, f2 = f * f, Df[3] = {f2 * D[0], f2 * D[1], f2 * D[2]};
        out[OUT_wave_elevation] = f * M[0];
        out[OUT_X_wave] = f * F[0] + Df[0];
        out[OUT_Y_wave] = f * F[1] + Df[1];
        out[OUT_K_wave] = f * F[2];
        out[OUT_N_wave] = f * F[3] + Df[2];
        out[OUT_X_drift] = Df[0];
        out[OUT_Y_drift] = Df[1];
        out[OUT_N_drift] = Df[2];
        out[OUT_heave] = f * M[1];
        out[OUT_pitch] = f * M[2];
        if (sim->fk) { /* the righting-lever change at the state's heel, time and place */
            double gram[4], S[3], Hw, xi, lam;
            const double *gr = w->gram;
            const double (*G)[3] = (const double (*)[3])w->G;
            if (waves == 2) {
                lam = ship_grim_fit(&w->sea, psi, sim->model.P.L, sim->model.P.B, w->Gx, gram);
                G = (const double (*)[3])w->Gx;
                gr = gram;
            } else {
                fit(sim, psi);
                lam = w->G_lam;
            }
            ship_wave_phasors(&w->sea, sim->t, s[3], s[4], w->A);
            ship_grim_sums(&w->sea, (const double (*)[2])w->A, G, S);
            ship_effective_wave(S, gr, f, &Hw, &xi);
            out[OUT_GZ_wave] = ship_dKN(phi, lam, Hw, xi);
        }
    }
}

