"""Linear model ẋ = A x + B u, y = C x + D u of the 4-DOF ship about a steady motion (docs/LINEARIZE.md).

The operating point is a steady state of the model (dynamics.steady_state): a straight run (rudder 0) or a
steady turn at a held rudder angle, at a shaft speed, GM, roll model, restoring, free-surface correction and
external loads. States are the model's ten, in its order (u, v, r, x, y, psi, p, phi, rudder_angle,
shaft_rpm); frozen_roll drops p and phi. Inputs and outputs are variables of the table (variables.py).

Derivative sources: `exact`, the FMU's fmi2GetDirectionalDerivative (Model Exchange), used when its
modelDescription says providesDirectionalDerivative="true"; `central`, central differences on the FMU in
Model Exchange (fmi2SetContinuousStates / fmi2SetReal, then fmi2GetDerivatives and the outputs), Richardson
extrapolated on request; `python`, central differences on the Python core (dynamics.derivatives) for A and B
only, the cross-check of the tests.

Eigen-analysis: x, y are integrators of the velocities and psi of r (in calm water nothing depends on where
the ship is or which way it heads), so each adds an eigenvalue 0 that says nothing of stability; they are
removed, and the modes are those of the rest (u, v, r, p, phi, rudder_angle, shaft_rpm). In a steady turn
x, y, psi keep moving: the linear model is the one of the velocity/roll/actuator subsystem, whose operating
point is constant; the kinematic rows of A are those at the operating point's heading psi (default 0).
"""
from __future__ import annotations

import ctypes
import math
import shutil
from dataclasses import dataclass, field, replace
from typing import Optional, Sequence

import numpy as np

from ..fmu.variables import BY_NAME, GM_MAX, range_error, value_reference
from ..model.data import FROZEN_ROLL, RESTORING, ROLL_MODELS
from ..model.dynamics import NO_LOADS, derivatives, steady_state, steady_straight_speed
from ..model.simulator import Setup
from ..model.wind import NO_ENV, environment

#: the model's states (dynamics.STATE_NAMES) by the names of their outputs
STATES = ("u", "v", "r", "x", "y", "psi", "p", "phi", "rudder_angle", "shaft_rpm")
DER = tuple(f"der({s})" for s in STATES)  #: the rows of A and B by name (the modelDescription's der(...))
KINEMATIC = ("x", "y", "psi")  #: neutral integrators, removed before the eigen-analysis
LATERAL = ("v", "r", "p", "phi")  #: the sway-yaw-roll subsystem (decoupled from u, n in a straight run)
DEFAULT_INPUTS = ("rudder", "rpm", "GM", "X_ext", "Y_ext", "K_ext", "N_ext")
ENV_INPUTS = ("current_speed", "current_direction", "wind_speed", "wind_direction")
DEFAULT_OUTPUTS = STATES + ("U", "beta", "sog", "cog")
#: outputs that wrap (cog in [0, 2 pi), the relative wind angle in (-pi, pi]): differences are taken modulo 2 pi
WRAPPED = ("cog", "wind_angle_rel")
#: the size of a typical change of each state and input: the finite-difference steps are 1e-5 of
#: max(|value|, scale), near eps^(1/3) for a central difference (docs/LINEARIZE.md)
SCALE = {"u": 1.0, "v": 1.0, "r": 0.01, "x": 100.0, "y": 100.0, "psi": 0.1, "p": 0.01, "phi": 0.1,
         "rudder_angle": 0.1, "shaft_rpm": 10.0, "rudder": 0.1, "rpm": 10.0, "GM": 0.1,
         "X_ext": 1e5, "Y_ext": 1e5, "K_ext": 1e7, "N_ext": 1e7, "current_speed": 0.1, "current_direction": 0.1,
         "wind_speed": 1.0, "wind_direction": 0.1}
REL_STEP = 1e-5
#: parameters of the FMU the operating point depends on (ME instance), with the Setup field of each
PARAMS = ("roll_model", "restoring", "free_surface", "Fn_ref", "rudder_max", "rudder_rate_max", "U_min")


class LinearizeError(ValueError):
    """The operating point or the request cannot be linearised (a one-line reason)."""


@dataclass(frozen=True)
class OperatingPoint:
    """The steady motion linearised about, SI units (angles in rad)."""

    rudder: float = 0.0  #: held rudder angle δ [rad] (0: a straight run); in a wind the first guess of the one found
    rpm: float = 70.0  #: shaft speed ordered and reached [rpm]
    GM: float = 0.3  #: [m]
    roll_model: int = 1
    restoring: int = 1
    free_surface: bool = False
    Fn_ref: float = 0.177
    loads: tuple = NO_LOADS  #: X_ext, Y_ext [N], K_ext, N_ext [N·m]
    psi: float = 0.0  #: heading [rad]: of the kinematic rows; with wind, of the steady run (the loads depend on it)
    current_speed: float = 0.0  #: [m/s], towards current_direction [rad] (adds to the track only)
    current_direction: float = 0.0
    wind_speed: float = 0.0  #: true wind [m/s], from wind_direction [rad]
    wind_direction: float = 0.0
    rudder_max: float = math.radians(35.0)
    rudder_rate_max: float = math.radians(5.0)

    def setup(self) -> Setup:
        return Setup(roll_model=self.roll_model, restoring=self.restoring, free_surface=self.free_surface,
                     Fn_ref=self.Fn_ref, rudder_max=self.rudder_max, rudder_rate_max=self.rudder_rate_max)

    def check(self) -> None:
        if self.roll_model not in ROLL_MODELS:
            raise LinearizeError(f"roll_model = {self.roll_model!r} must be one of {sorted(ROLL_MODELS)}")
        if self.restoring not in RESTORING:
            raise LinearizeError(f"restoring = {self.restoring!r} must be one of {sorted(RESTORING)}")
        for name in ("rudder", "rpm", "GM", "psi", "Fn_ref"):
            if not math.isfinite(getattr(self, name)):
                raise LinearizeError(f"{name} = {getattr(self, name)!r} is not finite")
        # at 160 rpm the shaft order saturates (n_max): no derivative there, a difference would halve it
        if not 0.0 < self.rpm < 160.0:
            raise LinearizeError(f"rpm = {self.rpm!r} must be in (0, 160) rpm: the steady states are runs ahead, "
                                 "and at 160 rpm (the shaft limit) the order saturates: no derivative")
        # the FMU's parameters rudder_max in (0, 90] deg and psi0 in [-360, 360] deg, said in degrees
        if not 0.0 < self.rudder_max <= math.pi / 2:
            raise LinearizeError(f"rudder_max = {math.degrees(self.rudder_max):g} deg must be in (0, 90] deg")
        if not abs(self.psi) <= 2.0 * math.pi:
            raise LinearizeError(f"psi = {math.degrees(self.psi):g} deg must be in [-360, 360] deg")
        # at the limit the steering gear's saturation has no derivative: a one-sided difference would halve it
        if abs(self.rudder) >= self.rudder_max - 1e-4:
            raise LinearizeError(f"rudder = {math.degrees(self.rudder):g} deg must be inside the rudder limit "
                                 f"+-{math.degrees(self.rudder_max):g} deg (at the limit the steering gear saturates: "
                                 "no derivative)")
        # the inputs' ranges as the FMU checks them (the variable table's)
        vals = dict(zip(("X_ext", "Y_ext", "K_ext", "N_ext"), self.loads), current_speed=self.current_speed,
                    current_direction=self.current_direction, wind_speed=self.wind_speed,
                    wind_direction=self.wind_direction)
        errs = [e for e in (range_error(BY_NAME[k], float(v)) for k, v in vals.items()) if e]
        if errs:
            raise LinearizeError("; ".join(errs))
        # (0, GM_MAX] for every roll model: frozen_roll ignores GM, but a value the FMU would refuse with roll is
        # no operating point to report
        if not 0.0 < self.GM <= GM_MAX:
            raise LinearizeError(f"GM = {self.GM!r} m must be in (0, {GM_MAX:g}] m")


    def state(self) -> list:
        """The steady state [u, v, r, x, y, psi, p, phi, δ, n] (x = y = 0), found by continuation (_continuation)
        and refused outside the model's validity (_check_valid)."""
        self.check()
        model = self.setup().model()
        x = self._continuation(model)
        self._check_valid(model, x)
        return x

    def _solve(self, model, s: float, guess):
        """The steady state with the rudder, the loads, the current and the wind scaled by s (s = 1: this point),
        Newton from `guess` ([u, v, r[, phi]] or, with wind, [u, v, δ[, phi]]); None where it does not converge."""
        loads = tuple(s * v for v in self.loads)
        env = self.env(s)
        if self.wind_speed > 0.0:
            return self._straight_in_wind(model, loads, env, guess)
        try:
            return steady_state(model, s * self.rudder, self.rpm, self.GM, loads, guess=guess, psi=self.psi, env=env)
        except (RuntimeError, ZeroDivisionError, OverflowError, ValueError):
            return None

    def _continuation(self, model) -> list:
        """Newton from the straight run in calm water with the rudder, the loads, the current and the wind scaled up
        in steps s = 0 … 1, each solution the next guess, a step halved where Newton fails or the solution jumps
        (more than 0.05 rad of heel or 0.5 m/s: a jump to another branch, e.g. a capsized one). Newton alone from
        the straight run found such branches (25° rudder, son_nomoto: phi -92°). Where the steps shrink below
        1/1024, a settled simulation of the Python core from the last solution gives the guess (_settle)."""
        frozen = self.roll_model == FROZEN_ROLL
        u0 = steady_straight_speed(model, self.rpm) or 1.0
        z = [u0, 0.0, 0.0 if self.wind_speed == 0.0 else self.rudder] + ([] if frozen else [0.0])
        s, ds = 0.0, 0.25
        while s < 1.0:
            s1 = min(1.0, s + ds)
            z1 = self._solve(model, s1, z)
            jump = z1 is None or not all(map(math.isfinite, z1)) or abs(z1[0] - z[0]) > 0.5 or \
                (not frozen and abs(z1[3] - z[3]) > 0.05)
            if not jump:
                s, z, ds = s1, list(z1), min(2.0 * ds, 0.25)
                continue
            ds /= 2.0
            if ds < 1.0 / 1024:
                z1 = self._settle(model, z, s)
                if z1 is None:
                    raise LinearizeError(f"no steady state at rudder {math.degrees(self.rudder):g} deg, "
                                         f"{self.rpm:g} rpm, GM {self.GM:g} m: Newton's continuation stops at "
                                         f"{100 * s:.4g} % of the rudder and loads, and a simulation from there "
                                         "does not settle")
                return z1
        return self._state_of(z)

    def _state_of(self, z) -> list:
        frozen = self.roll_model == FROZEN_ROLL
        phi = 0.0 if frozen else z[3]
        if self.wind_speed > 0.0:
            return [float(z[0]), float(z[1]), 0.0, 0.0, 0.0, self.psi, 0.0, float(phi), float(z[2]), self.rpm]
        return [float(z[0]), float(z[1]), float(z[2]), 0.0, 0.0, self.psi, 0.0, float(phi), self.rudder, self.rpm]

    def _settle(self, model, z, s: float, t_max: float = 3000.0):
        """A simulation of the Python core (simulator.Simulator, in calm water or the current) from the steady state
        z at s, the rudder, loads, current held at this point's (s = 1); Newton from where it has settled (max |ẋ|
        of u, v, r, p below 1e-6), the steady state or None. In a wind (its heading held by the rudder) None."""
        if self.wind_speed > 0.0:
            return None
        from ..model.simulator import SimulationError, Simulator
        sim = Simulator(self.setup(), rpm=self.rpm, rudder=self.rudder, GM=self.GM, model=model,
                        state=self._state_of(z)[:8] + [s * self.rudder, self.rpm])
        sim.loads = tuple(self.loads)
        if self.current_speed:
            sim.set_environment(self.current_speed, self.current_direction, 0.0, 0.0)
        t = 0.0
        try:
            while t < t_max:
                sim.advance(10.0)
                t += 10.0
                d = sim.rhs(sim.state)
                if max(abs(d[i]) for i in (0, 1, 2, 6)) < 1e-6 and abs(sim.state[8] - self.rudder) < 1e-9:
                    break
        except SimulationError:
            return None
        x = sim.state
        frozen = self.roll_model == FROZEN_ROLL
        z1 = self._solve(model, 1.0, [x[0], x[1], x[2]] + ([] if frozen else [x[7]]))
        return None if z1 is None else self._state_of(z1)

    def _check_valid(self, model, x) -> None:
        """Refuse a steady state outside the model's validity (docs/MODEL.md §9): |phi| beyond phi_valid (30°, the
        deck edge's 29.6° with restoring wall_sided), a speed not ahead (u <= U_min) or beyond Fn_max."""
        where = f"at rudder {math.degrees(x[8]):g} deg, {self.rpm:g} rpm, GM {self.GM:g} m"
        lim = model.lim
        if abs(x[7]) > lim.phi_valid:
            raise LinearizeError(f"the steady state {where} heels phi = {math.degrees(x[7]):.4g} deg, beyond the "
                                 f"model's validity |phi| <= {math.degrees(lim.phi_valid):.4g} deg "
                                 "(docs/MODEL.md §9): no linear model about it")
        U = math.hypot(x[0], x[1])
        if not x[0] > lim.U_min or U > lim.Fn_max * math.sqrt(model.P.g * model.P.L):
            raise LinearizeError(f"the steady state {where} has u = {x[0]:.4g} m/s, U = {U:.4g} m/s, outside the "
                                 f"model's validity (u > U_min = {lim.U_min:g} m/s, Fn <= {lim.Fn_max:g}; "
                                 "docs/MODEL.md §9): no linear model about it")

    def _straight_in_wind(self, model, loads, env, guess):
        """In a wind the loads turn with the heading, so the steady motion is a straight run (r = 0) at heading psi,
        held by the rudder angle that balances the wind's yaw moment: Newton on z = (u, v, δ[, phi]) for u̇ = v̇ =
        ṙ [= ṗ] = 0 from `guess`; None where it does not converge."""
        frozen = self.roll_model == FROZEN_ROLL

        def state(z):
            return [z[0], z[1], 0.0, 0.0, 0.0, self.psi, 0.0, 0.0 if frozen else z[3], z[2], self.rpm]

        def F(z):
            d = derivatives(model, state(z), z[2], self.rpm, self.GM, loads, env=env)
            return np.array([d[0], d[1], d[2]] + ([] if frozen else [d[6]]))
        z = np.array(guess, float)
        try:
            for _ in range(60):
                f = F(z)
                if not np.all(np.isfinite(f)):
                    return None
                if np.max(np.abs(f)) < 1e-13:
                    break
                J = np.column_stack([(F(z + h * e) - f) / h for h, e in
                                     ((1e-7 * max(1.0, abs(zj)), np.eye(len(z))[j]) for j, zj in enumerate(z))])
                z = z - np.linalg.solve(J, f)
            else:
                return None
        except (np.linalg.LinAlgError, ZeroDivisionError, OverflowError, ValueError):
            return None
        if abs(z[2]) >= self.rudder_max - 1e-4:
            raise LinearizeError(f"the rudder that holds heading {math.degrees(self.psi):g} deg in this wind, "
                                 f"{math.degrees(z[2]):.3g} deg, is at its limit: no derivative")
        return [float(a) for a in z]

    def env(self, s: float = 1.0) -> tuple:
        """The environment tuple of dynamics.derivatives (NO_ENV in calm water, as the FMU passes it); current and
        wind speed scaled by s (the continuation's)."""
        e = environment(s * self.current_speed, self.current_direction, s * self.wind_speed, self.wind_direction)
        return NO_ENV if e == (0.0, 0.0, 0.0, 0.0) else e

    def as_dict(self) -> dict:
        return {"rudder_deg": math.degrees(self.rudder), "rpm": self.rpm, "GM_m": self.GM,
                "roll_model": ROLL_MODELS[self.roll_model], "restoring": RESTORING[self.restoring],
                "free_surface": self.free_surface, "Fn_ref": self.Fn_ref,
                "loads": dict(zip(("X_ext_N", "Y_ext_N", "K_ext_Nm", "N_ext_Nm"), self.loads)),
                "psi_deg": math.degrees(self.psi), "current_speed_m_s": self.current_speed,
                "current_direction_deg": math.degrees(self.current_direction), "wind_speed_m_s": self.wind_speed,
                "wind_direction_deg": math.degrees(self.wind_direction),
                "rudder_max_deg": math.degrees(self.rudder_max),
                "rudder_rate_max_deg_s": math.degrees(self.rudder_rate_max)}


@dataclass
class Linearization:
    """A, B, C, D about `point` (rows/columns named by states, inputs, outputs), x0, u0, y0 there."""

    point: OperatingPoint
    states: tuple
    inputs: tuple
    outputs: tuple
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    method: str
    residual: float = 0.0  #: max |ẋ| of the dynamic states at x0 (0 for a steady state, to rounding)
    notes: list = field(default_factory=list)
    kinks: list = field(default_factory=list)  #: entries where the model has no derivative (_kinks)

    def block(self, rows: Sequence[str], cols: Sequence[str], which: str = "A") -> np.ndarray:
        """Sub-matrix of A (rows, cols states), B (cols inputs), C (rows outputs) or D by names."""
        M = getattr(self, which)
        rn = self.states if which in "AB" else self.outputs
        cn = self.states if which in "AC" else self.inputs
        return M[np.ix_([rn.index(r) for r in rows], [cn.index(c) for c in cols])]

    @property
    def removed(self) -> tuple:
        """The neutral integrators: x, y always (nothing depends on where the ship is), psi unless a dynamic state
        depends on it (with wind: the loads turn with the heading)."""
        rest = [i for i, s in enumerate(self.states) if s not in KINEMATIC]
        psi_feeds = bool(np.any(self.A[rest, self.states.index("psi")] != 0.0))
        return ("x", "y") if psi_feeds else KINEMATIC

    @property
    def dynamic_states(self) -> tuple:
        """The states without the neutral integrators (`removed`)."""
        return tuple(s for s in self.states if s not in self.removed)

    def modes(self) -> list:
        return modes(self.block(self.dynamic_states, self.dynamic_states), self.dynamic_states)

    @property
    def x0_of(self) -> dict:
        return dict(zip(self.states, self.x0))

    def course_stability(self) -> dict:
        return course_stability(self.block(self.dynamic_states, self.dynamic_states), self.dynamic_states)

    def nomoto(self) -> dict:
        return nomoto(self)

    def one_sided(self) -> dict:
        """At a kink the linear model is piecewise: the course-stability root and Nomoto's K, T of each side
        (every kink entry of A and B at its left, then at its right derivative), {} where there is none. The
        matrices themselves hold one side (exact) or the mean (central); these say how much that choice matters."""
        der = {f"der({s})": i for i, s in enumerate(self.states)}
        ks = [k for k in self.kinks if k["row"] in der and (k["column"] in self.states or k["column"] in self.inputs)]
        out = {}
        for side in ("left", "right") if ks else ():
            A, B = self.A.copy(), self.B.copy()
            for k in ks:
                if k["column"] in self.states:
                    A[der[k["row"]], self.states.index(k["column"])] = k[side]
                else:
                    B[der[k["row"]], self.inputs.index(k["column"])] = k[side]
            lin = replace(self, A=A, B=B, kinks=[])
            try:
                entry = {"course_stability": lin.course_stability()}
            except LinearizeError as e:
                entry = {"course_stability": {"error": str(e)}}
            try:
                entry["nomoto"] = lin.nomoto()
            except (LinearizeError, np.linalg.LinAlgError, ValueError) as e:
                entry["nomoto"] = {"error": str(e)}
            out[side] = entry
        return out

    def as_dict(self) -> dict:
        def either(f):  # where the roots hold no real sway-yaw pair (a heeled straight run) the reason, one line
            try:
                return f()
            except (LinearizeError, np.linalg.LinAlgError) as e:
                return {"error": str(e)}
        cs = either(self.course_stability)
        return {"operating_point": self.point.as_dict(), "method": self.method,
                "states": list(self.states), "inputs": list(self.inputs), "outputs": list(self.outputs),
                "units": {n: BY_NAME[n].unit for n in set(self.states) | set(self.inputs) | set(self.outputs)},
                "x0": self.x0.tolist(), "u0": self.u0.tolist(), "y0": self.y0.tolist(),
                "A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(), "D": self.D.tolist(),
                "residual": self.residual, "removed_for_modes": list(self.removed),
                "modes": self.modes(), "course_stability": cs, "nomoto": either(self.nomoto), "notes": self.notes,
                "kinks": self.kinks, "one_sided": self.one_sided()}


# ---------------------------------------------------------------- the derivative sources

class _MEInstance:
    """One Model Exchange instance of the FMU in continuous-time mode; refused calls raise LinearizeError."""

    def __init__(self, fmu, params: dict):
        from fmpy import extract, read_model_description
        from .drivers import FMULog
        self.log = FMULog()
        self.unzipdir = extract(str(fmu))
        self.md = read_model_description(self.unzipdir, validate=False)
        if self.md.modelExchange is None:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            raise LinearizeError(f"{fmu}: the FMU has no Model Exchange interface (the native one, "
                                 "dist/ship-native.fmu, has)")
        self.exact = bool(self.md.modelExchange.providesDirectionalDerivative)
        self._open = False
        try:
            self._start(fmu, params)
        except BaseException:
            self.close()
            raise

    def _start(self, fmu, params: dict):
        from fmpy.fmi2 import FMU2Model
        self.m = FMU2Model(guid=self.md.guid, unzipDirectory=self.unzipdir,
                           modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="linearize")
        from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self.log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.m.instantiate(callbacks=cb, loggingOn=True)
        self._open = True
        self.n = self.md.numberOfContinuousStates
        # the states and their derivatives as the modelDescription lists them (ModelStructure/Derivatives)
        self.state_vr = [d.variable.derivative.valueReference for d in self.md.derivatives]
        self.der_vr = [d.variable.valueReference for d in self.md.derivatives]
        names = {v.valueReference: v.name for v in self.md.modelVariables}
        if tuple(names[r] for r in self.state_vr) != STATES:
            raise LinearizeError(f"{fmu}: its states are {[names[r] for r in self.state_vr]}, not {list(STATES)}")
        self.call("setupExperiment", startTime=0.0)
        self.call("enterInitializationMode")
        for k, v in params.items():
            self.set(k, v)
        self.call("exitInitializationMode")
        self.call("enterContinuousTimeMode")

    def call(self, name, *a, **kw):
        from fmpy.fmi1 import FMICallException
        mark = self.log.mark()
        try:
            return getattr(self.m, name)(*a, **kw)
        except FMICallException as e:
            raise LinearizeError(f"the FMU refused {e.function}: {self.log.reason(mark)}") from None

    def set(self, name, value):
        kind, vr = BY_NAME[name].type, [value_reference(name)]
        if kind == "Boolean":
            self.call("setBoolean", vr, [bool(value)])
        elif kind == "Integer":
            self.call("setInteger", vr, [int(value)])
        else:
            self.call("setReal", vr, [float(value)])

    def evaluate(self, x, inputs: dict, outputs) -> tuple:
        """(ẋ, y) at state x and input values `inputs`."""
        for k, v in inputs.items():
            self.set(k, v)
        self.call("setContinuousStates", (ctypes.c_double * self.n)(*x), self.n)
        buf = (ctypes.c_double * self.n)()
        self.call("getDerivatives", buf, self.n)
        y = self.call("getReal", [value_reference(o) for o in outputs])
        return np.array(list(buf)), np.array(y)

    def directional(self, unknowns: list, known: int) -> np.ndarray:
        """∂(unknowns)/∂(known) by fmi2GetDirectionalDerivative (value references)."""
        return np.array(self.call("getDirectionalDerivative", unknowns, [known], [1.0]))

    def close(self):
        try:
            if self._open:
                self._open = False
                from .drivers import release
                release(self.m)
        finally:
            shutil.rmtree(self.unzipdir, ignore_errors=True)


def _step(name: str, value: float) -> float:
    return REL_STEP * max(abs(value), SCALE.get(name, 1.0))


def _diff(fp, fm, h, wrapped_mask=None):
    d = np.asarray(fp) - np.asarray(fm)
    if wrapped_mask is not None and wrapped_mask.any():
        d = np.where(wrapped_mask, (d + math.pi) % (2.0 * math.pi) - math.pi, d)
    return d / (2.0 * h)


def _in_range(name: str, value: float) -> bool:
    if name == "GM":  # its range (0, GM_MAX] is a rule of value_errors (with roll), not the table's min/max
        return 0.0 < value <= GM_MAX
    v = BY_NAME[name]
    return (v.min is None or value >= v.min) and (v.max is None or value <= v.max)


def _outside(name: str, v0: float, hh: float) -> int:
    """+1 where the forward step v0 + 2 hh leaves an input's range, -1 where the backward step v0 - hh does, else 0
    (the states have no range here)."""
    if name not in BY_NAME or BY_NAME[name].causality != "input":
        return 0
    if not _in_range(name, v0 - hh):
        return -1
    return 1 if not _in_range(name, v0 + 2 * hh) else 0


def _columns(f, names, values, richardson: bool, wrapped_mask=None) -> np.ndarray:
    """Columns ∂f/∂(names) at `values` (f(name, value) -> vector) by central differences; the inner one-sided
    second-order difference ±(-3 f0 + 4 f(±h) - f(±2h))/2h where a step leaves an input's range (wind_speed at 0,
    N_ext at its bound 2e9, GM at 10 m). Richardson: (4 D(h/2) - D(h))/3, error O(h^4) instead of O(h^2)."""
    cols = []
    for name, v0 in zip(names, values):
        h = _step(name, v0)

        def D(hh):
            side = _outside(name, v0, hh)
            if side:
                g = -side * hh  # towards the inside
                f0, f1, f2 = f(name, v0), f(name, v0 + g), f(name, v0 + 2 * g)
                return _diff(4 * f1 - f2, 3 * f0, g, None)
            return _diff(f(name, v0 + hh), f(name, v0 - hh), hh, wrapped_mask)
        cols.append((4.0 * D(h / 2) - D(h)) / 3.0 if richardson else D(h))
    return np.column_stack(cols)


def _input_values(point: OperatingPoint, inputs) -> dict:
    """The values of `inputs` at the operating point (all of them for none), refusing what has no derivative."""
    base = {"rudder": point.rudder, "rpm": point.rpm, "GM": point.GM, "X_ext": point.loads[0],
            "Y_ext": point.loads[1], "K_ext": point.loads[2], "N_ext": point.loads[3],
            "current_speed": point.current_speed, "current_direction": point.current_direction,
            "wind_speed": point.wind_speed, "wind_direction": point.wind_direction}
    bad = [n for n in inputs if n not in base]
    if bad:
        raise LinearizeError(f"inputs {bad} cannot be linearised about; choose from {sorted(base)}")
    if "wind_speed" in inputs and point.wind_speed == 0.0:
        # the model's wind loads switch on with the wind (dynamics.derivatives): the relative wind then holds the
        # ship's own speed, a jump at 0 with no derivative
        raise LinearizeError("input wind_speed has no derivative in calm air (the wind loads, relative wind "
                             "including the ship's own speed, switch on at wind_speed > 0): linearise about a wind "
                             "(wind_speed > 0)")
    return {n: base[n] for n in inputs} if inputs else base


def linearize(point: Optional[OperatingPoint] = None, fmu=None, method: str = "auto",
              inputs: Sequence[str] = DEFAULT_INPUTS, outputs: Optional[Sequence[str]] = None,
              richardson: bool = False) -> Linearization:
    """A, B, C, D about `point` (default: the straight run at 70 rpm, GM 0.3 m, sohn_kim).

    method: "auto" (exact when the FMU provides directional derivatives, else central), "exact", "central"
    (both need `fmu`, an FMU with Model Exchange: dist/ship-native.fmu), or "python" (the Python core, A and B
    only; C and D are left empty, and outputs given with it are refused). outputs: None, DEFAULT_OUTPUTS (none
    with python). richardson: for central differences (refused where they are exact). Raises LinearizeError with
    the reason in one line.
    """
    point = point or OperatingPoint()
    if method == "python" and outputs:
        raise LinearizeError("outputs with method python: the Python core gives A and B only (no C, D)")
    inputs = tuple(inputs)
    outputs = (() if method == "python" else DEFAULT_OUTPUTS) if outputs is None else tuple(outputs)
    if method not in ("auto", "exact", "central", "python"):
        raise LinearizeError(f"method = {method!r} must be auto, exact, central or python")
    for o in outputs:
        if o not in BY_NAME or BY_NAME[o].causality != "output":
            raise LinearizeError(f"output {o!r} is not an output of the FMU")
    if not inputs:
        raise LinearizeError("inputs is empty: B needs at least one input (e.g. rudder)")
    for what, names in (("inputs", inputs), ("outputs", outputs)):
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise LinearizeError(f"{what} name {', '.join(dup)} twice: each is one column of "
                                 f"{'B, D' if what == 'inputs' else 'one row of C, D'}")
    if richardson and method == "exact":
        raise LinearizeError("richardson is for central differences (method central or python): exact derivatives "
                             "have no step to extrapolate")
    x0 = point.state()
    u_vals = _input_values(point, inputs)  # its refusals first
    every = {**_input_values(point, ()), "rudder": x0[8]}  # in a wind δ is solved for
    u_vals = {n: every[n] for n in u_vals}
    states = STATES if point.roll_model != FROZEN_ROLL else tuple(s for s in STATES if s not in ("p", "phi"))
    keep = [STATES.index(s) for s in states]
    if method == "python":
        fx, fu = _py_functions(point, x0, every)
        A, B = _differences(fx, fu, x0, u_vals, 10, richardson)
        C, D, y0 = np.zeros((0, 10)), np.zeros((0, len(inputs))), np.zeros(0)
        outputs = ()
        used = "python"
        f0 = np.array(_py_rhs(point, x0, every))
        kinks = _kinks(fx, fu, x0, u_vals, DER)
    else:
        if fmu is None:
            raise LinearizeError(f"method {method!r} needs an FMU with Model Exchange (dist/ship-native.fmu)")
        params = {"roll_model": point.roll_model, "restoring": point.restoring, "free_surface": point.free_surface,
                  "Fn_ref": point.Fn_ref, "rudder_max": point.rudder_max, "rudder_rate_max": point.rudder_rate_max,
                  "start_steady": False, "u0": min(max(x0[0], 0.0), 20.0), "psi0": point.psi, **every}
        inst = _MEInstance(fmu, params)
        try:
            if method == "exact" and not inst.exact:
                raise LinearizeError(f"{fmu}: the FMU does not provide directional derivatives "
                                     "(providesDirectionalDerivative is not true); use method central")
            used = "exact" if (method == "exact" or (method == "auto" and inst.exact)) else "central"
            if richardson and used == "exact":
                raise LinearizeError(f"richardson is for central differences, and method auto takes exact "
                                     f"derivatives from {fmu}: choose method central (--method central)")
            f0, y0 = inst.evaluate(x0, u_vals, outputs)
            fx, fu, mask = _fmu_functions(inst, x0, u_vals, outputs)
            if used == "exact":
                A, B, C, D = _exact(inst, x0, u_vals, outputs, inputs)
            else:
                AC, BD = _differences(fx, fu, x0, u_vals, 10 + len(outputs), richardson, mask)
                A, B, C, D = AC[:10], BD[:10], AC[10:], BD[10:]
            kinks = _kinks(fx, fu, x0, u_vals, DER + outputs, mask)
        finally:
            inst.close()
    dyn = [i for i in keep if STATES[i] not in KINEMATIC]
    residual = float(np.max(np.abs(np.asarray(f0)[dyn])))
    notes = []
    if x0[2] != 0.0:  # r
        notes.append("a steady turn: x, y, psi move; the model is the one of the velocity/roll/actuator "
                     "subsystem, and the kinematic rows are taken at psi = %g deg" % math.degrees(point.psi))
    kinks = [k for k in kinks if k["column"] in states + inputs
             and k["row"] in tuple(f"der({s})" for s in states) + tuple(outputs)]
    if kinks:
        notes.append(f"the model has a kink at this point in {len(kinks)} entries (left and right derivatives "
                     f"differ: `kinks`); the matrices hold {'one side' if used == 'exact' else 'their mean'}: the "
                     "linear model is piecewise here, and its roots and Nomoto's K, T depend on the side "
                     "(`one_sided`)")
    return Linearization(point, states, inputs, tuple(outputs), A[np.ix_(keep, keep)], B[keep, :],
                         C[:, keep] if C.size else np.zeros((0, len(keep))), D, np.array(x0)[keep],
                         np.array(list(u_vals.values())), np.asarray(y0), used, residual, notes, kinks)


def _fmu_functions(inst: _MEInstance, x0, u_vals: dict, outputs):
    """fx(state, value), fu(input, value) -> [ẋ, y] through the FMU, and the mask of the wrapped outputs."""
    mask = np.concatenate([np.zeros(len(x0), bool), [o in WRAPPED for o in outputs]])

    def fx(name, value):
        x = list(x0)
        x[STATES.index(name)] = value
        d, y = inst.evaluate(x, u_vals, outputs)
        return np.concatenate([d, y])

    def fu(name, value):
        try:
            d, y = inst.evaluate(x0, {**u_vals, name: value}, outputs)
        finally:
            inst.set(name, u_vals[name])
        return np.concatenate([d, y])
    return fx, fu, mask


def _differences(fx, fu, x0, u_vals: dict, rows: int, richardson: bool, mask=None) -> tuple:
    """[A; C] and [B; D] by central differences of fx, fu (rows: the length of [ẋ, y])."""
    AC = _columns(fx, STATES, x0, richardson, mask)
    BD = _columns(fu, list(u_vals), list(u_vals.values()), richardson, mask) if u_vals else np.zeros((rows, 0))
    return AC, BD


def _kinks(fx, fu, x0, u_vals: dict, rows: Sequence[str], mask=None) -> list:
    """Entries whose one-sided differences disagree by a jump that does not shrink with the step: a kink of the
    model there (|r| φ at r = 0 in a heeled straight run, a saturation at its limit). Each: row, column, the
    left and right derivatives (at a tenth of the step). Central differences give their mean; exact directional
    derivatives (dual numbers) one of them."""
    out = []
    cols = [(fx, n, v) for n, v in zip(STATES, x0)] + [(fu, n, v) for n, v in u_vals.items()]
    for f, name, v0 in cols:
        if name in u_vals and _outside(name, v0, _step(name, v0)):
            continue  # at a range's edge: differenced one-sided, inwards (_columns); no outer side to compare
        f0 = np.asarray(f(name, v0))
        jumps = []
        for hh in (_step(name, v0), 0.1 * _step(name, v0)):
            right = _diff(f(name, v0 + hh), f0, hh / 2.0, mask)
            left = _diff(f0, f(name, v0 - hh), hh / 2.0, mask)
            jumps.append((right - left, left, right))
        (j1, _, _), (j2, left, right) = jumps
        size = np.maximum(np.abs(left), np.abs(right))
        noise = 1e4 * np.finfo(float).eps * (np.abs(f0) + 1e-300) / (0.1 * _step(name, v0))
        for i in np.nonzero((np.abs(j2) > 0.5 * np.abs(j1)) & (np.abs(j2) > 1e-4 * size) & (np.abs(j2) > noise))[0]:
            out.append({"row": rows[i], "column": name, "left": float(left[i]), "right": float(right[i])})
    return out


def _exact(inst: _MEInstance, x0, u_vals: dict, outputs, inputs):
    inst.evaluate(x0, u_vals, outputs)
    unknowns = inst.der_vr + [value_reference(o) for o in outputs]
    n = len(x0)
    AC = np.column_stack([inst.directional(unknowns, vr) for vr in inst.state_vr])
    BD = np.column_stack([inst.directional(unknowns, value_reference(i)) for i in inputs]) if inputs \
        else np.zeros((len(unknowns), 0))
    return AC[:n], BD[:n], AC[n:], BD[n:]


def _py_rhs(point: OperatingPoint, x, g: dict, model=None):
    """dynamics.derivatives at state x with every input's value in g."""
    model = model or point.setup().model()
    env = environment(g["current_speed"], g["current_direction"], g["wind_speed"], g["wind_direction"])
    if env == (0.0, 0.0, 0.0, 0.0):
        env = NO_ENV
    return derivatives(model, x, g["rudder"], g["rpm"], g["GM"], [g[k] for k in ("X_ext", "Y_ext", "K_ext", "N_ext")],
                       env=env)


def _py_functions(point: OperatingPoint, x0, every: dict):
    """fx(state, value), fu(input, value) -> ẋ by the Python core."""
    model = point.setup().model()

    def fx(name, value):
        x = list(x0)
        x[STATES.index(name)] = value
        return np.array(_py_rhs(point, x, every, model))

    def fu(name, value):
        return np.array(_py_rhs(point, x0, {**every, name: value}, model))
    return fx, fu


# ---------------------------------------------------------------- what the eigenvalues mean

def _weights(vec: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """|eigenvector| components made comparable: each divided by its state's SCALE (1 m/s of v weighs as
    0.01 rad/s of r and 0.1 rad of phi), then normalised to the largest."""
    w = np.abs(vec) / np.array([SCALE[n] for n in names])
    return w / w.max()


def modes(A: np.ndarray, names: Sequence[str], dominant: float = 0.3) -> list:
    """Eigenvalues of A (states `names`) with their modes: dominant components (weight >= `dominant`, the
    weights of _weights), a name, and the time constant [s] (real: -1/λ; negative = unstable, then also the
    doubling time ln 2/λ) or the period [s], natural frequency [rad/s] and damping ratio (complex pairs, one
    entry per pair). Sorted slowest first."""
    lam, V = np.linalg.eig(A)
    out = []
    done = set()
    order = sorted(range(len(lam)), key=lambda i: (abs(lam[i]), -lam[i].imag))
    for i in order:
        if i in done:
            continue
        l = complex(lam[i])
        if abs(l.imag) > 1e-12 * max(1.0, abs(l)):
            j = min((k for k in range(len(lam)) if k not in done and k != i),
                    key=lambda k: abs(lam[k] - l.conjugate()))
            done.add(j)
            l = complex(l.real, abs(l.imag))
        done.add(i)
        w = _weights(V[:, i], names)
        dom = [names[k] for k in np.argsort(-w) if w[k] >= dominant]
        m = {"eigenvalue": [l.real, l.imag], "dominant": dom,
             "weights": {names[k]: float(w[k]) for k in range(len(names))}}
        if l.imag != 0.0:
            wn = abs(l)
            m.update(kind="oscillatory", period_s=2 * math.pi / l.imag, natural_frequency_rad_s=wn,
                     damping_ratio=-l.real / wn)
        else:
            m.update(kind="real", time_constant_s=(-1.0 / l.real) if l.real != 0.0 else math.inf)
            if l.real > 0:
                m["doubling_time_s"] = math.log(2.0) / l.real
        m["name"] = _mode_name(m, dom)
        m["stable"] = l.real < 0.0
        out.append(m)
    # the roots _sway_yaw_roots finds, by name, where psi is not among the states (with it they are other roots)
    if "psi" not in names:
        _, _, surge, sy = _sway_yaw_roots(A, names)
        named = ([(surge, "surge")] if surge is not None else []) + [
            (l, "sway-yaw, course stability (1/T1)" if k == 0 else f"sway-yaw (1/T{k + 1})") for k, l in enumerate(sy)]
        for l, name in named:
            m = min((m for m in out if m["kind"] == "real"), key=lambda m: abs(m["eigenvalue"][0] - l))
            m["name"] = name
    return out


def _mode_name(m: dict, dom: list) -> str:
    top = dom[0]
    if top == "psi":
        return "heading (wind)"
    if m["kind"] == "oscillatory" and ({"p", "phi"} & set(dom[:2])):
        return "roll"
    if top == "rudder_angle":
        return "steering gear"
    if top == "shaft_rpm":
        return "shaft"
    if top == "u":
        return "surge"
    if top in ("v", "r") or m["kind"] == "real" and set(dom) <= set(LATERAL):
        return "sway-yaw"
    return "coupled " + "-".join(dom[:3])


def _sway_yaw_roots(A: np.ndarray, names: Sequence[str]) -> tuple:
    """(sub, eigenvalues of A over sub, the surge root, the sway-yaw roots rightmost first). sub is `names`
    without x, y, psi and the actuators. The steering gear and the shaft are driven by their orders only (their
    rows of A hold nothing but their own diagonal), so removing them removes just their roots. The surge root is
    the real root whose eigenvector weighs most on u (in a straight run in calm water its eigenvector is u
    alone); the other real roots are the sway-yaw ones."""
    sub = [n for n in names if n not in ("rudder_angle", "shaft_rpm", *KINEMATIC)]
    idx = [list(names).index(n) for n in sub]
    lam, V = np.linalg.eig(A[np.ix_(idx, idx)])
    real = [k for k, l in enumerate(lam) if abs(l.imag) <= 1e-12 * max(1.0, abs(l))]
    surge = None
    if "u" in sub and real:
        surge = max(real, key=lambda k: _weights(V[:, k], sub)[sub.index("u")])
        real.remove(surge)
        surge = float(lam[surge].real)
    return sub, lam, surge, sorted((float(lam[k].real) for k in real), reverse=True)


def course_stability(A: np.ndarray, names: Sequence[str]) -> dict:
    """The course-stability eigenvalue, stable when negative: of u, v, r, p, phi (x, y, psi and the actuators
    removed; in a wind the loads' dependence on the heading is left out: straight-line stability) the rightmost
    real root but the surge root (_sway_yaw_roots). In a straight run in calm water v, r, p, phi are exactly
    decoupled from u (u is even in them, they are odd), so this is the rightmost real root of the sway-yaw-roll
    block: Nomoto's -1/T1. Refuses when there is none."""
    sub, lam, _, sy = _sway_yaw_roots(A, names)
    if not sy:
        raise LinearizeError("no real sway-yaw eigenvalue among " + ", ".join(f"{complex(l):.4g}" for l in lam))
    lam1 = sy[0]
    return {"eigenvalue_per_s": lam1, "course_stable": bool(lam1 < 0.0), "T1_s": -1.0 / lam1,
            "subsystem": sub, "subsystem_eigenvalues": [[complex(l).real, complex(l).imag] for l in lam]}


def nomoto(lin: Linearization) -> dict:
    """Nomoto's r/δ of the linear model, δ the rudder angle (the steering gear's output, state rudder_angle):
    G(s) = c (sI - A_s)^-1 b over u, v, r[, p, phi] (in a straight run u drops out: b_u = 0, decoupled).
    K = G(0) [1/s]; the first-order equivalent T = -G'(0)/G(0) = T1 + T2 - T3 (exact for a transfer function
    of any order: its first moment); T1, T2 = -1/λ of the two real sway-yaw roots; T3 = T1 + T2 - T (with roll,
    the zeros and the roll pair folded into T3; without roll, also T3_from_zero_s, -1/zero of G)."""
    # Nomoto's r/δ holds no heading feedback: psi out (with wind its weathervaning moment is left out here)
    names = tuple(n for n in lin.states if n not in KINEMATIC)
    sub, _, _, sy = _sway_yaw_roots(lin.block(names, names), names)
    A = lin.block(sub, sub)
    b = lin.block(sub, ["rudder_angle"])[:, 0]
    c = np.zeros(len(sub))
    c[sub.index("r")] = 1.0
    Ainv_b = np.linalg.solve(A, b)
    K = float(-c @ Ainv_b)
    G1 = float(-c @ np.linalg.solve(A, Ainv_b))  # G'(0) = -c A^-2 b
    T = -G1 / K
    out = {"K_per_s": K, "T_s": T, "states": sub}
    if len(sy) >= 2:
        T1, T2 = float(-1.0 / sy[0]), float(-1.0 / sy[1])
        out.update(T1_s=T1, T2_s=T2, T3_s=T1 + T2 - T)
    if "p" not in sub and abs(b[sub.index("u")]) == 0.0 and abs(A[sub.index("u"), sub.index("r")]) == 0.0:
        # 3-DOF straight run: G(s) = (b_r s + a_rv b_v - a_vv b_r)/det(sI - A_vr), one zero
        iv, ir = sub.index("v"), sub.index("r")
        z = -(A[ir, iv] * b[iv] - A[iv, iv] * b[ir]) / b[ir]
        out["T3_from_zero_s"] = float(-1.0 / z)
    return out


# ---------------------------------------------------------------- printing and files

def format_table(lin: Linearization, digits: int = 4) -> str:
    """A readable text report: the operating point, A, B, C, D, the modes, course stability, Nomoto."""
    L = []
    p = lin.point
    wind = f", wind {p.wind_speed:g} m/s from {math.degrees(p.wind_direction):g} deg" if p.wind_speed else ""
    cur = (f", current {p.current_speed:g} m/s towards {math.degrees(p.current_direction):g} deg"
           if p.current_speed else "")
    L.append(f"linear model about rudder {math.degrees(lin.x0_of['rudder_angle']):+.6g} deg, {p.rpm:g} rpm, "
             f"GM {p.GM:g} m, "
             f"{ROLL_MODELS[p.roll_model]}, restoring {RESTORING[p.restoring]}"
             + (", free surface" if p.free_surface else "") + wind + cur + f" (derivatives: {lin.method})")
    x0 = lin.x0_of
    L.append("operating point: " + ", ".join(f"{n} {x0[n]:.6g} {BY_NAME[n].unit}".rstrip() for n in lin.states)
             + f"; residual max|xdot| {lin.residual:.2e}")
    for n in lin.notes:
        L.append("note: " + n)
    for k in lin.kinks:
        L.append(f"kink: d {k['row']}/d {k['column']}: left {k['left']:.6g}, right {k['right']:.6g}")

    def mat(name, M, rows, cols):
        w = max(12, digits + 8)
        L.append(f"\n{name}")
        L.append(" " * 14 + "".join(f"{c[:w - 1]:>{w}}" for c in cols))
        for r, row in zip(rows, M):
            L.append(f"{r:<14}" + "".join(f"{v:>{w}.{digits - 1}e}" for v in row))
    mat("A = d(xdot)/dx", lin.A, lin.states, lin.states)
    mat("B = d(xdot)/du", lin.B, lin.states, lin.inputs)
    if len(lin.outputs):
        mat("C = dy/dx", lin.C, lin.outputs, lin.states)
        mat("D = dy/du", lin.D, lin.outputs, lin.inputs)
    L.append(f"\nmodes ({', '.join(lin.removed)} removed: neutral integrators)")
    for m in lin.modes():
        re_, im = m["eigenvalue"]
        ev = f"{re_:+.5f}" + (f" +-{im:.5f}i" if im else "")
        if m["kind"] == "real":
            what = f"T = {m['time_constant_s']:.4g} s" + (f", doubles in {m['doubling_time_s']:.4g} s"
                                                           if "doubling_time_s" in m else "")
        else:
            what = (f"period {m['period_s']:.4g} s, wn {m['natural_frequency_rad_s']:.4g} rad/s, "
                    f"zeta {m['damping_ratio']:.4g}")
        L.append(f"  {ev:<26} {m['name']:<36} {what:<44} [{', '.join(m['dominant'])}]")
    try:
        cs = lin.course_stability()
        L.append(f"\ncourse stability: lambda = {cs['eigenvalue_per_s']:+.6f} 1/s (the rightmost real sway-yaw root "
                 f"of {'-'.join(cs['subsystem'])}): {'stable' if cs['course_stable'] else 'UNSTABLE'}")
    except LinearizeError as e:  # e.g. a heeled straight run whose sway-yaw roots are a complex pair
        L.append(f"\ncourse stability: not defined here: {e}")
    try:
        n = lin.nomoto()
        t = f"Nomoto r/delta: K = {n['K_per_s']:.5g} 1/s, T = {n['T_s']:.5g} s"
        if "T1_s" in n:
            t += f" (T1 {n['T1_s']:.5g} s, T2 {n['T2_s']:.5g} s, T3 {n['T3_s']:.5g} s)"
    except (LinearizeError, np.linalg.LinAlgError) as e:
        t = f"Nomoto r/delta: not defined here: {e}"
    L.append(t)
    for side, e in lin.one_sided().items():  # at a kink: how much the side matters
        c, k = e["course_stability"], e["nomoto"]
        L.append(f"  {side} of the kink: " + (f"course lambda {c['eigenvalue_per_s']:+.6f} 1/s"
                                              if "eigenvalue_per_s" in c else "no real course root")
                 + (f", Nomoto K {k['K_per_s']:.5g} 1/s, T {k['T_s']:.5g} s" if "K_per_s" in k else ""))
    return "\n".join(L)


def write_csv(lin: Linearization, directory) -> list:
    """A.csv, B.csv, C.csv, D.csv (a header row of column names, the row name first) and modes.csv; without
    outputs (method python) no C.csv, D.csv."""
    import csv
    from pathlib import Path
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    files = []
    for name, M, rows, cols in (("A", lin.A, lin.states, lin.states), ("B", lin.B, lin.states, lin.inputs),
                                ("C", lin.C, lin.outputs, lin.states), ("D", lin.D, lin.outputs, lin.inputs)):
        f = d / f"{name}.csv"
        if name in "CD" and not lin.outputs:  # no outputs (method python): no C, D, and none left of an earlier run
            f.unlink(missing_ok=True)
            continue
        with f.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow([name] + list(cols))
            for r, row in zip(rows, M):
                w.writerow([r] + [repr(float(v)) for v in row])
        files.append(f)
    f = d / "modes.csv"
    with f.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["real_per_s", "imag_rad_s", "name", "time_constant_s", "period_s", "damping_ratio", "dominant"])
        for m in lin.modes():
            w.writerow([m["eigenvalue"][0], m["eigenvalue"][1], m["name"], m.get("time_constant_s", ""),
                        m.get("period_s", ""), m.get("damping_ratio", ""), " ".join(m["dominant"])])
    files.append(f)
    return files


def to_json(lin: Linearization) -> dict:
    from ..trials.common import to_jsonable
    return to_jsonable(lin.as_dict())


# ---------------------------------------------------------------- Nomoto's K and T from a run

def _integrals(t, *ys):
    from scipy.integrate import cumulative_trapezoid
    return [cumulative_trapezoid(y, t, initial=0.0) for y in ys]


def fit_nomoto_first_order(t, r, delta) -> dict:
    """K [1/s], T [s] of T ṙ + r = K δ by least squares on the integrated equation
    T (r - r(0)) + ∫r = K ∫δ (no differentiation of a sampled r), δ the rudder angle reached [rad], r [rad/s]."""
    t, r, delta = (np.asarray(a, float) for a in (t, r, delta))
    Ir, Id = _integrals(t, r, delta)
    (T, K), *_ = np.linalg.lstsq(np.column_stack([r - r[0], -Id]), -Ir, rcond=None)
    return {"K_per_s": float(K), "T_s": float(T)}


def fit_nomoto_second_order(t, r, delta) -> dict:
    """K, T1, T2, T3 of T1 T2 r̈ + (T1 + T2) ṙ + r = K (δ + T3 δ̇) from a run that starts steady (r = ṙ = δ = 0)
    by least squares on the twice-integrated equation; T = T1 + T2 - T3 (Nomoto's first-order equivalent)."""
    t, r, delta = (np.asarray(a, float) for a in (t, r, delta))
    Ir, Id = _integrals(t, r, delta)
    IIr, IId = _integrals(t, Ir, Id)
    (a, b, K, e), *_ = np.linalg.lstsq(np.column_stack([r - r[0], Ir, -IId, -Id]), -IIr, rcond=None)
    T3 = e / K
    out = {"K_per_s": float(K), "T_s": float(b - T3), "T3_s": float(T3)}
    disc = b * b - 4.0 * a
    if disc >= 0.0:
        out.update(T1_s=float((b + math.sqrt(disc)) / 2.0), T2_s=float((b - math.sqrt(disc)) / 2.0))
    return out


def rudder_response(lin: Linearization, t, delta) -> np.ndarray:
    """r(t) [rad/s] of the linear model's r/δ (Nomoto's subsystem, lin.nomoto()["states"]) driven by the rudder
    angle history δ(t) [rad], from the operating point."""
    from scipy.signal import lsim
    sub = lin.nomoto()["states"]
    A = lin.block(sub, sub)
    b = lin.block(sub, ["rudder_angle"])
    c = np.zeros((1, len(sub)))
    c[0, sub.index("r")] = 1.0
    _, r, _ = lsim((A, b, c, np.zeros((1, 1))), np.asarray(delta, float) - lin.x0_of["rudder_angle"],
                   np.asarray(t, float))
    return lin.x0_of["r"] + np.asarray(r)


# ---------------------------------------------------------------- the files it writes, recognised by content

CSV_NAMES = ("A", "B", "C", "D", "modes")


def _is_json(path) -> bool:
    from .files import load_json
    doc = load_json(path)
    return isinstance(doc, dict) and {"operating_point", "A", "B", "modes", "course_stability"} <= set(doc)


def _is_csv(name: str):
    def earlier(path) -> bool:
        from .files import first_line
        line = first_line(path)
        return line.startswith("real_per_s,imag_rad_s,name,") if name == "modes" else line.startswith(name + ",")
    return earlier


def output_kinds(json_path=None, csv_dir=None) -> list:
    """(path, option, files.Kind) of each file `shipfmu linearize` would write (files.check_output replaces only
    earlier ones of the same kind)."""
    from pathlib import Path
    from .files import Kind
    out = []
    if json_path:
        out.append((Path(json_path), "--json", Kind("a shipfmu linearize JSON (no operating_point, A, B, modes, "
                                                   "course_stability keys)", _is_json)))
    for n in CSV_NAMES if csv_dir else ():
        out.append((Path(csv_dir) / f"{n}.csv", "--csv-dir", Kind(f"a shipfmu linearize {n}.csv (its header is "
                                                                   "not the matrix's)", _is_csv(n))))
    return out

