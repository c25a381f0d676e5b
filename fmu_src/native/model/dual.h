/* Forward-mode dual numbers for the C++ build of the physics files (dual.cpp; real.h): x = v + d ε, ε² = 0.
 *
 * v is computed by the very double operation the C build does (the same libm call, the same CPython twin for
 * hypot, max and %), so a Dual's value part equals the C result bit for bit; d is the directional derivative
 * along the seed put into the knowns' d. Comparisons look at the value only, so every branch is the one the C
 * build takes and the derivative is that branch's: one-sided at a kink (docs/MODEL.md "Derivatives at kinks").
 * Nothing of the C++ standard library (no exceptions, no RTTI, no new): the shared library links with a C
 * driver and needs no libc++ / libstdc++.
 */
#ifndef SHIP_DUAL_H
#define SHIP_DUAL_H

#include <math.h>

extern "C" {
double ship_py_hypot(double x, double y);
double ship_py_mod(double a, double b);
double ship_py_max(double a, double b);
}

extern "C++" {

struct Dual {
    double v, d; /* value, directional derivative */
    Dual() : v(0.0), d(0.0) {}
    Dual(double x) : v(x), d(0.0) {} /* a parameter: no derivative */
    Dual(double x, double dx) : v(x), d(dx) {}
    /* explicit only: a Dual never turns into a double silently (that would drop its derivative); the casts to an
       index, (long)x, are the tables' segment choice, a derivative of 0 taken on purpose */
    explicit operator double() const { return v; }
    explicit operator long() const { return (long)v; }
    explicit operator int() const { return (int)v; }
};
typedef Dual real;

static inline Dual operator+(Dual a, Dual b) { return Dual(a.v + b.v, a.d + b.d); }
static inline Dual operator-(Dual a, Dual b) { return Dual(a.v - b.v, a.d - b.d); }
static inline Dual operator*(Dual a, Dual b) { return Dual(a.v * b.v, a.d * b.v + a.v * b.d); }
static inline Dual operator/(Dual a, Dual b) { return Dual(a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)); }
static inline Dual operator+(Dual a, double b) { return Dual(a.v + b, a.d); }
static inline Dual operator-(Dual a, double b) { return Dual(a.v - b, a.d); }
static inline Dual operator*(Dual a, double b) { return Dual(a.v * b, a.d * b); }
static inline Dual operator/(Dual a, double b) { return Dual(a.v / b, a.d / b); }
static inline Dual operator+(double a, Dual b) { return Dual(a + b.v, b.d); }
static inline Dual operator-(double a, Dual b) { return Dual(a - b.v, -b.d); }
static inline Dual operator*(double a, Dual b) { return Dual(a * b.v, a * b.d); }
static inline Dual operator/(double a, Dual b) { return Dual(a / b.v, -(a * b.d) / (b.v * b.v)); }
static inline Dual operator-(Dual a) { return Dual(-a.v, -a.d); }
static inline Dual &operator+=(Dual &a, Dual b) { return a = a + b; }
static inline Dual &operator-=(Dual &a, Dual b) { return a = a - b; }
static inline Dual &operator*=(Dual &a, Dual b) { return a = a * b; }
static inline Dual &operator/=(Dual &a, Dual b) { return a = a / b; }

#define SHIP_DUAL_CMP(op)                                                              \
    static inline bool operator op(Dual a, Dual b) { return a.v op b.v; }              \
    static inline bool operator op(Dual a, double b) { return a.v op b; }              \
    static inline bool operator op(double a, Dual b) { return a op b.v; }
SHIP_DUAL_CMP(<)
SHIP_DUAL_CMP(<=)
SHIP_DUAL_CMP(>)
SHIP_DUAL_CMP(>=)
SHIP_DUAL_CMP(==)
SHIP_DUAL_CMP(!=)
#undef SHIP_DUAL_CMP

/* sqrt at 0: the derivative is infinite unless the seed's is 0 (then 0); a non-finite one is refused by the caller */
static inline Dual sqrt(Dual a) {
    double s = sqrt(a.v);
    return Dual(s, a.d == 0.0 ? 0.0 : a.d / (2.0 * s));
}
static inline Dual sin(Dual a) { return Dual(sin(a.v), cos(a.v) * a.d); }
static inline Dual cos(Dual a) { return Dual(cos(a.v), -sin(a.v) * a.d); }
static inline Dual tan(Dual a) {
    double t = tan(a.v);
    return Dual(t, (1.0 + t * t) * a.d);
}
/* d atan2(y, x) = (x dy - y dx)/(x² + y²); at (0, 0) (a kink) 0 */
static inline Dual atan2(Dual y, Dual x) {
    double r2 = x.v * x.v + y.v * y.v;
    return Dual(atan2(y.v, x.v), r2 == 0.0 ? 0.0 : (x.v * y.d - y.v * x.d) / r2);
}
/* |x|: at x = 0 the right-hand derivative (+dx; -0.0 as +0.0) */
static inline Dual fabs(Dual a) { return Dual(fabs(a.v), a.v < 0.0 ? -a.d : a.d); }
/* copysign(a, b): ±a by b's sign bit, the derivative with it (b's own derivative plays no part) */
static inline Dual copysign(Dual a, Dual b) {
    double r = copysign(a.v, b.v);
    return Dual(r, (__builtin_signbit(r) != __builtin_signbit(a.v)) ? -a.d : a.d);
}
/* CPython's math.hypot (pycompat.c) for the value; at (0, 0) the derivative 0 */
static inline Dual ship_py_hypot(Dual x, Dual y) {
    double h = ship_py_hypot(x.v, y.v);
    return Dual(h, h == 0.0 ? 0.0 : (x.v * x.d + y.v * y.d) / h);
}
/* max(a, b): the branch CPython takes (a unless b > a), its derivative with it */
static inline Dual ship_py_max(Dual a, Dual b) { return b.v > a.v ? b : a; }
/* a % b for a constant b: d(a % b) = da within a period (the jumps are the kinks) */
static inline Dual ship_py_mod(Dual a, double b) { return Dual(ship_py_mod(a.v, b), a.d); }

} /* extern "C++" */

/* x is not zero, or its derivative is not (real.h) */
#define ship_live(x) ((x).v != 0.0 || (x).d != 0.0)

#endif
