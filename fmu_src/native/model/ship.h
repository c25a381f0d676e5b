/* The C core of shipfmu: prototypes of the physics modules, one section per Python module.
 *
 * hull.c, propeller.c, rudder.c, actuators.c, dynamics.c, integrator.c, free_surface.c and
 * simulator.c are the twins of shipfmu/model/hull.py ... simulator.py: the same functions in the
 * same order with the same order of floating-point operations, so that compiled with
 * -ffp-contract=off (no fused multiply-add) they give the Python results to the last bit.
 * No FMI here: this directory (model/) is the core and includes nothing of FMI; the FMI 2.0 layer
 * (../fmi2/) sits over it, and an FMI 3 layer could sit beside that without touching the physics.
 *
 * Every function here is internal to the FMU: named ship_* (no clash with a host's or another FMU's
 * symbols when the sources are compiled into one binary) and, with GCC/Clang on ELF and Mach-O, of
 * hidden visibility, so that a plain build of sources/ (no -fvisibility flag) exports only the fmi2*
 * API (on Windows only the __declspec(dllexport) fmi2* functions are exported anyway).
 */
#ifndef SHIP_H
#define SHIP_H

#include <stddef.h>
#include <stdint.h>

#include "data.h"
#include "real.h" /* real: double here; the dual number in dual.cpp */

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

#define N_STATES 10 /* u, v, r, x, y, psi, p, phi, delta, n (MSS container.m order) */
#define N_LOADS 4   /* X_ext, Y_ext, K_ext, N_ext */
#define N_ENV 4     /* c_N, c_E, w_N, w_E: current and wind velocities [m/s] (wind.py: environment) */

/* pycompat.c (part of the core, not a test aid: the core computes with it): the few CPython float operations whose C spelling differs */
double ship_py_hypot(double x, double y);             /* math.hypot (CPython's vector_norm, not libm's) */
double ship_py_floordiv(double a, double b);          /* a // b for floats */
double ship_py_mod(double a, double b);               /* a % b for floats */
double ship_py_max(double a, double b);               /* max(a, b): a unless b > a */
char *ship_py_repr(double x, char *buf, size_t size); /* repr(float): shortest round-trip */

/* hull.py */
double ship_X_H(const Coefficients *c, double u, double v, double r, double phi);
void ship_roll_coupling(const Coefficients *c, double v, double r, double phi, int roll_model,
                   double *Y_roll, double *N_roll);
double ship_Y_H_sway(const Coefficients *c, double v, double r, double Y_v, double Y_r);
double ship_N_H_sway(const Coefficients *c, double v, double r, double N_v, double N_r);
double ship_K_H_son_nomoto(const Coefficients *c, double v, double r, double p, double phi);
void ship_hull_forces(const Coefficients *c, double u, double v, double r, double p, double phi, int roll_model,
                 double Y_v, double Y_r, double N_v, double N_r, double out[4]);

/* propeller.py */
double ship_u_P(const Coefficients *c, double u, double v, double r);
double ship_KT_n2(const Coefficients *c, double n, double uP, double D);
int ship_ahead(const Coefficients *c, double n, double uP, double D);
double ship_beta(double uP, double n, double D);
double ship_C_T_star(double b);
double ship_KT_n_abs_n(const Coefficients *c, double n, double uP, double D);
double ship_thrust(const Coefficients *c, double n, double uP, double D, double rho);
double ship_X_P(const Coefficients *c, double T, double u, double n, double D);

/* rudder.py */
double ship_v_R(const Coefficients *c, double v, double r);
double ship_u_R(const Coefficients *c, double uP, double KTnn, double D);
double ship_F_N(const MainParticulars *P, double uR, double vR, double alpha_R);
/* cs_delta: cos δ, sin δ when the caller has them (simulator.c's cache), else NULL */
void ship_rudder_forces(const Coefficients *c, const MainParticulars *P, double delta, double uR, double vR,
                   const double *cs_delta, double out[4]);

/* actuators.py */
double ship_sat(double x, double limit);
double ship_delta_dot(double delta, double delta_c, double delta_max, double delta_rate_max);
double ship_n_dot(double n, double n_c, const Limits *lim);

/* free_surface.py: the table is compiled in (nonaka_table.h, generated from nonaka_table.json) */
typedef struct {
    double Fn_ref;
    double ref[4]; /* R_SL, R_SM, R_TL, R_TM at Fn_ref */
    double low[4]; /* 1/R_SL, 1/R_TL, 1/R_SM, 1/R_TM at Fn_ref */
} FreeSurface;
void ship_table_ratios(double Fn, double out[4]);          /* RatioTable.ratios: R_SL, R_SM, R_TL, R_TM */
void ship_free_surface_init(FreeSurface *fs, double Fn_ref);
void ship_free_surface_factors(const FreeSurface *fs, double Fn, double k[4]); /* k_Yv, k_Yr, k_Nv, k_Nr */
double ship_free_surface_fn_min(void);
double ship_free_surface_fn_max(void);

/* wind.py */
void ship_environment(double current_speed, double current_direction, double wind_speed, double wind_direction,
                 double env[N_ENV]);
void ship_ground_velocity(double u, double v, double psi, double phi, double c_N, double c_E, double *u_g, double *v_g);
void ship_relative_wind(double u_g, double v_g, double psi, double w_N, double w_E, double *u_rw, double *v_rw);
void ship_blendermann_coefficients(double gamma, const Windage *W, const Blendermann *B, double C[4]);
void ship_blendermann_loads(double u_rw, double v_rw, const Windage *W, double arm_G, double out[4]);
double ship_heeling_arm(const MainParticulars *P, double GM, int frozen);
void ship_wind_loads(double u, double v, double psi, double phi, double arm_G, const double env[N_ENV], const Windage *W,
                double out[4]);

/* restoring.py: the cross-curve interpolant is compiled in (s175_kn.h, generated from s175_kn.json) */
double ship_GZ_residual(double a);
double ship_GZ_wall_sided(double phi, double GM, double BM);
double ship_GZ_cross_curves(double phi, double GM);
double ship_GZ(int restoring, double phi, double GM, double BM);
double ship_restoring_phi_valid(int restoring, double phi_coefficients);
/* restoring_waves.py: the righting-lever change in waves (s175_gz_waves.h, from s175_gz_waves.json) */
#define GZW_LAMBDA_MIN 0.3 /* restoring_waves.LAMBDA_MIN */
#define GZW_LAMBDA_MAX 3.0 /* restoring_waves.LAMBDA_MAX */
double ship_dKN(double phi, double lam_L, double H, double xi);

/* waves.py: the database is compiled in (s175_waves.h, generated from s175_waves.json) */
enum { SPECTRUM_REGULAR = 0, SPECTRUM_JONSWAP = 1, SPECTRUM_PM = 2 };
#define WAVE_MAX_COMPONENTS 256 /* waves.MAX_COMPONENTS: held inline, so a Simulator copies with no allocation */
#define WAVE_OMEGA_LO 0.5
#define WAVE_OMEGA_HI 4.0
#define WAVE_SPREAD_TRIES 10000
#define WAVE_NQ 19 /* the quantities of a table row (waves.Q_NAMES) */
#define WAVE_NL 11 /* ... of which the loads' and the drift's */
#define WAVE_PSI_QUANTUM (0.5 * (SHIP_PI / 180.0)) /* waves.PSI_QUANTUM, math.radians(0.5) */
typedef struct {
    int n; /* 0: calm water */
    double omega[WAVE_MAX_COMPONENTS], a[WAVE_MAX_COMPONENTS], kc[WAVE_MAX_COMPONENTS], ks[WAVE_MAX_COMPONENTS];
    double chi[WAVE_MAX_COMPONENTS], eps[WAVE_MAX_COMPONENTS], ww[WAVE_MAX_COMPONENTS];
    int iw[WAVE_MAX_COMPONENTS], cut[WAVE_MAX_COMPONENTS];
    /* the model's added masses less the database's at omega (waves.added_mass_correction) */
    double cX[WAVE_MAX_COMPONENTS], cY[WAVE_MAX_COMPONENTS], cK[WAVE_MAX_COMPONENTS], cN[WAVE_MAX_COMPONENTS];
} Sea;
void ship_model_added_mass(double Am[4]);
double ship_S_jonswap(double omega, double Hs, double Tp, double gamma);
int ship_sea_components(Sea *sea, int spectrum, double Hs, double Tp, double gamma, double direction, double spreading,
                        long seed, int n, double g);
void ship_wave_rotations(const Sea *sea, double dt, double rot[][2]);
double ship_wave_quantized(double psi);
void ship_wave_rows(const Sea *sea, double psi, double arm, double (*H)[WAVE_NL]);
#define WAVE_SMALL_PHASE 0.1 /* waves.SMALL_PHASE */
#define WAVE_FAST_TRIG_MAX 1e6 /* waves.FAST_TRIG_MAX */
void ship_wave_phasors(const Sea *sea, double t, double x, double y, double (*A)[2]);
void ship_wave_drift(const Sea *sea, const double (*H)[WAVE_NL], double D[3]);
void ship_wave_sum(const Sea *sea, const double (*A)[2], double arm, const double (*H)[WAVE_NL], double F[4]);
void ship_wave_stage_sums(const Sea *sea, double (*A)[2], int advance, double dx, double dy, double t, double x, double y,
                          double arm, const double (*r1)[2], const double (*r2)[2], const double (*H)[WAVE_NL],
                          double F[12], const double (*G)[3], double S[9]);
void ship_wave_motions(const Sea *sea, double t, double x, double y, double psi, double M[3],
                       double arm, const double (*H)[WAVE_NL], double F[4]);
double ship_grim_fit(const Sea *sea, double psi, double L, double B, double (*G)[3], double gram[4]);
void ship_grim_sums(const Sea *sea, const double (*A)[2], const double (*G)[3], double S[3]);
void ship_effective_wave(const double S[3], const double gram[4], double factor, double *H, double *xi);

/* dynamics.py */
typedef struct {
    int roll_model;
    MainParticulars P;
    Coefficients c;
    Limits lim;
    int free_surface; /* scale_linear is not None */
    FreeSurface fs;
    double M_inv[3][3];     /* 2x2 in the top-left corner for frozen_roll */
    double base_linear[4];  /* Y_v, Y_r, N_v, N_r */
    Windage W;
    int restoring; /* RESTORING_*: the righting arm GZ(phi) */
    double rho_D4; /* rho D^4 [kg/m]: the thrust's scale, once at init (pow() was 8 % of a doStep) */
    /* the right-hand side's other constants, once at init as the first operations of the same expressions (the
       same bits): ½ρL² [kg/m] of q = ½ρL²U², ρg∇ [N] of the restoring, √(gL) [m/s] of the Froude number */
    double half_rho_L2, rho_g_nabla, sqrt_gL;
} ShipModel;
int ship_model_init(ShipModel *m, int roll_model, const Coefficients *c, const Limits *lim,
                    int free_surface, double Fn_ref);  /* W: SR108's windage, restoring linear; set them after */
void ship_model_linear(const ShipModel *m, double Fn, double lin[4]);
double ship_froude(const ShipModel *m, const double x[N_STATES]);
double ship_speed(double u, double v, double U_min);
void ship_derivatives(const ShipModel *m, const double x[N_STATES], double delta_c, double n_c_rpm, double GM,
                 const double loads[N_LOADS], const double *lin, const double env[N_ENV], double dx[N_STATES]);
/* the same with cos δ, sin δ of the state's rudder angle x[8] given (ship_rudder_forces' cs_delta) */
void ship_derivatives_cs(const ShipModel *m, const double x[N_STATES], double delta_c, double n_c_rpm, double GM,
                         const double loads[N_LOADS], const double *lin, const double env[N_ENV],
                         const double *cs_delta, double dx[N_STATES]);
/* the jump (du, dv, dr, dp) of the velocity through the water at a sudden current change (c_N, c_E) */
double ship_steady_straight_speed(const ShipModel *m, double n_rpm);

/* integrator.py */
typedef void (*RhsFn)(void *ctx, const double y[N_STATES], double dy[N_STATES]);
void ship_rk_step(RhsFn f, void *ctx, const double y[N_STATES], double h, double out[N_STATES]);
int ship_substeps(double H, double h_max, long max_steps, long *n, double *h);

/* simulator.py */
#define FN_DEADBAND 2e-5
#define MAX_SUBSTEPS 50000L
enum { WARN_U_MIN = 1, WARN_PHI = 2, WARN_REVERSE = 4, WARN_RPM_MAX = 8 };

typedef struct {
    int roll_model;
    double rudder_max, rudder_rate_max, h_max, U_min, x0, y0, psi0;
    int start_steady;
    double u0, rudder0, Y_vphi, Y_rphi, N_vphi, N_rphi;
    int free_surface;
    double Fn_ref;
    double A_F_wind, A_L_wind, s_L_wind, s_H_wind, L_oa;
    int restoring;
    int wave_spectrum;
    double wave_Hs, wave_Tp, wave_gamma, wave_direction, wave_spreading;
    long wave_seed;
    int wave_components;
    int wave_restoring; /* 1: the righting lever in waves (Froude-Krylov, docs/MODEL.md 14.6); 0: the calm one */
} Setup;

/* the seaway of a simulator and its caches (50 KB at 256 components): held by pointer, so that a Simulator stays
   small on the stack (hosts' threads may have 64 KB) and calm water costs nothing */
typedef struct {
    Sea sea;
    double rot_h; /* the substep rot_half and rot_full are for (-1: none yet) */
    double rot_half[WAVE_MAX_COMPONENTS][2], rot_full[WAVE_MAX_COMPONENTS][2];
    double H_psi, H_arm; /* the quantized heading and roll lever H is for (NAN: none): a pure cache */
    double H[WAVE_MAX_COMPONENTS][WAVE_NL];
    double D[3];                              /* the drift of H */
    double A[WAVE_MAX_COMPONENTS][2];         /* the components' phasors at the current substep (simulator_advance) */
    double Hx[WAVE_MAX_COMPONENTS][WAVE_NL];  /* scratch: the quantities at the exact heading (loads_now) */
    double G_psi;                             /* the quantized heading G is for (NAN: none): a pure cache */
    double G[WAVE_MAX_COMPONENTS][3], gram[4], G_lam; /* ship_grim_fit there */
    double Gx[WAVE_MAX_COMPONENTS][3];        /* scratch: the fit's weights at the exact heading */
} Waves;

typedef struct {
    Setup setup;
    ShipModel model;
    double state[N_STATES];
    double rudder, rpm, GM;
    double loads[N_LOADS];
    double env_inputs[4]; /* current_speed, current_direction, wind_speed, wind_direction held */
    double env[N_ENV];    /* the same as velocities (simulator_set_environment) */
    int warned;    /* WARN_* bits: each validity warning is issued once per run */
    double lin[4]; /* (Y_v, Y_r, N_v, N_r) of the current internal step */
    double Fn_lin; /* the Froude number lin was evaluated at (free surface on) */
    double t;      /* the time of state [s]: the waves' clock */
    Waves *w;      /* the seaway, in storage the caller owns (ship_simulator_init); NULL: calm water */
    double stage_loads[3][N_LOADS]; /* the loads at a substep's start, middle and end, waves included */
    int stage;
    int fk;                  /* the righting lever in waves on (waves, wave_restoring 1, roll not frozen) */
    double stage_gz[3][3];   /* (lambda/L, H, xi) of the effective wave at a substep's start, middle, end */
    double W_fk;             /* rho g nabla [N] */
    double wave_factor;      /* the input wave_height_factor */
    double sub_H, sub_h_max, sub_h; /* ship_substeps(sub_H, sub_h_max) = (sub_n, sub_h), a pure cache (NAN: none) */
    long sub_n;
    double cs_delta_of;      /* the rudder angle cs_delta is cos, sin of (its bits; NAN: none): a pure cache, the
                                rudder held at its stop over a turning circle's stages and steps */
    double cs_delta[2];
} Simulator;

enum { SIM_OK = 0, SIM_NONFINITE = 1, SIM_TOO_MANY_STEPS = 2, SIM_INVALID = 3 };
#define SIM_MSG 512

void ship_setup_defaults(Setup *s);
/* waves: the storage of the seaway when setup->wave_Hs != 0 (the caller's; sim->w points at it), else unused;
   -1 when the setup has no model, or waves but no storage */
int ship_simulator_init(Simulator *sim, const Setup *setup, double rpm, double rudder, double GM, Waves *waves);
void ship_simulator_rhs(void *sim, const double x[N_STATES], double dx[N_STATES]);
double ship_simulator_wave_arm(const Simulator *sim);
void ship_simulator_loads_now(const Simulator *sim, double loads[N_LOADS]); /* external + waves at sim->t */
void ship_simulator_set_environment(Simulator *sim, double current_speed, double current_direction, double wind_speed,
                               double wind_direction);
/* Integrate over H with the inputs held. Returns SIM_*; on failure the state is kept and msg says why.
   new_warnings gets the WARN_* bits raised by this step (texts: simulator_warning). */
int ship_simulator_advance(Simulator *sim, double H, int *new_warnings, char *msg, size_t msg_size);
/* SIM_OK when a step can start from x; else why not (not finite, capsized, U beyond Fn_max) in msg */
int ship_simulator_state_error(const Simulator *sim, const double x[N_STATES], char *msg, size_t msg_size);
/* the validity warnings newly raised by the current state (WARN_* bits; each once per run) */
int ship_simulator_check_validity(Simulator *sim);
void ship_simulator_warning(const Simulator *sim, int which, char *buf, size_t size);
enum { OUT_x, OUT_y, OUT_psi, OUT_phi, OUT_u, OUT_v, OUT_r, OUT_p, OUT_rudder_angle, OUT_shaft_rpm,
       OUT_U, OUT_beta, OUT_Fn, OUT_sog, OUT_cog, OUT_X_wind, OUT_Y_wind, OUT_K_wind, OUT_N_wind,
       OUT_wind_speed_rel, OUT_wind_angle_rel, OUT_wave_elevation, OUT_X_wave, OUT_Y_wave, OUT_K_wave, OUT_N_wave,
       OUT_X_drift, OUT_Y_drift, OUT_N_drift, OUT_heave, OUT_pitch, OUT_GZ_wave, N_OUTPUTS };
/* waves: also the wave outputs (wave_elevation ... pitch; else they are left 0: a host that reads none of them
   does not pay for them): 1 with the loads of the Co-Simulation stepping (the heading quantized), 2 at the exact
   heading (Model Exchange, as its derivatives) */
void ship_simulator_outputs(const Simulator *sim, double out[N_OUTPUTS], int waves);
/* outputs.c: out[OUT_x .. OUT_wind_angle_rel] of state s with GM and the environment's velocities env (no seaway) */
void ship_calm_outputs(const ShipModel *m, const double s[N_STATES], double GM, const double env[N_ENV], double out[]);

/* Directional derivatives (docs/NATIVE.md "Directional derivatives"; docs/MODEL.md "Derivatives at kinks"). The
   knowns: the states, then the real inputs a Simulator holds, in this order */
enum { KN_rudder = N_STATES, KN_rpm, KN_GM, KN_X_ext, KN_Y_ext, KN_K_ext, KN_N_ext, KN_current_speed,
       KN_current_direction, KN_wind_speed, KN_wind_direction, KN_wave_height_factor, N_KNOWNS };
#define N_CALM_OUTPUTS OUT_wave_elevation /* OUT_x .. OUT_wind_angle_rel */
/* dual.cpp, forward-mode dual numbers through the same physics files: dx = ship_derivatives at the knowns k (lin
   NULL: the free-surface factors at the state's Fn; the environment ship_environment of k's current and wind)
   with the loads `loads` (external plus waves), and dx_d its derivative along the seed kd, loads_d the loads'.
   dx is the C build's to the last bit. */
void ship_derivatives_jvp(const ShipModel *m, const double k[N_KNOWNS], const double kd[N_KNOWNS],
                          const double loads[N_LOADS], const double loads_d[N_LOADS], double dx[N_STATES],
                          double dx_d[N_STATES]);
/* ship_calm_outputs at the knowns k and its derivative along kd */
void ship_calm_outputs_jvp(const ShipModel *m, const double k[N_KNOWNS], const double kd[N_KNOWNS],
                           double out[N_CALM_OUTPUTS], double out_d[N_CALM_OUTPUTS]);
/* simulator.c: the knowns of sim (its state and held inputs) */
void ship_simulator_knowns(const Simulator *sim, double k[N_KNOWNS]);
/* the derivatives (as Model Exchange evaluates them: loads_now, the free-surface factors at the state's Fn) and,
   when out != NULL, the outputs (waves as Model Exchange's, 2) of sim at its time, with their derivatives along kd:
   the calm physics by dual numbers, the seaway's loads and outputs by central differences (waves.c) */
void ship_simulator_jvp(const Simulator *sim, const double kd[N_KNOWNS], double dx[N_STATES], double dx_d[N_STATES],
                        double out[N_OUTPUTS], double out_d[N_OUTPUTS]);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
