"""A stateful, FMI-free simulation core: the state, the held inputs, fixed-step RK4 between
communication points, output quantities and the validity warnings of docs/MODEL.md §9.

The pythonfmu slave is a thin adapter over `Simulator`; so are the tests of the physics.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional, Sequence

from .actuators import sat
from .data import (DEFAULT_GM, DEFAULT_LIMITS, FROZEN_ROLL, RESTORING_CROSS_CURVES, RESTORING_LINEAR,
                   RESTORING_WALL_SIDED, SR108, SR108_COEFFICIENTS, SR108_WINDAGE, Windage)
from .dynamics import NO_LOADS, ShipModel, derivatives, froude, steady_straight_speed
from .integrator import RK4, rk_step, substeps
from .restoring import phi_valid
from .restoring_waves import dKN
from .waves import (SPECTRUM_JONSWAP, Sea, advance_phasors, effective_wave, grim_fit, grim_sums, phasors, quantized,
                    rotations, sea_components, wave_drift, wave_motions, wave_rows, wave_sum)
from .wind import NO_ENV, environment, heeling_arm, wind_loads


FN_DEADBAND = 2e-5  #: Froude-number change that re-evaluates the free-surface factors [-]
#: most internal RK4 steps in one communication step: about 1.5 s of CPU in Python, so that no single
#: call can hang a host (600 s at h_max 0.05 s is 12 000 steps)
MAX_SUBSTEPS = 50_000
#: the RK4 stages' nodes as indices into the wave loads of a substep: at its start, middle (twice), end
STAGE_NODE = (0, 1, 1, 2)
WAVES_CALM = dict.fromkeys(("wave_elevation", "X_wave", "Y_wave", "K_wave", "N_wave", "X_drift", "Y_drift",
                            "N_drift", "heave", "pitch", "GZ_wave"), 0.0)
WAVE_RESTORING_NONE, WAVE_RESTORING_FK = 0, 1  #: parameter wave_restoring (docs/MODEL.md §14.6)


class SimulationError(RuntimeError):
    """The step could not be taken; the state before it is kept."""


@dataclass(frozen=True)
class Setup:
    """Run parameters (the FMU's parameters), SI units."""

    roll_model: int = 1
    rudder_max: float = DEFAULT_LIMITS.rudder_max  #: [rad]
    rudder_rate_max: float = DEFAULT_LIMITS.rudder_rate_max  #: [rad/s]
    h_max: float = 0.05  #: largest internal RK4 step [s]
    U_min: float = DEFAULT_LIMITS.U_min  #: [m/s]
    x0: float = 0.0  #: [m] North
    y0: float = 0.0  #: [m] East
    psi0: float = 0.0  #: [rad]
    start_steady: bool = True
    u0: float = 7.3  #: [m/s], used when start_steady is false
    rudder0: float = 0.0  #: initial actual rudder angle [rad]
    Y_vphi: float = SR108_COEFFICIENTS.Y_vphi
    Y_rphi: float = SR108_COEFFICIENTS.Y_rphi
    N_vphi: float = SR108_COEFFICIENTS.N_vphi
    N_rphi: float = SR108_COEFFICIENTS.N_rphi
    free_surface: bool = False  #: Nonaka's correction of Y_v, N_v, Y_r, N_r (docs/MODEL.md §10)
    Fn_ref: float = 0.177  #: Froude number of the captive tests [-]
    A_F_wind: float = SR108_WINDAGE.A_F  #: [m^2] (docs/MODEL.md §13)
    A_L_wind: float = SR108_WINDAGE.A_L  #: [m^2]
    s_L_wind: float = SR108_WINDAGE.s_L  #: [m]
    s_H_wind: float = SR108_WINDAGE.s_H  #: [m]
    L_oa: float = SR108_WINDAGE.L_oa  #: [m]
    restoring: int = RESTORING_LINEAR  #: the righting arm: 1 linear GM·φ, 2 wall_sided, 3 cross_curves (§3a)
    # the seaway (docs/MODEL.md §14); wave_Hs = 0: calm water, today's runs to the bit
    wave_spectrum: int = SPECTRUM_JONSWAP  #: 0 regular, 1 JONSWAP, 2 Pierson–Moskowitz/ITTC
    wave_Hs: float = 0.0  #: significant wave height (regular: the height) [m]
    wave_Tp: float = 10.0  #: peak period (regular: the period) [s]
    wave_gamma: float = 3.3  #: JONSWAP peak enhancement [-]
    wave_direction: float = 0.0  #: where the waves come from, clockwise from North [rad]
    wave_spreading: float = 0.0  #: s of cos^{2s}(θ/2) spreading; 0 long-crested [-]
    wave_seed: int = 1
    wave_components: int = 200
    wave_restoring: int = WAVE_RESTORING_FK  #: 1: the righting lever in waves (Froude–Krylov, §14.6); 0: the calm one

    def sea(self) -> Optional[Sea]:
        """The components of the seaway, or None in calm water (wave_Hs = 0)."""
        if self.wave_Hs == 0.0:
            return None
        return sea_components(self.wave_spectrum, self.wave_Hs, self.wave_Tp, self.wave_gamma, self.wave_direction,
                              self.wave_spreading, self.wave_seed, self.wave_components, SR108.g)

    def restoring_used(self) -> int:
        """The righting lever the model uses: `restoring`, except in waves with the restoring in waves on, where it
        is the hull's in the wave profile — its cross curves (3) plus ΔKN (docs/MODEL.md §14.6), whatever
        `restoring` says (the linear and wall-sided forms are calm-water simplifications)."""
        if self.wave_Hs != 0.0 and self.wave_restoring == WAVE_RESTORING_FK and self.roll_model != FROZEN_ROLL:
            return RESTORING_CROSS_CURVES
        return self.restoring

    def model(self) -> ShipModel:
        c = replace(SR108_COEFFICIENTS, Y_vphi=self.Y_vphi, Y_rphi=self.Y_rphi,
                    N_vphi=self.N_vphi, N_rphi=self.N_rphi)
        restoring = self.restoring_used()
        lim = replace(DEFAULT_LIMITS, rudder_max=self.rudder_max,
                      rudder_rate_max=self.rudder_rate_max, U_min=self.U_min,
                      phi_valid=phi_valid(restoring, DEFAULT_LIMITS.phi_valid))
        scale = None
        if self.free_surface:
            from .free_surface import free_surface
            scale = free_surface(self.Fn_ref)
        W = Windage(A_F=self.A_F_wind, A_L=self.A_L_wind, s_L=self.s_L_wind, s_H=self.s_H_wind, L_oa=self.L_oa)
        return ShipModel(roll_model=self.roll_model, c=c, lim=lim, scale_linear=scale, W=W, restoring=restoring)


class Simulator:
    """Integrates the model between communication points with RK4 steps ≤ h_max."""

    def __init__(self, setup: Setup = Setup(), rpm: float = 70.0, rudder: float = 0.0,
                 GM: float = DEFAULT_GM, model: Optional[ShipModel] = None,
                 state: Optional[Sequence[float]] = None, t: float = 0.0):
        """Initial state from the setup (steady straight running at `rpm` when start_steady, in calm
        water), or `state` as given; t [s] the time of the state (the waves' clock)."""
        self.setup = setup
        self.model = model if model is not None else setup.model()
        self.t = float(t)
        self.sea = setup.sea()
        self._rots = (None, (), ())  #: (h, the components' rotations over h/2 and h)
        self._stage_loads: list = []
        self._stage = 0
        self._H = (None, None, None)  #: (quantized ψ, the components' table quantities there, the drift): a pure cache
        self._G = (None, None)  #: (quantized ψ, grim_fit there): a pure cache
        self._fk = self.sea is not None and setup.wave_restoring == WAVE_RESTORING_FK and \
            self.model.roll_model != FROZEN_ROLL
        self._stage_gz: list = []  #: (λ/L, H, ξ) of the effective wave at a substep's start, middle, end
        P = self.model.P
        self._W = (P.rho * P.g) * P.nabla  #: ρg∇ [N]: the moment of a righting-lever change of 1 m
        self.wave_factor = 1.0  #: the input wave_height_factor: every amplitude × it
        if state is None:
            n0 = sat(rpm, self.model.lim.n_max_rpm)  # the shaft starts where the governor would hold it
            u0 = steady_straight_speed(self.model, n0) if setup.start_steady else setup.u0
            state = [u0, 0.0, 0.0, setup.x0, setup.y0, setup.psi0, 0.0, 0.0, setup.rudder0, n0]
        self.state = [float(v) for v in state]
        self.rudder, self.rpm, self.GM = rudder, rpm, GM
        self.loads = NO_LOADS
        self.env_inputs = (0.0, 0.0, 0.0, 0.0)  #: current_speed, current_direction, wind_speed, wind_direction
        self.env = NO_ENV  #: the same as velocities (c_N, c_E, w_N, w_E), wind.environment
        self.warned: set[str] = set()
        self._lin = self.model.base_linear  # (Y_v, Y_r, N_v, N_r) of the current internal step
        self._Fn_lin = -1.0  # the Froude number _lin was evaluated at (free surface on)

    def set_environment(self, current_speed: float, current_direction: float, wind_speed: float,
                        wind_direction: float) -> None:
        """Hold current [m/s, rad towards] and wind [m/s, rad from] for the next steps."""
        inputs = (current_speed, current_direction, wind_speed, wind_direction)
        if inputs != self.env_inputs:
            self.env_inputs = inputs
            self.env = environment(*inputs)

    def snapshot(self) -> dict:
        """Everything that evolves during a run, as plain JSON-able data (for FMU states)."""
        return {"state": list(self.state), "rudder": self.rudder, "rpm": self.rpm, "GM": self.GM,
                "loads": list(self.loads), "warned": sorted(self.warned),
                "Fn_lin": self._Fn_lin, "env": list(self.env_inputs), "wave_factor": self.wave_factor}

    def restore(self, snap: dict) -> None:
        """Return to a snapshot() of a simulator with the same setup."""
        self.state = [float(v) for v in snap["state"]]
        self.rudder, self.rpm, self.GM = snap["rudder"], snap["rpm"], snap["GM"]
        self.loads = tuple(snap["loads"])
        self.set_environment(*snap.get("env", (0.0, 0.0, 0.0, 0.0)))
        self.wave_factor = float(snap.get("wave_factor", 1.0))
        self.warned = set(snap["warned"])
        # the factors are a function of the Froude number they were taken at: recompute, bit for bit
        self._Fn_lin = snap["Fn_lin"]
        self._lin = self.model.base_linear if self._Fn_lin == -1.0 else self.model.linear(self._Fn_lin)

    def rhs(self, x: Sequence[float]) -> list[float]:
        loads = self.loads
        if self.sea is not None:  # the loads of this RK stage, waves included (advance)
            node = STAGE_NODE[self._stage]
            loads = self._stage_loads[node]
            self._stage += 1
            if self._fk:  # the righting lever in the effective wave at this stage's heel (§14.6)
                lam, Hw, xi = self._stage_gz[node]
                loads = (loads[0], loads[1], loads[2] - self._W * dKN(x[7], lam, Hw, xi), loads[3])
        return derivatives(self.model, x, self.rudder, self.rpm, self.GM, loads, lin=self._lin, env=self.env)

    def wave_arm(self) -> float:
        """KG − d [m]: the wave roll moment's lever from the waterline to G (KG = KM − GM)."""
        P = self.model.P
        return (P.KM - self.GM) - P.d

    def loads_now(self) -> tuple:
        """The external loads plus the wave loads at the state's time and place (Model Exchange's right-hand
        side: exact, nothing held)."""
        if self.sea is None:
            return tuple(self.loads)
        x = self.state
        f = self.wave_factor
        f2 = f * f
        H = wave_rows(self.sea, x[5], self.wave_arm())
        A = phasors(self.sea, self.t, x[3], x[4])
        F, = wave_sum(self.sea, A, self.wave_arm(), (), H)
        D = wave_drift(self.sea, H)
        Xe, Ye, Ke, Ne = self.loads
        K = Ke + f * F[2]
        if self._fk:
            lam, G, gram = grim_fit(self.sea, x[5], self.model.P.L, self.model.P.B)
            Hw, xi = effective_wave(grim_sums(self.sea, A, (), G)[0], gram, f)
            K = K - self._W * dKN(x[7], lam, Hw, xi)
        return (Xe + (f * F[0] + f2 * D[0]), Ye + (f * F[1] + f2 * D[1]), K, Ne + (f * F[3] + f2 * D[2]))

    def _rows(self, psi: float) -> list:
        """The components' table quantities at ψ rounded to waves.PSI_QUANTUM (Co-Simulation's heading)."""
        q, arm = quantized(psi), self.wave_arm()
        if self._H[0] != (q, arm):
            H = wave_rows(self.sea, q, arm)
            self._H = ((q, arm), H, wave_drift(self.sea, H))
        return self._H[1]

    def _fit(self, psi: float) -> tuple:
        """grim_fit at ψ rounded to waves.PSI_QUANTUM (Co-Simulation's heading)."""
        q = quantized(psi)
        if self._G[0] != q:
            self._G = (q, grim_fit(self.sea, q, self.model.P.L, self.model.P.B))
        return self._G[1]

    def _wave_stages(self, A: Sequence, x: Sequence[float], h: float) -> None:
        """The external loads plus the wave loads at t, t + h/2 and t + h for the RK4 stages of a substep from
        state x, A the phasors at its start: the ship's position and heading held over the substep (it moves
        0.4 m in 0.05 s against waves of 15 m and more), the waves moving on."""
        w = wave_sum(self.sea, A, self.wave_arm(), self._rots[1:], self._rows(x[5]))
        DX, DY, DN = self._H[2]
        Xe, Ye, Ke, Ne = self.loads
        f = self.wave_factor
        f2 = f * f
        self._stage_loads = [(Xe + (f * F[0] + f2 * DX), Ye + (f * F[1] + f2 * DY), Ke + f * F[2],
                              Ne + (f * F[3] + f2 * DN)) for F in w]
        if self._fk:
            lam, G, gram = self._fit(x[5])
            self._stage_gz = [(lam, *effective_wave(S, gram, f)) for S in grim_sums(self.sea, A, self._rots[1:], G)]
        self._stage = 0

    def advance(self, H: float) -> list[str]:
        """Integrate over a communication step H [s] with the inputs held.

        Returns the validity warnings newly raised (each is issued once per run).
        Raises SimulationError, keeping the old state, if H needs more than MAX_SUBSTEPS internal
        steps, if an internal step ends where the model has no meaning (capsized, |phi| >
        phi_capsize; or U beyond Fn_max) or if the new state is not finite.

        The states u, v are the velocity through the water, continuous whatever the current does:
        a uniform current carries the ship (docs/MODEL.md §13), it enters only the kinematics.
        """
        h_max = self.setup.h_max
        if not H / h_max <= MAX_SUBSTEPS:
            raise SimulationError(f"communicationStepSize = {H!r} s needs {H / h_max:.3g} internal steps of "
                                  f"h_max = {h_max!r} s, more than the {MAX_SUBSTEPS} allowed per doStep; "
                                  "use shorter communication steps")
        n, h = substeps(H, h_max)
        x = self.state
        fs = self.model.scale_linear
        f = self.rhs
        cap = self.model.lim.phi_capsize
        U2_max = (self.model.lim.Fn_max * self.model.P.g) * self.model.P.L * self.model.lim.Fn_max
        sea, t0 = self.sea, self.t
        if sea is not None:
            if self._rots[0] != h:
                self._rots = (h, rotations(sea, 0.5 * h), rotations(sea, h))
            A = phasors(sea, t0, x[3], x[4])
            for i in range(n):
                if fs is not None:
                    Fn = froude(self.model, x)
                    if abs(Fn - self._Fn_lin) > FN_DEADBAND:
                        self._lin, self._Fn_lin = self.model.linear(Fn), Fn
                if i:  # the phasors a substep on, at the new place
                    A = advance_phasors(sea, A, self._rots[2], x[3] - xy[0], x[4] - xy[1], t0 + i * h, x[3], x[4])
                xy = (x[3], x[4])
                self._wave_stages(A, x, h)
                x = rk_step(f, x, h, RK4)
                if not (abs(x[7]) <= cap and x[0] * x[0] + x[1] * x[1] <= U2_max):
                    self._refuse_invalid(x)
        elif fs is None:
            for _ in range(n):
                x = rk_step(f, x, h, RK4)
                if not (abs(x[7]) <= cap and x[0] * x[0] + x[1] * x[1] <= U2_max):
                    self._refuse_invalid(x)
        else:
            # Free-surface factors at the start of an internal step (not in the four RK stages),
            # and only when Fn has moved by more than FN_DEADBAND since they were evaluated: the
            # factors then err by < 3e-4, below the table's own 4e-4, and a steady turn costs nothing.
            model = self.model
            for _ in range(n):
                Fn = froude(model, x)
                if abs(Fn - self._Fn_lin) > FN_DEADBAND:
                    self._lin, self._Fn_lin = model.linear(Fn), Fn
                x = rk_step(f, x, h, RK4)
                if not (abs(x[7]) <= cap and x[0] * x[0] + x[1] * x[1] <= U2_max):
                    self._refuse_invalid(x)
        if not all(math.isfinite(xi) for xi in x):
            raise SimulationError(f"the state became non-finite within the step of {H} s; state kept")
        self.state = x
        self.t = t0 + H
        return self._check_validity()

    def state_error(self, x: Sequence[float]) -> Optional[str]:
        """Why no step can start from state x (not finite, capsized or U beyond Fn_max), or None: a
        restored or host-set state is held to what advance() refuses to end in."""
        lim, P = self.model.lim, self.model.P
        if not all(math.isfinite(xi) for xi in x):
            return "the state is not finite"
        if abs(x[7]) <= lim.phi_capsize and x[0] * x[0] + x[1] * x[1] <= (lim.Fn_max * P.g) * P.L * lim.Fn_max:
            return None
        return self._invalid_reason(x)

    def _invalid_reason(self, x: Sequence[float]) -> str:
        if not (math.isfinite(x[7]) and math.isfinite(x[0]) and math.isfinite(x[1])):
            return "the state became non-finite; state kept"
        lim = self.model.lim
        U = math.hypot(x[0], x[1])
        if U > lim.Fn_max * self.model.sqrt_gL:
            return (f"speed U = {U:.3g} m/s (Fn {U / self.model.sqrt_gL:.3g}) beyond Fn "
                    f"{lim.Fn_max:g}, far outside the model's data; state kept")
        return (f"roll |phi| = {math.degrees(abs(x[7])):.1f} deg: the ship capsizes (beyond "
                f"{math.degrees(self.model.lim.phi_capsize):.0f} deg the model has no meaning); state kept")

    def _refuse_invalid(self, x: Sequence[float]) -> None:
        raise SimulationError(self._invalid_reason(x))

    def _check_validity(self) -> list[str]:
        u, v, _, _, _, _, _, phi, _, _ = self.state
        lim = self.model.lim
        new = []
        checks = (
            ("U_min", math.hypot(u, v) < lim.U_min,
             f"speed U = {math.hypot(u, v):.4f} m/s fell below U_min = {lim.U_min} m/s: "  # 4 decimals: not "0.5 below 0.5"
             "outside the manoeuvring model's data (U floored in the non-dimensionalisation)"),
            ("phi", abs(phi) > lim.phi_valid, self._phi_warning(phi)),
            # the key is the FMU state's "reverse" flag; astern thrust is inside the model (four-quadrant
            # data), sternway's hull lateral forces are not (docs/MODEL.md §9)
            ("reverse", u < 0.0,
             f"sternway (u = {u:.2f} m/s): the hull's sway and yaw data (Son & Nomoto) are for headway; "
             "astern the model has the four-quadrant propeller, the rudder and the resistance only"),
            ("rpm_max", abs(self.rpm) > lim.n_max_rpm,
             f"commanded rpm = {self.rpm:g} saturated at {lim.n_max_rpm:g} rpm"),
        )
        for key, bad, msg in checks:
            if bad and key not in self.warned:
                self.warned.add(key)
                new.append(msg)
        return new

    def _phi_warning(self, phi: float) -> str:
        """What limits validity in heel under the restoring chosen (docs/MODEL.md §9)."""
        lim, restoring = self.model.lim, self.model.restoring
        head = f"roll |phi| = {math.degrees(abs(phi)):.1f} deg beyond "
        if restoring == RESTORING_WALL_SIDED:
            return head + (f"{math.degrees(lim.phi_valid):.1f} deg: the deck edge immerses (the wall-sided GZ of "
                           "restoring 2 is above the hull's from about 20 deg, where the bilge emerges); outside the "
                           "model's validity")
        if restoring == RESTORING_CROSS_CURVES:
            return head + (f"{math.degrees(lim.phi_valid):.0f} deg: outside the manoeuvring coefficients' "
                           "validity (the GZ curve of restoring 3 goes on, on the hull's topsides extrapolated above "
                           "11 m)")
        return head + f"{math.degrees(lim.phi_valid):.0f} deg: outside the model's validity"

    def outputs(self) -> dict[str, float]:
        """Output quantities of the current state (SI units, rpm for shaft speed)."""
        u, v, r, x, y, psi, p, phi, delta, n = self.state
        U = math.hypot(u, v)
        c_N, c_E, w_N, w_E = self.env
        cpsi, spsi, cphi = math.cos(psi), math.sin(psi), math.cos(phi)
        # over the ground: the kinematics of dynamics.derivatives
        dx_N = u * cpsi - v * cphi * spsi + c_N
        dy_E = u * spsi + v * cphi * cpsi + c_E
        cog = math.atan2(dy_E, dx_N) if (dx_N or dy_E) else psi
        cog = cog % (2.0 * math.pi)
        # wind.ground_velocity and wind.relative_wind written out with the trigonometry above (the same
        # expressions, so the same bits; this runs after every doStep)
        u_g, v_g = u + (c_N * cpsi + c_E * spsi), v * cphi + (c_E * cpsi - c_N * spsi)
        u_rw, v_rw = u_g - (w_N * cpsi + w_E * spsi), v_g - (w_E * cpsi - w_N * spsi)
        X_w = Y_w = K_w = N_w = 0.0
        if w_N != 0.0 or w_E != 0.0:
            arm = heeling_arm(self.model.P, self.GM, self.model.roll_model == FROZEN_ROLL)
            X_w, Y_w, K_w, N_w = wind_loads(u, v, psi, phi, arm, self.env, self.model.W)
        wave = WAVES_CALM
        if self.sea is not None:  # at the state's time and place (heave, pitch: the RAOs over the calm 0)
            A = phasors(self.sea, self.t, x, y)
            F, = wave_sum(self.sea, A, self.wave_arm(), (), self._rows(psi))
            f = self.wave_factor
            f2 = f * f
            D = (f2 * self._H[2][0], f2 * self._H[2][1], f2 * self._H[2][2])
            M = wave_motions(self.sea, self.t, x, y, psi)
            gz = 0.0
            if self._fk:
                lam, G, gram = self._fit(psi)
                gz = dKN(phi, lam, *effective_wave(grim_sums(self.sea, A, (), G)[0], gram, f))
            wave = {"wave_elevation": f * M[0], "X_wave": f * F[0] + D[0], "Y_wave": f * F[1] + D[1], "K_wave": f * F[2],
                    "N_wave": f * F[3] + D[2], "X_drift": D[0], "Y_drift": D[1], "N_drift": D[2],
                    "heave": f * M[1], "pitch": f * M[2], "GZ_wave": gz}
        return {"x": x, "y": y, "psi": psi, "phi": phi, "u": u, "v": v, "r": r, "p": p,
                "rudder_angle": delta, "shaft_rpm": n, "U": U,
                "beta": math.atan2(-v, u) if (u or v) else 0.0,
                "Fn": U / self.model.sqrt_gL,
                "sog": math.hypot(dx_N, dy_E), "cog": cog if cog < 2.0 * math.pi else 0.0,
                "X_wind": X_w, "Y_wind": Y_w, "K_wind": K_w, "N_wind": N_w,
                "wind_speed_rel": math.hypot(u_rw, v_rw),
                "wind_angle_rel": math.atan2(v_rw, u_rw) if (u_rw or v_rw) else 0.0, **wave}
