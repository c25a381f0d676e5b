/* Directional derivatives of the simulator (docs/NATIVE.md "Directional derivatives"): ẋ and the outputs as Model
 * Exchange evaluates them, with their derivative along a seed over the states and the inputs. The calm-water physics
 * by dual numbers (dual.cpp: the physics files themselves, compiled again); the seaway (waves.c: 200 components,
 * their caches, the righting lever in waves) by central differences of its double code with one Richardson step.
 */
#include <math.h>
#include <string.h>

#include "ship.h"

void ship_simulator_knowns(const Simulator *sim, double k[N_KNOWNS]) {
    memcpy(k, sim->state, N_STATES * sizeof(double));
    k[KN_rudder] = sim->rudder;
    k[KN_rpm] = sim->rpm;
    k[KN_GM] = sim->GM;
    memcpy(k + KN_X_ext, sim->loads, N_LOADS * sizeof(double));
    memcpy(k + KN_current_speed, sim->env_inputs, 4 * sizeof(double));
    k[KN_wave_height_factor] = sim->wave_factor;
}

/* the knowns the seaway sees (the place, the heading, the heel of the righting lever, the lever arm through GM,
   the height factor) and the central-difference steps for them: 0.05 m against waves 3.9 m long at the least
   (omega 4 rad/s), 1e-3 rad of heading, 1e-4 rad of heel (the tables of dKN are linear between nodes 5 deg
   apart), 1e-3 m of GM (the loads are linear in it) and of the factor (quadratic: the differences are exact) */
static const int WAVE_KNOWNS[6] = {3, 4, 5, 7, KN_GM, KN_wave_height_factor};
static const double WAVE_STEP[6] = {0.05, 0.05, 1e-3, 1e-4, 1e-3, 1e-3};

static double *known_of(Simulator *s, int j) {
    return j < N_STATES ? &s->state[j] : j == KN_GM ? &s->GM : &s->wave_factor;
}

typedef void (*WaveFn)(const Simulator *s, double *v); /* WAVE_NV values of the seaway at s */
#define WAVE_NV 11

static void wave_loads_of(const Simulator *s, double *v) { ship_simulator_loads_now(s, v); }

static void wave_outputs_of(const Simulator *s, double *v) {
    double out[N_OUTPUTS];
    ship_simulator_outputs(s, out, 2);
    memcpy(v, out + OUT_wave_elevation, (N_OUTPUTS - OUT_wave_elevation) * sizeof(double));
}

/* d += the derivative of f along kd's seaway knowns: per known, central differences at steps h and h/2 and one
   Richardson extrapolation, (4 D(h/2) - D(h))/3, exact to O(h^4) where f is smooth over [k - h, k + h] (at a
   node of the dKN table within h: a weighted mean of the two one-sided slopes) */
static void wave_jvp(const Simulator *sim, const double kd[N_KNOWNS], WaveFn f, int nv, double *d) {
    Simulator p = *sim; /* p.w is sim's seaway: loads_now and the outputs write only its scratch */
    double a[WAVE_NV], b[WAVE_NV], Dh[WAVE_NV], Dh2[WAVE_NV];
    for (int q = 0; q < 6; q++) {
        int j = WAVE_KNOWNS[q];
        if (kd[j] == 0.0) continue;
        double *x = known_of(&p, j), x0 = *x;
        for (int half = 0; half < 2; half++) {
            double h = half ? 0.5 * WAVE_STEP[q] : WAVE_STEP[q];
            double *D = half ? Dh2 : Dh;
            *x = x0 + h;
            f(&p, a);
            *x = x0 - h;
            f(&p, b);
            for (int i = 0; i < nv; i++) D[i] = (a[i] - b[i]) / (2.0 * h);
        }
        *x = x0;
        for (int i = 0; i < nv; i++) d[i] += kd[j] * ((4.0 * Dh2[i] - Dh[i]) / 3.0);
    }
}

void ship_simulator_jvp(const Simulator *sim, const double kd[N_KNOWNS], double dx[N_STATES], double dx_d[N_STATES],
                        double out[N_OUTPUTS], double out_d[N_OUTPUTS]) {
    double k[N_KNOWNS], loads[N_LOADS], loads_d[N_LOADS];
    ship_simulator_knowns(sim, k);
    memcpy(loads_d, kd + KN_X_ext, sizeof loads_d); /* the external loads add in */
    if (sim->w) {
        ship_simulator_loads_now(sim, loads);
        wave_jvp(sim, kd, wave_loads_of, N_LOADS, loads_d);
    } else {
        memcpy(loads, sim->loads, sizeof loads);
    }
    ship_derivatives_jvp(&sim->model, k, kd, loads, loads_d, dx, dx_d);
    if (!out) return;
    ship_calm_outputs_jvp(&sim->model, k, kd, out, out_d);
    for (int i = OUT_wave_elevation; i < N_OUTPUTS; i++) out[i] = out_d[i] = 0.0;
    if (sim->w) {
        wave_outputs_of(sim, out + OUT_wave_elevation);
        wave_jvp(sim, kd, wave_outputs_of, N_OUTPUTS - OUT_wave_elevation, out_d + OUT_wave_elevation);
    }
}
