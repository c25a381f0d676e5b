"""The hydrodynamic database for waves (issue 23; model/s175_waves.json, made by shipfmu.tools.hydro with
Capytaine). These tests read the JSON only (and tests/data/hydro_mss_s175.json): capytaine is not needed."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "fmu_src" / "shipfmu" / "model" / "s175_waves.json"
MSS = ROOT / "tests" / "data" / "hydro_mss_s175.json"
G = 9.81


@pytest.fixture(scope="module")
def t():
    return json.loads(TABLE.read_text(encoding="utf-8"))


def cplx(d):
    return np.array(d["re"]) + 1j * np.array(d["im"])


def jb(t, beta):
    """The row of the heading beta [deg]."""
    return t["beta_deg"].index(beta)


def test_shape_axes_and_units(t):
    om, beta = t["omega"], t["beta_deg"]
    assert beta == list(range(0, 181, 5))  # tool version 3: every 5 deg
    assert om == sorted(om) and om[0] <= 0.2 and om[-1] >= 2.0
    n, m = len(beta), len(om)
    for q in ("X", "Y", "K", "N"):
        for part in ("re", "im"):
            assert np.array(t["excitation"][q][part]).shape == (n, m)
    for q in ("X", "Y", "N"):
        assert np.array(t["drift"][q]).shape == (n, m)
    for q in ("heave", "pitch"):
        assert cplx(t["motion"][q]).shape == (n, m)
    c = t["conventions"]
    assert c["axes"].startswith("x forward, y starboard, z down")
    assert c["units"]["X"] == "N/m" and c["units"]["K"] == "N m/m" and c["units"]["drift_N"] == "N m/m^2"
    assert "a Re{H exp(i(omega t" in c["phase"]
    assert t["condition"]["rho"] == 1025 and t["condition"]["g"] == 9.81 and t["condition"]["L"] == 175
    assert t["provenance"]["tool"] == "shipfmu.tools.hydro" and t["provenance"]["capytaine"]
    assert all(np.isfinite(np.array(t["drift"][q])).all() for q in ("X", "Y", "N"))


def test_port_starboard_symmetry_at_following_and_head_seas(t):
    """Y, K, N and the drift Y, N vanish at 0 and 180° up to the mesh's asymmetry (the warped quads' centroids and
    areas depend on the vertex order, which mirroring reverses: 1e-4 of the maximum)."""
    for q in ("Y", "K", "N"):
        H = np.abs(cplx(t["excitation"][q]))
        assert H[[0, -1]].max() <= 3e-4 * H.max(), q
    for q in ("Y", "N"):
        D = np.abs(np.array(t["drift"][q]))
        assert D[[0, -1]].max() <= 3e-4 * D.max(), q


def test_symmetry_minus_90_solved(t):
    """β = 270° (−90°) was solved: X, heave, pitch equal, Y, K, N opposite to β = 90° (to the mesh's asymmetry;
    X is small in beam seas, hence its larger relative figure)."""
    rel = t["checks"]["c_symmetry"]["relative_difference"]
    for q, v in rel.items():
        assert v < (5e-3 if q == "X" else 2e-3), q


def test_long_wave_limits(t):
    om = np.array(t["omega"])
    k = om ** 2 / G
    heave = cplx(t["motion"]["heave"])
    pitch = cplx(t["motion"]["pitch"])
    # heave follows the wave (in phase, amplitude 1) in every heading
    assert np.all(np.abs(heave[:, 0] - 1.0) < 0.02)
    # pitch follows the wave slope: -i k cos β (bow up when the slope at O rises forward)
    for b in (0, 180, 40, 140):
        j = jb(t, b)
        ref = -1j * k[0] * math.cos(math.radians(b))
        assert abs(pitch[j, 0] - ref) < 0.02 * abs(ref), b
    assert np.all(np.abs(pitch[jb(t, 90), 0]) < 0.1 * k[0])  # beam seas: no slope along x
    # heave Froude-Krylov -> rho g A_wp
    ck = t["checks"]["d_limits"]
    # (1 - k nabla / A_wp to first order: 1.6 % below 1 at the lowest omega)
    assert all(abs(v - 1.0) < 0.025 for v in ck["heave_FK_over_rho_g_Awp"])
    # horizontal excitation vanishes like k; the yaw moment faster (its Froude-Krylov O(k) term is the volume's
    # product moment, zero for a port/starboard-symmetric hull: k^1.7 between the two lowest omega)
    for q, b in (("X", 180), ("Y", 90), ("K", 90), ("N", 120)):
        H = np.abs(cplx(t["excitation"][q])[jb(t, b)])
        r = (H[1] / H[0]) / (k[1] / k[0])
        assert (0.8 < r < 1.25) if q != "N" else (1.2 < r < (k[1] / k[0]) * 1.05), (q, r)
    # drift -> 0 (the yaw moment slowest: the ship held in sway and yaw keeps a Munk-moment part ~ omega^2)
    for q, lim in (("X", 1e-3), ("Y", 1e-3), ("N", 0.03)):
        D = np.abs(np.array(t["drift"][q]))
        assert D[:, 0].max() < lim * D.max(), q


def test_head_sea_surge_drift_is_added_resistance(t):
    D = np.array(t["drift"]["X"])
    for j in range(jb(t, 150), jb(t, 180) + 1):  # 150..180 deg
        big = np.abs(D[j]) > 1e-3 * np.abs(D).max()
        assert np.all(D[j][big] < 0.0), t["beta_deg"][j]
    # the short-wave end: of the order of the geometric reflection estimate of the waterline (fine bow: small);
    # ours, mesh-converged within 6 %, is 2.6 times it at 2 rad/s (docs/MODEL.md §14.5): an order of magnitude only
    lim = t["checks"]["d_limits"]["short_wave_reflection_limit_N_per_m2"]["180"]["X"]
    assert lim < 0 and 1.0 < D[18, -1] / lim < 4.0


def test_beam_sea_sway_drift_pushes_down_wave(t):
    D = np.array(t["drift"]["Y"])
    j = jb(t, 90)
    big = np.abs(D[j]) > 1e-3 * np.abs(D).max()
    assert big.sum() > 15 and np.all(D[j][big] > 0.0)  # β = 90: waves travel to starboard, so does the drift
    lim = t["checks"]["d_limits"]["short_wave_reflection_limit_N_per_m2"]["90"]["Y"]
    assert 0.5 < D[j, -1] / lim < 1.2


def test_haskind(t):
    h = t["checks"]["c_haskind"]
    for q, v in h["max_over_table_relative_to_max_abs"].items():
        assert v < 0.015, q
    for p in h["points_relative"]:
        for q in ("X", "Y", "K", "N"):
            if q in p:
                assert p[q] < 0.03, p


#: |fine - coarse| / max|fine| allowed (check b): excitation and motions 5 %, drift 10 % (second order; the
#: head-sea surge drift converges slowest, at short waves)
MESH_TOL = {"X": 0.05, "Y": 0.05, "K": 0.05, "N": 0.05, "heave": 0.05, "pitch": 0.05,
            "drift_X": 0.1, "drift_Y": 0.05, "drift_N": 0.05}


def test_mesh_convergence(t):
    b = t["checks"]["b_mesh_convergence"]
    assert b["fine"]["panels"] > 1.5 * b["coarse"]["panels"]
    for q, per in b["relative_difference"].items():
        for beta, v in per.items():
            assert v <= MESH_TOL[q], (q, beta, v)
    # the short-wave drift on a third mesh (h 1.1 m): the table's (h 1.5 m) within 7 % of it
    seq = t["checks"]["b_short_wave_drift_three_meshes"]
    for key, q in (("2.0_180", "X"), ("1.4_180", "X"), ("2.0_90", "Y"), ("2.0_140", "Y"), ("2.0_140", "N"),
                   ("1.4_90", "N")):
        coarse, table, xfine = seq[key][q]
        assert abs(table - xfine) <= 0.07 * abs(xfine), (key, q)
        assert abs(table - xfine) <= abs(coarse - xfine) + 0.01 * abs(xfine), (key, q)  # refinement approaches it


@pytest.fixture(scope="module")
def mss():
    return json.loads(MSS.read_text(encoding="utf-8"))


def test_mss_comparison(t, mss):
    """T 9.5 m against ShipX (MSS s175.mat, zero speed) at the points and tolerances of tests/data/hydro_mss_s175.json."""
    ours = t["checks"]["a_mss"]["pairs_ours_mss"]
    for p in mss["points"]:
        row = next(r for r in ours[str(p["beta_deg"])] if abs(r["omega"] - p["omega"]) < 1e-3)
        o, m = row[p["quantity"]]
        assert m == pytest.approx(p["mss"], rel=1e-5, abs=1e-9), p
        assert abs(o - m) <= p["tol_rel"] * abs(m) + p.get("tol_abs", 0.0), (p, o)


def test_phase_and_sign_of_the_long_wave_excitation(t):
    """At the lowest ω the horizontal loads are inertial, in phase with the particle acceleration at O: head seas
    X ≈ −i (m + A11) ω² (the acceleration aft is a ω² sin ωt), following seas +i; waves travelling to starboard
    (β 90°) Y ≈ +i (m + A22) ω²; the roll moment follows the wave slope (water rising to starboard heels the ship
    to port: K ≈ −ρg(I_T + ∇ z_B) k sin ωt, i.e. +i)."""
    m = t["condition"]["rho"] * t["condition"]["nabla_mesh"]
    w = t["omega"][0]
    for q, b, sign, lo, hi in (("X", 180, -1, 1.0, 1.1), ("X", 0, 1, 1.0, 1.1), ("Y", 90, 1, 1.5, 2.5), ("K", 90, 1, None, None)):
        H = cplx(t["excitation"][q])[jb(t, b), 0]
        assert abs(H.real) < 0.03 * abs(H), (q, H)
        assert np.sign(H.imag) == sign, (q, H)
        if lo is not None:
            assert lo < abs(H) / (m * w * w) < hi, (q, H)


def test_froude_krylov_part(t):
    """froude_krylov X, Y: the incident-pressure part of the excitation, same axes and phase. In long beam seas
    Y_FK = ρ∇ a_y with the volume-mean fluid acceleration (Gauss): +i ρ∇ ω² e^{−k z_B} at β 90°; zero at 0 and
    180° by symmetry; in head seas X_FK is −i (the acceleration aft), following seas +i."""
    n, m = len(t["beta_deg"]), len(t["omega"])
    for q in ("X", "Y"):
        assert cplx(t["froude_krylov"][q]).shape == (n, m)
    c = t["condition"]
    rho_nabla = c["rho"] * c["nabla_mesh"]
    w = np.array(t["omega"])
    k = w ** 2 / G
    zb = c["draught"] - t["provenance"]["mesh"]["KB_m"]  # depth of the centre of buoyancy
    Y = cplx(t["froude_krylov"]["Y"])
    r = Y[jb(t, 90), :2] / (1j * rho_nabla * w[:2] ** 2)
    assert np.all(np.abs(r - np.exp(-k[:2] * zb)) < 2e-3), r
    assert np.abs(Y[[0, -1]]).max() <= 3e-4 * np.abs(Y).max()
    X = cplx(t["froude_krylov"]["X"])
    for j, sign in ((jb(t, 180), -1), (0, 1)):
        assert abs(X[j, 0].real) < 0.03 * abs(X[j, 0]) and np.sign(X[j, 0].imag) == sign
    # the diffraction part (excitation - FK) is smaller than the FK part in long waves, of the same phase in sway
    D = cplx(t["excitation"]["Y"]) - Y
    j = jb(t, 90)
    assert abs(D[j, 0].real) < 0.01 * abs(D[j, 0]) and D[j, 0].imag > 0


def test_added_mass(t):
    """added_mass A11, A22, A42, A62 per ω, our axes, F_i = −A_ij ẍ_j, checked against the long-wave diffraction
    loads at β = 90° (a fixed body in a uniform accelerating flow a feels F_diff = A a; a_y = Y_FK / (ρ∇)):
    (i) Y_diff ≈ A22 a_y, the total Y ≈ (1 + A22/(ρ∇)) Y_FK; (ii) A42 = −z_c A22 with the centre of the sway
    added-mass force z_c slightly above the waterline (z down: z_c < 0; 0.34 m above at the lowest ω, as a
    referee estimated, 0.3 m); (iii) K_diff ≈ A42 a_y (the sign of A42 independently of its derivation), and
    N_diff ≈ A62 a_y. The ratios tend to 1 like k (0.91 for K at the lowest ω; 0.99 extrapolated to ω → 0)."""
    am = {q: np.array(v) for q, v in t["added_mass"].items()}
    m = len(t["omega"])
    assert all(v.shape == (m,) for v in am.values()) and set(am) == {"A11", "A22", "A42", "A62"}
    assert np.all(am["A11"] > 0) and np.all(am["A22"] > 0)
    assert t["conventions"]["units"]["A42"] == "kg m" and "F_i = -A_ij" in t["conventions"]["added_mass"]
    c = t["condition"]
    rho_nabla = c["rho"] * c["nabla_mesh"]
    assert 0.01 < am["A11"][0] / rho_nabla < 0.1  # a slender ship: small surge added mass
    assert 0.7 < am["A22"][0] / rho_nabla < 1.3
    # (i) from the table's arrays
    Yfk = cplx(t["froude_krylov"]["Y"])[jb(t, 90)]
    Ytot = cplx(t["excitation"]["Y"])[jb(t, 90)]
    ay = Yfk / rho_nabla
    r = (Ytot - Yfk)[0] / (am["A22"][0] * ay[0])
    assert abs(r - 1.0) < 0.015, r
    assert abs(abs(Ytot[0] / Yfk[0]) / (1.0 + am["A22"][0] / rho_nabla) - 1.0) < 0.01
    e = t["checks"]["e_added_mass"]
    assert abs(e["i_Y_diff_over_A22_ay"]["extrapolated_to_omega_0"] - 1.0) < 0.005
    # (ii) the centre of the sway added-mass force in long waves: slightly above the waterline
    zc = -am["A42"] / am["A22"]
    assert -0.6 < zc[0] < -0.1, zc[0]
    assert e["ii_z_c_m"]["lowest_omega"] == pytest.approx(zc[0], abs=2e-3)
    assert np.all(np.abs(zc) < 1.0)  # within a metre of the waterline at every omega
    # (iii) the diffraction roll moment (K_FK is not stored: from the checks) and yaw moment
    for q, lo in (("iii_K_diff_over_A42_ay", 0.85), ("N_diff_over_A62_ay", 0.97)):
        re, im = e[q]["at_omega"][0]
        assert lo < re < 1.03 and abs(im) < 0.01, (q, re, im)
        assert abs(e[q]["extrapolated_to_omega_0"] - 1.0) < 0.02, q
    # A is symmetric up to the discretisation; the coarse mesh agrees
    assert all(v < 0.02 for v in e["symmetry_A24_A42_A26_A62"].values())
    assert all(v < (0.06 if q == "A42" else 0.03) for q, v in e["coarse_mesh_relative_difference"].items())


def test_heading_grid(t):
    """The table's 5° headings (tool version 3): what the former 10° grid missed, the error of linear
    interpolation between 10° neighbours at the odd 5° headings (checks.f_heading_grid), is small in long waves
    and large above 0.7 rad/s, where the transfer functions oscillate in β with a period of about 2π/(kL sin β)."""
    assert t["beta_deg"][1] - t["beta_deg"][0] == 5
    f = t["checks"]["f_heading_grid"]
    for q in ("X", "Y", "K", "N", "heave", "pitch", "drift_X", "drift_Y", "drift_N"):
        assert f[q]["omega_le_0.7"] < 0.03, q
    assert max(f[q]["omega_0.7_1.2"] for q in ("X", "Y", "K", "N")) > 0.1
    # the 5° grid's own interpolation error, from a 2.5° run at 1.0, 1.4, 2.0 rad/s (60..120, 135..145°): a few %
    # at 1 rad/s, up to 17 % of the maximum (N) at 2 rad/s; the motions and drift within 4 %
    p = t["checks"]["f_heading_grid"]["probe_2_5deg"]
    assert p["omega"] == [1.0, 1.4, 2.0]
    assert all(p[q][0] < 0.05 for q in ("X", "Y", "K", "N", "heave", "pitch", "drift_X", "drift_Y", "drift_N"))
    assert all(max(p[q]) < 0.05 for q in ("heave", "pitch", "drift_X", "drift_Y", "drift_N"))
    assert all(max(p[q]) < 0.2 for q in ("X", "Y", "K", "N"))
    # the coarse-mesh and T 9.5 m checks stay on 10°: their headings are on the table's grid
    assert all(int(b) in t["beta_deg"] for b in t["checks"]["a_mss"]["pairs_ours_mss"])
