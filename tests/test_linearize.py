"""`shipfmu linearize` (shipfmu.tools.linearize): A, B, C, D of the 4-DOF model about a steady run or turn, checked
by hand (kinematic and actuator rows, the output rows), against the Python core, against the spiral trial's
course-stability verdict, and Nomoto's K and T against zigzags through the native FMU (docs/LINEARIZE.md)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from native_helpers import build_once, needs_compiler
from shipfmu.model.data import DEFAULT_LIMITS
from shipfmu.model.dynamics import steady_state
from shipfmu.tools.linearize import (KINEMATIC, LinearizeError, OperatingPoint, course_stability,
                                     fit_nomoto_first_order, fit_nomoto_second_order, linearize, rudder_response)
from shipfmu.trials import TrialSetup, spiral_trial, zigzag_run

pytestmark = needs_compiler
ROLL = {"sohn_kim": 1, "son_nomoto": 2, "frozen_roll": 3}


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    return build_once(tmp_path_factory)


POINTS = {
    "straight": OperatingPoint(),
    "turn10_son_nomoto_gm1": OperatingPoint(rudder=math.radians(10.0), roll_model=2, GM=1.0, psi=math.radians(30.0)),
    "turn-20_frozen": OperatingPoint(rudder=math.radians(-20.0), roll_model=3, rpm=100.0, psi=math.radians(-120.0)),
    "free_surface_wall_sided": OperatingPoint(rudder=math.radians(5.0), free_surface=True, restoring=2, GM=0.5),
    "slow_shaft_loads": OperatingPoint(rpm=15.0, loads=(1e5, 2e5, 1e7, -1e7)),  # below n_Tm: T_m = 18.83 s
}


def _rel(a, b, floor):
    """Largest |a - b| / max(|b|, floor) over the entries."""
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), floor)))


@pytest.mark.parametrize("name", list(POINTS))
def test_fmu_central_differences_are_the_python_core_and_converged(native_fmu, name):
    """A and B through the FMU (central differences in ME) agree with those of the Python core (the twin cores
    agree to the bit, so do their differences), and with the Richardson-extrapolated differences to 1e-6
    relative (entries above 1e-9 of the largest in their row): the step 1e-5 of the scale is converged."""
    p = POINTS[name]
    fmu = linearize(p, native_fmu, method="central")
    py = linearize(p, method="python")
    rich = linearize(p, native_fmu, method="central", richardson=True)
    assert fmu.residual < 1e-12, "steady state"
    assert fmu.kinks == [] and py.kinks == [], "smooth here"
    assert fmu.states == py.states
    for M in ("A", "B"):
        a, b, c = getattr(fmu, M), getattr(py, M), getattr(rich, M)
        floor = 1e-9 * np.max(np.abs(c), axis=1, keepdims=True) + 1e-300
        assert _rel(a, b, floor) <= 1e-6, M
        assert _rel(a, c, floor) <= 1e-6, M


@pytest.mark.parametrize("name", ["turn10_son_nomoto_gm1", "turn-20_frozen"])
def test_kinematic_rows_are_the_kinematics(native_fmu, name):
    """ẋ = u cos ψ - v cos φ sin ψ, ẏ = u sin ψ + v cos φ cos ψ, ψ̇ = r cos φ (docs/MODEL.md §3): their
    rows of A, written out at the operating point (a turn, heeled, at a heading of 30° or -120°)."""
    lin = linearize(POINTS[name], native_fmu)
    x0 = lin.x0_of
    u, v, r, psi = x0["u"], x0["v"], x0["r"], x0["psi"]
    phi = x0.get("phi", 0.0)
    want = {
        "x": {"u": math.cos(psi), "v": -math.cos(phi) * math.sin(psi),
              "psi": -u * math.sin(psi) - v * math.cos(phi) * math.cos(psi), "phi": v * math.sin(phi) * math.sin(psi)},
        "y": {"u": math.sin(psi), "v": math.cos(phi) * math.cos(psi),
              "psi": u * math.cos(psi) - v * math.cos(phi) * math.sin(psi), "phi": -v * math.sin(phi) * math.cos(psi)},
        "psi": {"r": math.cos(phi), "phi": -r * math.sin(phi)},
    }
    for row, entries in want.items():
        got = dict(zip(lin.states, lin.block([row], lin.states)[0]))
        for col in lin.states:
            w = entries.get(col, 0.0)
            assert got[col] == pytest.approx(w, rel=1e-8, abs=1e-12), (row, col)
        assert not lin.block([row], lin.inputs, "B").any(), "no input in the kinematics (calm water)"
    if "phi" in lin.states:
        assert abs(phi) > 0.01, "heeled: the cos phi terms are tested"


@pytest.mark.parametrize("name", list(POINTS))
def test_actuator_rows_are_the_steering_gear_and_shaft_data(native_fmu, name):
    """Steering gear δ̇ = sat(sat(δ_c) - δ, rate) inside its limits: a unit time constant, A = -1, B(rudder) = 1;
    shaft ṅ = (n_c - n)/T_m, T_m = 5.65/|n| above 0.3 rev/s, 18.83 s below (docs/MODEL.md §8, data.Limits):
    A = -1/T_m, B(rpm) = +1/T_m. Nothing else in either row."""
    p = POINTS[name]
    lin = linearize(p, native_fmu)
    n = p.rpm / 60.0
    Tm = DEFAULT_LIMITS.Tm_k / n if n > DEFAULT_LIMITS.n_Tm else DEFAULT_LIMITS.Tm_low
    rows = {"rudder_angle": ({"rudder_angle": -1.0}, {"rudder": 1.0}),
            "shaft_rpm": ({"shaft_rpm": -1.0 / Tm}, {"rpm": 1.0 / Tm})}
    for row, (a_want, b_want) in rows.items():
        a = dict(zip(lin.states, lin.block([row], lin.states)[0]))
        b = dict(zip(lin.inputs, lin.block([row], lin.inputs, "B")[0]))
        for k, v in a.items():
            assert v == pytest.approx(a_want.get(k, 0.0), rel=1e-8, abs=1e-12), (row, k)
        for k, v in b.items():
            assert v == pytest.approx(b_want.get(k, 0.0), rel=1e-8, abs=1e-12), (row, k)


def test_output_rows(native_fmu):
    """C of U = √(u² + v²), β = atan2(-v, u), and the states' own outputs (the identity); D = 0 (no output
    depends on an input directly in calm water)."""
    lin = linearize(POINTS["turn10_son_nomoto_gm1"], native_fmu)
    x0 = lin.x0_of
    u, v = x0["u"], x0["v"]
    U2 = u * u + v * v
    C = {o: dict(zip(lin.states, lin.block([o], lin.states, "C")[0])) for o in lin.outputs}
    assert C["U"]["u"] == pytest.approx(u / math.sqrt(U2), rel=1e-8)
    assert C["U"]["v"] == pytest.approx(v / math.sqrt(U2), rel=1e-8)
    assert C["beta"]["u"] == pytest.approx(v / U2, rel=1e-7) and C["beta"]["v"] == pytest.approx(-u / U2, rel=1e-7)
    for s in lin.states:
        for s2 in lin.states:
            assert C[s][s2] == pytest.approx(1.0 if s == s2 else 0.0, abs=1e-9), (s, s2)
    assert np.max(np.abs(lin.D)) < 1e-9
    assert abs(C["cog"]["psi"] - 1.0) < 1e-8, "cog wraps at 0/2 pi: differenced modulo 2 pi"


# ---------------------------------------------------------------- course stability against the spiral trial

SPIRAL = dict(rudders_deg=(5.0, 1.0, 0.0, -1.0, -5.0), step=2.0, progress=False, plot=False)
CASES = [(rm, gm) for rm in ("sohn_kim", "son_nomoto") for gm in (0.3, 0.5, 1.0, 3.0)] + [("frozen_roll", 0.3)]


def _spiral(fmu, roll_model, GM, k=0.0, **setup):
    fb = (lambda o: {"N_ext": k * o["r"]}) if k else None
    return spiral_trial(fmu, TrialSetup(roll_model=roll_model, GM=GM, h_max=0.1, **setup), feedback=fb,
                        **SPIRAL).metrics


def _with_yaw_feedback(lin, k):
    """The dynamic states' A with N_ext = k r closed around it (k [N·m per rad/s])."""
    dyn = lin.dynamic_states
    A = lin.block(dyn, dyn).copy()
    A[:, dyn.index("r")] += k * lin.block(dyn, ["N_ext"], "B")[:, 0]
    return A, dyn


@pytest.mark.parametrize("roll_model, GM", CASES, ids=[f"{r}-{g:g}" for r, g in CASES])
def test_straight_run_eigenvalue_gives_the_spirals_verdict(native_fmu, roll_model, GM):
    """At every GM and roll model: the course-stability root (the rightmost real sway-yaw root of u, v, r, p,
    phi; x, y, psi and the actuators removed) is negative, and the direct spiral through the FMU shows no loop.
    The linear model is the small-rudder limit of the spiral: its K is the steady turn's r/δ at 0.1° within 2 %
    (measured at most 0.1 %, sohn_kim 1.6 % at GM 0.3 m: its |v|φ, |r|φ coupling is not smooth at midships),
    and the spiral's slope at ±1° is the steady turn's r/δ at 1° within 0.5 % (its holds settle; 3.9 % to
    -7.7 % from K: the nonlinear terms already count at 1°)."""
    point = OperatingPoint(roll_model=ROLL[roll_model], GM=GM)
    lin = linearize(point, native_fmu)
    cs = lin.course_stability()
    m = _spiral(native_fmu, roll_model, GM)
    assert cs["course_stable"] is True and m["course_stable"] is True and m["all_settled"]
    modes = {mm["name"]: mm for mm in lin.modes()}
    one = modes["sway-yaw, course stability (1/T1)"]
    assert one["eigenvalue"] == [cs["eigenvalue_per_s"], 0.0] and 80.0 < cs["T1_s"] < 120.0
    assert set(one["dominant"]) <= {"v", "r", "p", "phi"}
    K = lin.nomoto()["K_per_s"]
    model = point.setup().model()

    def rate(d_deg):
        return steady_state(model, math.radians(d_deg), point.rpm, GM)[2] / math.radians(d_deg)
    assert rate(0.1) == pytest.approx(K, rel=0.02)
    assert m["dr_ddelta_small_rudder_per_s"] == pytest.approx(rate(1.0), rel=0.005)


@pytest.mark.parametrize("factor, stable", [(0.5, True), (1.25, False), (1.6, False)])
def test_destabilised_ship_the_linear_model_predicts_the_loop(native_fmu, factor, stable):
    """A yaw moment N_ext = k r through the FMU's input makes the ship course-unstable beyond the k_c at which
    the linear model's course-stability root crosses zero (found here by bisection; 2.78e9 N·m s at GM 0.3 m).
    At 0.5 k_c the spiral shows no loop, at 1.25 and 1.6 k_c it does: the root is the one that decides. (At
    0.8 k_c, T1 = 440 s, the spiral's holds of at most 1500 s do not settle: that trial cannot tell there.)"""
    lin = linearize(OperatingPoint(), native_fmu)

    def lam(k):
        return course_stability(*_with_yaw_feedback(lin, k))["eigenvalue_per_s"]
    lo, hi = 0.0, 2e10
    assert lam(lo) < 0.0 < lam(hi)
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lam(mid) < 0.0 else (lo, mid)
    kc = 0.5 * (lo + hi)
    assert 2.0e9 < kc < 3.5e9
    k = factor * kc
    assert bool(lam(k) < 0.0) is stable
    m = _spiral(native_fmu, "sohn_kim", 0.3, k)
    assert m["course_stable"] is stable
    if not stable:
        assert m["hysteresis_width_deg"] > 0 and 0.0 in m["rudder_with_two_steady_turns_deg"]


# ---------------------------------------------------------------- Nomoto's K and T against zigzags

NOMOTO_CASES = [("sohn_kim", 0.3), ("son_nomoto", 3.0), ("frozen_roll", 0.3)]


@pytest.mark.parametrize("roll_model, GM", NOMOTO_CASES, ids=[f"{r}-{g:g}" for r, g in NOMOTO_CASES])
def test_nomoto_of_the_linear_model_against_zigzags(native_fmu, roll_model, GM):
    """Nomoto from the linear model (r/δ, δ the rudder angle reached): K = G(0), T = -G'(0)/G(0) = T1 + T2 - T3.

    1. The identification is right: the second-order Nomoto model fitted (least squares of the twice-integrated
       T1 T2 r̈ + (T1 + T2) ṙ + r = K (δ + T3 δ̇)) to the linear model's own response to a 10/10 zigzag's rudder
       gives back its K and T: to 1e-3 without roll (the model is exactly second order), 2 % with roll.
    2. The first-order fit T ṙ + r = K δ (least squares of the integrated equation) of the FMU's zigzag, against
       the same fit of the linear model driven by the same rudder history (so the fit's bias, the zigzag's band
       against a first-order model, is the same on both sides): at 1°/1° within 5 % (the small-amplitude limit;
       measured 2.5 % sohn_kim, 0.7 % frozen_roll); at 10/10 and 20/20 the FMU's K and T are smaller, more so at
       20/20 (the nonlinear yaw damping grows with r²): K ratio 0.55-0.85 at 10/10, 0.3-0.5 at 20/20 (measured
       0.65-0.72 and 0.38-0.39, 2026-12-24).
    """
    lin = linearize(OperatingPoint(roll_model=ROLL[roll_model], GM=GM), native_fmu)
    n = lin.nomoto()
    setup = TrialSetup(roll_model=roll_model, GM=GM)
    ratio = {}
    for A in (1.0, 10.0, 20.0):
        run, rev = zigzag_run(native_fmu, setup, A, A, duration=1500.0 if A < 5 else 800.0, step=0.1)
        assert len(rev) >= 6
        t, d = run["time"], run["rudder_angle"]
        r_lin = rudder_response(lin, t, d)
        if A == 10.0:
            f2 = fit_nomoto_second_order(t, r_lin, d)
            tol = 1e-3 if roll_model == "frozen_roll" else 0.02
            assert f2["K_per_s"] == pytest.approx(n["K_per_s"], rel=tol)
            assert f2["T_s"] == pytest.approx(n["T_s"], rel=tol)
            if roll_model == "frozen_roll":
                for k in ("T1_s", "T2_s", "T3_s"):
                    assert f2[k] == pytest.approx(n[k], rel=1e-3), k
        fz, fl = fit_nomoto_first_order(t, run["r"], d), fit_nomoto_first_order(t, r_lin, d)
        ratio[A] = (fz["K_per_s"] / fl["K_per_s"], fz["T_s"] / fl["T_s"])
    assert ratio[1.0][0] == pytest.approx(1.0, abs=0.05) and ratio[1.0][1] == pytest.approx(1.0, abs=0.05)
    assert 0.55 < ratio[10.0][0] < 0.85 and 0.5 < ratio[10.0][1] < 0.85
    assert 0.3 < ratio[20.0][0] < 0.5 and 0.25 < ratio[20.0][1] < 0.45
    assert ratio[20.0][0] < ratio[10.0][0] < ratio[1.0][0]


def test_nomoto_three_dof_zero_is_T3(native_fmu):
    """Without roll r/δ is K (1 + T3 s)/((1 + T1 s)(1 + T2 s)) exactly: T3 = T1 + T2 - T is the numerator's zero."""
    n = linearize(OperatingPoint(roll_model=3), native_fmu).nomoto()
    assert n["T3_s"] == pytest.approx(n["T3_from_zero_s"], rel=1e-9)
    assert n["T1_s"] > n["T3_s"] > n["T2_s"] > 0 and n["K_per_s"] > 0


# ---------------------------------------------------------------- the derivative source, the command

def test_exact_method_when_the_fmu_provides_directional_derivatives(native_fmu):
    """method exact reads fmi2GetDirectionalDerivative; refused in one line while the FMU does not provide it;
    where it does (auto then picks it), it agrees with Richardson central differences to 1e-6 relative (entries
    below 1e-3 of their row's largest: within 1e-9 of it, the differences' rounding; d sog/d psi, 0 exactly in calm
    water, differences to 2e-10)."""
    from fmpy import read_model_description
    provides = read_model_description(str(native_fmu)).modelExchange.providesDirectionalDerivative
    p = POINTS["turn10_son_nomoto_gm1"]
    if not provides:
        with pytest.raises(LinearizeError, match="does not provide directional derivatives"):
            linearize(p, native_fmu, method="exact")
        assert linearize(p, native_fmu).method == "central"
        pytest.skip("the native FMU does not provide directional derivatives yet")
    ex, ce = linearize(p, native_fmu), linearize(p, native_fmu, method="central", richardson=True)
    assert ex.method == "exact"
    for M in "ABCD":
        a, b = getattr(ex, M), getattr(ce, M)
        floor = 1e-3 * np.max(np.abs(b), axis=1, keepdims=True) + 1e-300
        assert _rel(a, b, floor) <= 1e-6, M


@pytest.mark.parametrize("kw, match", [
    (dict(rudder=math.radians(35.0)), "inside the rudder limit"),
    (dict(rpm=-20.0), "rpm = -20.0 must be in"),
    (dict(GM=0.0), "GM = 0.0 m must be in"),
    (dict(roll_model=7), "roll_model = 7"),
    (dict(loads=(2e7, 0.0, 0.0, 0.0)), r"input X_ext = 20000000.0 N must be in \[-10000000, 10000000\] N"),
    (dict(wind_speed=-1.0), "input wind_speed = -1.0 m/s must be in"),
])
def test_bad_operating_points_are_refused(kw, match):
    with pytest.raises(LinearizeError, match=match):
        linearize(OperatingPoint(**kw), method="python")


def test_command_prints_and_writes_json_and_csv(native_fmu, tmp_path, capsys):
    from shipfmu.cli import main
    j, d = tmp_path / "lin.json", tmp_path / "csv"
    assert main(["linearize", "--fmu", str(native_fmu), "--rudder", "10", "--gm", "1", "--roll-model", "son_nomoto",
                 "--inputs", "rudder,rpm,N_ext,current_speed", "--json", str(j), "--csv-dir", str(d)]) == 0
    text = capsys.readouterr().out
    assert "course stability: lambda = -" in text and "Nomoto r/delta: K = " in text and "roll" in text
    doc = json.loads(j.read_text())
    lin = linearize(OperatingPoint(rudder=math.radians(10.0), GM=1.0, roll_model=2), native_fmu,
                    inputs=("rudder", "rpm", "N_ext", "current_speed"))
    assert np.array_equal(np.array(doc["A"]), lin.A) and np.array_equal(np.array(doc["B"]), lin.B)
    assert doc["inputs"] == ["rudder", "rpm", "N_ext", "current_speed"] and doc["removed_for_modes"] == list(KINEMATIC)
    assert doc["course_stability"]["course_stable"] is True and len(doc["modes"]) == 6  # 7 states, one roll pair
    B = dict(zip(doc["inputs"], np.array(doc["B"]).T))
    assert B["current_speed"][doc["states"].index("x")] == pytest.approx(1.0, rel=1e-8), "the current flows North"
    assert np.count_nonzero(B["current_speed"]) == 1, "a uniform current adds to the track only"
    rows = (d / "A.csv").read_text().splitlines()
    assert rows[0].split(",") == ["A"] + doc["states"] and len(rows) == 1 + len(doc["states"])
    assert float(rows[2].split(",")[3]) == doc["A"][1][2]
    assert main(["linearize", "--fmu", str(native_fmu), "--wind", "30,90", "--psi", "10"]) == 0
    text = capsys.readouterr().out
    assert "wind 15.4333 m/s from 90 deg" in text and "heading (wind)" in text and "(x, y removed" in text
    assert main(["linearize", "--fmu", str(native_fmu), "--rudder", "36"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("shipfmu linearize: error: rudder = 36 deg")
    notes = tmp_path / "notes.txt"
    notes.write_text("mine\n")
    assert main(["linearize", "--fmu", str(native_fmu), "--json", str(notes)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a shipfmu linearize JSON" in err[0] and notes.read_text() == "mine\n"
    assert main(["linearize", "--fmu", str(native_fmu), "--json", str(j), "--csv-dir", str(d)]) == 0, "its own: replaced"


def test_wind_operating_point_keeps_the_heading(native_fmu):
    """In a wind the loads turn with the heading, so the steady motion is a straight run at a heading, held by the
    rudder angle found with it: r = 0, the rudder order equal to that angle, the residual at rounding. psi is no
    neutral integrator any more and stays in the modes (a "heading (wind)" root); the course-stability root
    leaves the heading's loads out. wind_speed is refused about calm air (the wind loads switch on with the wind,
    relative to the moving ship: a jump, no derivative) and has a slope in a 15 m/s beam wind."""
    with pytest.raises(LinearizeError, match="wind_speed has no derivative in calm air"):
        linearize(OperatingPoint(), native_fmu, inputs=("wind_speed",))
    p = OperatingPoint(wind_speed=15.0, wind_direction=math.radians(90.0))
    ins = ("rudder", "wind_speed", "wind_direction")
    lin, py = linearize(p, native_fmu, method="central", inputs=ins), linearize(p, method="python", inputs=ins)
    x0 = lin.x0_of
    assert x0["r"] == 0.0 and x0["rudder_angle"] < -0.01 and lin.u0[0] == x0["rudder_angle"], "weather helm"
    assert lin.residual < 1e-12 and py.residual < 1e-12
    assert _rel(lin.A, py.A, 1e-12) <= 1e-6 and _rel(lin.B, py.B, 1e-12) <= 1e-6
    assert lin.removed == ("x", "y") and "psi" in lin.dynamic_states
    assert np.any(lin.block(["r"], ["psi"]) != 0.0) and np.any(lin.block(["v"], ["wind_speed"], "B") != 0.0)
    assert any(m["name"] == "heading (wind)" for m in lin.modes())
    assert lin.course_stability()["course_stable"] is True


def test_a_kink_is_found_and_said(native_fmu):
    """Heeled by a beam wind on a straight run, sohn_kim's |r|φ (and son_nomoto's none: its terms are smooth)
    has a kink at r = 0: the one-sided derivatives of v̇, ṙ, ṗ by r differ (v̇: -2.79 left, -2.94 right, measured).
    The tool lists them; central differences hold their mean, exact directional derivatives one side."""
    p = OperatingPoint(wind_speed=15.0, wind_direction=math.radians(90.0))
    lin = linearize(p, native_fmu)
    k = {(e["row"], e["column"]): e for e in lin.kinks}
    assert set(k) == {("der(v)", "r"), ("der(r)", "r"), ("der(p)", "r")}
    assert any("kink" in n for n in lin.notes)
    e = k[("der(v)", "r")]
    assert abs(e["left"] - e["right"]) > 0.05 * abs(e["right"])
    got = lin.block(["v"], ["r"])[0, 0]
    if lin.method == "exact":
        assert min(abs(got - e["left"]), abs(got - e["right"])) < 1e-4 * abs(got)
    else:
        assert got == pytest.approx(0.5 * (e["left"] + e["right"]), rel=1e-4)
    # the linear model is piecewise there: each side's course root and Nomoto, the matrices' own one of them
    sides = lin.one_sided()
    assert set(sides) == {"left", "right"}
    lam = {s: e["course_stability"]["eigenvalue_per_s"] for s, e in sides.items()}
    assert lam["left"] != pytest.approx(lam["right"], rel=0.05)
    if lin.method == "exact":
        here = lin.course_stability()["eigenvalue_per_s"]  # the sides' entries are one-sided differences
        assert min(abs(here - lam["left"]), abs(here - lam["right"])) < 1e-3 * abs(here)
    else:
        assert min(lam.values()) < lin.course_stability()["eigenvalue_per_s"] < max(lam.values())
    smooth = linearize(OperatingPoint(roll_model=2, wind_speed=15.0, wind_direction=math.radians(90.0)), native_fmu)
    assert smooth.kinks == [] and smooth.one_sided() == {}


def test_full_rpm_is_refused_at_the_shaft_limit():
    """At 160 rpm (n_max) the order saturates: d(shaft rpm rate)/d(rpm order) has no derivative there (central
    differences halved it: a referee's finding), refused in one line as the rudder limit is."""
    with pytest.raises(LinearizeError, match=r"rpm = 160.0 must be in \(0, 160\) rpm"):
        OperatingPoint(rpm=160.0).check()


def test_exact_method_puts_each_directional_derivative_in_its_place(native_fmu, monkeypatch):
    """The exact path's bookkeeping, whatever the FMU provides: with fmpy's
    getDirectionalDerivative answering d(unknown)/d(known) = 1000 vr(unknown) + vr(known), A, B, C, D hold
    each value at its row (der(state), output) and column (state, input) by the modelDescription's references."""
    from fmpy.fmi2 import FMU2Model
    from shipfmu.fmu.variables import value_reference as vr
    from shipfmu.tools import linearize as L
    calls = []

    def fake(self, unknowns, known, dknown):
        calls.append((tuple(unknowns), tuple(known), tuple(dknown)))
        return [1000.0 * u + known[0] for u in unknowns]
    init = L._MEInstance.__init__

    def provides(self, *a, **kw):
        init(self, *a, **kw)
        self.exact = True
    monkeypatch.setattr(FMU2Model, "getDirectionalDerivative", fake)
    monkeypatch.setattr(L._MEInstance, "__init__", provides)
    lin = linearize(POINTS["straight"], native_fmu, inputs=("rudder", "N_ext"), outputs=("U", "psi"))
    assert lin.method == "exact" and all(d == (1.0,) for _, _, d in calls)
    from fmpy import read_model_description
    md = read_model_description(str(native_fmu))
    der = {d.variable.derivative.name: d.variable.valueReference for d in md.derivatives}
    for i, s in enumerate(lin.states):
        for j, s2 in enumerate(lin.states):
            assert lin.A[i, j] == 1000.0 * der[s] + vr(s2)
        for j, u in enumerate(lin.inputs):
            assert lin.B[i, j] == 1000.0 * der[s] + vr(u)
    for k, o in enumerate(lin.outputs):
        assert list(lin.C[k]) == [1000.0 * vr(o) + vr(s) for s in lin.states]
        assert list(lin.D[k]) == [1000.0 * vr(o) + vr(u) for u in lin.inputs]


# ---------------------------------------------------------------- the autopilot example

def test_autopilot_lqr_example(native_fmu, tmp_path, capsys):
    """examples/autopilot_lqr.py: the LQR heading autopilot designed on the linear sway-yaw-roll-rudder model,
    flown through the native FMU on steps of +10°, -10°, +20°, -20°. Each step settles within 1° in 130 s (10°)
    and 170 s (20°) (measured 109 s, 143 s), overshoots at most 15 % of the change (13 %), ends within 0.1°;
    the rudder stays below 25° (17.6°: the 35° limit never reached) and its order moves slower than the
    steering gear's 5 °/s (1.6 °/s: the linear model, which knows no rate limit, stays valid); the roll stays
    within 8° (5.6°). The linear closed loop predicts the FMU's heading within 0.5° (0.23°), each overshoot
    within 0.3° and each settling time within 5 s: the 20° steps' speed loss (to 6.9 m/s) is what it misses."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parent.parent / "examples" / "autopilot_lqr.py"
    spec = importlib.util.spec_from_file_location("autopilot_lqr", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.run(fmu=native_fmu, out=tmp_path / "ap.png")
    assert "closed-loop eigenvalues" in capsys.readouterr().out
    assert all(l.real < 0 for l in res["design"]["closed_loop_eigenvalues"])
    assert res["run"]["fmu_warnings"] == []
    for m, ml in zip(res["metrics"], res["linear_metrics"]):
        big = abs(m["change_deg"]) > 15.0
        assert m["settling_s"] < (170.0 if big else 130.0), m
        assert m["overshoot_deg"] <= 0.15 * abs(m["change_deg"]), m
        assert abs(m["final_error_deg"]) < 0.1, m
        assert m["overshoot_deg"] == pytest.approx(ml["overshoot_deg"], abs=0.3)
        assert m["settling_s"] == pytest.approx(ml["settling_s"], abs=5.0)
    s = res["summary"]
    assert s["max_rudder_deg"] < 25.0 and s["max_rudder_order_rate_deg_s"] < 5.0 and s["max_roll_deg"] < 8.0
    assert s["max_heading_difference_to_linear_deg"] < 0.5
    assert Path(res["plot"]).stat().st_size > 30_000


# ---------------------------------------------------------------- a newcomer's findings (docs/LINEARIZE.md)

def _settle(fmu, start: dict, t_end: float = 2000.0) -> dict:
    """The native FMU (CS, 5 s steps) from a straight run, the inputs of `start` held, after t_end [s]."""
    from shipfmu.tools.drivers import Stepper, start_values
    inputs = {k: start.pop(k) for k in ("rudder", "K_ext") if k in start}
    with Stepper(fmu, start_values(**start)) as s:
        for k, v in inputs.items():
            s.set(k, v)
        for _ in range(int(t_end / 5.0)):
            s.step(5.0)
        return s.outputs()


@pytest.mark.parametrize("kw, start", [
    (dict(rudder=math.radians(25.0), roll_model=2), dict(roll_model="son_nomoto", rudder=math.radians(25.0))),
    (dict(loads=(0.0, 0.0, 1e7, 0.0)), dict(K_ext=1e7)),
    # the continuation stops short here (a fold): the guess comes from a settled run of the Python core
    (dict(rudder=math.radians(30.0), GM=0.05), dict(GM=0.05, rudder=math.radians(30.0))),
], ids=["son_nomoto-25deg", "K_ext-1e7", "gm0.05-30deg-settled"])
def test_steady_state_is_where_the_fmu_settles(native_fmu, kw, start):
    """Continuation from the straight run finds the steady state the FMU settles at (2000 s): at 25° rudder with
    son_nomoto Newton from the straight run alone found a capsized branch (phi -92°, u 8.06 m/s), and at K_ext 1e7
    N·m it did not converge; at 30° and GM 0.05 m the continuation meets a fold, and a settled run of the Python
    core gives Newton its guess. u, v, r, phi agree with the settled run within 1e-4 (relative, floors 1e-3 m/s,
    1e-5 rad/s, 1e-4 rad): the run has settled to that (measured: 1e-7)."""
    lin = linearize(OperatingPoint(**kw), method="python")
    o = _settle(native_fmu, dict(start))
    x0 = lin.x0_of
    for n, floor in (("u", 1e-3), ("v", 1e-3), ("r", 1e-5), ("phi", 1e-4)):
        assert x0[n] == pytest.approx(o[n], rel=1e-4, abs=floor * 1e-1), n
    assert abs(x0["phi"]) < math.radians(30.0)


@pytest.mark.parametrize("kw, match", [
    (dict(loads=(0.0, 0.0, 5e8, 0.0)), r"heels phi = .* deg, beyond the model's validity \|phi\| <= 30 deg"),
    (dict(loads=(0.0, 0.0, 1e8, 0.0)), r"beyond the model's validity \|phi\| <= 30 deg"),
    # the FMU settles at phi 0.545 rad = 31.2 deg here: a steady state, but outside the data
    (dict(loads=(0.0, 0.0, 3e7, 0.0)), r"heels phi = 31\.2\d* deg, beyond"),
    (dict(GM=0.05, wind_speed=30.0, wind_direction=math.radians(90.0)), r"beyond the model's validity"),
    (dict(loads=(-1e7, 0.0, 0.0, 0.0)), r"u = -.* outside the model's validity"),
    (dict(GM=50.0, roll_model=3), r"GM = 50.0 m must be in \(0, 10\] m"),
    (dict(rudder_max=0.0), r"rudder_max = 0 deg must be in \(0, 90\] deg"),
    (dict(psi=math.radians(400.0)), r"psi = 400 deg must be in \[-360, 360\] deg"),
], ids=["K5e8", "K1e8", "K3e7", "gm0.05-wind", "X-1e7", "frozen-gm50", "rudder_max0", "psi400"])
def test_points_outside_the_model_are_refused(kw, match):
    """Never a linear model about a capsized ship, sternway, or a parameter the FMU would refuse."""
    with pytest.raises(LinearizeError, match=match):
        linearize(OperatingPoint(**kw), method="python")


@pytest.mark.parametrize("kw", [dict(loads=(0.0, 0.0, 0.0, 2e9), roll_model=3), dict(GM=10.0),
                                dict(loads=(0.0, 1e6, 0.0, 0.0), GM=10.0)], ids=["N_ext-2e9", "GM-10", "GM-10-Y"])
def test_values_at_a_range_edge_take_inner_differences(native_fmu, kw):
    """At N_ext = 2e9 (its maximum) and GM = 10 m the FMU refuses a value beyond: the differences (central and the
    kink detector's) step inwards, one-sided second order. Exact and central B agree within 1e-6 of each row's
    largest entry, and there is no kink."""
    p = OperatingPoint(**kw)
    ex = linearize(p, native_fmu, method="exact")
    ce = linearize(p, native_fmu, method="central")
    assert ex.kinks == [] and ce.kinks == []
    for M in ("A", "B"):
        a, b = getattr(ce, M), getattr(ex, M)
        assert np.max(np.abs(a - b) / (1e-300 + np.max(np.abs(b), axis=1, keepdims=True))) < 1e-6, M


@pytest.mark.parametrize("args, value", [(["--y-ext", "-1e5"], ("Y_ext_N", -1e5)),
                                         (["--x-ext", "-1e5"], ("X_ext_N", -1e5)),
                                         (["--n-ext", "-2.5e6"], ("N_ext_Nm", -2.5e6))])
def test_negative_numbers_in_exponent_form_parse(tmp_path, args, value):
    """argparse reads -1e7 as an option (its negative-number rule knows -5 and -.5): the linearize options that
    take a value get it joined (--y-ext=-1e5)."""
    from shipfmu.cli import main
    j = tmp_path / "lin.json"
    assert main(["linearize", "--method", "python", *args, "--json", str(j)]) == 0
    assert json.loads(j.read_text())["operating_point"]["loads"][value[0]] == value[1]


def test_negative_current_parses_to_its_own_check(capsys):
    from shipfmu.cli import main
    with pytest.raises(SystemExit) as e:
        main(["linearize", "--method", "python", "--current", "-2,90"])
    assert e.value.code == 2
    assert "speed -2 kn must be in" in capsys.readouterr().err  # the option's check, not "expected one argument"


@pytest.mark.parametrize("args, match", [
    (["--richardson"], "richardson is for central differences, and method auto takes exact"),
    (["--richardson", "--method", "exact"], "--richardson is for central differences"),
    (["--method", "python", "--outputs", "r,psi"], "--outputs with --method python"),
    (["--method", "python", "--fmu", "nosuch.fmu"], "--fmu is not used by --method python"),
    (["--inputs", "rudder,rudder"], "inputs name rudder twice"),
    (["--inputs", ""], "--inputs '' names no input"),
    (["--rudder-max", "0"], r"rudder_max = 0 deg must be in \(0, 90\] deg"),
    (["--psi", "400"], r"psi = 400 deg must be in \[-360, 360\] deg"),
    (["--roll-model", "frozen_roll", "--gm", "50"], r"GM = 50.0 m must be in"),
    (["--roll-model", "son_nomoto", "--rudder", "25", "--k-ext", "5e8"], "beyond the model's validity"),
], ids=lambda a: " ".join(a) if isinstance(a, list) else None)
def test_options_that_would_be_ignored_are_refused_in_one_line(native_fmu, capsys, args, match):
    import re
    from shipfmu.cli import main
    fmu = [] if "--method" in args and "python" in args else ["--fmu", str(native_fmu)]
    assert main(["linearize", *fmu, *args]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("shipfmu linearize: error: ") and re.search(match, err[0]), err


def test_no_course_root_is_said_not_raised(native_fmu, capsys):
    """Heeled by K_ext 1e7 (phi 0.197 rad) or about a 60° rudder (rudder_max 90°), the sway-yaw roots are complex:
    the report says course stability is not defined there, in one line, instead of a traceback."""
    from shipfmu.cli import main
    for args in (["--k-ext", "1e7"], ["--rudder-max", "90", "--rudder", "60"]):
        assert main(["linearize", "--fmu", str(native_fmu), *args]) == 0
        out = capsys.readouterr().out
        line = [l for l in out.splitlines() if l.startswith("course stability")]
        assert len(line) == 1 and "not defined here: no real sway-yaw eigenvalue among" in line[0]
    lin = linearize(OperatingPoint(loads=(0.0, 0.0, 1e7, 0.0)), native_fmu)
    assert "error" in lin.as_dict()["course_stability"]


def test_python_method_writes_no_empty_c_d_and_units_and_defaults_are_shown(tmp_path, capsys):
    from shipfmu.cli import main
    d = tmp_path / "csv"
    assert main(["linearize", "--method", "python", "--csv-dir", str(d)]) == 0
    out = capsys.readouterr().out
    assert sorted(f.name for f in d.iterdir()) == ["A.csv", "B.csv", "modes.csv"] and "no C.csv, D.csv" in out
    assert "phi 0 rad, rudder_angle 0 rad, shaft_rpm 70 rpm" in out and "u 7.32959 m/s" in out
    with pytest.raises(SystemExit):
        main(["linearize", "--help"])
    h = " ".join(capsys.readouterr().out.split())
    assert "a straight run (default: 0.0)" in h and "of the steady run (default: 0.0)" in h
    assert "external load N_ext [N.m] (default: 0.0)" in h


def _autopilot():
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parent.parent / "examples" / "autopilot_lqr.py"
    spec = importlib.util.spec_from_file_location("autopilot_lqr", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("args, match", [
    (["--gm", "0"], "GM = 0.0 m must be in"), (["--rpm", "0"], "rpm = 0.0 must be in"),
    (["--rpm", "200"], "rpm = 200.0 must be in"), (["--out", "x.csv"], ".csv is not a figure format"),
    (["--fmu", "PYFMU"], "has no Model Exchange interface"),
], ids=["gm0", "rpm0", "rpm200", "out-csv", "pythonfmu"])
def test_autopilot_example_refuses_in_one_line(native_fmu, tmp_path, capsys, args, match):
    """Before the 1200 s run (--out checked first): one line on stderr, exit 2, no file written."""
    mod = _autopilot()
    if "PYFMU" in args:
        from shipfmu.fmu.build import build
        args = ["--fmu", str(build(tmp_path / "ship.fmu"))]
    fmu = [] if "--fmu" in args else ["--fmu", str(native_fmu)]
    out = [] if "--out" in args else ["--out", str(tmp_path / "ap.png")]
    assert mod.main([*fmu, *out, *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert not (tmp_path / "ap.png").exists()


def test_autopilot_example_warns_where_the_linear_design_does_not_hold(native_fmu, tmp_path, capsys):
    """At 20 rpm (2.1 m/s) the law saturates the rudder and the FMU's heading departs ~9.9° from the linear
    prediction (the doc's bound 0.5°): the example warns, on stderr, and still writes its figure."""
    mod = _autopilot()
    assert mod.main(["--fmu", str(native_fmu), "--rpm", "20", "--out", str(tmp_path / "ap.png")]) == 0
    err = capsys.readouterr().err
    assert "warning: the FMU's heading departs" in err and "beyond the 0.5 deg" in err
    assert "warning: the rudder reached its limit 35 deg" in err
    assert (tmp_path / "ap.png").exists()
    assert mod.departures({"max_heading_difference_to_linear_deg": 0.23, "max_rudder_deg": 17.6},
                          math.radians(35.0)) == []
