/* Rudder normal force and its contributions (Sohn & Kim eq. 8, docs/MODEL.md §7): shipfmu/model/rudder.py. */
#include <math.h>

#include "ship.h"
#include "propeller_4q.h" /* ASTERN_KAPPA_R, ASTERN_C_REV (from propeller_4q.json) */

#define PY_PI 3.141592653589793 /* math.pi */

/* v'_R = γ v' + c_Rr r' + c_Rrrr r'³ + c_Rrrv r'² v' */
real ship_v_R(const Coefficients *c, real v, real r) {
    return c->gamma * v + c->c_Rr * r + c->c_Rrrr * r * r * r + c->c_Rrrv * r * r * v;
}

/* signed u_R [m/s]: ε √(u_P² + (8k/π) K_T n|n| D²) with a slipstream ahead, else ε sgn(Φ) √|Φ|,
   Φ = u_P|u_P| + S (c_rev S when the screw's term is negative) */
real ship_u_R(const Coefficients *c, real uP, real KTnn, double D) {
    if (uP >= 0.0 && KTnn >= 0.0) return c->epsilon * sqrt(uP * uP + (8.0 * c->k / PY_PI) * KTnn * D * D);
    real S = (8.0 * c->k / PY_PI) * KTnn * D * D;
    real Phi = uP * fabs(uP) + (S >= 0.0 ? S : ASTERN_C_REV * S);
    return c->epsilon * copysign(sqrt(fabs(Phi)), Phi);
}

/* F'_N = −(6.13λ/(λ + 2.25))(A_R/L²)(u'_R² + v'_R²) sin α_R */
real ship_F_N(const MainParticulars *P, real uR, real vR, real alpha_R) {
    double lam = P->Lambda;
    return -(6.13 * lam / (lam + 2.25)) * (P->A_R / (P->L * P->L)) * (uR * uR + vR * vR) * sin(alpha_R);
}

/* (X'_R, Y'_R, K'_R, N'_R); α_R = δ + atan2(v_R, u_R) so u_R = 0 gives no 0/0 and inflow from astern
   reverses the sense; from astern × g = 1 − (1 − κ) u_R²/(u_R² + v_R²) */
void ship_rudder_forces(const Coefficients *c, const MainParticulars *P, real delta, real uR, real vR,
                   const double *cs_delta, real out[4]) {
    real alpha_R = delta + atan2(vR, uR);
    real FN = ship_F_N(P, uR, vR, alpha_R);
    real cd, sd;
    if (cs_delta) {
        cd = cs_delta[0];
        sd = cs_delta[1];
    } else {
        cd = cos(delta);
        sd = sin(delta);
    }
    real FNc = FN * cd;
    out[0] = c->one_minus_t_R * FN * sd;
    out[1] = (1.0 + c->a_H) * FNc;
    out[2] = -(1.0 + c->a_H) * c->z_R * FNc;
    out[3] = (c->x_R + c->a_H * c->x_H) * FNc;
    if (uR >= 0.0) return;
    real g = 1.0 - (1.0 - ASTERN_KAPPA_R) * (uR * uR / (uR * uR + vR * vR));
    for (int i = 0; i < 4; i++) out[i] = out[i] * g;
}
