/* Forward-mode directional derivatives of the physics: the physics files compiled a second time, as C++, with
 * real = Dual (real.h, dual.h), in one translation unit (docs/NATIVE.md "Directional derivatives").
 *
 * The files are included as they are, inside namespace ship_dual (so that their functions do not clash with the
 * C build's of the same names); what they include (ship.h, math.h, the generated tables) is included here first,
 * outside it, so their guards keep it out of the namespace. The physics are thus written once: a derivative
 * cannot drift from the value it is the derivative of, and the value part is the C build's to the last bit
 * (dual.h; tests/test_directional_derivatives.py). Seaway (waves.c) and the righting lever in waves are not here:
 * simulator.c differentiates them by central differences.
 *
 * Compiled with -fno-exceptions -fno-rtti -ffp-contract=off and no C++ standard library (-nostdinc++): nothing of
 * libc++ / libstdc++ is needed to link or load (tests/test_native_binaries.py reads the imports).
 */
#define SHIP_DUAL 1
#include <math.h>
#include <string.h>

extern "C" {
#include "ship.h"
}
#define PROPELLER_4Q_TABLE /* propeller.c's arrays (hull.c includes the header first, without them) */
#include "propeller_4q.h"
#include "nonaka_table.h"
#include "s175_kn.h"

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

namespace ship_dual {
#include "hull.c"
#include "propeller.c"
#include "rudder.c"
#include "actuators.c"
#include "free_surface.c"
#include "wind.c"
#include "restoring.c"
#include "dynamics.c"
#include "outputs.c"
} /* namespace ship_dual */

static void seeded(const double k[N_KNOWNS], const double kd[N_KNOWNS], Dual K[N_KNOWNS]) {
    for (int i = 0; i < N_KNOWNS; i++) K[i] = Dual(k[i], kd[i]);
}

extern "C" void ship_derivatives_jvp(const ShipModel *m, const double k[N_KNOWNS], const double kd[N_KNOWNS],
                                     const double loads[N_LOADS], const double loads_d[N_LOADS], double dx[N_STATES],
                                     double dx_d[N_STATES]) {
    Dual K[N_KNOWNS], L[N_LOADS], env[N_ENV], D[N_STATES];
    seeded(k, kd, K);
    for (int i = 0; i < N_LOADS; i++) L[i] = Dual(loads[i], loads_d[i]);
    ship_dual::ship_environment(K[KN_current_speed], K[KN_current_direction], K[KN_wind_speed], K[KN_wind_direction],
                                env);
    ship_dual::ship_derivatives(m, K, K[KN_rudder], K[KN_rpm], K[KN_GM], L, NULL, env, D);
    for (int i = 0; i < N_STATES; i++) {
        dx[i] = D[i].v;
        dx_d[i] = D[i].d;
    }
}

extern "C" void ship_calm_outputs_jvp(const ShipModel *m, const double k[N_KNOWNS], const double kd[N_KNOWNS],
                                      double out[N_CALM_OUTPUTS], double out_d[N_CALM_OUTPUTS]) {
    Dual K[N_KNOWNS], env[N_ENV], O[N_CALM_OUTPUTS];
    seeded(k, kd, K);
    ship_dual::ship_environment(K[KN_current_speed], K[KN_current_direction], K[KN_wind_speed], K[KN_wind_direction],
                                env);
    ship_dual::ship_calm_outputs(m, K, K[KN_GM], env, O);
    for (int i = 0; i < N_CALM_OUTPUTS; i++) {
        out[i] = O[i].v;
        out_d[i] = O[i].d;
    }
}

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif
