/* Hydrostatic restoring beyond small heel, the righting arm GZ(φ) (docs/MODEL.md §3a): shipfmu/model/restoring.py.
 *
 * The cross-curve interpolant's coefficients are compiled in: s175_kn.h is written at build time by
 * shipfmu.fmu.native from shipfmu/model/s175_kn.json with restoring.py's own coefficients, printed by repr(),
 * so the C and the Python evaluate the same polynomial with the same doubles.
 */
#include <math.h>

#include "ship.h"
#include "s175_kn.h" /* S175_N (intervals), S175_DPHI [rad], S175_PHI_DECK_EDGE [rad], S175_C[S175_N][5] [m] */

/* R(a) = KN(a) - KM_hull sin a [m] at a = |phi| >= 0; past the table's end the last interval's polynomial */
real ship_GZ_residual(real a) {
    real x = a / S175_DPHI;
    long i = x < (double)S175_N ? (long)x : S175_N - 1; /* NaN, inf: the last interval (no cast of them) */
    real t = x - (double)i;
    const double *c = S175_C[i];
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * c[4])));
}

/* righting arm [m] of a wall-sided hull: sin phi (GM + BM tan^2 phi / 2), evaluated at |phi| */
real ship_GZ_wall_sided(real phi, real GM, double BM) {
    real a = fabs(phi);
    real t = tan(a);
    real gz = sin(a) * (GM + 0.5 * BM * (t * t));
    return phi >= 0.0 ? gz : -gz;
}

/* righting arm [m] from the S-175 cross curves: GM sin phi + KN(phi) - KM_hull sin phi */
real ship_GZ_cross_curves(real phi, real GM) {
    real a = fabs(phi);
    real gz = GM * sin(a) + ship_GZ_residual(a);
    return phi >= 0.0 ? gz : -gz;
}

real ship_GZ(int restoring, real phi, real GM, double BM) {
    if (restoring == RESTORING_WALL_SIDED) return ship_GZ_wall_sided(phi, GM, BM);
    if (restoring == RESTORING_CROSS_CURVES) return ship_GZ_cross_curves(phi, GM);
    return GM * phi;
}

/* the heel beyond which results are outside the model: the coefficients' bound, or the deck-edge immersion
   where the wall-sided GZ stops holding, if that comes first */
double ship_restoring_phi_valid(int restoring, double phi_coefficients) {
    if (restoring == RESTORING_WALL_SIDED) return S175_PHI_DECK_EDGE < phi_coefficients ? S175_PHI_DECK_EDGE : phi_coefficients;
    return phi_coefficients;
}

#ifndef SHIP_DUAL /* the restoring in waves is differentiated by differences with the wave loads (simulator.c) */
/* ------------------------------------------------------------------ restoring in waves: restoring_waves.py */
#include "s175_gz_waves.h" /* GZW_NPHI, GZW_DPHI, GZW_NLAM, GZW_LAM, GZW_DH, GZW_NH, GZW_NXI, GZW_DATA */

/* restoring_waves.dKN, bilinear in (H, xi) at heel i, lambda j */
static double gzw_at(int i, int j, int k, double wh, int m, int m1, double wx) {
    double lo0, lo1, hi0, hi1, lo, hi;
    long base = ((long)i * GZW_NLAM + j) * GZW_NH, r;
    if (k == 0) {
        lo0 = lo1 = 0.0;
    } else {
        r = (base + k - 1) * GZW_NXI;
        lo0 = GZW_DATA[r + m];
        lo1 = GZW_DATA[r + m1];
    }
    r = (base + k) * GZW_NXI;
    hi0 = GZW_DATA[r + m];
    hi1 = GZW_DATA[r + m1];
    lo = lo0 + wx * (lo1 - lo0);
    hi = hi0 + wx * (hi1 - hi0);
    return lo + wh * (hi - lo);
}

/* the change of the righting lever [m] at heel phi [rad] in the longitudinal wave lam_L L long, H [m] high, crest
   phase xi [rad]; odd in phi; clamped at the table's ends; a NaN gives a finite index (no undefined cast) */
double ship_dKN(double phi, double lam_L, double H, double xi) {
    double a = phi < 0.0 ? -phi : phi, f = a / GZW_DPHI, wp, wl, g, wh, e, wx;
    int i, j, k, m, m1;
    if (f < (double)(GZW_NPHI - 1)) {
        i = (int)f;
        wp = f - (double)i;
    } else {
        i = GZW_NPHI - 2;
        wp = 1.0;
    }
    if (lam_L <= GZW_LAM[0]) {
        j = 0;
        wl = 0.0;
    } else if (lam_L >= GZW_LAM[GZW_NLAM - 1]) {
        j = GZW_NLAM - 2;
        wl = 1.0;
    } else {
        j = 0;
        while (GZW_LAM[j + 1] < lam_L) j++;
        wl = (lam_L - GZW_LAM[j]) / (GZW_LAM[j + 1] - GZW_LAM[j]);
    }
    g = H / GZW_DH;
    if (!(g > 0.0)) { /* H <= 0 (or NaN): no wave */
        k = 0;
        wh = 0.0;
    } else if (g < (double)GZW_NH) {
        k = (int)g;
        wh = g - (double)k;
    } else {
        k = GZW_NH - 1;
        wh = 1.0;
    }
    e = ship_py_mod(xi, 2.0 * SHIP_PI) / (2.0 * SHIP_PI / (double)GZW_NXI);
    if (e < (double)GZW_NXI) {
        m = (int)e;
        wx = e - (double)m;
    } else {
        m = GZW_NXI - 1;
        wx = 1.0;
    }
    m1 = m + 1 < GZW_NXI ? m + 1 : 0;
    {
        double a0 = gzw_at(i, j, k, wh, m, m1, wx), a1 = gzw_at(i, j + 1, k, wh, m, m1, wx);
        double b0 = gzw_at(i + 1, j, k, wh, m, m1, wx), b1 = gzw_at(i + 1, j + 1, k, wh, m, m1, wx);
        double lo = a0 + wl * (a1 - a0), hi = b0 + wl * (b1 - b0), v = lo + wp * (hi - lo);
        return phi < 0.0 ? -v : v;
    }
}
#endif
