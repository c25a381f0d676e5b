"""Exact directional derivatives of the native FMU (docs/NATIVE.md "Directional derivatives").

The C core's forward-mode dual numbers (model/dual.cpp: the physics files compiled again with real = Dual) against
central differences of the double C core with one Richardson extrapolation, at random physically plausible states
and inputs over the roll models, the free surface, the restorings and the wind; the value part against the C build
bit for bit; the branch taken at a kink; then through the built FMU with fmpy (Model Exchange and Co-Simulation, the
seaway's loads by the core's own differences), its refusals, and the ModelStructure's dependencies against the
Jacobian itself.
"""
from __future__ import annotations

import ctypes
import math
import re
import zipfile

import numpy as np
import pytest

from native_helpers import Host, build_once, needs_compiler
from shipfmu.fmu import native
from shipfmu.fmu.variables import INPUTS, OUTPUTS, value_reference as vr

pytestmark = needs_compiler

D = ctypes.c_double
P = ctypes.POINTER(D)
STATES = native.STATES
N_STATES = len(STATES)
KNOWNS = STATES + INPUTS  # the core's KN_* order: the states, then the Real inputs
NK = len(KNOWNS)
CALM = OUTPUTS[:OUTPUTS.index("wave_elevation")]  # ship_calm_outputs: x ... wind_angle_rel
WINDAGE = (500.0, 2400.0, -3.4, 7.0, 183.0)
#: a scale per known (u, v, r, x, y, psi, p, phi, delta, n; rudder, rpm, GM, loads, current, wind, factor)
SCALE = np.array([10, 1, 0.01, 1000, 1000, 1, 0.01, 0.1, 0.1, 100, 0.1, 100, 1, 1e5, 1e6, 1e6, 1e7, 1, 1, 10, 1, 1.0])


def arr(values):
    return (D * len(values))(*values)


@pytest.fixture(scope="module")
def core(tmp_path_factory):
    lib = ctypes.CDLL(str(native.build_core_library(tmp_path_factory.mktemp("core") / "libshipcore.so")))
    lib.ship_test_jvp.argtypes = [P, P, P, P, P, P, P, P]
    lib.ship_test_derivatives.argtypes = [P, P, D, D, D, P, P, P, P, P]
    lib.ship_test_environment.argtypes = [D, D, D, D, P]
    lib.ship_test_calm_outputs.argtypes = [P, P, P, D, P, P]
    return lib


def params(roll=1, fs=0, restoring=1):
    """testhook's model parameters: the FMU's defaults but for roll model, free surface, restoring"""
    return arr([roll, fs, 0.177, 0.0033095, 0.0014893, -0.0046639, -0.0019980, math.radians(35.0), math.radians(5.0),
                0.5, restoring])


def double_core(core, p, k):
    """ẋ and the calm outputs of the double C build at knowns k (the loads the external ones)"""
    env = (D * 4)()
    core.ship_test_environment(k[17], k[18], k[19], k[20], env)
    dx, out = (D * N_STATES)(), (D * len(CALM))()
    core.ship_test_derivatives(p, arr(k[:N_STATES]), k[10], k[11], k[12], arr(k[13:17]), None, env, arr(WINDAGE), dx)
    core.ship_test_calm_outputs(p, arr(WINDAGE), arr(k[:N_STATES]), k[12], env, out)
    return np.array(list(dx) + list(out))


def dual_core(core, p, k, kd):
    dx, dxd, o, od = (D * N_STATES)(), (D * N_STATES)(), (D * len(CALM))(), (D * len(CALM))()
    assert core.ship_test_jvp(p, arr(WINDAGE), arr(k), arr(kd), dx, dxd, o, od) == 0
    return np.array(list(dx) + list(o)), np.array(list(dxd) + list(od))


def plausible(rng, wind=True):
    """u 0.5-12 m/s, v +-2 m/s, r +-0.02 rad/s, phi +-0.3 rad, ...; the inputs within their ranges"""
    return [rng.uniform(0.5, 12), rng.uniform(-2, 2), rng.uniform(-0.02, 0.02), rng.uniform(-1e3, 1e3),
            rng.uniform(-1e3, 1e3), rng.uniform(-3, 3), rng.uniform(-0.02, 0.02), rng.uniform(-0.3, 0.3),
            rng.uniform(-0.6, 0.6), rng.uniform(20, 150),
            rng.uniform(-0.7, 0.7), rng.uniform(-160, 160), rng.uniform(0.1, 2.0), rng.uniform(-1e5, 1e5),
            rng.uniform(-1e5, 1e5), rng.uniform(-1e6, 1e6), rng.uniform(-1e7, 1e7), rng.uniform(0, 2),
            rng.uniform(-3, 3), rng.uniform(2, 25) if wind else 0.0, rng.uniform(-3, 3), 1.0]


def richardson(f, k, j, h):
    """∂f/∂k_j: central differences at h and h/2, one Richardson step; and the same at h/2, h/4 (their
    disagreement says whether a kink lies within h, where no difference quotient is the derivative)"""
    def cd(h):
        kp, km = list(k), list(k)
        kp[j] += h
        km[j] -= h
        return (f(kp) - f(km)) / (2 * h)
    d1, d2, d4 = cd(h), cd(h / 2), cd(h / 4)
    return (4 * d2 - d1) / 3, (4 * d4 - d2) / 3


CONFIGS = [(roll, fs, rest) for roll in (1, 2, 3) for fs in (0, 1) for rest in (1, 2, 3)]


def test_dual_value_is_the_c_build_bit_for_bit(core):
    """The value part of every dual evaluation is the double C core's result, to the last bit (and so the Python
    core's: tests/test_native_core.py), wind on and off, every roll model, free surface and restoring."""
    rng = np.random.default_rng(11)
    for roll, fs, rest in CONFIGS:
        p = params(roll, fs, rest)
        for s in range(20):
            k = plausible(rng, wind=s % 2 == 0)
            kd = rng.normal(size=NK) * SCALE
            v, _ = dual_core(core, p, k, kd)
            c = double_core(core, p, k)
            assert v.tobytes() == c.tobytes(), (roll, fs, rest, np.nonzero(v != c))


def scaled_error(J, R, ok, f0, steps):
    """|J - R|, less the differences' own rounding (16 eps |f_i| / h_j: the quotient of two values each rounded to
    an ulp), relative to R's entry, or, for an entry a million times below its row's largest term (each entry times
    its known's scale: the row's terms in one unit), to a millionth of that term: such an entry is the difference
    of larger ones and is only as exact as they are. Entries where `ok` is false (a kink within the step): 0."""
    terms = np.abs(R) * SCALE[None, :]
    floor = 1e-6 * terms.max(axis=1, keepdims=True) / SCALE[None, :] + 1e-300
    noise = 16 * np.finfo(float).eps * np.abs(f0)[:, None] / steps[None, :]
    return np.where(ok, np.maximum(np.abs(J - R) - noise, 0.0) / np.maximum(np.abs(R), floor), 0.0)


def test_jacobian_matches_richardson_differences_of_the_double_core(core):
    """At 1080 random states and inputs (3 roll models x free surface off/on x 3 restorings, wind on), the Jacobian
    of ẋ and the calm outputs with respect to the 22 knowns: relative error <= 1e-7 (scaled_error) against central
    differences with Richardson extrapolation (step 1e-3 of the known's scale), wherever those are themselves
    consistent to 1e-9 (no kink within the step); at least 99 % of the entries are checked."""
    rng = np.random.default_rng(7)
    checked = total = 0
    for roll, fs, rest in CONFIGS:
        p = params(roll, fs, rest)
        for _ in range(60):
            k = plausible(rng)
            J, R, ok = (np.zeros((N_STATES + len(CALM), NK)) for _ in range(3))
            for j in range(NK):
                kd = np.zeros(NK)
                kd[j] = 1.0
                J[:, j] = dual_core(core, p, k, kd)[1]
                R[:, j], R2 = richardson(lambda kk: double_core(core, p, kk), k, j, 1e-3 * SCALE[j])
                ok[:, j] = np.abs(R[:, j] - R2) <= 1e-9 * np.abs(R[:, j]) + 1e-300
            err = scaled_error(J, R, ok.astype(bool), double_core(core, p, k), 1e-3 * SCALE)
            i, j = np.unravel_index(np.argmax(err), err.shape)
            assert err.max() <= 1e-7, (roll, fs, rest, i, KNOWNS[j], J[i, j], R[i, j])
            checked += int(ok.sum())
            total += ok.size
    assert checked >= 0.99 * total, (checked, total)


def test_one_sided_derivative_at_the_kinks(core):
    """At a kink the derivative is that of the branch taken (docs/MODEL.md "Derivatives at kinks"):
    the steering gear's rate limit reached exactly (δ_c − δ = δ̇_max: sat returns its argument, so ∂δ̇/∂δ_c = 1, the
    left side; just beyond it 0), and U at U_min exactly (max(√(u²+v²), U_min) keeps √: the right side in u)."""
    p = params()
    rate = math.radians(5.0)
    k = plausible(np.random.default_rng(3))
    k[8], k[10] = 0.0, rate  # delta, rudder order: delta_c - delta is the rate limit exactly
    kd = np.zeros(NK)
    kd[10] = 1.0
    _, d = dual_core(core, p, k, kd)
    assert d[8] == 1.0
    f = lambda kk: double_core(core, p, kk)[8]  # noqa: E731
    h = 1e-6
    left = (f(k) - f(k[:10] + [k[10] - h] + k[11:])) / h
    right = (f(k[:10] + [k[10] + h] + k[11:]) - f(k)) / h
    assert left == pytest.approx(1.0, rel=1e-6) and abs(right) < 1e-9
    k = plausible(np.random.default_rng(4))
    k[0], k[1] = 0.5, 0.0  # U = U_min exactly
    kd = np.zeros(NK)
    kd[0] = 1.0
    _, d = dual_core(core, p, k, kd)
    g = lambda kk: double_core(core, p, kk)[:N_STATES]  # noqa: E731
    h = 1e-7
    right = (g(k[:0] + [k[0] + h] + k[1:]) - g(k)) / h
    left = (g(k) - g([k[0] - h] + k[1:])) / h
    assert np.allclose(d[:N_STATES], right, rtol=1e-5, atol=1e-9 * np.abs(right).max())
    assert not np.allclose(d[:N_STATES], left, rtol=1e-5, atol=1e-9 * np.abs(left).max())


# ------------------------------------------------------------------------------------- through the FMU

@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    return build_once(tmp_path_factory)


def der_refs(fmu):
    md = zipfile.ZipFile(fmu).read("modelDescription.xml").decode()
    return [int(re.search(rf'name="der\({s}\)" valueReference="(\d+)"', md).group(1)) for s in STATES]


def set_knowns(h, k):
    h.s.setContinuousStates(arr(k[:N_STATES]), N_STATES)
    h.s.setReal([vr(n) for n in INPUTS], list(k[N_STATES:]))


def fmu_values(h, ders, k):
    set_knowns(h, k)
    dx = (D * N_STATES)()
    h.s.getDerivatives(dx, N_STATES)
    return np.array(list(dx) + h.s.getReal([vr(n) for n in OUTPUTS]))


def fmu_jacobian(h, ders, k):
    set_knowns(h, k)
    unknowns = ders + [vr(n) for n in OUTPUTS]
    known = [vr(n) for n in KNOWNS]
    return np.array([h.s.getDirectionalDerivative(unknowns, [q], [1.0]) for q in known]).T


def me_host(fmu, **params):
    h = Host(fmu, params, me=True)
    h.s.enterContinuousTimeMode()
    return h


def fmu_plausible(rng, wind=True):
    k = plausible(rng, wind)
    k[11] = abs(k[11])  # rpm ahead
    k[21] = rng.uniform(0.3, 0.95)  # the factor is in [0, 1]
    return k


#: the outer differences' steps through the FMU: 1e-3 of the scale, but in x, y, psi, phi, GM and the factor other
#: than the core's own for the seaway (jacobian.c: 0.05 m, 1e-3 rad, 1e-4 rad, 1e-3 m, 1e-3), so that the two
#: difference schemes are independent and the check sees the core's truncation error
FMU_STEPS = 1e-3 * SCALE
FMU_STEPS[[3, 4, 5, 7, 12, 21]] = [0.02, 0.02, 3e-4, 3e-5, 3e-4, 3e-4]


@pytest.mark.parametrize("sea", [0.0, 2.5], ids=["calm", "waves"])
def test_fmu_jacobian_matches_differences(native_fmu, sea):
    """Model Exchange through fmpy: the Jacobian of der(x) and all outputs by fmi2GetDirectionalDerivative against
    Richardson differences of fmi2GetDerivatives / fmi2GetReal at 12 random states and inputs (wind on, current
    on), son_nomoto, calm and in a JONSWAP sea (Hs 2.5 m, 200 components, from 40 deg: the seaway's partials are the
    core's own central differences with one Richardson step): relative error <= 1e-7 (measured: 2e-9 calm, 3e-9 in
    waves), with the x, y, psi columns checked (no kink within the step)."""
    h = me_host(native_fmu, roll_model=2, wave_Hs=sea, wave_Tp=9.0, wave_direction=0.7)
    ders = der_refs(native_fmu)
    rng = np.random.default_rng(21)
    try:
        for _ in range(12):
            k = fmu_plausible(rng)
            J = fmu_jacobian(h, ders, k)
            R, ok = np.zeros_like(J), np.zeros(J.shape, bool)
            for j in range(NK):
                R[:, j], R2 = richardson(lambda kk: fmu_values(h, ders, kk), k, j, FMU_STEPS[j])
                ok[:, j] = np.abs(R[:, j] - R2) <= 1e-8 * np.abs(R[:, j]) + 1e-300
            err = scaled_error(J, R, ok, fmu_values(h, ders, k), FMU_STEPS)
            i, j = np.unravel_index(np.argmax(err), err.shape)
            assert err.max() <= 1e-7, (i, KNOWNS[j], J[i, j], R[i, j])
            assert ok.mean() > 0.97 and ok[:, 3:6].mean() > 0.97
            assert not h.errors()
    finally:
        h.close()


def test_fmu_columns_are_the_core_function_bit_for_bit(native_fmu, core):
    """fmi2GetDirectionalDerivative's columns (Model Exchange, calm water, the FMU's default parameters) are those of
    the core's ship_derivatives_jvp / ship_calm_outputs_jvp called directly, to the last bit."""
    h = me_host(native_fmu)
    ders = der_refs(native_fmu)
    rng = np.random.default_rng(5)
    p = params()
    try:
        for _ in range(10):
            k = fmu_plausible(rng)
            J = fmu_jacobian(h, ders, k)
            for j in range(NK):
                kd = np.zeros(NK)
                kd[j] = 1.0
                _, d = dual_core(core, p, k, kd)
                assert J[:N_STATES + len(CALM), j].tobytes() == d.tobytes(), KNOWNS[j]
    finally:
        h.close()


def test_co_simulation_outputs_hold_and_state_derivatives_follow_the_inputs(native_fmu):
    """Co-Simulation: the outputs at a communication point are those of the step that led there (no feedthrough:
    fmi2GetReal does not move with an input set since), so their derivatives with respect to the inputs are 0;
    der(x) follows the current inputs as fmi2GetReal of der(x) does, and equals its differences; a state as a
    known is refused."""
    h = Host(native_fmu, {"roll_model": 1})
    ders = der_refs(native_fmu)
    try:
        h.run(5.0, rudder=0.2, wind_speed=12.0, current_speed=1.0, wave_height_factor=0.5)
        outs = [vr(n) for n in OUTPUTS]
        for name in INPUTS:
            sens = h.s.getDirectionalDerivative(outs + ders, [vr(name)], [1.0])
            assert all(s == 0.0 for s in sens[:len(outs)]), name
            x0 = h.s.getReal([vr(name)])[0]
            step = 1e-3 * SCALE[KNOWNS.index(name)]
            y0 = np.array(h.s.getReal(outs + ders))
            h.s.setReal([vr(name)], [x0 + step])
            y1 = np.array(h.s.getReal(outs + ders))
            h.s.setReal([vr(name)], [x0 - step])
            ym = np.array(h.s.getReal(outs + ders))
            h.s.setReal([vr(name)], [x0])
            assert np.array_equal(y1[:len(outs)], y0[:len(outs)])
            fd = (y1 - ym)[len(outs):] / (2 * step)
            assert np.allclose(sens[len(outs):], fd, rtol=1e-5, atol=1e-9 * (np.abs(fd).max() + 1e-30)), name
        with pytest.raises(Exception):
            h.s.getDirectionalDerivative(ders, [vr("u")], [1.0])
        assert any("is a state: in Co-Simulation the knowns are the Real inputs" in m for m in h.errors())
    finally:
        h.close()


def test_refusals_are_logged_and_change_nothing(native_fmu):
    """Every bad call: fmi2Error and a log line naming the function and what is wrong; the state is unchanged."""
    ders = der_refs(native_fmu)
    h = Host(native_fmu, me=True, init=False)
    try:
        h.s.setupExperiment(startTime=0.0)
        h.s.enterInitializationMode()
        with pytest.raises(Exception):
            h.s.getDirectionalDerivative(ders, [vr("rudder")], [1.0])
        assert "fmi2GetDirectionalDerivative: not before fmi2ExitInitializationMode" in h.errors()[-1]
        h.s.exitInitializationMode()
        h.s.enterContinuousTimeMode()
        x0 = h.s.getReal([vr(s) for s in STATES])
        cases = [([9999], [vr("rudder")], [1.0], "unknown value reference 9999 is not a variable"),
                 ([vr("rudder")], [vr("rudder")], [1.0], "unknown rudder (value reference"),
                 ([ders[0]], [vr("h_max")], [1.0], "known h_max (value reference"),
                 ([ders[0]], [vr("rudder")], [math.nan], "seed 0 (of rudder) = nan is not finite"),
                 ([ders[0]], [vr("rpm"), vr("rpm")], [1.0, 1.0], "given twice"),
                 ([ders[0]], [12345], [1.0], "known value reference 12345 is not")]
        for unknowns, knowns, seed, says in cases:
            with pytest.raises(Exception):
                h.s.getDirectionalDerivative(unknowns, knowns, seed)
            assert says in h.errors()[-1], (says, h.errors()[-1])
        lib = h.s.dll
        st = lib.fmi2GetDirectionalDerivative(h.s.component, None, 1, None, 0, None, None)
        assert st == 3 and "NULL array with nUnknown = 1" in h.errors()[-1]
        h.s.setReal([vr("GM")], [-1.0])  # an input out of range: refused as fmi2GetDerivatives refuses it
        with pytest.raises(Exception):
            h.s.getDirectionalDerivative([ders[0]], [vr("rudder")], [1.0])
        assert "derivatives refused: input GM = -1.0" in h.errors()[-1]
        h.s.setReal([vr("GM")], [0.3])
        assert h.s.getReal([vr(s) for s in STATES]) == x0
        assert h.s.getDirectionalDerivative([ders[8]], [vr("rudder")], [2.0]) == [2.0]  # δ̇ = δ_c − δ unsaturated
    finally:
        h.close()


# ------------------------------------------------------------------------------------- the sparsity

def declared(fmu):
    """{unknown value reference: set of known value references} of the native ModelStructure's Outputs and
    Derivatives"""
    md = zipfile.ZipFile(fmu).read("modelDescription.xml").decode()
    index_vr = {i + 1: int(v) for i, v in enumerate(re.findall(r'<ScalarVariable name="[^"]*" valueReference="(\d+)"',
                                                               md))}
    out = {}
    for block in ("Outputs", "Derivatives"):
        body = re.search(rf"<{block}>(.*?)</{block}>", md, re.S).group(1)
        for i, deps in re.findall(r'<Unknown index="(\d+)" dependencies="([^"]*)"', body):
            out[index_vr[int(i)]] = {index_vr[int(d)] for d in deps.split()}
    return out


@pytest.mark.parametrize("roll", [1, 2, 3], ids=["sohn_kim", "son_nomoto", "frozen"])
def test_model_structure_is_the_jacobian_s_pattern(native_fmu, roll):
    """Every nonzero of the exact Jacobian (Model Exchange: der(x) and the outputs by the states and inputs) is
    declared in the ModelStructure, at random states and inputs with the wind on and off and the waves on and off;
    and, over the three roll models together (test_every_declared_dependency_is_used), every declared one is
    nonzero somewhere."""
    dec = declared(native_fmu)
    ders = der_refs(native_fmu)
    unknowns = ders + [vr(n) for n in OUTPUTS]
    rng = np.random.default_rng(roll)
    for sea in (0.0, 2.5):
        # waves from 40 deg off north: long-crested waves from ahead would see no y
        h = me_host(native_fmu, roll_model=roll, wave_Hs=sea, wave_Tp=9.0, wave_direction=0.7)
        try:
            for s in range(6):
                J = fmu_jacobian(h, ders, fmu_plausible(rng, wind=s % 2 == 0))
                for i, u in enumerate(unknowns):
                    for j, q in enumerate(KNOWNS):
                        if J[i, j] != 0.0:
                            assert vr(q) in dec[u], (u, q, J[i, j])
                        if J[i, j] != 0.0:
                            USED.add((u, vr(q)))
        finally:
            h.close()


USED: set = set()


def test_every_declared_dependency_is_used(native_fmu):
    """(after the three roll models above) no declared dependency is zero everywhere"""
    if len(USED) == 0:
        pytest.skip("runs after test_model_structure_is_the_jacobian_s_pattern")
    dec = declared(native_fmu)
    unused = sorted((u, k) for u, ks in dec.items() for k in ks if (u, k) not in USED)
    names = {vr(n): n for n in KNOWNS + OUTPUTS}
    names.update({d: f"der({s})" for d, s in zip(der_refs(native_fmu), STATES)})
    assert not [(names[u], names[k]) for u, k in unused]


# ------------------------------------------------------------------------------------- a host that uses them

def test_cvode_with_the_exact_jacobian_needs_fewer_right_hand_sides(native_fmu):
    """benchmarks/bench_jacobian.py's CVode (fmpy's SUNDIALS, BDF, dense) over 300 s of the turning circle with wind
    and current: with the exact Jacobian no right-hand side goes into difference quotients, so the total is
    smaller than with CVode's own (measured: 440 against 490, docs/PERFORMANCE.md); the two runs end within 20 times
    the solver's tolerance (rtol |x| + atol) of each other (measured 4.6: the global error of two runs of one
    tolerance). No timing is asserted."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).parents[1] / "benchmarks" / "bench_jacobian.py"
    spec = importlib.util.spec_from_file_location("bench_jacobian", path)
    bj = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bj)
    dq, ex = bj.run(str(native_fmu), False, 300.0, 1e-6), bj.run(str(native_fmu), True, 300.0, 1e-6)
    assert ex["rhs_dq"] == 0 and ex["jac_fmu"] == ex["jac"] > 0 and dq["rhs_dq"] == 10 * dq["jac"]
    assert ex["rhs_fmu"] < dq["rhs_fmu"]
    scale = 1e-6 * (np.abs(dq["x"]) + dq["nominal"])
    assert np.max(np.abs(ex["x"] - dq["x"]) / scale) < 20.0


@pytest.mark.skipif(native.system_cc() is None, reason="needs a system C compiler")
def test_adjoint_is_the_transpose_of_the_directional_columns(tmp_path):
    """ship_adjoint (vᵀJ; no FMI 2 function reaches it, an FMI 3 layer's fmi3GetAdjointDerivative will) equals vᵀ
    times ship_directional's columns over the 22 knowns and every unknown (tests/c/adjoint_check.c, the FMU's
    sources linked into one program), to rounding; a NULL result refused."""
    import subprocess
    from pathlib import Path
    src = native._sources_dir(tmp_path / "sources")
    cc = native.system_cc()
    obj = tmp_path / "dual.o"
    subprocess.run([cc, *native.CXXFLAGS, "-c", "-I", str(src), str(src / native.CXX_SOURCES[0]), "-o", str(obj)],
                   check=True, capture_output=True, text=True)
    exe = tmp_path / "adjoint_check"
    test_c = Path(__file__).parent / "c" / "adjoint_check.c"
    subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-I", str(src), "-I", str(src / "fmi2"), "-I",
                    str(native.fmi_headers()), *[str(src / f) for f in native.C_SOURCES], str(test_c), str(obj),
                    "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    worst = float(re.search(r"worst (\S+)", out.stdout).group(1))
    assert worst < 1e-14, out.stdout  # measured 0 (the same columns, summed in the same order)
    assert "null -1" in out.stdout and "test: NULL array with nUnknown = 42, nKnown = 22" in out.stdout
