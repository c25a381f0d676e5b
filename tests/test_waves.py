"""The seaway (issue 23, docs/MODEL.md §14): the sea itself, the wave loads and the motions they cause,
checked through the Python core and through both built FMUs."""
from __future__ import annotations

import ctypes
import math
import struct

import numpy as np
import pytest

from fmihost import Host
from shipfmu.fmu.variables import VARIABLES
from shipfmu.model.data import SR108
from shipfmu.model.dynamics import derivatives
from shipfmu.model.simulator import Setup, Simulator
from shipfmu.model import waves
from shipfmu.model.waves import S_jonswap, elevation, sea_components

DEG = math.pi / 180.0
G = SR108.g
trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy 2 renamed it


def bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", x))[0]


def native(tmp_path_factory):
    from native_helpers import REASON, build_once
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    return build_once(tmp_path_factory)


# ----------------------------------------------------------------------------------------------- the sea
def test_calm_water_is_todays_run_to_the_bit():
    """wave_Hs = 0 (the default) leaves every other wave parameter without effect: the same doubles as a run
    that never heard of waves, and every wave output 0."""
    runs = []
    for setup in (Setup(), Setup(wave_Hs=0.0, wave_Tp=6.0, wave_spectrum=0, wave_seed=77, wave_spreading=4.0,
                                 wave_components=3, wave_direction=1.0, wave_gamma=7.0)):
        sim = Simulator(setup, rudder=35 * DEG)
        rows = []
        for _ in range(50):
            sim.advance(2.0)
            rows.append(sim.outputs())
        runs.append(rows)
    assert runs[0] == runs[1]
    assert all(runs[0][-1][k] == 0.0 for k in waves_outputs())


def waves_outputs():
    return ("wave_elevation", "X_wave", "Y_wave", "K_wave", "N_wave", "X_drift", "Y_drift", "N_drift", "heave", "pitch")


@pytest.mark.parametrize("gamma", (1.0, 3.3, 7.0))
def test_jonswap_holds_Hs(gamma):
    """The JONSWAP density of waves.S_jonswap (DNV-RP-C205's A_γ = 1 − 0.287 ln γ) integrates to m₀ = Hs²/16
    within DNV's stated 1-2 % for γ up to 7 (γ = 1, Pierson–Moskowitz: exactly)."""
    Hs, Tp = 4.0, 10.0
    w = np.linspace(0.05, 12.0, 200_001)
    m0 = trapezoid([S_jonswap(x, Hs, Tp, gamma) for x in w], w)
    assert m0 == pytest.approx(Hs * Hs / 16, rel=0.002 if gamma == 1.0 else 0.02)


@pytest.mark.parametrize("spectrum, seed, n", [(1, 1, 200), (1, 12345, 37), (2, 9, 256), (1, 2**31 - 1, 1)])
def test_components_hold_Hs_exactly(spectrum, seed, n):
    """Σ a²/2 = Hs²/16 (4√m₀ = Hs, the normalisation), the frequencies one per bin of [0.5, 4] ω_p, phases in
    [0, 2π), wave numbers deep water."""
    Hs, Tp = 3.0, 9.0
    sea = sea_components(spectrum, Hs, Tp, 3.3, 0.3, 0.0, seed, n, G)
    assert len(sea.omega) == n
    assert sum(a * a for a in sea.a) / 2 == pytest.approx(Hs * Hs / 16, rel=1e-12)
    wp = 2 * math.pi / Tp
    edges = np.linspace(0.5 * wp, 4.0 * wp, n + 1)
    assert all(edges[i] <= w <= edges[i + 1] for i, w in enumerate(sea.omega))
    assert all(0.0 <= e < 2 * math.pi for e in sea.eps)
    for w, kc, ks in zip(sea.omega, sea.kc, sea.ks):
        assert math.hypot(kc, ks) == pytest.approx(w * w / G, rel=1e-12)


def test_regular_wave_is_one_component():
    """wave_spectrum 0: a = H/2 at ω = 2π/T from the given direction, a crest at the origin at t = 0."""
    sea = sea_components(0, 2.0, 8.0, 3.3, 90 * DEG, 5.0, 3, 200, G)
    assert sea.a == (1.0,) and sea.omega == (2 * math.pi / 8.0,)
    assert sea.chi[0] == pytest.approx(270 * DEG)  # from the East, travelling West
    assert elevation(sea, 0.0, 0.0, 0.0) == 1.0
    lam = 2 * math.pi * G / sea.omega[0] ** 2
    assert elevation(sea, 0.0, 0.0, -lam / 2) == pytest.approx(-1.0)  # a trough half a wavelength down-wave


@pytest.mark.parametrize("s", (1.0, 4.0, 15.0))
def test_spreading_has_the_cos_2s_shape(s):
    """Directions drawn from D(θ) ∝ cos^{2s}(θ/2): the circular mean E[cos θ] is s/(s+1) (Longuet-Higgins et al.
    1963) and E[cos 2θ] is s(s−1)/((s+1)(s+2)); over 40 seeds × 256 components, within 4 standard errors."""
    d0 = 30 * DEG
    th = []
    for seed in range(40):
        sea = sea_components(1, 3.0, 9.0, 3.3, d0, s, seed, 256, G)
        th += [((c - math.pi - d0 + math.pi) % (2 * math.pi)) - math.pi for c in sea.chi]
    th = np.array(th)
    for k, want in ((1, s / (s + 1)), (2, s * (s - 1) / ((s + 1) * (s + 2)))):
        c = np.cos(k * th)
        assert abs(c.mean() - want) < 4 * c.std() / math.sqrt(len(c)), (k, c.mean(), want)
    assert sea_components(1, 3.0, 9.0, 3.3, d0, 0.0, 5, 50, G).chi == (d0 + math.pi,) * 50  # long-crested


def test_the_record_has_no_repeat_period():
    """Random frequencies within the bins: the record one grid period 2π/Δω later is another record
    (a harmonic grid would repeat exactly: correlation 1)."""
    Tp, n = 10.0, 100
    sea = sea_components(1, 3.0, Tp, 3.3, 0.0, 0.0, 4, n, G)
    period = 2 * math.pi / ((4.0 - 0.5) * 2 * math.pi / Tp / n)
    t = np.arange(0.0, 1800.0, 0.5)
    a = np.array([elevation(sea, x, 0.0, 0.0) for x in t])
    b = np.array([elevation(sea, x + period, 0.0, 0.0) for x in t])
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.3


def test_draws_are_splitmix64():
    """The generator is SplitMix64 (Steele, Lea & Flood 2014): its published first outputs from seed 0."""
    state, out = 0, []
    for _ in range(3):
        state, u = waves.splitmix64(state)
        out.append(u)
    # 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F from seed 0, as doubles (z >> 11) / 2**53
    assert out == [(z >> 11) / 2**53 for z in (0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F)]


# ---------------------------------------------------------------------------------------- through the FMUs
SEAS = {
    "regular": dict(wave_spectrum=0, wave_Hs=2.0, wave_Tp=9.0, wave_direction=200 * DEG),
    "jonswap_short_crested": dict(wave_spectrum=1, wave_Hs=4.0, wave_Tp=10.0, wave_direction=60 * DEG,
                                  wave_spreading=5.0, wave_components=120, wave_seed=7),
    "pierson_moskowitz": dict(wave_spectrum=2, wave_Hs=3.0, wave_Tp=8.0, wave_direction=300 * DEG, wave_components=60),
}


@pytest.mark.parametrize("sea", sorted(SEAS))
def test_both_fmus_agree_to_the_bit_in_waves(fmu, tmp_path_factory, sea):
    """A 35° turn through head, beam and following seas with the free-surface correction on: the pythonfmu and
    the native FMU give the same doubles at every communication point, every output."""
    out = []
    for f in (fmu, native(tmp_path_factory)):
        host = Host(f, dict(SEAS[sea], rudder=35 * DEG, free_surface=True, GM=0.5))
        try:
            out.append([host.run(2.0, h=0.5) for _ in range(40)])
            assert not host.errors()
        finally:
            host.close()
    assert out[0] == out[1]
    assert out[0][-1]["wave_elevation"] != 0.0 and out[0][-1]["heave"] != 0.0


def test_model_exchange_derivatives_carry_the_waves_exactly(tmp_path_factory):
    """Model Exchange: der(u, v, r, p) at a state and time are the Python core's with the wave loads at that
    time and place (Simulator.loads_now), to the bit; they change with time at a fixed state."""
    params = dict(SEAS["jonswap_short_crested"], GM=0.5)
    host = Host(native(tmp_path_factory), params, me=True)
    try:
        s = host.s
        s.newDiscreteStates()
        s.enterContinuousTimeMode()
        sim = Simulator(Setup(**{k: v for k, v in params.items() if k != "GM"}), GM=0.5)
        x = [7.0, 0.3, 0.002, 120.0, -40.0, 0.7, 0.01, 0.05, 0.0, 70.0]
        ders = [len(VARIABLES) + i for i in range(10)]
        seen = []
        for t in (0.0, 13.7, 1000.25):
            s.setTime(t)
            s.setContinuousStates((ctypes.c_double * 10)(*x), 10)
            got = s.getReal(ders)
            sim.state, sim.t = list(x), t
            want = derivatives(sim.model, x, 0.0, 70.0, 0.5, sim.loads_now())
            assert [bits(a) for a in got] == [bits(b) for b in want], t
            seen.append(got[1])
        assert len(set(seen)) == 3
        assert not host.errors()
    finally:
        host.close()


def test_elevation_statistics_through_the_native_fmu(tmp_path_factory):
    """Three hours of a JONSWAP sea at a moored ship (a spring and damper on G, set by the host as X_ext, Y_ext,
    holds it within metres of the origin against the drift): 4σ of wave_elevation within 3 % of Hs, and the Welch
    spectrum's peak at 1/Tp (the S⁴-weighted peak frequency within 3 %, the energy of the peak band within 10 %)."""
    from scipy.signal import welch
    Hs, Tp, h = 3.0, 9.0, 0.5
    k, c = 1e5, 3e6  # [N/m], [N s/m]: about critical damping of the ship's 2.2e7 kg
    host = Host(native(tmp_path_factory), dict(wave_Hs=Hs, wave_Tp=Tp, wave_direction=30 * DEG, rpm=0.0,
                                               start_steady=False, u0=0.0, roll_model=3))
    names = [VR[n] for n in ("x", "y", "psi", "u", "v", "wave_elevation")]
    try:
        z = []
        for _ in range(int(3 * 3600 / h)):
            x, y, psi, u, v, zeta = host.s.getReal(names)
            cp, sp = math.cos(psi), math.sin(psi)
            FN = -k * x - c * (u * cp - v * sp)
            FE = -k * y - c * (u * sp + v * cp)
            host.set("X_ext", FN * cp + FE * sp)
            host.set("Y_ext", -FN * sp + FE * cp)
            host.step(h)
            z.append(host.s.getReal([VR["wave_elevation"]])[0])
        assert math.hypot(*host.s.getReal([VR["x"], VR["y"]])) < 10.0
    finally:
        host.close()
    z = np.array(z)
    assert 4 * z.std() == pytest.approx(Hs, rel=0.03)
    # the highest bin of a record of 200 lines scatters by ±8 mHz from seed to seed: Young's (1995) peak
    # frequency, weighted by S⁴, is the robust reading; and the energy around the peak is the spectrum's
    f, P = welch(z, fs=1 / h, nperseg=512)
    fp = np.sum(f * P ** 4) / np.sum(P ** 4)
    assert fp == pytest.approx(1 / Tp, rel=0.03)
    band = (f > 0.8 / Tp) & (f < 1.25 / Tp)
    want = np.array([2 * math.pi * S_jonswap(2 * math.pi * x, Hs, Tp, 3.3) for x in f[band]])
    assert trapezoid(P[band], f[band]) == pytest.approx(trapezoid(want, f[band]), rel=0.10)


VR = {v.name: i for i, v in enumerate(VARIABLES)}


def linear_roll_response(omega: float, beta: float, H: float, GM: float, rpm: float) -> complex:
    """φ̂ per the regular wave of height H [m] from the model's own equations: the right-hand side linearised
    (central differences) about the straight run at `rpm`, forced by the database's first-order loads at
    (ω, β) — (iω − A) x̂ = B F̂ over (u, v, r, p, φ)."""
    setup = Setup()
    sim = Simulator(setup, rpm=rpm, GM=GM)
    model = sim.model
    x0 = list(sim.state)
    idx = (0, 1, 2, 6, 7)
    def f(x, loads=(0.0, 0.0, 0.0, 0.0)):
        d = derivatives(model, x, 0.0, rpm, GM, loads)
        return np.array([d[i] for i in idx])
    A = np.zeros((5, 5))
    for j, i in enumerate(idx):
        e = 1e-6 * max(1.0, abs(x0[i]))
        xp, xm = list(x0), list(x0)
        xp[i] += e
        xm[i] -= e
        A[:, j] = (f(xp) - f(xm)) / (2 * e)
    B = np.zeros((5, 4))
    for j in range(4):
        L = [0.0] * 4
        L[j] = 1e6
        B[:, j] = (f(x0, L) - f(x0)) / 1e6
    # the loads the FMU applies: the database's, with the model's added masses (waves.wave_rows at the relative
    # heading β of a ship heading North, arm = KG − d)
    arm = (SR108.KM - GM) - SR108.d
    sea = sea_components(0, H, 2 * math.pi / omega, 3.3, beta + math.pi, 0.0, 1, 1, G)
    row = waves.wave_rows(sea, 0.0, arm)[0]
    Hx, Hy, Hk, Hn = (complex(row[2 * k], row[2 * k + 1]) for k in range(4))
    F = (H / 2) * np.array([Hx, Hy, Hk - arm * Hy, Hn])
    xh = np.linalg.solve(1j * omega * np.eye(5) - A, B @ F)
    return xh[4], np.linalg.eigvals(A)


@pytest.mark.parametrize("T", (8.0, 12.0, 16.0))
def test_roll_in_regular_beam_waves_is_the_linear_response(tmp_path_factory, T):
    """Regular beam waves (from port) at 3 m/s: the roll amplitude at the wave frequency, read off the native FMU
    against the elevation at the ship (the phase the ship meets), is the linear response computed from the
    same excitation and the model's own equations, within 10 % (measured in docs/VALIDATION.md). The host holds the ship beam-on without a rudder
    (whose forces at the wave frequency would roll it too): the external loads cancel the mean drift
    (Y_ext = −Y_drift) and a slow yaw moment steers (N_ext = −N_drift − 1e9 ψ_f − 1e11 r_f, ψ_f and r_f the
    heading and yaw rate low-passed over 30 s, SR-108 being course-unstable)."""
    H, GM, rpm = 1.0, 0.5, 30.0
    want, _ = linear_roll_response(2 * math.pi / T, 90 * DEG, H, GM, rpm)
    got, zeta = beam_sea_roll(native(tmp_path_factory), T, H, GM, rpm)
    assert zeta == pytest.approx(H / 2, rel=0.02)
    assert got == pytest.approx(abs(want), rel=0.10), (got, abs(want))


def beam_sea_roll(f, T: float, H: float, GM: float, rpm: float, duration: float = 600.0, h: float = 0.1):
    """The roll amplitude [rad] at the wave frequency in regular beam waves from port (the ship held beam-on as in
    the test above), and the elevation amplitude the ship meets."""
    omega = 2 * math.pi / T
    host = Host(f, dict(wave_spectrum=0, wave_Hs=H, wave_Tp=T, wave_direction=270 * DEG, rpm=rpm, GM=GM))
    rows, psi_f, r_f = [], 0.0, 0.0
    try:
        for _ in range(int(duration / h)):
            Yd, Nd, psi, r = host.s.getReal([VR["Y_drift"], VR["N_drift"], VR["psi"], VR["r"]])
            psi_f += (psi - psi_f) * h / 30.0
            r_f += (r - r_f) * h / 30.0
            host.set("Y_ext", -Yd)
            host.set("N_ext", max(-2e9, min(2e9, -Nd - 1e9 * psi_f - 1e11 * r_f)))
            host.step(h)
            rows.append(host.s.getReal([VR["phi"], VR["wave_elevation"], VR["psi"]]))
    finally:
        host.close()
    rows = np.array(rows)
    t = h * np.arange(1, len(rows) + 1)
    assert abs(rows[:, 2]).max() < 5 * DEG
    keep = t > duration / 3
    z = rows[:, 1]
    zq = np.gradient(z, h) / omega
    cols = [z, zq, np.ones_like(t)]
    for wn in np.linspace(0.15, 0.7, 12):  # soak up the free roll at the natural frequency, wherever it is
        cols += [np.cos(wn * t), np.sin(wn * t)]
    c, *_ = np.linalg.lstsq(np.column_stack(cols)[keep], rows[keep, 0], rcond=None)
    return math.hypot(c[0], c[1]) * (H / 2), np.abs(z[keep]).max()


@pytest.mark.parametrize("GM, T", [(3.0, 30.0), (1.0, 30.0)])
def test_roll_in_long_beam_waves_follows_the_wave_slope(tmp_path_factory, GM, T):
    """In waves much longer than the ship (λ = 8 L) a floating body heels with the wave slope: at low speed
    (20 rpm) the roll amplitude is the slope ka times the one-degree-of-freedom dynamic factor
    1/(1 − (ω/ω_φ)²), ω_φ² = ρg∇GM/(I_x + J_x), within 10 % (measured −4.4 %, −4.6 %). This holds only because
    the database's diffraction is given the manoeuvring model's own added masses (the model's roll-sway coupling
    m_y l_y is four times the hull's: without the correction the roll was 2.6 times the slope at GM 3 m; at speed
    the hull's lift on the orbital sway velocity adds more, docs/MODEL.md §14.3)."""
    from shipfmu.model.data import SR108_COEFFICIENTS as c
    H = 2.0
    omega = 2 * math.pi / T
    k = omega * omega / G
    I = (c.I_x + c.J_x) * 0.5 * SR108.rho * SR108.L ** 5
    w_phi2 = SR108.rho * G * SR108.nabla * GM / I
    want = k * (H / 2) / abs(1.0 - omega * omega / w_phi2)
    got, zeta = beam_sea_roll(native(tmp_path_factory), T, H, GM, rpm=20.0, duration=900.0)
    assert zeta == pytest.approx(H / 2, rel=0.02)
    assert got == pytest.approx(want, rel=0.10), (math.degrees(got), math.degrees(want))


def autopilot_run(f, params, hours: float, h: float = 0.5, psi_ref: float = 0.0):
    """Steer psi_ref with a PID autopilot (δ = −2 e − 40 s·r − 0.01/s ∫e, e = ψ − ψ_ref, ±35°); the outputs at
    every step."""
    host = Host(f, params)
    rows, ie = [], 0.0
    try:
        for _ in range(int(hours * 3600 / h)):
            o = host.s.getReal([VR["psi"], VR["r"]])
            e = o[0] - psi_ref
            ie += e * h
            host.set("rudder", max(-35 * DEG, min(35 * DEG, -2.0 * e - 40.0 * o[1] - 0.01 * ie)))
            host.step(h)
            rows.append(host.s.getReal([VR[n] for n in ("x", "y", "psi", "Y_wave", "Y_drift", "X_wave", "X_drift")]))
    finally:
        host.close()
    return np.array(rows)


def drift_integral(Hs, Tp, gamma, beta, q=9):
    """2 ∫ S(ω) D(ω, β) dω over [0.5, 4] ω_p with S normalised to Hs there (the FMU's normalisation) and D the
    database's drift (row quantity q) interpolated linearly in ω."""
    tab = waves.table()
    wp = 2 * math.pi / Tp
    w = np.linspace(0.5 * wp, 4.0 * wp, 20001)
    S = np.array([S_jonswap(x, Hs, Tp, gamma) for x in w])
    S *= (Hs * Hs / 16) / trapezoid(S, w)
    j = int(round(beta / tab.dbeta))
    D = np.interp(w, tab.omega, [c[q] for c in tab.rows[j]])
    return 2 * trapezoid(S * D, w)


def test_mean_sway_drift_in_beam_seas_is_the_spectral_integral(tmp_path_factory):
    """A ship held on North by its autopilot in long-crested beam seas from the West (β = 90°): the mean sway
    drift force over an hour is 2 ∫ S D_Y dω of the database within 5 %, the mean of the whole sway wave load
    within 10 % (it adds the first-order load's mean over the ship's own sway, docs/MODEL.md §14.5), and the ship
    drifts down-wave (East) of the course it steers."""
    Hs, Tp = 3.0, 9.0
    rows = autopilot_run(native(tmp_path_factory), dict(wave_Hs=Hs, wave_Tp=Tp, wave_direction=270 * DEG, rpm=50.0),
                         hours=1.0)
    want = drift_integral(Hs, Tp, 3.3, 90 * DEG)
    assert want > 0
    assert rows[:, 4].mean() == pytest.approx(want, rel=0.05)
    assert rows[:, 3].mean() == pytest.approx(want, rel=0.10)
    # pushed East, to starboard of the heading steered: the track's sideways part in the ship's axes grows
    dx, dy, psi = np.diff(rows[:, 0]), np.diff(rows[:, 1]), rows[1:, 2]
    side = np.cumsum(dy * np.cos(psi) - dx * np.sin(psi))
    assert side[-1] > 0.0 and side[-1] > side[len(side) // 2] > 0.0
    assert rows[-1, 1] > 0.0


def test_waves_from_port_mirror_waves_from_starboard(tmp_path_factory):
    """Long-crested beam-to-bow-quartering seas from port and from starboard of a ship straight ahead: the
    motions mirror (y, ψ, φ, v, r change sign), the surge and heave are the same (to rounding)."""
    f = native(tmp_path_factory)
    out = []
    for d in (300 * DEG, 60 * DEG):
        host = Host(f, dict(wave_Hs=3.0, wave_Tp=9.0, wave_direction=d, wave_components=80))
        try:
            out.append([host.run(5.0, h=0.5) for _ in range(40)])
        finally:
            host.close()
    for a, b in zip(*out):
        for k in ("x", "u", "X_wave", "heave", "pitch", "wave_elevation"):
            assert a[k] == pytest.approx(b[k], rel=1e-6, abs=1e-6 * (abs(a[k]) + 1.0)), k
        for k in ("y", "psi", "phi", "v", "r", "Y_wave", "K_wave", "N_wave", "Y_drift", "N_drift"):
            assert a[k] == pytest.approx(-b[k], rel=1e-6, abs=1e-9 * (abs(a[k]) + 1.0)), k
    assert abs(out[0][-1]["phi"]) > 0.1 * DEG


@pytest.mark.parametrize("params, text", [
    (dict(wave_Hs=12.0, wave_Tp=8.0), "parameter wave_Hs = 12.0 m with wave_Tp = 8.0 s is steeper than waves can be: "
                                      "2 pi Hs/(g Tp^2) = 0.12 above 0.0667 (DNV-RP-C205 3.5.5.4)"),
    (dict(wave_spectrum=0, wave_Hs=15.0, wave_Tp=7.0), "H/lambda = 0.196 above 0.143 (regular waves break at 1/7)"),
    (dict(wave_components=257, wave_Hs=1.0), "parameter wave_components = 257 must be in [1, 256]"),
    (dict(wave_Hs=-1.0), "parameter wave_Hs = -1.0 m must be in [0, 20] m"),
    (dict(wave_spectrum=3, wave_Hs=1.0), "parameter wave_spectrum = 3 must be in [0, 2]"),
])
def test_an_impossible_sea_is_refused_with_its_reason(any_fmu, params, text):
    """A sea steeper than waves can be, or out of range, is refused at initialisation with a log line that
    names the variable and value: no run starts."""
    from shipfmu.tools.drivers import FMURefused, Stepper
    with pytest.raises(FMURefused) as e:
        Stepper(any_fmu, params)
    assert text in str(e.value) + " ".join(e.value.messages)


def test_the_sea_lives_in_the_fmu_state(any_fmu):
    """An FMU state taken in waves and restored (in the same instance, and serialised into a fresh one with
    other parameters) goes on to the bit: the sea is rebuilt from the parameters the state carries, the time
    is the state's."""
    params = dict(SEAS["jonswap_short_crested"], wave_components=40)
    a = Host(any_fmu, params, name="a")
    a.run(20.0, h=0.5, rudder=20 * DEG)
    state = a.s.getFMUstate()
    blob = a.s.serializeFMUstate(state)
    ref = [a.run(1.0, h=0.5) for _ in range(10)]
    a.run(7.0, h=0.5, rudder=-0.3)
    a.s.setFMUstate(state)
    a.t = 20.0
    assert [a.run(1.0, h=0.5) for _ in range(10)] == ref
    fresh = Host(any_fmu, dict(wave_Hs=1.0, wave_seed=99), name="fresh")
    fresh.s.setFMUstate(fresh.s.deSerializeFMUstate(blob))
    fresh.t = 20.0
    assert [fresh.run(1.0, h=0.5) for _ in range(10)] == ref
    assert not a.errors() and not fresh.errors()
    a.close()
    fresh.close()


@pytest.mark.parametrize("k", range(6))
def test_any_sea_in_range_runs_finite_in_both_fmus_alike(fmu, tmp_path_factory, k):
    """Random seas across every parameter's range (spectrum, Hs up to the steepness limit, Tp, γ, direction,
    spreading to 100, seed, 1-256 components) on a turning ship: both FMUs give the same doubles, every output
    finite, or both refuse the same step with the same reason."""
    import random
    from shipfmu.fmu.variables import steepness_limit
    rnd = random.Random(k)
    sp = rnd.choice((0, 1, 2))
    Tp = rnd.uniform(3.0, 30.0)
    Hs = min(rnd.uniform(0.01, 20.0), 0.99 * steepness_limit(sp, Tp) * 9.81 * Tp * Tp / (2 * math.pi))
    params = dict(wave_spectrum=sp, wave_Hs=Hs, wave_Tp=Tp, wave_gamma=rnd.uniform(1.0, 10.0),
                  wave_direction=rnd.uniform(-4 * math.pi, 4 * math.pi), wave_spreading=rnd.choice((0.0, rnd.uniform(0, 100))),
                  wave_seed=rnd.randrange(2**31), wave_components=rnd.choice((1, 2, 17, 200, 256)),
                  rudder=rnd.uniform(-0.6, 0.6), roll_model=rnd.choice((1, 2, 3)), GM=rnd.uniform(0.3, 3.0))
    runs = []
    for f in (fmu, native(tmp_path_factory)):
        h = Host(f, params)
        rows, refused = [], None
        try:
            for _ in range(15):
                try:
                    rows.append(h.run(2.0, h=0.5))
                except Exception:
                    refused = [m for m in h.errors()][-1:]
                    break
        finally:
            h.close()
        runs.append((rows, refused))
    assert runs[0] == runs[1]
    assert all(math.isfinite(v) for row in runs[0][0] for v in row.values())


def test_model_exchange_in_waves_through_fmpy_cvode(tmp_path_factory):
    """fmpy's CVode integrates the native FMU's Model Exchange interface in a regular beam sea: the roll it finds
    is the Co-Simulation's within 5 % of its amplitude (measured 3.5 %, 2.6 % with h_max 0.01 s: the two integrate
    the same equations, CS with the position held over each substep and the table read at the heading rounded to
    0.5°, and the course-unstable ship, unsteered, yaws 9° in two minutes on either)."""
    from fmpy import simulate_fmu
    f = str(native(tmp_path_factory))
    p = dict(wave_spectrum=0, wave_Hs=2.0, wave_Tp=10.0, wave_direction=270 * DEG, rpm=40.0, GM=0.5)
    me = simulate_fmu(f, fmi_type="ModelExchange", solver="CVode", stop_time=120.0, output_interval=0.5,
                      start_values=p, output=["phi", "Y_wave"], relative_tolerance=1e-8)
    cs = simulate_fmu(f, fmi_type="CoSimulation", stop_time=120.0, output_interval=0.5, start_values=p,
                      output=["phi", "Y_wave"])
    amp = abs(cs["phi"]).max()
    assert amp > 0.05 * DEG
    assert abs(me["phi"] - cs["phi"]).max() < 0.05 * amp
    assert abs(me["Y_wave"] - cs["Y_wave"]).max() < 0.05 * abs(cs["Y_wave"]).max()


def test_the_c_cores_wave_constants_are_the_pythons():
    """ship.h's wave constants are waves.py's (the twin's arithmetic depends on them)."""
    import re
    from pathlib import Path
    h = (Path(__file__).resolve().parents[1] / "fmu_src" / "native" / "model" / "ship.h").read_text()
    def define(name):
        return re.search(rf"#define {name} (\S+)", h).group(1)
    assert int(define("WAVE_MAX_COMPONENTS")) == waves.MAX_COMPONENTS
    assert float(define("WAVE_OMEGA_LO")) == waves.OMEGA_LO and float(define("WAVE_OMEGA_HI")) == waves.OMEGA_HI
    assert int(define("WAVE_SPREAD_TRIES")) == waves.SPREAD_TRIES
    assert int(define("WAVE_NQ")) == waves.NQ
    assert float(define("WAVE_SMALL_PHASE")) == waves.SMALL_PHASE
    assert float(define("WAVE_FAST_TRIG_MAX")) == waves.FAST_TRIG_MAX
    assert re.search(r"#define WAVE_PSI_QUANTUM \(0\.5 \* \(SHIP_PI / 180\.0\)\)", h)
    assert waves.PSI_QUANTUM == 0.5 * (math.pi / 180.0)


def test_own_sine_and_cosine_are_libms_to_one_ulp():
    """waves.sincos (the phases' sine and cosine in both cores) within 2.3e-16 of libm over |θ| ≤ 1e5 and at
    the edges of its quadrants; libm's own beyond 1e6 rad."""
    import random
    rnd = random.Random(3)
    xs = [rnd.uniform(-1e5, 1e5) for _ in range(20000)] + [rnd.uniform(-7, 7) for _ in range(20000)]
    xs += [k * math.pi / 4 + e for k in range(-40, 41) for e in (-1e-12, 0.0, 1e-12)]
    for x in xs:
        s, c = waves.sincos(x)
        assert abs(s - math.sin(x)) <= 2.3e-16 and abs(c - math.cos(x)) <= 2.3e-16, x
    assert waves.sincos(3e6) == (math.sin(3e6), math.cos(3e6))


def test_a_second_pythonfmu_instance_in_one_process_has_its_waves(fmu):
    """fmpy unpacks each run's FMU into a folder of its own and deletes it after the run; a second pythonfmu
    instance in the same process runs the first one's imported modules. The wave table is read when the module is
    imported, so a calm run followed by a wave run still gets its waves (it read a deleted folder and silently
    ran calm water, a newcomer found)."""
    from fmpy import simulate_fmu
    calm = simulate_fmu(str(fmu), stop_time=10.0, output_interval=1.0, output=["x", "wave_elevation"])
    sea = simulate_fmu(str(fmu), stop_time=10.0, output_interval=1.0, start_values=dict(wave_Hs=3.0, wave_Tp=9.0),
                       output=["x", "wave_elevation"])
    assert abs(calm["wave_elevation"]).max() == 0.0
    assert abs(sea["wave_elevation"]).max() > 0.1
    assert sea["x"][-1] != calm["x"][-1]


def test_a_refused_setup_experiment_refuses_the_run_in_both_fmus(any_fmu):
    """fmi2SetupExperiment refused (startTime beyond 1e10 s): the exit from initialisation is refused with its
    reason and no step runs, in both FMUs alike (the native one went on from t = 0, a hostile host found)."""
    h = Host(any_fmu, init=False)
    try:
        try:
            h.s.setupExperiment(startTime=2e10)
        except Exception:
            pass
        h.s.enterInitializationMode()
        try:
            h.s.exitInitializationMode()
        except Exception:
            pass
        with pytest.raises(Exception):
            h.s.doStep(0.0, 0.5)
        assert any("startTime = 20000000000.0 s is beyond +-1e+10 s" in m for m in h.errors()), h.errors()
    finally:
        h.close()
