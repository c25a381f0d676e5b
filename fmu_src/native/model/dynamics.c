/* Equations of motion of the 4-DOF (surge, sway, roll, yaw) model (docs/MODEL.md §3): shipfmu/model/dynamics.py.
 *
 * State x = [u, v, r, x_N, y_E, psi, p, phi, delta, n], dimensional (MSS container.m order).
 * Inputs held over a step: delta_c [rad], n_c [rpm], GM [m], loads X_ext, Y_ext [N], K_ext, N_ext [N·m].
 */
#include <math.h>

#include "ship.h"

#ifndef SHIP_DUAL /* the model's setup, of the parameters: not differentiated */
/* inverse of the (v', p', r') mass matrix; (v', r') only when roll is frozen */
static void mass_matrix_inverse(const Coefficients *c, int frozen, double Mi[3][3]) {
    double m22 = c->m + c->m_y;
    double m32 = -c->m_y * c->l_y;
    double m42 = c->m_y * c->alpha_y;
    double m33 = c->I_x + c->J_x;
    double m44 = c->I_z + c->J_z;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) Mi[i][j] = 0.0;
    if (frozen) {
        double det = m22 * m44 - m42 * m42;
        Mi[0][0] = m44 / det; Mi[0][1] = -m42 / det;
        Mi[1][0] = -m42 / det; Mi[1][1] = m22 / det;
        return;
    }
    double det = m22 * m33 * m44 - m32 * m32 * m44 - m42 * m42 * m33;
    Mi[0][0] = m33 * m44 / det; Mi[0][1] = -m32 * m44 / det; Mi[0][2] = -m42 * m33 / det;
    Mi[1][0] = -m32 * m44 / det; Mi[1][1] = (m22 * m44 - m42 * m42) / det; Mi[1][2] = m32 * m42 / det;
    Mi[2][0] = -m42 * m33 / det; Mi[2][1] = m32 * m42 / det; Mi[2][2] = (m22 * m33 - m32 * m32) / det;
}

int ship_model_init(ShipModel *m, int roll_model, const Coefficients *c, const Limits *lim,
                    int free_surface, double Fn_ref) {
    if (roll_model < SOHN_KIM || roll_model > FROZEN_ROLL) return -1;
    m->roll_model = roll_model;
    m->P = SR108;
    m->c = *c;
    m->lim = *lim;
    m->free_surface = free_surface;
    if (free_surface) ship_free_surface_init(&m->fs, Fn_ref);
    mass_matrix_inverse(c, roll_model == FROZEN_ROLL, m->M_inv);
    {
        const Windage W = SHIP_SR108_WINDAGE;
        m->W = W;
    }
    m->restoring = RESTORING_LINEAR;
    m->base_linear[0] = c->Y_v; m->base_linear[1] = c->Y_r;
    m->base_linear[2] = c->N_v; m->base_linear[3] = c->N_r;
    m->rho_D4 = m->P.rho * pow(m->P.D, 4.0); /* the first product of rho * D ** 4 * KTnn: the same bits */
    m->half_rho_L2 = 0.5 * m->P.rho * m->P.L * m->P.L;
    m->rho_g_nabla = m->P.rho * m->P.g * m->P.nabla;
    m->sqrt_gL = sqrt(m->P.g * m->P.L);
    return 0;
}
#endif

/* (Y_v, Y_r, N_v, N_r) at Froude number Fn: scaled by the free-surface factors when on */
void ship_model_linear(const ShipModel *m, real Fn, real lin[4]) {
    int q;
    if (!m->free_surface) {
        for (q = 0; q < 4; q++) lin[q] = m->base_linear[q];
        return;
    }
    real k[4];
    ship_free_surface_factors(&m->fs, Fn, k);
    for (q = 0; q < 4; q++) lin[q] = m->base_linear[q] * k[q];
}

/* U = √(u² + v²), floored at U_min [m/s] */
real ship_speed(real u, real v, double U_min) { return ship_py_max(sqrt(u * u + v * v), U_min); }

/* U/√(gL) with U floored at U_min as in the right-hand side */
real ship_froude(const ShipModel *m, const real x[N_STATES]) {
    return ship_speed(x[0], x[1], m->lim.U_min) / m->sqrt_gL;
}

/* ẋ for state x, the right-hand side of docs/MODEL.md §3; lin = (Y_v, Y_r, N_v, N_r) or NULL (model_linear);
   cs_delta = (cos, sin) of the rudder angle x[8], or NULL */
void ship_derivatives_cs(const ShipModel *m, const real x[N_STATES], real delta_c, real n_c_rpm, real GM,
                         const real loads[N_LOADS], const real *lin, const real env[N_ENV], const double *cs_delta,
                         real dx[N_STATES]) {
    const MainParticulars *P = &m->P;
    const Coefficients *c = &m->c;
    const Limits *lim = &m->lim;
    double L = P->L;
    real u_d = x[0], v_d = x[1], r_d = x[2], psi = x[5], p_d = x[6], phi = x[7], delta = x[8];
    real n_rpm = x[9];
    int frozen = m->roll_model == FROZEN_ROLL;
    if (frozen) p_d = phi = 0.0;
    real U = ship_speed(u_d, v_d, lim->U_min);
    real u = u_d / U, v = v_d / U, r = r_d * L / U, p = p_d * L / U;
    real n = n_rpm / 60.0; /* rev/s */

    real lin_here[4];
    if (lin == NULL) {
        ship_model_linear(m, U / m->sqrt_gL, lin_here);
        lin = lin_here;
    }
    real H[4];
    ship_hull_forces(c, u, v, r, p, phi, m->roll_model, lin[0], lin[1], lin[2], lin[3], H);
    real XH = H[0], YH = H[1], KH = H[2], NH = H[3];

    /* propeller and rudder (dimensional inflow, then back to primes) */
    real uP = ship_u_P(c, u, v, r) * U;
    real KTnn = ship_KT_n_abs_n(c, n, uP, P->D); /* K_T n|n|, all four quadrants (the fit's K_T n² ahead) */
    real q = m->half_rho_L2 * U * U; /* force scale ½ρL²U² */
    real XP = ship_X_P(c, m->rho_D4 * KTnn, u_d, n, P->D) / q; /* ρD⁴ K_T n|n| = ship_thrust */
    real R[4];
    ship_rudder_forces(c, P, delta, ship_u_R(c, uP, KTnn, P->D) / U, ship_v_R(c, v, r), cs_delta, R);
    real XR = R[0], YR = R[1], KR = R[2], NR = R[3];

    real X_e = loads[0], Y_e = loads[1], K_e = loads[2], N_e = loads[3];
    if (ship_live(env[2]) || ship_live(env[3])) { /* wind on (a current alone adds to the track only) */
        real Wl[4];
        ship_wind_loads(u_d, v_d, psi, phi, ship_heeling_arm(P, GM, frozen), env, &m->W, Wl);
        X_e = X_e + Wl[0]; Y_e = Y_e + Wl[1]; K_e = K_e + Wl[2]; N_e = N_e + Wl[3];
    }
    real X = XH + XP + XR + (c->m + c->m_y) * v * r + X_e / q;
    real Y = YH + YR - (c->m + c->m_x) * u * r + Y_e / q;
    real N = NH + NR + N_e / (q * L);

    real Ms = U * U / L; /* v̇ = (U²/L) v̇', ṙ = (U²/L²) ṙ' */
    real du = X / (c->m + c->m_x) * Ms;
    const double (*Mi)[3] = m->M_inv;
    real dv, dr, dp, dphi;
    if (frozen) {
        dv = (Mi[0][0] * Y + Mi[0][1] * N) * Ms;
        dr = (Mi[1][0] * Y + Mi[1][1] * N) * Ms / L;
        dp = dphi = 0.0;
    } else {
        real W = m->rho_g_nabla / q;
        real K_GZ;
        if (m->restoring == RESTORING_LINEAR) K_GZ = W * (GM / L) * phi; /* the papers' linear restoring, as ever */
        else K_GZ = W * (ship_GZ(m->restoring, phi, GM, P->KM - P->KB) / L); /* GZ beyond small heel (§3a) */
        real K = KH + KR + c->m_x * c->l_x * u * r - K_GZ + K_e / (q * L);
        dv = (Mi[0][0] * Y + Mi[0][1] * K + Mi[0][2] * N) * Ms;
        dp = (Mi[1][0] * Y + Mi[1][1] * K + Mi[1][2] * N) * Ms / L;
        dr = (Mi[2][0] * Y + Mi[2][1] * K + Mi[2][2] * N) * Ms / L;
        dphi = p_d;
    }

    real cpsi = cos(psi), spsi = sin(psi), cphi = cos(phi);
    dx[0] = du;
    dx[1] = dv;
    dx[2] = dr;
    dx[3] = u_d * cpsi - v_d * cphi * spsi + env[0];
    dx[4] = u_d * spsi + v_d * cphi * cpsi + env[1];
    dx[5] = r_d * cphi;
    dx[6] = dp;
    dx[7] = dphi;
    dx[8] = ship_delta_dot(delta, delta_c, lim->rudder_max, lim->rudder_rate_max);
    dx[9] = 60.0 * ship_n_dot(n, n_c_rpm / 60.0, lim);
}

void ship_derivatives(const ShipModel *m, const real x[N_STATES], real delta_c, real n_c_rpm, real GM,
                      const real loads[N_LOADS], const real *lin, const real env[N_ENV], real dx[N_STATES]) {
    ship_derivatives_cs(m, x, delta_c, n_c_rpm, GM, loads, lin, env, NULL, dx);
}

#ifndef SHIP_DUAL /* of the parameters: not differentiated */
static double surge_accel(const ShipModel *m, double u, double n_rpm) {
    static const double no_loads[N_LOADS] = {0.0, 0.0, 0.0, 0.0};
    static const double no_env[N_ENV] = {0.0, 0.0, 0.0, 0.0};
    double x[N_STATES] = {u, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, n_rpm}, dx[N_STATES];
    ship_derivatives(m, x, 0.0, n_rpm, 0.3, no_loads, NULL, no_env, dx);
    return dx[0];
}

/* steady straight-running speed u [m/s] at n [rpm], zero rudder: X(u) = 0 by bisection on [0, 40] */
double ship_steady_straight_speed(const ShipModel *m, double n_rpm) {
    double lo = 0.0, hi = 40.0;
    int it;
    if (surge_accel(m, lo + 1e-9, n_rpm) <= 0.0) return 0.0;
    for (it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi) break;
        if (surge_accel(m, mid, n_rpm) > 0.0) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}
#endif
