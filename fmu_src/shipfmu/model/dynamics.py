"""Equations of motion of the 4-DOF (surge, sway, roll, yaw) model (docs/MODEL.md §3).

State vector, dimensional (the order of MSS `container.m`):
    x = [u, v, r, x_N, y_E, psi, p, phi, delta, n]
    u, v [m/s]; r, p [rad/s]; x_N, y_E [m]; psi, phi, delta [rad]; n [rpm].
u, v are the velocity through the water (docs/MODEL.md §13): the current only adds to the track.
Inputs held over a step: delta_c [rad], n_c [rpm], GM [m], external loads (X_ext, Y_ext [N],
K_ext, N_ext [N·m]) in body axes about G, and the environment env = wind.environment(...).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

from .actuators import delta_dot, n_dot
from .data import (DEFAULT_LIMITS, FROZEN_ROLL, RESTORING, RESTORING_LINEAR, ROLL_MODELS, SR108,
                   SR108_COEFFICIENTS, SR108_WINDAGE, Coefficients, Limits, MainParticulars, Windage)
from .hull import hull_forces
from .propeller import X_P, KT_n_abs_n, u_P
from .restoring import GZ
from .rudder import rudder_forces, u_R, v_R
from .wind import NO_ENV, heeling_arm, wind_loads

STATE_NAMES = ("u", "v", "r", "x", "y", "psi", "p", "phi", "delta", "n")
NO_LOADS = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ShipModel:
    """Everything the right-hand side needs that does not change during a run.

    `scale_linear(Fn)`, when given, returns factors (k_Yv, k_Yr, k_Nv, k_Nr) for the linear
    derivatives at Froude number Fn (the free-surface correction of docs/MODEL.md §10).
    """

    roll_model: int = 1
    P: MainParticulars = SR108
    c: Coefficients = SR108_COEFFICIENTS
    lim: Limits = DEFAULT_LIMITS
    scale_linear: Optional[Callable[[float], Sequence[float]]] = None
    W: Windage = SR108_WINDAGE
    restoring: int = RESTORING_LINEAR  #: the righting arm GZ(φ): 1 linear, 2 wall_sided, 3 cross_curves
    # derived constants, filled in __post_init__
    M_inv: tuple = field(init=False, repr=False, compare=False)
    base_linear: tuple = field(init=False, repr=False, compare=False)  #: (Y_v, Y_r, N_v, N_r)
    rho_D4: float = field(init=False, repr=False, compare=False)  #: ρD⁴ [kg/m], the thrust's scale
    #: ½ρL² [kg/m] of q = ½ρL²U², ρg∇ [N] of the restoring, √(gL) [m/s] of the Froude number
    half_rho_L2: float = field(init=False, repr=False, compare=False)
    rho_g_nabla: float = field(init=False, repr=False, compare=False)
    sqrt_gL: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.roll_model not in ROLL_MODELS:
            raise ValueError(f"roll_model must be one of {sorted(ROLL_MODELS)}, got {self.roll_model!r}")
        if self.restoring not in RESTORING:
            raise ValueError(f"restoring must be one of {sorted(RESTORING)}, got {self.restoring!r}")
        object.__setattr__(self, "M_inv", _mass_matrix_inverse(self.c, self.roll_model == FROZEN_ROLL))
        object.__setattr__(self, "base_linear", (self.c.Y_v, self.c.Y_r, self.c.N_v, self.c.N_r))
        # the first product of ρ * D ** 4 * KTnn, once: the same double (dynamics.c: m->rho_D4)
        object.__setattr__(self, "rho_D4", self.P.rho * self.P.D ** 4)
        # the right-hand side's other constants, as the first operations of the same expressions: the same doubles
        object.__setattr__(self, "half_rho_L2", 0.5 * self.P.rho * self.P.L * self.P.L)
        object.__setattr__(self, "rho_g_nabla", self.P.rho * self.P.g * self.P.nabla)
        object.__setattr__(self, "sqrt_gL", math.sqrt(self.P.g * self.P.L))

    def linear(self, Fn: float) -> tuple:
        """(Y_v, Y_r, N_v, N_r) at Froude number Fn: scaled by the free-surface factors when on."""
        if self.scale_linear is None:
            return self.base_linear
        kYv, kYr, kNv, kNr = self.scale_linear(Fn)
        Y_v, Y_r, N_v, N_r = self.base_linear
        return Y_v * kYv, Y_r * kYr, N_v * kNv, N_r * kNr


def _mass_matrix_inverse(c: Coefficients, frozen: bool) -> tuple:
    """Inverse of the (v', p', r') mass matrix of docs/MODEL.md §3; (v', r') only when roll is frozen."""
    m22 = c.m + c.m_y
    m32 = -c.m_y * c.l_y
    m42 = c.m_y * c.alpha_y
    m33 = c.I_x + c.J_x
    m44 = c.I_z + c.J_z
    if frozen:
        det = m22 * m44 - m42 * m42
        return ((m44 / det, -m42 / det), (-m42 / det, m22 / det))
    det = m22 * m33 * m44 - m32 * m32 * m44 - m42 * m42 * m33
    return ((m33 * m44 / det, -m32 * m44 / det, -m42 * m33 / det),
            (-m32 * m44 / det, (m22 * m44 - m42 * m42) / det, m32 * m42 / det),
            (-m42 * m33 / det, m32 * m42 / det, (m22 * m33 - m32 * m32) / det))


def froude(model: ShipModel, x: Sequence[float]) -> float:
    """Froude number U/√(gL) of state x, with U floored at U_min as in the right-hand side."""
    return speed(x[0], x[1], model.lim.U_min) / model.sqrt_gL


def speed(u: float, v: float, U_min: float) -> float:
    """U = √(u² + v²), floored at U_min [m/s] so the non-dimensionalisation never divides by 0."""
    return max(math.sqrt(u * u + v * v), U_min)


def derivatives(model: ShipModel, x: Sequence[float], delta_c: float, n_c_rpm: float, GM: float,
                loads: Sequence[float] = NO_LOADS, delta_max: Optional[float] = None,
                delta_rate_max: Optional[float] = None, lin: Optional[Sequence[float]] = None,
                env: Sequence[float] = NO_ENV) -> list[float]:
    """ẋ for state x (see module docstring), the right-hand side of docs/MODEL.md §3 and §13.

    delta_max, delta_rate_max [rad, rad/s] default to model.lim. `lin` = (Y_v, Y_r, N_v, N_r)
    when the caller has them already (model.linear(Fn)); otherwise they are model.linear at
    this state's Froude number.
    """
    P, c, lim = model.P, model.c, model.lim
    L = P.L
    u_d, v_d, r_d, _, _, psi, p_d, phi, delta, n_rpm = x
    frozen = model.roll_model == FROZEN_ROLL
    if frozen:
        p_d = phi = 0.0
    U = speed(u_d, v_d, lim.U_min)
    u, v, r, p = u_d / U, v_d / U, r_d * L / U, p_d * L / U
    n = n_rpm / 60.0  # rev/s

    Y_v, Y_r, N_v, N_r = lin if lin is not None else model.linear(U / model.sqrt_gL)
    XH, YH, KH, NH = hull_forces(c, u, v, r, p, phi, model.roll_model, Y_v, Y_r, N_v, N_r)

    # propeller and rudder (dimensional inflow, then back to primes)
    uP = u_P(c, u, v, r) * U
    KTnn = KT_n_abs_n(c, n, uP, P.D)  # K_T n|n|, all four quadrants (the fit's K_T n² ahead)
    q = model.half_rho_L2 * U * U  # force scale ½ρL²U²
    XP = X_P(c, model.rho_D4 * KTnn, u_d, n, P.D) / q  # ρD⁴ K_T n|n| = propeller.thrust
    XR, YR, KR, NR = rudder_forces(c, P, delta, u_R(c, uP, KTnn, P.D) / U, v_R(c, v, r))

    X_e, Y_e, K_e, N_e = loads
    if env[2] != 0.0 or env[3] != 0.0:  # wind on (a current alone adds to the track only)
        Xw, Yw, Kw, Nw = wind_loads(u_d, v_d, psi, phi, heeling_arm(P, GM, frozen), env, model.W)
        X_e, Y_e, K_e, N_e = X_e + Xw, Y_e + Yw, K_e + Kw, N_e + Nw
    X = XH + XP + XR + (c.m + c.m_y) * v * r + X_e / q
    Y = YH + YR - (c.m + c.m_x) * u * r + Y_e / q
    N = NH + NR + N_e / (q * L)

    Ms = U * U / L  # v̇ = (U²/L) v̇', ṙ = (U²/L²) ṙ'
    du = X / (c.m + c.m_x) * Ms
    Mi = model.M_inv
    if frozen:
        dv = (Mi[0][0] * Y + Mi[0][1] * N) * Ms
        dr = (Mi[1][0] * Y + Mi[1][1] * N) * Ms / L
        dp = dphi = 0.0
    else:
        W = model.rho_g_nabla / q
        if model.restoring == RESTORING_LINEAR:
            K_GZ = W * (GM / L) * phi  # the papers' linear restoring, the same expression as ever
        else:  # GZ beyond small heel (docs/MODEL.md §3a); BM = KM - KB of the particulars
            K_GZ = W * (GZ(model.restoring, phi, GM, P.KM - P.KB) / L)
        K = KH + KR + c.m_x * c.l_x * u * r - K_GZ + K_e / (q * L)
        dv = (Mi[0][0] * Y + Mi[0][1] * K + Mi[0][2] * N) * Ms
        dp = (Mi[1][0] * Y + Mi[1][1] * K + Mi[1][2] * N) * Ms / L
        dr = (Mi[2][0] * Y + Mi[2][1] * K + Mi[2][2] * N) * Ms / L
        dphi = p_d

    cpsi, spsi, cphi = math.cos(psi), math.sin(psi), math.cos(phi)
    return [du, dv, dr,
            u_d * cpsi - v_d * cphi * spsi + env[0],
            u_d * spsi + v_d * cphi * cpsi + env[1],
            r_d * cphi,
            dp, dphi,
            delta_dot(delta, delta_c,
                      lim.rudder_max if delta_max is None else delta_max,
                      lim.rudder_rate_max if delta_rate_max is None else delta_rate_max),
            60.0 * n_dot(n, n_c_rpm / 60.0, lim)]


def steady_straight_speed(model: ShipModel, n_rpm: float) -> float:
    """Steady straight-running speed u [m/s] at shaft speed n [rpm] with zero rudder: X(u) = 0.

    Found by bisection on u ∈ [0, 40] m/s (the surge force falls monotonically with u there);
    0 when there is no forward thrust (n ≤ 0).
    """
    def f(u: float) -> float:
        return derivatives(model, (u, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, n_rpm), 0.0, n_rpm, 0.3)[0]

    lo, hi = 0.0, 40.0
    if f(lo + 1e-9) <= 0.0:
        return 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if f(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def steady_state(model: ShipModel, delta: float, n_rpm: float, GM: float, loads: Sequence[float] = NO_LOADS,
                 guess: Optional[Sequence[float]] = None, tol: float = 1e-13, max_iter: int = 60,
                 env: Sequence[float] = NO_ENV, psi: float = 0.0) -> list[float]:
    """Steady motion (u, v, r, phi) with u̇ = v̇ = ṙ = ṗ = 0 and p = 0, for a held rudder angle
    δ [rad] (already reached by the steering gear), shaft speed [rpm], GM [m] and external loads.
    With wind (env) the loads depend on the heading psi [rad]: a steady state with wind is a straight
    run (r = 0) at that heading, or a turn in which the heading is frozen at psi (for the balance).

    Newton's method with a finite-difference Jacobian on the same right-hand side the simulator
    integrates; phi is 0 for frozen_roll. Raises RuntimeError if it does not converge.
    """
    frozen = model.roll_model == FROZEN_ROLL
    z = list(guess) if guess is not None else [steady_straight_speed(model, n_rpm) or 1.0, 0.0, 0.0, 0.0]
    idx = (0, 1, 2) if frozen else (0, 1, 2, 7)  # unknowns: u, v, r[, phi]
    eqs = (0, 1, 2) if frozen else (0, 1, 2, 6)  # u̇, v̇, ṙ[, ṗ]

    def F(zz):
        x = [zz[0], zz[1], zz[2], 0.0, 0.0, psi, 0.0, 0.0 if frozen else zz[3], delta, n_rpm]
        d = derivatives(model, x, delta, n_rpm, GM, loads, env=env)
        return [d[i] for i in eqs]

    k = len(idx)
    z = z[:k]
    for _ in range(max_iter):
        f = F(z)
        if max(abs(v) for v in f) < tol:
            return z + ([0.0] if frozen else [])
        J = [[0.0] * k for _ in range(k)]
        for j in range(k):
            hj = 1e-7 * max(1.0, abs(z[j]))
            zp = list(z)
            zp[j] += hj
            fp = F(zp)
            for i in range(k):
                J[i][j] = (fp[i] - f[i]) / hj
        step = _solve(J, [-v for v in f])
        z = [a + b for a, b in zip(z, step)]
    raise RuntimeError(f"steady_state did not converge (residual {max(abs(v) for v in F(z)):.3g})")


def _solve(A: list, b: list) -> list:
    """Gaussian elimination with partial pivoting (small dense systems)."""
    n = len(b)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            for cc in range(c, n + 1):
                M[r][cc] -= f * M[c][cc]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (M[r][n] - sum(M[r][cc] * x[cc] for cc in range(r + 1, n))) / M[r][r]
    return x
