/* Nonaka's free-surface correction in the time step (docs/MODEL.md §10): shipfmu/model/free_surface.py.
 *
 * The table of R_SL, R_SM, R_TL, R_TM on κ = 1/(2Fn²) is compiled in: nonaka_table.h is written
 * at build time from shipfmu/model/nonaka_table.json (shipfmu.fmu.native), the same file the Python FMU
 * ships, with every number printed by repr() so it reads back to the same double.
 */
#include <math.h>

#include "ship.h"
#include "nonaka_table.h" /* NONAKA_N, NONAKA_KAPPA0, NONAKA_DKAPPA, NONAKA_FN_MIN, NONAKA_FN_MAX, NONAKA_SL ... */

static const double *const COLS[4] = {NONAKA_SL, NONAKA_SM, NONAKA_TL, NONAKA_TM};

double ship_free_surface_fn_min(void) { return NONAKA_FN_MIN; }
double ship_free_surface_fn_max(void) { return NONAKA_FN_MAX; }

/* interpolate columns cols[0..3], each divided by div[0..3] (1 for the raw table), at Fn */
static void interp(const double *const cols[4], const double div[4], real Fn, real out[4]) {
    int q;
    if (Fn >= NONAKA_FN_MAX) {
        for (q = 0; q < 4; q++) out[q] = cols[q][0] / div[q];
        return;
    }
    real x = (0.5 / (Fn * Fn) - NONAKA_KAPPA0) / NONAKA_DKAPPA;
    if (!(x >= 0.0 && x < (double)NONAKA_N)) { /* NaN Fn (a non-finite state): no index */
        for (q = 0; q < 4; q++) out[q] = NAN;
        return;
    }
    long i = (long)x;
    if (i > NONAKA_N - 2) i = NONAKA_N - 2;
    real f = x - (double)i;
    long j = i + 1;
    for (q = 0; q < 4; q++) {
        double a = cols[q][i] / div[q], b = cols[q][j] / div[q];
        out[q] = a + f * (b - a);
    }
}

/* RatioTable.ratios: (R_SL, R_SM, R_TL, R_TM) at Fn, linear in κ; a ramp to 1 below fn_min */
void ship_table_ratios(real Fn, real out[4]) {
    static const double one[4] = {1.0, 1.0, 1.0, 1.0};
    int q;
    if (Fn >= NONAKA_FN_MAX) {
        interp(COLS, one, Fn, out);
        return;
    }
    if (Fn <= NONAKA_FN_MIN) {
        real w = ship_py_max(Fn, 0.0) / NONAKA_FN_MIN;
        for (q = 0; q < 4; q++) out[q] = 1.0 + w * (COLS[q][NONAKA_N - 1] - 1.0);
        return;
    }
    interp(COLS, one, Fn, out);
}

#ifndef SHIP_DUAL /* of the parameter Fn_ref only */
void ship_free_surface_init(FreeSurface *fs, double Fn_ref) {
    double R[4];
    fs->Fn_ref = Fn_ref;
    ship_table_ratios(Fn_ref, R);
    fs->ref[0] = R[0]; fs->ref[1] = R[1]; fs->ref[2] = R[2]; fs->ref[3] = R[3];
    /* _low = (1/SL, 1/TL, 1/SM, 1/TM) */
    fs->low[0] = 1.0 / R[0]; fs->low[1] = 1.0 / R[2]; fs->low[2] = 1.0 / R[1]; fs->low[3] = 1.0 / R[3];
}

#endif

/* FreeSurface.__call__: (k_Yv, k_Yr, k_Nv, k_Nr) = (R_SL, R_TL, R_SM, R_TM)(Fn) / their values at Fn_ref.
 * Above fn_min the Python divides the table once (scaled columns SL/SL_ref, TL/TL_ref, SM/SM_ref,
 * TM/TM_ref) and interpolates those; dividing each entry on the fly gives the same doubles. */
void ship_free_surface_factors(const FreeSurface *fs, real Fn, real k[4]) {
    if (Fn <= NONAKA_FN_MIN) { /* the ramp to R = 1 at Fn = 0 is of R, not of R/R_ref */
        real R[4];
        ship_table_ratios(Fn, R);
        k[0] = R[0] * fs->low[0];
        k[1] = R[2] * fs->low[1];
        k[2] = R[1] * fs->low[2];
        k[3] = R[3] * fs->low[3];
        return;
    }
    static const double *const SCALED[4] = {NONAKA_SL, NONAKA_TL, NONAKA_SM, NONAKA_TM};
    const double div[4] = {fs->ref[0], fs->ref[2], fs->ref[1], fs->ref[3]};
    interp(SCALED, div, Fn, k);
}
