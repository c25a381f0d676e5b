"""Propeller inflow and thrust in all four quadrants (Son & Nomoto form of Sohn & Kim eqs. 6–7 ahead,
the Wageningen B-series four-quadrant data elsewhere; docs/MODEL.md §6).

Ahead (n > 0, u_P ≥ 0, K_T ≥ 0: the SR-108 fit's own range) the thrust is today's expression,
written without dividing by n: T = ρD⁴ (a1 n² + a2 n u_P/D + a3 u_P²/D²). Elsewhere it is
T = s C_T*(β) ½ρ(u_P² + (0.7πnD)²)(π/4)D² with β = atan2(u_P, 0.7πnD) (Roddy, Hess & Faller 2006),
finite at n = 0 (the locked screw) and at u_P = 0 (bollard); the two meet with no jump at J = 0 and
at the fit's zero thrust J0 (propeller_4q.json "matching").
"""
from __future__ import annotations

import math

from .data import SR108_4Q, Coefficients, FourQuadrant

K07 = 0.7 * math.pi  #: 0.7π: the blade section at 0.7 R sees 0.7πnD from the rotation


def u_P(c: Coefficients, u: float, v: float, r: float) -> float:
    """Non-dimensional axial inflow to the propeller u'_P = u'[(1 − w_p) + τ((v' + x_p r')² + c_pv v' + c_pr r')].

    In sternway (u' < 0) the screw leads into undisturbed water: no hull wake, u'_P = u'
    (as the MMG low-speed models take 1 − w_P = 1 for u ≤ 0)."""
    if u < 0.0:
        return u
    vp = v + c.x_p * r
    return u * ((1.0 - c.w_p) + c.tau * (vp * vp + c.c_pv * v + c.c_pr * r))


def KT_n2(c: Coefficients, n: float, uP: float, D: float) -> float:
    """The SR-108 fit's K_T(J)·n² [1/s²] for propeller speed n [rev/s] and inflow u_P [m/s], J = u_P/(nD) eliminated.

    Equals (a1 + a2 J + a3 J²) n² for either sign of n.
    """
    return c.a1 * n * n + c.a2 * n * uP / D + c.a3 * uP * uP / (D * D)


def ahead(c: Coefficients, n: float, uP: float, D: float) -> bool:
    """Whether (n [rev/s], u_P [m/s]) lies in the SR-108 fit's own range: n > 0, u_P ≥ 0, K_T ≥ 0 (0 ≤ J ≤ J0)."""
    return n > 0.0 and uP >= 0.0 and KT_n2(c, n, uP, D) >= 0.0


def beta(uP: float, n: float, D: float) -> float:
    """Advance angle β = atan2(u_P, 0.7πnD) [rad] ∈ (−π, π]: Q1 0..90°, Q2 90..180° (n < 0, headway),
    Q3 −180..−90° (n < 0, sternway), Q4 −90..0° (n > 0, sternway)."""
    return math.atan2(uP, K07 * n * D)


def C_T_star(b: float, q: FourQuadrant = SR108_4Q) -> float:
    """C_T*(β) = s (1/100) Σ_{k=0}^{30} [A_T(k) cos kβ + B_T(k) sin kβ] [-] (Roddy et al. 2006 App. B; s scales
    the series' bollard value to the fit's a1). C_T* = T/(½ρ(V_A² + (0.7πnD)²)(π/4)D²)."""
    acc = 0.0
    for k in range(len(q.A_T)):
        acc += q.A_T[k] * math.cos(k * b) + q.B_T[k] * math.sin(k * b)
    return q.s * (acc / 100.0)


def KT_n_abs_n(c: Coefficients, n: float, uP: float, D: float, q: FourQuadrant = SR108_4Q) -> float:
    """K_T n|n| = T/(ρD⁴) [1/s²] in all four quadrants: the fit's K_T n² (KT_n2) in its own range,
    else s C_T*(β) (π/8)(u_P² + (0.7πnD)²)/D²; 0 with neither flow nor rotation."""
    if n > 0.0 and uP >= 0.0:  # ahead() with its K_T n² kept: evaluated once, not twice
        KTn2 = KT_n2(c, n, uP, D)
        if KTn2 >= 0.0:
            return KTn2
    Vt = K07 * n * D
    if uP == 0.0 and Vt == 0.0:
        return 0.0
    return C_T_star(math.atan2(uP, Vt), q) * (math.pi / 8.0) * (uP * uP + Vt * Vt) / (D * D)


def thrust(c: Coefficients, n: float, uP: float, D: float, rho: float) -> float:
    """Open-water propeller thrust T = ρ D⁴ K_T n|n| [N] for n [rev/s], u_P [m/s], D [m], ρ [kg/m³]."""
    return rho * D ** 4 * KT_n_abs_n(c, n, uP, D)


def X_P(c: Coefficients, T: float, u: float, n: float, D: float, q: FourQuadrant = SR108_4Q) -> float:
    """Effective thrust on the hull [N] for open-water thrust T [N], ship speed u [m/s], n [rev/s], D [m].

    T ≥ 0: (1 − t) T, as ahead. T < 0 (astern thrust): (1 − t_A f) T, the reversed race blown onto the
    afterbody (t_A, from the Esso Osaka's captive data, docs/MODEL.md §6); f = 1 without headway, fading
    linearly to 0 at u = J_A |n| D, where the oncoming flow turns the race back before it reaches the hull.
    """
    if T >= 0.0:
        return (1.0 - c.t) * T
    f = 1.0
    if u > 0.0:
        uA = q.J_A * abs(n) * D
        f = 1.0 - u / uA if u < uA else 0.0
    return (1.0 - q.t_A * f) * T
