/* The number type of the physics files' differentiable quantities (docs/NATIVE.md "Directional derivatives").
 *
 * The C build: real is double, so the C core's code and results are unchanged (the twin agreement holds to the
 * last bit). dual.cpp compiles the same files again as C++ with SHIP_DUAL defined: real is then the forward-mode
 * dual number of dual.h, whose value part is the same double operation for operation, and whose second part
 * carries the directional derivative along a seed. Parameters (coefficients, tables, limits) stay double.
 */
#ifndef SHIP_REAL_H
#define SHIP_REAL_H

#ifdef SHIP_DUAL
#include "dual.h"
#else
typedef double real;
/* x is not zero. The dual build also counts a zero whose derivative is not zero: a branch skipped where x is
   exactly 0 (no wind: no wind loads) would drop a derivative (of the loads with respect to the wind speed) that
   is not zero there */
#define ship_live(x) ((x) != 0.0)
#endif

#endif
