/* Wind loads: Blendermann (1994) on the ship's windage, from the relative wind (docs/MODEL.md §13):
 * shipfmu/model/wind.py, the same functions and order of operations (see its docstring for the formulas
 * and the two readings of MSS blendermann94.m).
 */
#include <math.h>

#include "ship.h"

/* (c_N, c_E, w_N, w_E): current velocity (towards current_direction), wind velocity (from wind_direction) */
void ship_environment(real current_speed, real current_direction, real wind_speed, real wind_direction,
                 real env[N_ENV]) {
    env[0] = current_speed * cos(current_direction);
    env[1] = current_speed * sin(current_direction);
    env[2] = -wind_speed * cos(wind_direction);
    env[3] = -wind_speed * sin(wind_direction);
}

/* velocity over the ground in the heading axes from the velocity through the water and the current */
void ship_ground_velocity(real u, real v, real psi, real phi, real c_N, real c_E, real *u_g, real *v_g) {
    real cpsi = cos(psi), spsi = sin(psi);
    *u_g = u + (c_N * cpsi + c_E * spsi);
    *v_g = v * cos(phi) + (c_E * cpsi - c_N * spsi);
}

/* the ship's velocity relative to the air, heading axes */
void ship_relative_wind(real u_g, real v_g, real psi, real w_N, real w_E, real *u_rw, real *v_rw) {
    real cpsi = cos(psi), spsi = sin(psi);
    *u_rw = u_g - (w_N * cpsi + w_E * spsi);
    *v_rw = v_g - (w_E * cpsi - w_N * spsi);
}

/* (C_X, C_Y, C_K, C_N) at Fossen's relative wind angle gamma [rad] (0 head wind, +pi/2 from port) */
void ship_blendermann_coefficients(real gamma, const Windage *W, const Blendermann *B, real C[4]) {
    real g = fabs(gamma);
    double CD_lAF = g <= 0.5 * SHIP_PI ? B->CD_lAF_bow : B->CD_lAF_stern;
    double CD_l = CD_lAF * W->A_F / W->A_L;
    real s2 = sin(2.0 * gamma);
    real D = 1.0 - 0.5 * B->delta * (1.0 - CD_l / B->CD_t) * (s2 * s2);
    real C_Y = B->CD_t * sin(gamma) / D;
    C[0] = -CD_lAF * cos(gamma) / D;
    C[1] = C_Y;
    C[2] = B->kappa * (W->s_H / (W->A_L / W->L_oa)) * C_Y;
    C[3] = (W->s_L / W->L_oa - 0.18 * (g - 0.5 * SHIP_PI)) * C_Y;
}

/* (X, Y, K, N) of a relative wind, K about a point arm_G above the waterline */
void ship_blendermann_loads(real u_rw, real v_rw, const Windage *W, real arm_G, real out[4]) {
    static const Blendermann B = SHIP_CONTAINER_SHIP;
    real V2 = u_rw * u_rw + v_rw * v_rw;
    if (V2 == 0.0) {
        out[0] = out[1] = out[2] = out[3] = 0.0;
        return;
    }
    real C[4];
    ship_blendermann_coefficients(-atan2(v_rw, u_rw), W, &B, C);
    real q = 0.5 * RHO_AIR * V2;
    real Y = q * C[1] * W->A_L;
    out[0] = q * C[0] * W->A_F;
    out[1] = Y;
    out[2] = q * C[2] * W->A_L * (W->A_L / W->L_oa) - Y * arm_G;
    out[3] = q * C[3] * W->A_L * W->L_oa;
}

/* height of G above the waterline, KG - d; 0 with frozen roll (GM not used: K about the waterline) */
real ship_heeling_arm(const MainParticulars *P, real GM, int frozen) { return frozen ? 0.0 : (P->KM - GM) - P->d; }

/* the wind's loads about G in excess of those of still air (wind.py: wind_loads) */
void ship_wind_loads(real u, real v, real psi, real phi, real arm_G, const real env[N_ENV], const Windage *W,
                real out[4]) {
    real c_N = env[0], c_E = env[1], w_N = env[2], w_E = env[3];
    if (!ship_live(w_N) && !ship_live(w_E)) {
        out[0] = out[1] = out[2] = out[3] = 0.0;
        return;
    }
    real u_g, v_g, u_rw, v_rw, F[4], F0[4];
    ship_ground_velocity(u, v, psi, phi, c_N, c_E, &u_g, &v_g);
    ship_relative_wind(u_g, v_g, psi, w_N, w_E, &u_rw, &v_rw);
    ship_blendermann_loads(u_rw, v_rw, W, arm_G, F);
    ship_blendermann_loads(u_g, v_g, W, arm_G, F0);
    for (int i = 0; i < 4; i++) out[i] = F[i] - F0[i];
}
