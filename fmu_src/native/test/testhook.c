/* A flat interface to the C core for the agreement tests (ctypes); not part of the FMU. */
#include <string.h>

#include "../model/ship.h"

#if defined(_WIN32)
#define HOOK __declspec(dllexport)
#else
#define HOOK __attribute__((visibility("default")))
#endif

/* p = roll_model, free_surface, Fn_ref, Y_vphi, Y_rphi, N_vphi, N_rphi, rudder_max, rudder_rate_max, U_min, restoring */
static int model_from(const double p[11], ShipModel *m) {
    Coefficients c = SR108_COEFFICIENTS;
    Limits lim = SHIP_DEFAULT_LIMITS;
    c.Y_vphi = p[3]; c.Y_rphi = p[4]; c.N_vphi = p[5]; c.N_rphi = p[6];
    lim.rudder_max = p[7]; lim.rudder_rate_max = p[8]; lim.U_min = p[9];
    if (ship_model_init(m, (int)p[0], &c, &lim, (int)p[1], p[2]) != 0) return -1;
    m->restoring = (int)p[10];
    return 0;
}

/* restoring.c: GZ(phi) under `restoring` */
HOOK double ship_test_GZ(int restoring, double phi, double GM, double BM) { return ship_GZ(restoring, phi, GM, BM); }

/* ship_derivatives(); lin may be NULL (then model.linear at the state's Fn) */
HOOK int ship_test_derivatives(const double p[11], const double x[N_STATES], double delta_c, double n_c, double GM,
                               const double loads[N_LOADS], const double *lin, const double env[N_ENV],
                               const double windage[5], double dx[N_STATES]) {
    ShipModel m;
    if (model_from(p, &m) != 0) return -1;
    m.W.A_F = windage[0]; m.W.A_L = windage[1]; m.W.s_L = windage[2]; m.W.s_H = windage[3]; m.W.L_oa = windage[4];
    ship_derivatives(&m, x, delta_c, n_c, GM, loads, lin, env, dx);
    return 0;
}

/* ship_environment() and ship_wind_loads() */
HOOK void ship_test_environment(double cs, double cd, double ws, double wd, double env[N_ENV]) {
    ship_environment(cs, cd, ws, wd, env);
}
HOOK void ship_test_wind_loads(double u, double v, double psi, double phi, double GM, int frozen,
                               const double env[N_ENV], const double windage[5], double out[4]) {
    const MainParticulars P = SR108;
    Windage W = {windage[0], windage[1], windage[2], windage[3], windage[4]};
    ship_wind_loads(u, v, psi, phi, ship_heeling_arm(&P, GM, frozen), env, &W, out);
}
HOOK double ship_test_mod(double a, double b) { return ship_py_mod(a, b); }

HOOK int ship_test_linear(const double p[11], double Fn, double lin[4]) {
    ShipModel m;
    if (model_from(p, &m) != 0) return -1;
    ship_model_linear(&m, Fn, lin);
    return 0;
}

HOOK double ship_test_steady_speed(const double p[11], double n_rpm) {
    ShipModel m;
    if (model_from(p, &m) != 0) return -1.0;
    return ship_steady_straight_speed(&m, n_rpm);
}

HOOK void ship_test_mass_inverse(const double p[11], double Mi[9]) {
    ShipModel m;
    model_from(p, &m);
    memcpy(Mi, m.M_inv, 9 * sizeof(double));
}

/* the default Limits as n doubles (data.Limits' field order); returns how many data.h has, and
   writes nothing when that is not n */
HOOK int ship_test_limits(double *out, int n) {
    const Limits lim = SHIP_DEFAULT_LIMITS;
    int have = (int)(sizeof lim / sizeof(double));
    if (have == n) memcpy(out, &lim, sizeof lim);
    return have;
}

HOOK double ship_test_hypot(double x, double y) { return ship_py_hypot(x, y); }
HOOK double ship_test_floordiv(double a, double b) { return ship_py_floordiv(a, b); }
HOOK void ship_test_repr(double x, char *buf, size_t size) { ship_py_repr(x, buf, size); }
HOOK int ship_test_substeps(double H, double h_max, long *n, double *h) {
    return ship_substeps(H, h_max, MAX_SUBSTEPS, n, h);
}
HOOK void ship_test_rk_step(const double p[11], const double x[N_STATES], double delta_c, double n_c, double GM,
                            const double loads[N_LOADS], double h, double out[N_STATES]) {
    Simulator sim;
    memset(&sim, 0, sizeof sim);
    model_from(p, &sim.model);
    sim.rudder = delta_c; sim.rpm = n_c; sim.GM = GM; /* env: zero (memset) */
    memcpy(sim.loads, loads, sizeof sim.loads);
    memcpy(sim.lin, sim.model.base_linear, sizeof sim.lin);
    ship_rk_step(ship_simulator_rhs, &sim, x, h, out);
}

/* ship_derivatives_jvp() and ship_calm_outputs_jvp() at the knowns k (states, then the real inputs: ship.h KN_*)
   along kd, the loads the external ones of k; out, out_d: N_CALM_OUTPUTS */
HOOK int ship_test_jvp(const double p[11], const double windage[5], const double k[N_KNOWNS], const double kd[N_KNOWNS],
                       double dx[N_STATES], double dx_d[N_STATES], double out[N_CALM_OUTPUTS], double out_d[N_CALM_OUTPUTS]) {
    ShipModel m;
    if (model_from(p, &m) != 0) return -1;
    m.W.A_F = windage[0]; m.W.A_L = windage[1]; m.W.s_L = windage[2]; m.W.s_H = windage[3]; m.W.L_oa = windage[4];
    ship_derivatives_jvp(&m, k, kd, k + KN_X_ext, kd + KN_X_ext, dx, dx_d);
    ship_calm_outputs_jvp(&m, k, kd, out, out_d);
    return 0;
}

/* ship_calm_outputs() of the C build */
HOOK int ship_test_calm_outputs(const double p[11], const double windage[5], const double x[N_STATES], double GM,
                                const double env[N_ENV], double out[N_CALM_OUTPUTS]) {
    ShipModel m;
    if (model_from(p, &m) != 0) return -1;
    m.W.A_F = windage[0]; m.W.A_L = windage[1]; m.W.s_L = windage[2]; m.W.s_H = windage[3]; m.W.L_oa = windage[4];
    ship_calm_outputs(&m, x, GM, env, out);
    return 0;
}
