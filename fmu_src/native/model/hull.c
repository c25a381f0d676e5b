/* Hull forces X_H, Y_H, N_H, K_H and the roll-coupling terms (docs/MODEL.md §4, §5): shipfmu/model/hull.py.
 *
 * All arguments and results are non-dimensional (prime system); phi is the roll angle [rad].
 */
#include <math.h>

#include "ship.h"
#include "propeller_4q.h" /* ASTERN_K_H (from propeller_4q.json) */

/* X'_H = X_uu u'|u'| + X_vv v'² + X_vr v'r' + X_rr r'² + X_φφ φ² (u'|u'|: sternway is resisted too,
   k_H X_uu u'|u'| in sternway) */
real ship_X_H(const Coefficients *c, real u, real v, real r, real phi) {
    real X_u = c->X_uu * u * fabs(u);
    if (u < 0.0) X_u = ASTERN_K_H * X_u;
    return X_u + c->X_vv * v * v + c->X_vr * v * r + c->X_rr * r * r + c->X_phiphi * phi * phi;
}

/* (Y_roll, N_roll): sohn_kim Y_vφ|v'|φ + Y_rφ|r'|φ; son_nomoto the cubic terms; frozen_roll none */
void ship_roll_coupling(const Coefficients *c, real v, real r, real phi, int roll_model,
                   real *Y_roll, real *N_roll) {
    if (roll_model == SOHN_KIM) {
        real av = fabs(v), ar = fabs(r);
        *Y_roll = (c->Y_vphi * av + c->Y_rphi * ar) * phi;
        *N_roll = (c->N_vphi * av + c->N_rphi * ar) * phi;
    } else if (roll_model == SON_NOMOTO) {
        real vvp = v * v * phi, vpp = v * phi * phi, rrp = r * r * phi, rpp = r * phi * phi;
        *Y_roll = c->Y_vvphi * vvp + c->Y_vphiphi * vpp + c->Y_rrphi * rrp + c->Y_rphiphi * rpp;
        *N_roll = c->N_vvphi * vvp + c->N_vphiphi * vpp + c->N_rrphi * rrp + c->N_rphiphi * rpp;
    } else {
        *Y_roll = 0.0;
        *N_roll = 0.0;
    }
}

/* the part of Y'_H that depends on v', r' only: Y_v v' + Y_r r' + cubic terms */
real ship_Y_H_sway(const Coefficients *c, real v, real r, real Y_v, real Y_r) {
    return Y_v * v + Y_r * r + c->Y_vvv * v * v * v + c->Y_rrr * r * r * r + c->Y_vvr * v * v * r
           + c->Y_vrr * v * r * r;
}

/* the part of N'_H that depends on v', r' only: N_v v' + N_r r' + cubic terms */
real ship_N_H_sway(const Coefficients *c, real v, real r, real N_v, real N_r) {
    return N_v * v + N_r * r + c->N_vvv * v * v * v + c->N_rrr * r * r * r + c->N_vvr * v * v * r
           + c->N_vrr * v * r * r;
}

/* Son & Nomoto's hull roll moment K'_H with their own K-derivatives */
real ship_K_H_son_nomoto(const Coefficients *c, real v, real r, real p, real phi) {
    return (c->K_v * v + c->K_r * r + c->K_p * p + c->K_phi * phi
            + c->K_vvv * v * v * v + c->K_rrr * r * r * r + c->K_vvr * v * v * r + c->K_vrr * v * r * r
            + c->K_vvphi * v * v * phi + c->K_vphiphi * v * phi * phi
            + c->K_rrphi * r * r * phi + c->K_rphiphi * r * phi * phi);
}

/* (X'_H, Y'_H, K'_H, N'_H); sohn_kim: K_H = K_p p' + K_φ φ − z_H (Y_H − Y_p p' − Y_φ φ) */
void ship_hull_forces(const Coefficients *c, real u, real v, real r, real p, real phi, int roll_model,
                 real Y_v, real Y_r, real N_v, real N_r, real out[4]) {
    real Y_roll, N_roll;
    ship_roll_coupling(c, v, r, phi, roll_model, &Y_roll, &N_roll);
    real Y_vr = ship_Y_H_sway(c, v, r, Y_v, Y_r) + Y_roll;
    real Y = Y_vr + c->Y_p * p + c->Y_phi * phi;
    real N = ship_N_H_sway(c, v, r, N_v, N_r) + N_roll + c->N_p * p + c->N_phi * phi;
    real K;
    if (roll_model == SOHN_KIM) {
        real z_H = -c->K_v / c->Y_v;
        K = c->K_p * p + c->K_phi * phi - z_H * Y_vr;
    } else {
        K = ship_K_H_son_nomoto(c, v, r, p, phi);
    }
    out[0] = ship_X_H(c, u, v, r, phi);
    out[1] = Y;
    out[2] = K;
    out[3] = N;
}
