/* ship_adjoint (vᵀJ, the FMI-version neutral function an FMI 3 layer's fmi3GetAdjointDerivative calls) against
 * ship_directional's columns: the native FMU's sources linked into this program with it (its internal functions
 * are hidden only in a shared library). Model Exchange at a turning state with wind; prints the largest relative
 * difference of vᵀJ over 22 knowns and 42 unknowns, and the refusal of a NULL result. tests/test_directional_derivatives.py. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2/fmi2.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status st, fmi2String cat, fmi2String msg, ...) {
    (void)env; (void)name; (void)cat;
    printf("log %d %s\n", (int)st, msg);
}

int main(void) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("adjoint", fmi2ModelExchange, SHIP_GUID, "", &cb, fmi2False, fmi2True);
    if (!c) return 2;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    const fmi2ValueReference in[3] = {VR_rudder, VR_wind_speed, VR_current_speed};
    const fmi2Real val[3] = {0.3, 12.0, 1.0};
    fmi2SetReal(c, in, 3, val);
    fmi2ExitInitializationMode(c);
    const fmi2Real x[N_STATES] = {7.0, 0.4, 0.006, 10.0, 20.0, 0.5, 0.003, 0.04, 0.2, 90.0};
    fmi2EnterContinuousTimeMode(c);
    fmi2SetContinuousStates(c, x, N_STATES);
    unsigned unknowns[N_STATES + N_OUTPUTS], knowns[N_KNOWNS];
    const int state_vr[N_STATES] = {VR_u, VR_v, VR_r, VR_x, VR_y, VR_psi, VR_p, VR_phi, VR_rudder_angle, VR_shaft_rpm};
    const int input_vr[N_KNOWNS - N_STATES] = {VR_rudder, VR_rpm, VR_GM, VR_X_ext, VR_Y_ext, VR_K_ext, VR_N_ext,
                                               VR_current_speed, VR_current_direction, VR_wind_speed,
                                               VR_wind_direction, VR_wave_height_factor};
    size_t nU = 0;
    for (int i = 0; i < N_STATES; i++) unknowns[nU++] = VR_DER0 + i;
    for (int v = 0; v < N_VARIABLES; v++)
        if (VARIABLES[v].output) unknowns[nU++] = (unsigned)v;
    for (int j = 0; j < N_KNOWNS; j++) knowns[j] = (unsigned)(j < N_STATES ? state_vr[j] : input_vr[j - N_STATES]);
    double w[N_STATES + N_OUTPUTS], adj[N_KNOWNS], col[N_STATES + N_OUTPUTS], worst = 0.0;
    for (size_t i = 0; i < nU; i++) w[i] = sin(1.0 + 3.7 * (double)i); /* a fixed mixed-sign weighting */
    Instance *inst = (Instance *)c;
    if (ship_adjoint(inst, "test", unknowns, nU, knowns, N_KNOWNS, w, adj) != 0) return 3;
    for (int j = 0; j < N_KNOWNS; j++) {
        double one = 1.0, ref = 0.0, mag = 0.0;
        if (ship_directional(inst, "test", unknowns, nU, &knowns[j], 1, &one, col) != 0) return 4;
        for (size_t i = 0; i < nU; i++) {
            ref += w[i] * col[i];
            mag += fabs(w[i] * col[i]);
        }
        double e = mag > 0.0 ? fabs(adj[j] - ref) / mag : fabs(adj[j]);
        if (e > worst) worst = e;
    }
    printf("worst %.3e\n", worst);
    printf("null %d\n", ship_adjoint(inst, "test", unknowns, nU, knowns, N_KNOWNS, w, NULL));
    fmi2FreeInstance(c);
    return 0;
}
