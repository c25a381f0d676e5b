/* The outputs of simulator.py's outputs() that the state and the inputs give without the seaway: the state, the
 * speed, over the ground (the current), the relative wind and Blendermann's loads (docs/MODEL.md §9, §13).
 * simulator.c adds the wave outputs; dual.cpp differentiates this file as it is.
 */
#include <math.h>

#include "ship.h"

/* out[OUT_x .. OUT_wind_angle_rel] at state s with GM [m] and the environment's velocities env (ship_environment) */
void ship_calm_outputs(const ShipModel *m, const real s[N_STATES], real GM, const real env[N_ENV], real out[]) {
    real u = s[0], v = s[1];
    real U = ship_py_hypot(u, v);
    out[OUT_x] = s[3];
    out[OUT_y] = s[4];
    out[OUT_psi] = s[5];
    out[OUT_phi] = s[7];
    out[OUT_u] = u;
    out[OUT_v] = v;
    out[OUT_r] = s[2];
    out[OUT_p] = s[6];
    out[OUT_rudder_angle] = s[8];
    out[OUT_shaft_rpm] = s[9];
    out[OUT_U] = U;
    out[OUT_beta] = (u != 0.0 || v != 0.0) ? atan2(-v, u) : (real)0.0;
    out[OUT_Fn] = U / m->sqrt_gL;
    /* over the ground: the kinematics of derivatives() (ship_derivatives) */
    real psi = s[5], phi = s[7];
    real c_N = env[0], c_E = env[1], w_N = env[2], w_E = env[3];
    real cpsi = cos(psi), spsi = sin(psi), cphi = cos(phi);
    real dx_N = u * cpsi - v * cphi * spsi + c_N;
    real dy_E = u * spsi + v * cphi * cpsi + c_E;
    real cog = (dx_N != 0.0 || dy_E != 0.0) ? atan2(dy_E, dx_N) : psi;
    cog = ship_py_mod(cog, 2.0 * SHIP_PI);
    /* ground_velocity() and relative_wind() written out with the trigonometry above (the same expressions,
       so the same bits as the Python outputs; a getReal after every step pays for it) */
    real u_g = u + (c_N * cpsi + c_E * spsi), v_g = v * cphi + (c_E * cpsi - c_N * spsi);
    real u_rw = u_g - (w_N * cpsi + w_E * spsi), v_rw = v_g - (w_E * cpsi - w_N * spsi);
    real Wl[4] = {0.0, 0.0, 0.0, 0.0};
    if (ship_live(w_N) || ship_live(w_E))
        ship_wind_loads(u, v, psi, phi, ship_heeling_arm(&m->P, GM, m->roll_model == FROZEN_ROLL), env, &m->W, Wl);
    out[OUT_sog] = ship_py_hypot(dx_N, dy_E);
    out[OUT_cog] = cog < 2.0 * SHIP_PI ? cog : (real)0.0;
    out[OUT_X_wind] = Wl[0];
    out[OUT_Y_wind] = Wl[1];
    out[OUT_K_wind] = Wl[2];
    out[OUT_N_wind] = Wl[3];
    out[OUT_wind_speed_rel] = ship_py_hypot(u_rw, v_rw);
    out[OUT_wind_angle_rel] = (u_rw != 0.0 || v_rw != 0.0) ? atan2(v_rw, u_rw) : (real)0.0;
}
