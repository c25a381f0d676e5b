/* Steering gear and shaft dynamics (docs/MODEL.md §8, as in MSS container.m): shipfmu/model/actuators.py. */
#include <math.h>

#include "ship.h"

/* saturate x to [−limit, limit] */
real ship_sat(real x, real limit) { return x > limit ? limit : (x < -limit ? -limit : x); }

/* δ̇ = sat(sat(δ_c, δ_max) − δ, δ̇_max) [rad/s]: unit time constant, rate limited */
real ship_delta_dot(real delta, real delta_c, double delta_max, double delta_rate_max) {
    return ship_sat(ship_sat(delta_c, delta_max) - delta, delta_rate_max);
}

/* ṅ = (sat(n_c, n_max) − n)/T_m [rev/s²]; T_m = 5.65/|n| above 0.3 rev/s, else 18.83 s; while the shaft
   turns against the order (n n_c < 0) |ṅ| ≤ n_rev_rate */
real ship_n_dot(real n, real n_c, const Limits *lim) {
    real an = fabs(n);
    real Tm = an > lim->n_Tm ? lim->Tm_k / an : lim->Tm_low;
    real nd = (ship_sat(n_c, lim->n_max_rpm / 60.0) - n) / Tm;
    if (n * n_c < 0.0) return ship_sat(nd, lim->n_rev_rate);
    return nd;
}
