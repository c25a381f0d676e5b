/* Propeller inflow and thrust in all four quadrants (docs/MODEL.md §6): shipfmu/model/propeller.py.
 *
 * Ahead (the SR-108 fit's own range) T = ρD⁴ K_T(J) n² written without dividing by n; elsewhere the
 * B-series four-quadrant series T = s C_T*(β) ½ρ(u_P² + (0.7πnD)²)(π/4)D², finite at n = 0 and u_P = 0.
 */
#include <math.h>

#include "ship.h"
#define PROPELLER_4Q_TABLE /* this file uses the coefficient arrays */
#include "propeller_4q.h"  /* FOURQ_N, FOURQ_A_T, FOURQ_B_T, FOURQ_S, ASTERN_T_A, ASTERN_J_A (from propeller_4q.json) */

#define PY_PI 3.141592653589793 /* math.pi */
#define K07 (0.7 * PY_PI)

/* u'_P = u'[(1 − w_p) + τ((v' + x_p r')² + c_pv v' + c_pr r')]; in sternway u'_P = u' (no hull wake) */
real ship_u_P(const Coefficients *c, real u, real v, real r) {
    if (u < 0.0) return u;
    real vp = v + c->x_p * r;
    return u * ((1.0 - c->w_p) + c->tau * (vp * vp + c->c_pv * v + c->c_pr * r));
}

/* the fit's K_T(J)·n² [1/s²] with J = u_P/(nD) eliminated */
real ship_KT_n2(const Coefficients *c, real n, real uP, double D) {
    return c->a1 * n * n + c->a2 * n * uP / D + c->a3 * uP * uP / (D * D);
}

/* the fit's own range: n > 0, u_P ≥ 0, K_T ≥ 0 */
int ship_ahead(const Coefficients *c, real n, real uP, double D) {
    return n > 0.0 && uP >= 0.0 && ship_KT_n2(c, n, uP, D) >= 0.0;
}

/* β = atan2(u_P, 0.7πnD) [rad] */
real ship_beta(real uP, real n, double D) { return atan2(uP, K07 * n * D); }

/* C_T*(β) = s (1/100) Σ [A_T(k) cos kβ + B_T(k) sin kβ] */
real ship_C_T_star(real b) {
    real acc = 0.0;
    for (int k = 0; k < FOURQ_N; k++) acc += FOURQ_A_T[k] * cos(k * b) + FOURQ_B_T[k] * sin(k * b);
    return FOURQ_S * (acc / 100.0);
}

/* K_T n|n| = T/(ρD⁴) [1/s²]: the fit's K_T n² in its range, else s C_T*(β)(π/8)(u_P² + (0.7πnD)²)/D² */
real ship_KT_n_abs_n(const Coefficients *c, real n, real uP, double D) {
    if (n > 0.0 && uP >= 0.0) { /* ship_ahead with its K_T n² kept: evaluated once, not twice */
        real KTn2 = ship_KT_n2(c, n, uP, D);
        if (KTn2 >= 0.0) return KTn2;
    }
    real Vt = K07 * n * D;
    if (uP == 0.0 && Vt == 0.0) return 0.0;
    return ship_C_T_star(atan2(uP, Vt)) * (PY_PI / 8.0) * (uP * uP + Vt * Vt) / (D * D);
}

/* T = ρ D⁴ K_T n|n| [N]; D ** 4 is pow() in CPython */
real ship_thrust(const Coefficients *c, real n, real uP, double D, double rho) {
    return rho * pow(D, 4.0) * ship_KT_n_abs_n(c, n, uP, D);
}

/* effective thrust [N]: (1 − t) T for T ≥ 0; (1 − t_A f) T astern, f = 1 without headway, 0 beyond u = J_A|n|D */
real ship_X_P(const Coefficients *c, real T, real u, real n, double D) {
    if (T >= 0.0) return (1.0 - c->t) * T;
    real f = 1.0;
    if (u > 0.0) {
        real uA = ASTERN_J_A * fabs(n) * D;
        f = u < uA ? 1.0 - u / uA : 0.0;
    }
    return (1.0 - ASTERN_T_A * f) * T;
}
