"""Restoring beyond small heel: the parameter `restoring` (docs/MODEL.md §3a; issue 21 §3).

1 linear GM·φ (the default: the reference runs, tests/test_reference.py, are unchanged), 2 wall-sided,
3 the S-175 cross curves. The hand calculations here are written from the formulas and the json table,
not from shipfmu.model.restoring.
"""
from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from fmihost import Host
from shipfmu.model.data import SR108
from shipfmu.model.dynamics import derivatives
from shipfmu.model.restoring import GZ
from shipfmu.model.simulator import Setup, Simulator

DEG = math.pi / 180.0
TABLE = json.loads((Path(__file__).resolve().parents[1] / "fmu_src" / "shipfmu" / "model" / "s175_kn.json")
                   .read_text(encoding="utf-8"))
BM = 10.39 - 4.6154  #: data.py KM - KB [m]
RHO_G_NABLA = 1025.0 * 9.81 * 21222.0  #: displacement [N]
K_EXT = 2.8e7  #: a heeling moment [N·m] that heels SR-108 at GM 0.3 m by 15 (GZ curves) to 25 deg (linear)


def bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", x))[0]


def gz_hand(restoring: int, phi: float, GM: float) -> float:
    """GZ [m] from the formulas; for the cross curves, KN linearly interpolated in the table (phi >= 0)."""
    if restoring == 1:
        return GM * phi
    if restoring == 2:
        return math.sin(phi) * (GM + 0.5 * BM * math.tan(phi) ** 2)
    kn = float(np.interp(math.degrees(phi), TABLE["phi_deg"], TABLE["KN_m"]))
    return kn - (TABLE["KM_hull_m"] - GM) * math.sin(phi)


def bisect(f, lo: float, hi: float) -> float:
    """The root of f on [lo, hi] (f(lo) < 0 < f(hi)), to the last bit."""
    assert f(lo) < 0.0 < f(hi)
    while True:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            return mid
        lo, hi = (mid, hi) if f(mid) < 0.0 else (lo, mid)


def test_wall_sided_BM_is_the_particulars():
    """Option 2's BM is data.py's KM - KB (5.7746 m); the hull's own (s175_kn.json) is 0.7 % smaller."""
    assert SR108.KM - SR108.KB == BM
    assert BM == pytest.approx(5.7746, abs=1e-12)
    assert TABLE["BM_m"] == pytest.approx(BM, rel=0.01)


@pytest.mark.parametrize("GM", (0.05, 0.3, 1.0, 3.0))
@pytest.mark.parametrize("restoring", (1, 2, 3))
def test_small_heel_slope_is_GM(restoring, GM):
    """dGZ/dphi at upright is the GM input (central difference at 1e-4 rad, relative 1e-6)."""
    h = 1e-4
    assert (GZ(restoring, h, GM, BM) - GZ(restoring, -h, GM, BM)) / (2 * h) == pytest.approx(GM, rel=1e-6)


@pytest.mark.parametrize("restoring", (1, 2, 3))
def test_GZ_is_odd_to_the_bit(restoring):
    rng = np.random.default_rng(restoring)
    for phi in list(rng.uniform(1e-12, math.pi / 2, 2000)) + [k * DEG for k in range(1, 91)]:
        GM = float(rng.uniform(0.01, 10.0))
        assert bits(GZ(restoring, -phi, GM, BM)) == bits(-GZ(restoring, phi, GM, BM)), phi


def test_cross_curves_meet_the_table_and_are_smooth():
    """At each tabulated heel GZ is the table's KN - (KM_hull - GM) sin phi; the slope is continuous at
    the nodes (C1), and between them the curve stays within 1 mm of the linear interpolation of KN (whose chord error is 0.8 mm past the deck edge)."""
    GM = 0.3
    for p, kn in zip(TABLE["phi_deg"], TABLE["KN_m"]):
        assert GZ(3, p * DEG, GM, BM) == pytest.approx(kn - (TABLE["KM_hull_m"] - GM) * math.sin(p * DEG), abs=1e-12)
    e = 1e-7
    for p in range(1, 90):
        f = p * DEG
        left = (GZ(3, f, GM, BM) - GZ(3, f - e, GM, BM)) / e
        right = (GZ(3, f + e, GM, BM) - GZ(3, f, GM, BM)) / e
        assert right == pytest.approx(left, abs=1e-5), p
    for phi in np.linspace(0.0, 90.0 * DEG, 901):
        assert GZ(3, float(phi), GM, BM) == pytest.approx(gz_hand(3, float(phi), GM), abs=1e-3)


def test_the_hull_is_wall_sided_at_small_heel():
    """Options 2 and 3 agree to a few mm up to 10 deg (the S-175 is nearly wall-sided there), and part
    beyond the deck-edge immersion (29.6 deg), where the wall-sided arm keeps growing."""
    for p in range(0, 11):
        assert GZ(3, p * DEG, 0.3, BM) == pytest.approx(GZ(2, p * DEG, 0.3, BM), abs=2e-3)
    assert GZ(2, 40 * DEG, 0.3, BM) > 1.5 * GZ(3, 40 * DEG, 0.3, BM)


@pytest.mark.parametrize("restoring", (1, 2, 3))
def test_steady_heel_under_a_heeling_moment_is_the_hand_calculation(restoring):
    """At rest (rpm 0, U floored at 0.01 m/s, so the hull's hydrodynamic moments are ~1e-10 of the
    hydrostatic one) a constant K_ext heels the ship to the root of rho g nabla GZ(phi) = K_ext: the
    model's roll balance (p' = 0) and the hand calculation's bisection give the same heel (to 1e-5 deg,
    what is left of the hydrodynamic moments, for the formulas; 0.01 deg for the table, whose
    interpolations differ: cubic in the model, linear in KN here)."""
    GM = 0.3
    model = Setup(restoring=restoring, U_min=0.01, start_steady=False, u0=0.0).model()

    def p_dot(phi):
        x = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, phi, 0.0, 0.0]
        return -derivatives(model, x, 0.0, 0.0, GM, (0.0, 0.0, K_EXT, 0.0))[6]

    heel_model = bisect(p_dot, 0.0, 60 * DEG)
    heel_hand = bisect(lambda f: RHO_G_NABLA * gz_hand(restoring, f, GM) - K_EXT, 0.0, 60 * DEG)
    assert math.degrees(heel_model) == pytest.approx(math.degrees(heel_hand), abs=0.01 if restoring == 3 else 1e-5)
    expected = {1: 25.06, 2: 14.99, 3: 15.23}[restoring]  # deg: docs/VALIDATION.md, docs/MODEL.md §3a
    assert math.degrees(heel_model) == pytest.approx(expected, abs=0.01)


def test_steady_heel_through_the_native_fmu(tmp_path_factory):
    """The same balance through the native FMU's Model Exchange interface: der(p) at the heel found above
    is the Python core's, bit for bit, for each restoring, on both sides of the heels found above."""
    from native_helpers import REASON, build_once
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    from shipfmu.fmu.variables import VARIABLES
    native = build_once(tmp_path_factory)
    for restoring in (1, 2, 3):
        params = dict(restoring=restoring, U_min=0.01, start_steady=False, u0=0.0, rpm=0.0, K_ext=K_EXT, GM=0.3)
        model = Setup(restoring=restoring, U_min=0.01, start_steady=False, u0=0.0).model()
        host = Host(native, params, me=True)
        try:
            s = host.s
            s.newDiscreteStates()
            s.enterContinuousTimeMode()
            for phi in (10 * DEG, 14 * DEG, 15 * DEG, 16 * DEG, 25 * DEG, 26 * DEG):
                x = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, phi, 0.0, 0.0]
                s.setContinuousStates((ctypes_array(x)), 10)
                got = s.getReal([len(VARIABLES) + 6])[0]  # der(p)
                want = derivatives(model, x, 0.0, 0.0, 0.3, (0.0, 0.0, K_EXT, 0.0))[6]
                assert bits(got) == bits(want), (restoring, phi)
            assert not host.errors()
        finally:
            host.close()


def ctypes_array(x):
    import ctypes
    return (ctypes.c_double * len(x))(*x)


TURN = {1: (-9.085, -2.380), 2: (-8.105, -2.341), 3: (-8.126, -2.334)}  #: (max outward, steady) heel [deg]


@pytest.mark.parametrize("restoring", (1, 2, 3))
def test_35_degree_turn_heel_at_GM_0_3(restoring):
    """The 35 deg turn at 70 rpm, GM 0.3 m (the numbers of docs/VALIDATION.md and docs/MODEL.md §3a): the non-linear arms
    take a degree off the first outward heel, which passes 8 deg, and leave the steady heel (2.3 deg)."""
    sim = Simulator(Setup(restoring=restoring), rpm=70.0, rudder=35 * DEG, GM=0.3)
    phis, warnings = [], []
    for _ in range(1200):
        warnings += sim.advance(1.0)
        phis.append(sim.state[7])
    assert not warnings
    peak, steady = TURN[restoring]
    assert math.degrees(min(phis)) == pytest.approx(peak, abs=0.002)
    assert math.degrees(phis[-1]) == pytest.approx(steady, abs=0.002)


def gz_smooth(restoring: int, phi: float, GM: float) -> float:
    """GZ [m] by hand as gz_hand, but for the cross curves GM sin(phi) + R(phi) with the hull's residual
    R = KN - KM_hull sin(phi) interpolated by the cubic through the four nearest table nodes (Lagrange; not the
    model's Hermite scheme): at a few degrees of heel R is a few mm, and linear interpolation of KN is not
    fine enough to check it."""
    if restoring != 3:
        return gz_hand(restoring, phi, GM)
    deg = np.array(TABLE["phi_deg"], dtype=float)
    R = np.array(TABLE["KN_m"]) - TABLE["KM_hull_m"] * np.sin(np.radians(deg))
    k = int(np.clip(np.searchsorted(deg, math.degrees(phi)) - 2, 0, len(deg) - 4))
    xs, ys = np.radians(deg[k:k + 4]), R[k:k + 4]
    r = sum(ys[i] * np.prod([(phi - xs[j]) / (xs[i] - xs[j]) for j in range(4) if j != i]) for i in range(4))
    return GM * math.sin(phi) + float(r)


def _balances_by_hand(restoring, delta, GM, env, psi=0.0):
    """The steady state (u, v, r, phi) of the model under `restoring`, and the derivatives at that state of the
    LINEAR model loaded with the hand-computed difference of the righting moments, K_e = -rho g nabla
    (GZ_hand(phi) - GM phi): zero where the model's GZ at the steady heel is the hand calculation's."""
    from shipfmu.model.dynamics import steady_state
    from shipfmu.model.wind import environment
    e = environment(*env)
    model = Setup(restoring=restoring).model()
    # from the linear model's state: Newton could otherwise find the unstable balance beyond GZ's peak
    guess = steady_state(Setup().model(), delta, 70.0, GM, env=e, psi=psi)
    u, v, r, phi = steady_state(model, delta, 70.0, GM, env=e, psi=psi, guess=guess)
    K_e = -RHO_G_NABLA * math.copysign(gz_smooth(restoring, abs(phi), GM) - GM * abs(phi), phi)
    x = [u, v, r, 0.0, 0.0, psi, 0.0, phi, delta, 70.0]
    d = derivatives(Setup().model(), x, delta, 70.0, GM, (0.0, 0.0, K_e, 0.0), env=e)
    d_lin = derivatives(Setup().model(), x, delta, 70.0, GM, env=e)  # the same state, linear restoring unloaded
    return phi, d, d_lin


@pytest.mark.parametrize("restoring", (2, 3))
@pytest.mark.parametrize("case", ("turn35", "beam_wind"))
def test_steady_turning_and_wind_heel_is_the_hand_calculation(restoring, case):
    """The steady heel of a 35 deg turn at GM 0.15 m (where the arms differ most from GM·phi) and of a straight
    run in a 35 m/s wind from 60 deg on the port bow (rudder 8 deg holds it near straight): the roll moment that
    holds the ship there is the hand GZ's. With the linear restoring the same state is off balance in roll
    only by what the hand GZ says (the difference is 2-10 % of the restoring moment)."""
    if case == "turn35":
        phi, d, d_lin = _balances_by_hand(restoring, 35 * DEG, 0.15, (0.0, 0.0, 0.0, 0.0))
    else:
        phi, d, d_lin = _balances_by_hand(restoring, 8 * DEG, 0.3, (0.0, 0.0, 35.0, -60 * DEG))
    assert 3.0 < abs(math.degrees(phi)) < 20.0  # a heel at which the arms are non-linear
    scale = max(abs(d_lin[i]) for i in (1, 6))  # the linear model's imbalance at that state
    assert scale > 1e-6
    # the hand GZ of option 3 interpolates R otherwise than the model does (to ~1e-6 m at these heels)
    tol = 1e-9 if restoring == 2 else 4e-3  # a wall-sided GZ in place of the hull's would be off by 3-7e-2
    for i in (0, 1, 2, 6):  # u', v', r', p': in balance
        assert abs(d[i]) <= tol * scale + 1e-15, (i, d[i], scale)


@pytest.mark.parametrize("restoring", (2, 3))
def test_port_and_starboard_turns_mirror(any_fmu, restoring):
    """A 35 deg turn to port is the starboard one mirrored, under each non-linear restoring (and GM 0.3 m,
    where the heel passes 8 deg)."""
    runs = []
    for rudder in (35 * DEG, -35 * DEG):
        host = Host(any_fmu, dict(restoring=restoring, rudder=rudder))
        try:
            rows = [host.run(10.0, h=1.0) for _ in range(30)]
            assert not host.errors()
        finally:
            host.close()
        runs.append(rows)
    for a, b in zip(*runs):
        for k in ("x", "u", "U", "shaft_rpm"):
            assert b[k] == pytest.approx(a[k], rel=1e-12, abs=1e-9), k
        for k in ("y", "v", "r", "psi", "phi", "p", "rudder_angle"):
            assert b[k] == pytest.approx(-a[k], rel=1e-12, abs=1e-12), k
    assert min(r["phi"] for r in runs[0]) < -7 * DEG  # (sampled every 10 s: the peak is 8.1 deg)


@pytest.mark.parametrize("restoring", (2, 3))
def test_both_fmus_agree_to_the_bit(fmu, tmp_path_factory, restoring):
    """A 35 deg turn with a gusty beam wind and a heeling moment under restoring 2 and 3: the pythonfmu and
    the native FMU give the same doubles at every communication point."""
    from native_helpers import REASON, build_once
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    out = []
    for f in (fmu, build_once(tmp_path_factory)):
        host = Host(f, dict(restoring=restoring, rudder=35 * DEG, GM=0.5, wind_speed=15.0, wind_direction=250 * DEG,
                            K_ext=-1e7))
        try:
            out.append([host.run(5.0, h=1.0) for _ in range(60)])
            assert not host.errors()
        finally:
            host.close()
    assert out[0] == out[1]


@pytest.mark.parametrize("restoring, K, limit, text", [
    (1, 3e7, "30", "outside the model's validity"),
    (2, 5e7, "29.6", "the deck edge immerses (the wall-sided GZ of restoring 2 is above the hull's from about 20 deg"),
    (3, 5e7, "30", "outside the manoeuvring coefficients' validity (the GZ curve of restoring 3 goes on, on the hull's topsides")])
def test_the_heel_warning_says_what_limits_validity(any_fmu, restoring, K, limit, text):
    """One warning past the heel of validity, naming what limits it under the restoring chosen (a moment
    applied at rest: the lightly damped roll overshoots the static heel)."""
    host = Host(any_fmu, dict(restoring=restoring, rpm=0.0, start_steady=False, u0=0.0, K_ext=K))
    try:
        for _ in range(40):
            host.run(1.0, h=1.0)
        warns = [m for st, m in host.msgs if st == 1 and "roll |phi|" in m]
    finally:
        host.close()
    assert len(warns) == 1, warns
    assert f"deg beyond {limit} deg: {text}" in warns[0]


@pytest.mark.parametrize("restoring", (2, 3))
def test_an_fmu_state_carries_restoring(any_fmu, restoring):
    """restoring is in the FMU state like roll_model: a state taken under restoring 2 or 3 and restored into a
    fresh default instance (restoring 1) goes on as the original, and reads back its restoring."""
    from shipfmu.fmu.variables import value_reference as vr
    a = Host(any_fmu, name="a", params={"restoring": restoring, "GM": 0.3})
    fresh = Host(any_fmu, name="fresh")
    try:
        a.run(100.0, h=1.0, rudder=35 * DEG)
        blob = a.s.serializeFMUstate(a.s.getFMUstate())
        ref = [a.run(10.0, h=1.0) for _ in range(10)]
        fresh.s.setFMUstate(fresh.s.deSerializeFMUstate(blob))
        fresh.t = 100.0
        assert fresh.s.getInteger([vr("restoring")]) == [restoring]
        assert [fresh.run(10.0, h=1.0) for _ in range(10)] == ref
        assert not a.errors() and not fresh.errors()
    finally:
        a.close()
        fresh.close()


def test_trial_cli_runs_and_reports_restoring(fmu, tmp_path, capsys):
    """`shipfmu trial turning --restoring cross_curves`: the metrics say which restoring ran, and are its."""
    from shipfmu.cli import main
    rc = main(["trial", "turning", "--rudder", "35", "--gm", "0.3", "--restoring", "cross_curves", "--json",
               "--fmu", str(fmu), "--out", str(tmp_path / "turn.png")])
    assert rc == 0
    m = json.loads(capsys.readouterr().out)
    assert m["restoring"] == "cross_curves" and m["roll_model"] == "sohn_kim"
    assert m["max_outward_heel_deg"] == pytest.approx(TURN[3][0], abs=0.02)


def test_the_imo_report_names_the_restoring():
    from shipfmu.trials import TrialSetup
    from shipfmu.trials.imo import conditions  # noqa: F401  (the report's head is built beside it)
    setup = TrialSetup(restoring="wall_sided")
    assert "restoring wall_sided" in setup.label() and setup.fmi_params()["restoring"] == "wall_sided"
    assert "restoring" not in TrialSetup().label()
    with pytest.raises(ValueError, match="restoring 'gz' is not one of"):
        TrialSetup(restoring="gz")


def test_a_sweep_varies_restoring(fmu, tmp_path):
    """restoring is a sweep parameter like roll_model: by name (or number); a wrong name is refused before
    running, a number the FMU refuses is a failed run."""
    from shipfmu.sweep import Spec, SpecError, plan, read_table, run_sweep
    d = {"sweep": {"trial": "turning", "metrics": ["max_outward_heel_deg"]},
         "grid": {"restoring": ["linear", "wall_sided", "cross_curves", 7]}, "fixed": {"stop_time": 200.0, "GM": 0.3}}
    res = run_sweep(Spec.from_dict(d), fmu, tmp_path / "t.csv", serial=True, progress=False, log=lambda s: None)
    assert (res.n_runs, res.n_ok, res.n_failed) == (4, 3, 1)
    rows = read_table(tmp_path / "t.csv")
    heel = {r["restoring"]: r["max_outward_heel_deg"] for r in rows}
    for k, name in ((1, "linear"), (2, "wall_sided"), (3, "cross_curves")):
        assert heel[name] == pytest.approx(TURN[k][0], abs=0.02), name
    assert "restoring = 7" in rows[3]["error"]
    bad = dict(d, grid={"restoring": ["wallsided"]})
    with pytest.raises(SpecError, match="expected one of linear, wall_sided, cross_curves"):
        plan(Spec.from_dict(bad), tmp_path / "u.csv")
