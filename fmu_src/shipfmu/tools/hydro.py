"""The hydrodynamic database for waves of the S-175 hull (issue 23), computed with the BEM solver Capytaine.

Writes model/s175_waves.json: at zero speed, deep water, for wave frequencies ω and relative headings β (every
5° from 0 to 180° since tool version 3; the coarse-mesh and T 9.5 m checks stay on 10°),
  * the first-order wave excitation (Froude–Krylov + diffraction) X, Y, K, N per unit wave amplitude, complex;
  * the mean second-order drift force X, Y, N per unit amplitude squared, far field (Maruo 1960 for X, Y from
    the Kochin function, Newman 1967 for the yaw moment), of the ship free in surge, heave and pitch (sway,
    roll, yaw held: GM-independent; the all-free, heave-pitch and restrained variants are kept in the checks);
  * the heave and pitch motion RAOs at midship of the freely floating ship;
  * (tool version 2) the Froude–Krylov part alone of the surge and sway excitation X_FK, Y_FK per unit amplitude
    (complex, the same conversion as the total excitation), and the radiation added mass A11, A22, A42, A62 per
    ω in our axes (F_i = −A_ij ẍ_j; A42 = the roll moment about the x axis through O, A62 the yaw moment about
    the z axis through O, per unit sway acceleration): A_ours = S A_capytaine S with S = diag(1, −1, −1, 1, −1,
    −1) (our dof i = S_i × Capytaine's), so A11 = A_11, A22 = A_22, A42 = −A_42, A62 = +A_62 of Capytaine
    (A_ij: influenced i, radiating j; checked against the long-wave diffraction loads, checks.e_added_mass).

Method (Capytaine 3, Ancellin & Dias 2019; linear potential flow, constant-strength panels, Delhommeau's
deep-water Green function, indirect (source) method, the xOz symmetry of the hull used to halve the systems,
an interior lid on the waterplane to remove the irregular frequencies):
  * mesh: the station offsets of tools/data/s175_offsets.json (MSS's ShipX geometry) cut at the draught, each
    station's wetted girth (centreline keel to the waterline) divided into equal arcs, the stations lofted
    linearly in x (new stations between the tabulated ones so that no panel exceeds the set size), the end
    stations closed by flat transverse caps; quads on the port half, mirrored by Capytaine;
  * excitation = Froude–Krylov (the incident pressure on the hull) + diffraction; checked by Haskind's
    relation (the diffraction part from the radiation potentials);
  * motions: [−ω²(M + A) − iωB + C] ξ = F in six dofs about O, C from the waterplane of the mesh (C44 =
    ρg∇GM), M from ρ∇ of the mesh with k_yy = 0.24 L (ITTC S-175 seakeeping condition; an estimate here),
    k_xx, k_zz from data.py, G on the vertical of the mesh's centre of buoyancy (equilibrium) at KG, roll
    damping = potential + 5 % of critical (an estimate; heave and pitch do not depend on it);
  * drift: Capytaine's far-field formulae (post_pro.mean_drift_force) from the total Kochin function
    (diffraction + the surge, heave and pitch radiation weighted by the RAOs);
  * 1.9 rad/s is solved but left out of the table (an irregular-frequency residue the lid does not remove).

The BEM results are cached (--cache, .npz per mesh and grid): the table mesh takes about 12 min on two shared
cores (10° headings; the 5° grid adds about a quarter: a diffraction problem reuses the frequency's matrices), the coarse mesh 3 min, the T 9.5 m mesh of the MSS check 8 min; post-processing takes seconds.

Axes: Capytaine's are x forward, y to port, z up, time factor e^{−iωt}, wave_direction = direction of
propagation measured from +x towards +y (its airy_waves.py: φ0 = −i g/ω e^{kz} e^{ik(x cos β + y sin β)}, so the
elevation at the origin is cos ωt). Ours (the file's): x forward, y starboard, z down, origin midship,
centreline, calm waterline; β = direction of propagation measured from the bow towards starboard (0 following,
90° waves travelling to starboard, 180° head seas). Hence β_capytaine = −β; X = F_x, Y = −F_y, K = M_x,
N = −M_z; heave up = ξ_3; pitch bow up = −ξ_5; and, for the phase convention of the file (ζ = a cos(ωt + ε) at
O, F = a Re{H e^{i(ωt + ε)}}), H = conj(H_capytaine).

Run: ``python -m shipfmu.tools.hydro`` (in a venv with capytaine; it is GPL-3, a data tool, never imported by
the FMUs) writes the table; ``--check`` recomputes a few points and compares with the table; ``--report``
prints the checks stored in the table.

References: M. Ancellin, F. Dias (2019), Capytaine: a Python-based linear potential flow solver, JOSS 4(36),
1341; H. Maruo (1960), The drift of a body floating on waves, J. Ship Res. 4(3), 1-10; J. N. Newman (1967),
The drift force and moment on ships in waves, J. Ship Res. 11(1), 51-60.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import platform
import sys
import time
from pathlib import Path
from typing import Dict, Sequence

import numpy as np

TOOL_VERSION = "3"  #: 2: + froude_krylov (X, Y) and added_mass (A11, A22, A42, A62), post-processing only;
#: 3: the table's headings every 5° (BETA_DEG; the table mesh re-solved), the checks (a), (b) on 10° (BETA_CHECK)
CACHE_VERSION = "1"  #: the key of the BEM cache: changes only when the BEM results would
HERE = Path(__file__).resolve().parent
OFFSETS = HERE / "data" / "s175_offsets.json"
TABLE = HERE.parent / "model" / "s175_waves.json"

RHO, G = 1025.0, 9.81
L_PP = 175.0
NABLA_SR108 = 21222.0
KM_MODEL = 10.39
GM_DEFAULT = 0.3
K_YY = 0.24 * L_PP  #: pitch radius of gyration [m], ITTC S-175 seakeeping condition (an estimate here)
K_XX = round(L_PP * math.sqrt(0.0000176 / 0.00792), 3)  #: roll radius of gyration [m]: data.py I_x'/m' (8.25 m)
K_ZZ = round(L_PP * math.sqrt(0.000456 / 0.00792), 3)  #: yaw radius of gyration [m]: data.py I_z'/m' (42.0 m)
ZETA44 = 0.05  #: viscous roll damping, fraction of critical (an estimate)
DRAUGHT = 8.5  #: mean draught of SR-108 [m]; meshed at even keel
OMEGA = tuple(round(float(v), 4) for v in np.concatenate([np.arange(0.15, 0.30, 0.05), np.arange(0.30, 1.30, 0.05),
                                                     np.arange(1.30, 2.001, 0.1)]))
BETA_DEG = tuple(range(0, 181, 5))  #: the table's headings (tool version 3: 5°; the transfer functions oscillate in β
#: with a period of about 2π/(kL sin β), 20° at 1 rad/s, 5° at 2 rad/s, near beam seas)
BETA_CHECK = tuple(range(0, 181, 10))  #: the headings of the coarse-mesh (b) and T 9.5 m (a) checks (10°, cached)
#: ω of MSS's s175.mat in 0.2..2.1 rad/s (ShipX/VERES; the T 9.5 m check is solved at these)
MSS_OMEGA = (0.2094395, 0.2513274, 0.3141593, 0.330694, 0.3490659, 0.3695991, 0.3926991, 0.4053668, 0.418879,
             0.4333231, 0.448799, 0.4654211, 0.483322, 0.5026549, 0.5235988, 0.5463639, 0.5711987, 0.5983986,
             0.6283185, 0.6613879, 0.6981317, 0.7391983, 0.7853982, 0.8377581, 0.8975979, 0.9666439, 1.047198,
             1.142397, 1.256637, 1.396263, 1.570796, 1.795196, 2.094395)
SIG = 7
#: solved but left out of the table: at 1.9 rad/s the radiation problems show an irregular-frequency residue the
#: lid does not remove (A33 jumps 8 %, Haskind and diffraction differ by 19 % in pitch at beta 70 deg)
OMEGA_DROPPED = (1.9,)


def _capytaine():
    try:
        import capytaine as cpt  # noqa: F401
    except ImportError:
        sys.exit("shipfmu.tools.hydro needs capytaine: pip install capytaine (GPL-3; a data tool, never imported "
                 "by the FMUs)")
    return cpt


# --------------------------------------------------------------------------------------------- mesh
def load_offsets(path: Path = OFFSETS) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def _wetted_profile(offsets_y_z, T: float, n: int):
    """n + 1 points (y, z_keel) equally spaced in girth along a station's wetted starboard side, from the
    centreline at its lowest point (the highest of the points on the centreline at the bottom) to the
    waterline z = T; None if the station is dry."""
    pts = sorted((float(z), float(y)) for y, z in offsets_y_z)
    i0 = 0
    while i0 + 1 < len(pts) and pts[i0 + 1][1] == 0.0:
        i0 += 1
    pts = pts[i0:]
    if pts[0][0] >= T:
        return None
    zs = [p[0] for p in pts if p[0] < T]
    ys = [p[1] for p in pts if p[0] < T]
    k = len(zs)
    if k < len(pts):
        z1, y1 = pts[k]
        z0, y0 = zs[-1], ys[-1]
        zs.append(T)
        ys.append(y0 + (y1 - y0) * (T - z0) / (z1 - z0))
    else:  # offsets end below T: carry the top one vertically
        zs.append(T)
        ys.append(ys[-1])
    y, z = np.array(ys), np.array(zs)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))])
    t = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(t, s, y), np.interp(t, s, z)])


def _loft(offsets: dict, T: float, h: float):
    """Stations (bow first, our x = −x_ShipX) with their wetted girth points, new stations interpolated
    linearly so that the x spacing is ≤ h: (xs, points [n_g + 1, 2] (y, z_keel) per station, n_g)."""
    st = sorted(offsets["stations"], key=lambda s: s["x_m"])  # bow first (ShipX x + aft), our x = −x_ShipX
    B = float(offsets["breadth_m"])
    n_g = max(4, int(math.ceil((0.5 * B + T) / h)))
    prof = [(-float(s["x_m"]), _wetted_profile(s["offsets_y_z_m"], T, n_g)) for s in st]
    prof = [(x, p) for x, p in prof if p is not None]
    xs, ps = [], []
    for (xa, pa), (xb, pb) in zip(prof[:-1], prof[1:]):
        m = max(1, int(math.ceil((xa - xb) / h)))
        for j in range(m):
            f = j / m
            xs.append(xa + f * (xb - xa))
            ps.append(pa + f * (pb - pa))
    xs.append(prof[-1][0])
    ps.append(prof[-1][1])
    return xs, ps, n_g


def hull_panels(offsets: dict, T: float, h: float, trim: float = 0.0):
    """Quads of the port half of the wetted hull at draught T [m] (even keel), panel size about ≤ h [m].

    Returns (vertices, faces, lid_vertices, lid_faces) in Capytaine's axes (x forward from midships, y to
    port, z up from the calm waterline)."""
    if trim:
        raise NotImplementedError("only even keel is meshed")
    B = float(offsets["breadth_m"])
    xs, ps, n_g = _loft(offsets, T, h)
    verts, faces = [], []

    def v(x, y, z):
        verts.append((x, y, z - T))
        return len(verts) - 1

    idx = [[v(x, p[k, 0], p[k, 1]) for k in range(n_g + 1)] for x, p in zip(xs, ps)]
    for i in range(len(xs) - 1):
        for k in range(n_g):
            faces.append((idx[i][k], idx[i + 1][k], idx[i + 1][k + 1], idx[i][k + 1]))
    # end caps: the stations' wetted parts closed to the centreline
    for end, sign in ((0, 1), (len(xs) - 1, -1)):
        p = ps[end]
        if p[:, 0].max() < 1e-3:
            continue
        c = [v(xs[end], 0.0, p[k, 1]) for k in range(n_g + 1)]
        for k in range(n_g):
            q = (c[k], idx[end][k], idx[end][k + 1], c[k + 1])
            faces.append(q if sign > 0 else q[::-1])
    # lid: the waterplane inside the hull, slightly below z = 0
    lv, lf = [], []
    n_l = max(2, int(math.ceil(0.5 * B / (1.5 * h))))  # the lid only has to remove the irregular frequencies
    zl = -0.05 * h
    for i, (x, p) in enumerate(zip(xs, ps)):
        yw = float(np.interp(T + zl, p[:, 1], p[:, 0])) if p[0, 1] < T + zl else 0.0
        for k in range(n_l + 1):
            lv.append((x, yw * k / n_l, zl))
    for i in range(len(xs) - 1):
        for k in range(n_l):
            a = i * (n_l + 1) + k
            lf.append((a, a + 1, a + n_l + 2, a + n_l + 1))
    return np.array(verts), np.array(faces), np.array(lv), np.array(lf)


def make_body(offsets: dict, T: float, h: float, lid: bool = True):
    """The Capytaine FloatingBody (all six rigid dofs about O = midship, centreline, waterline)."""
    cpt = _capytaine()
    V, F, LV, LF = hull_panels(offsets, T, h)
    half = cpt.Mesh(V, F, name="s175_half")
    # outward normals (into the water): on the port half the normal of a side panel has n_y > 0
    mid = np.argmax(np.abs(half.faces_centers[:, 1]) * (np.abs(half.faces_centers[:, 2]) < 0.5 * T))
    if half.faces_normals[mid, 1] < 0:
        half = cpt.Mesh(V, F[:, ::-1], name="s175_half")
    mesh = cpt.ReflectionSymmetricMesh(half, plane="xOz", name="s175")
    lid_mesh = None
    if lid:
        lhalf = cpt.Mesh(LV, LF, name="s175_lid_half")
        lid_mesh = cpt.ReflectionSymmetricMesh(lhalf, plane="xOz", name="s175_lid")
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid_mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0, 0, 0)),
                            name="s175")
    return body


def mesh_stats(body, h: float, T: float) -> dict:
    m = body.mesh
    c, n, a = m.faces_centers, m.faces_normals, m.faces_areas
    vol = float(np.sum(c[:, 2] * n[:, 2] * a))  # ∇ = ∮ z n_z dS, n out of the body (closed by z = 0, where z = 0)
    xb = float(np.sum(0.5 * c[:, 0] ** 2 * n[:, 0] * a)) / vol
    zb = float(np.sum(0.5 * c[:, 2] ** 2 * n[:, 2] * a)) / vol
    edges = []
    for f in m.faces:
        p = m.vertices[f]
        edges.append(np.max(np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1)))
    return {"panels": int(m.nb_faces), "lid_panels": int(body.lid_mesh.nb_faces) if body.lid_mesh is not None else 0,
            "max_panel_size_m": round(float(np.max(edges)), 3), "panel_size_setting_m": h,
            "draught_m": T, "trim_m": 0.0, "volume_m3": round(vol, 1), "x_B_m": round(xb, 3),
            "KB_m": round(T + zb, 3), "wetted_area_m2": round(float(np.sum(a)), 1)}


DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")


def theta_grid(n: int = 144) -> np.ndarray:
    """Kochin angles: a uniform grid over [0, 2π] extended by 3 steps on each side (Capytaine's drift needs the
    wave directions strictly inside; ours, β_capytaine = −β, run from −π to 0)."""
    d = 2.0 * math.pi / n
    return d * np.arange(-n // 2 - 3, n + 4)


def solve_frequency(body, omega: float, beta_deg: Sequence[float], theta: np.ndarray, solver=None) -> dict:
    """All the BEM results at one frequency, in Capytaine's axes and convention (see the module docstring):
    FK, diffraction and Haskind excitation [n_beta, 6], A and B [6, 6], Kochin functions of the diffraction
    [n_beta, n_theta] and of the six radiation problems [6, n_theta] (unit motion amplitude, Capytaine's
    RadiationProblem), the wavenumber."""
    cpt = _capytaine()
    from capytaine.bem.airy_waves import froude_krylov_force, airy_waves_velocity
    from capytaine.post_pro.kochin import compute_kochin
    solver = solver or cpt.BEMSolver(method="indirect")
    out: Dict[str, np.ndarray] = {}
    rad = [solver.solve(cpt.RadiationProblem(body=body, omega=omega, radiating_dof=d, rho=RHO, g=G,
                                             water_depth=np.inf), keep_details=True) for d in DOFS]
    out["A"] = np.array([[r.added_mass[i] for r in rad] for i in DOFS])  # [influenced, radiating]
    out["B"] = np.array([[r.radiation_damping[i] for r in rad] for i in DOFS])
    out["kochin_rad"] = np.array([compute_kochin(r, theta) for r in rad])
    hull = body.hull_mask
    n, a = body.mesh.faces_normals, body.mesh.faces_areas
    phi_rad = np.array([r.potential[hull] for r in rad])  # [dof, faces] on the hull
    fk, dif, has, kd = [], [], [], []
    for b in beta_deg:
        pb = cpt.DiffractionProblem(body=body, omega=omega, wave_direction=-math.radians(b), rho=RHO, g=G,
                                    water_depth=np.inf)
        r = solver.solve(pb, keep_details=True)
        f = froude_krylov_force(pb)
        fk.append([f[d] for d in DOFS])
        dif.append([r.forces[d] for d in DOFS])
        # Haskind: diffraction force from the radiation potentials, D_j = −ρ ∫ φ_j (v_0 · n) dS (BC of φ_j:
        # ∂φ_j/∂n = −iω n_j; force = −∫ p n_j dS with p = iωρφ)
        vn = np.sum(airy_waves_velocity(body.mesh.faces_centers, pb) * n, axis=1)
        has.append(list(-RHO * (phi_rad * vn * a).sum(axis=1)))
        kd.append(compute_kochin(r, theta))
    out["FK"], out["diffraction"], out["haskind"] = np.array(fk), np.array(dif), np.array(has)
    out["kochin_diff"] = np.array(kd)
    out["wavenumber"] = np.array(rad[0].wavenumber)
    return out


def compute(offsets: dict, T: float, h: float, omegas: Sequence[float], beta_deg: Sequence[float],
            cache_dir: Path | None = None, log=print) -> dict:
    """The BEM results over the frequencies (stacked along a first axis), with the mesh statistics; cached in
    cache_dir (an .npz keyed by the draught, the panel size, the frequencies and the headings)."""
    key = hashlib.sha256(json.dumps([T, h, list(map(float, omegas)), list(map(float, beta_deg)),
                                     CACHE_VERSION]).encode()).hexdigest()[:12]
    path = Path(cache_dir) / f"hydro_T{T}_h{h}_{key}.npz" if cache_dir else None
    if path is not None and path.is_file():
        z = np.load(path, allow_pickle=False)
        res = {k: z[k] for k in z.files}
        res["mesh"] = json.loads(str(res.pop("mesh_json")))
        log(f"read {path}")
        return res
    cpt = _capytaine()
    cpt.set_logging("ERROR")
    body = make_body(offsets, T, h)
    stats = mesh_stats(body, h, T)
    log(f"mesh T = {T} m, h = {h} m: {stats}")
    solver = cpt.BEMSolver(method="indirect")
    theta = theta_grid()
    parts = []
    t0 = time.time()
    for i, w in enumerate(omegas):
        parts.append(solve_frequency(body, float(w), beta_deg, theta, solver=solver))
        log(f"  omega {w:.4f} rad/s done ({i + 1}/{len(omegas)}, {time.time() - t0:.0f} s)")
    res = {k: np.array([p[k] for p in parts]) for k in parts[0]}
    res.update(omega=np.array(omegas, float), beta_deg=np.array(beta_deg, float), theta=theta)
    stats["wall_time_s"] = round(time.time() - t0, 1)
    stats.update(waterplane(body))
    res["mesh"] = stats
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, mesh_json=json.dumps(stats), **{k: v for k, v in res.items() if k != "mesh"})
        log(f"wrote {path}")
    return res


def waterplane(body) -> dict:
    """Waterplane area and its moments from the hull panels (closed surface: ∫_wp f dA = −∫_hull f n_z dS for
    f independent of z)."""
    c, n, a = body.mesh.faces_centers, body.mesh.faces_normals, body.mesh.faces_areas
    w = -n[:, 2] * a
    return {"A_wp_m2": round(float(np.sum(w)), 2), "x_F_m": round(float(np.sum(c[:, 0] * w) / np.sum(w)), 4),
            "I_L_wp_m4": round(float(np.sum(c[:, 0] ** 2 * w)), 0), "I_T_wp_m4": round(float(np.sum(c[:, 1] ** 2 * w)), 1)}


# --------------------------------------------------------------------------------------------- post-processing
I_HEAVE, I_PITCH = DOFS.index("Heave"), DOFS.index("Pitch")


def mass_and_stiffness(res: dict, T: float, KG: float, k_yy: float):
    """Heave-pitch mass and hydrostatic stiffness [2, 2] (Capytaine's dofs about O): m = ρ∇ of the mesh, G on the
    vertical of the mesh's centre of buoyancy (equilibrium) at KG; C from the mesh's waterplane."""
    ms = res["mesh"]
    vol, xb, zb = ms["volume_m3"], ms["x_B_m"], ms["KB_m"] - T
    zg = KG - T
    m = RHO * vol
    M = np.array([[m, -m * xb], [-m * xb, m * (k_yy ** 2 + xb ** 2 + zg ** 2)]])
    A, xf, IL = ms["A_wp_m2"], ms["x_F_m"], ms["I_L_wp_m4"]
    C = RHO * G * np.array([[A, -A * xf], [-A * xf, IL + vol * (zb - zg)]])
    return M, C


def motions(res: dict, T: float, KG: float, k_yy: float) -> np.ndarray:
    """Heave and pitch amplitudes ξ [n_omega, n_beta, 2] per unit wave amplitude, Capytaine's convention
    (ξ_3 up, ξ_5 about +y to port = bow down, e^{−iωt}); the other dofs held."""
    M, C = mass_and_stiffness(res, T, KG, k_yy)
    ix = [I_HEAVE, I_PITCH]
    out = []
    for i, w in enumerate(res["omega"]):
        A = res["A"][i][np.ix_(ix, ix)]
        B = res["B"][i][np.ix_(ix, ix)]
        Z = -w ** 2 * (M + A) - 1j * w * B + C
        F = (res["FK"][i] + res["diffraction"][i])[:, ix]  # [n_beta, 2]
        out.append(np.linalg.solve(Z[None, :, :], F[:, :, None])[:, :, 0])
    return np.array(out)


def motions6(res: dict, T: float, KG: float, GM: float, k_xx: float, k_yy: float, k_zz: float,
             zeta44: float = 0.05) -> np.ndarray:
    """Six-dof motions ξ [n_omega, n_beta, 6] of the freely floating ship per unit wave amplitude (Capytaine's
    convention): rigid-body mass about O with G at (x_B, 0, KG − T), hydrostatics of the mesh's waterplane with
    C44 = ρg∇GM (the condition's GM), no stiffness in surge, sway, yaw; roll damping = potential + a linear
    viscous part, zeta44 of critical at the undamped roll natural frequency (an estimate)."""
    ms = res["mesh"]
    vol, xg, zb = ms["volume_m3"], ms["x_B_m"], ms["KB_m"] - T
    zg = KG - T
    m = RHO * vol
    M = np.zeros((6, 6))
    M[0, 0] = M[1, 1] = M[2, 2] = m
    M[0, 4] = M[4, 0] = m * zg
    M[1, 3] = M[3, 1] = -m * zg
    M[1, 5] = M[5, 1] = m * xg
    M[2, 4] = M[4, 2] = -m * xg
    M[3, 3] = m * (k_xx ** 2 + zg ** 2)
    M[4, 4] = m * (k_yy ** 2 + xg ** 2 + zg ** 2)
    M[5, 5] = m * (k_zz ** 2 + xg ** 2)
    M[3, 5] = M[5, 3] = -m * xg * zg
    A, xf, IL = ms["A_wp_m2"], ms["x_F_m"], ms["I_L_wp_m4"]
    C = np.zeros((6, 6))
    C[2, 2] = RHO * G * A
    C[2, 4] = C[4, 2] = -RHO * G * A * xf
    C[3, 3] = RHO * G * vol * GM
    C[4, 4] = RHO * G * (IL + vol * (zb - zg))
    om = res["omega"]
    # undamped roll natural frequency with the added inertia at that frequency (fixed point over the grid)
    wn = math.sqrt(C[3, 3] / (M[3, 3] + res["A"][0][3, 3]))
    for _ in range(5):
        a44 = float(np.interp(wn, om, res["A"][:, 3, 3]))
        wn = math.sqrt(C[3, 3] / (M[3, 3] + a44))
    b44 = 2.0 * zeta44 * math.sqrt(C[3, 3] * (M[3, 3] + a44))
    out = []
    for i, w in enumerate(om):
        Bv = res["B"][i].copy()
        Bv[3, 3] += b44
        Z = -w ** 2 * (M + res["A"][i]) - 1j * w * Bv + C
        F = res["FK"][i] + res["diffraction"][i]  # [n_beta, 6]
        out.append(np.linalg.solve(Z[None, :, :], F[:, :, None])[:, :, 0])
    xi = np.array(out)
    return xi, {"omega_roll": wn, "B44_viscous": b44, "zeta44": zeta44}


def drift(res: dict, xi: np.ndarray | None, n_beta: int, dofs=("Heave", "Pitch")) -> np.ndarray:
    """Mean drift X, Y, N [n_omega, n_beta, 3] per unit amplitude squared, OUR axes (x forward, y starboard,
    z down), far field (Capytaine's post_pro.mean_drift_force: Maruo 1960 for X, Y; the far-field yaw moment,
    Newman 1967), of the ship free in heave and pitch with the amplitudes xi (None: the restrained ship)."""
    import xarray as xr
    from capytaine.post_pro.mean_drift_force import far_field_mean_drift_force
    om = res["omega"]
    bc = -np.radians(res["beta_deg"][:n_beta])
    theta = res["theta"]
    dofs = list(dofs)
    kr = res["kochin_rad"][:, [DOFS.index(d) for d in dofs], :]
    X = np.zeros((len(om), n_beta, len(dofs)), complex) if xi is None else xi[:, :n_beta, :]
    ds = xr.Dataset(
        {"kochin_diffraction": (("omega", "wave_direction", "theta"), res["kochin_diff"][:, :n_beta, :]),
         "kochin_radiation": (("omega", "radiating_dof", "theta"), kr),
         "wavenumber": (("omega",), res["wavenumber"]),
         "water_depth": np.inf, "rho": RHO, "g": G},
        coords={"omega": om, "wave_direction": bc, "theta": theta, "radiating_dof": dofs})
    Xa = xr.DataArray(X, dims=("omega", "wave_direction", "radiating_dof"),
                      coords={"omega": om, "wave_direction": bc, "radiating_dof": dofs})
    out = np.zeros((len(om), n_beta, 3))
    for j in range(n_beta):  # one direction at a time (the function pairs every two directions)
        d = far_field_mean_drift_force(Xa.isel(wave_direction=[j]), ds.isel(wave_direction=[j]))
        fx = d["drift_force_surge"].values[:, 0, 0]
        fy = d["drift_force_sway"].values[:, 0, 0]
        mz = d["drift_force_yaw"].values[:, 0, 0]
        out[:, j, 0], out[:, j, 1], out[:, j, 2] = fx.real, -fy.real, -mz.real
    return out


def excitation_ours(F: np.ndarray) -> Dict[str, np.ndarray]:
    """X, Y, K, N [..., ] in our axes and phase convention from Capytaine's [..., 6]."""
    c = np.conj(F)
    return {"X": c[..., 0], "Y": -c[..., 1], "K": c[..., 3], "N": -c[..., 5]}


#: our dof i = S_i × Capytaine's dof i (x forward both; our y, z = −its y, z; roll about the same x axis; pitch
#: and yaw about our y, z = −its): forces and motions transform alike, so F = −A ẍ gives A_ours = S A_capy S
AXES_SIGN = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def added_mass_ours(A: np.ndarray) -> np.ndarray:
    """Added mass [..., 6, 6] in our axes (x forward, y starboard, z down; about O) from Capytaine's
    (influenced, radiating): A_ours = S A S, S = AXES_SIGN (A11 = A_11, A22 = A_22, A42 = −A_42, A62 = +A_62)."""
    return AXES_SIGN[:, None] * np.asarray(A) * AXES_SIGN[None, :]


def heading_grid_check(d: dict, om: np.ndarray) -> dict:
    """checks.f_heading_grid: what a 10° grid would miss: at the odd 5° headings (5, 15, ..., 175°), the largest
    |H(β) − (H(β − 5°) + H(β + 5°))/2| (linear interpolation between the 10° neighbours) relative to max |H| of the
    quantity, over ω ≤ 0.7, 0.7 < ω ≤ 1.2 and ω > 1.2 rad/s."""
    qs = {"X": d["ex"]["X"], "Y": d["ex"]["Y"], "K": d["ex"]["K"], "N": d["ex"]["N"], "heave": d["heave"],
          "pitch": d["pitch"], "drift_X": d["drift"][..., 0], "drift_Y": d["drift"][..., 1],
          "drift_N": d["drift"][..., 2]}
    odd = [j for j, b in enumerate(BETA_DEG) if b % 10]
    bands = {"omega_le_0.7": om <= 0.7 + 1e-9, "omega_0.7_1.2": (om > 0.7 + 1e-9) & (om <= 1.2 + 1e-9),
             "omega_gt_1.2": om > 1.2 + 1e-9}
    out = {"what": "max over the odd 5 deg headings of |H(beta) - mean of H(beta -+ 5 deg)| / max |H| (the error of "
                   "linear interpolation on a 10 deg grid), per omega band"}
    for q, H in qs.items():
        H = np.asarray(H)
        scale = np.max(np.abs(H))
        e = np.array([np.abs(H[:, j] - 0.5 * (H[:, j - 1] + H[:, j + 1])) for j in odd]).max(axis=0) / scale
        out[q] = {k_: round(float(e[m_].max()), 4) for k_, m_ in bands.items()}
    return out


#: the 2.5° probe of check f (the table's mesh at three short-wave frequencies, near beam and bow-quartering seas)
OMEGA_PROBE = (1.0, 1.4, 2.0)
BETA_PROBE = tuple([60.0 + 2.5 * i for i in range(25)] + [135.0, 137.5, 140.0, 142.5, 145.0])


def heading_probe_check(res: dict, KG: float, GM: float, scales: Dict[str, float]) -> dict:
    """checks.f_heading_grid.probe_2_5deg: the error of linear interpolation on the table's own 5° grid, from a
    2.5° run (BETA_PROBE at OMEGA_PROBE): max over the 2.5° midpoints of |H(β) − mean of H(β ∓ 2.5°)| relative to
    the table's max |H| of the quantity, per ω."""
    nb = len(BETA_PROBE)
    d = derived(res, DRAUGHT, KG, GM, K_XX, K_YY, K_ZZ, nb)
    qs = {"X": d["ex"]["X"], "Y": d["ex"]["Y"], "K": d["ex"]["K"], "N": d["ex"]["N"], "heave": d["heave"],
          "pitch": d["pitch"], "drift_X": d["drift"][..., 0], "drift_Y": d["drift"][..., 1],
          "drift_N": d["drift"][..., 2]}
    mid = [j for j, b in enumerate(BETA_PROBE) if b % 5 and 0 < j < nb - 1 and BETA_PROBE[j + 1] - BETA_PROBE[j - 1] == 5]
    out = {"what": "2.5 deg run at beta 60..120, 135..145 deg: max over the 2.5 deg midpoints of |H(beta) - mean of "
                   "H(beta -+ 2.5 deg)| / max |H| of the table (the error of linear interpolation on the 5 deg grid)",
           "omega": list(OMEGA_PROBE)}
    for q, H in qs.items():
        e = np.array([np.abs(H[:, j] - 0.5 * (H[:, j - 1] + H[:, j + 1])) for j in mid]).max(axis=0) / scales[q]
        out[q] = [round(float(v), 4) for v in e]
    return out


def added_mass_checks(fine: dict, coarse: dict) -> dict:
    """checks.e_added_mass: the sway, roll and yaw added masses against the long-wave diffraction loads at
    β = 90° (a fixed body in a uniform accelerating flow a: F_diff,i = A_ij a_j, the Froude–Krylov part ρ∇ a by
    Gauss, so a_y = Y_FK / (ρ∇_mesh)), the centre of the sway added-mass force, the symmetry of A and the
    coarse mesh. The ratios tend to 1 like k (the flow's variation over the section, k T = 0.02 at the lowest
    ω): given at the two lowest ω and extrapolated linearly in k to ω → 0."""
    om = fine["omega"]
    k = om ** 2 / G
    vol = fine["mesh"]["volume_m3"]
    m = RHO * vol
    A = added_mass_ours(fine["A"])
    j = BETA_DEG.index(90)
    fk = excitation_ours(fine["FK"][:, j, :])
    dif = excitation_ours(fine["diffraction"][:, j, :])
    ay = fk["Y"] / m
    out = {"what": "long-wave checks of added_mass (our axes) at beta 90 deg: a_y = Y_FK / (rho nabla_mesh) is the "
                   "volume-mean fluid acceleration (Gauss); a fixed body in a uniform accelerating flow feels "
                   "F_diff = A a: Y_diff ~ A22 a_y, K_diff ~ A42 a_y, N_diff ~ A62 a_y. Ratios (complex: re, im) at "
                   "the two lowest omega and their linear extrapolation in k to omega -> 0; z_c = -A42/A22 = the "
                   "height (z down) of the centre of the sway added-mass force, x_c = A62/A22 its x",
           "omega": [float(om[0]), float(om[1])], "rho_nabla_mesh": _r(m)}

    def pair(num, den):
        r = num[:2] / den[:2]
        ext = r[0] - (r[1] - r[0]) * k[0] / (k[1] - k[0])
        return {"at_omega": [[round(float(v.real), 4), round(float(v.imag), 4)] for v in r],
                "extrapolated_to_omega_0": round(float(ext.real), 4)}

    out["A11_over_rho_nabla"] = round(float(A[0, 0, 0] / m), 4)
    out["A22_over_rho_nabla"] = [round(float(v), 4) for v in A[:2, 1, 1] / m]
    out["Y_FK_over_i_rho_nabla_omega2"] = [[round(float(v.real), 4), round(float(v.imag), 4)]
                                           for v in fk["Y"][:2] / (1j * m * om[:2] ** 2)]
    out["i_Y_diff_over_A22_ay"] = pair(dif["Y"], A[:, 1, 1] * ay)
    tot = fk["Y"] + dif["Y"]
    out["i_Y_total_over_Y_FK_vs_1_plus_A22_over_rho_nabla"] = [
        [round(float(abs(tot[i] / fk["Y"][i])), 4), round(float(1.0 + A[i, 1, 1] / m), 4)] for i in (0, 1)]
    out["iii_K_diff_over_A42_ay"] = pair(dif["K"], A[:, 3, 1] * ay)
    out["N_diff_over_A62_ay"] = pair(dif["N"], A[:, 5, 1] * ay)
    zc = -A[:, 3, 1] / A[:, 1, 1]
    xc = A[:, 5, 1] / A[:, 1, 1]
    out["ii_z_c_m"] = {"lowest_omega": round(float(zc[0]), 3), "min": round(float(zc.min()), 3),
                       "max": round(float(zc.max()), 3), "note": "z down: negative = above the calm waterline"}
    out["x_c_m"] = {"lowest_omega": round(float(xc[0]), 3), "min": round(float(xc.min()), 3),
                    "max": round(float(xc.max()), 3)}
    out["symmetry_A24_A42_A26_A62"] = {
        q: round(float(np.max(np.abs(A[:, a, b] - A[:, b, a])) / np.max(np.abs(A[:, b, a]))), 4)
        for q, a, b in (("A24_vs_A42", 1, 3), ("A26_vs_A62", 1, 5))}
    Ac = added_mass_ours(coarse["A"])
    out["coarse_mesh_relative_difference"] = {
        q: round(_rel(A[:, a, b], np.interp(om, coarse["omega"], Ac[:, a, b]), np.max(np.abs(A[:, a, b]))), 4)
        for q, a, b in (("A11", 0, 0), ("A22", 1, 1), ("A42", 3, 1), ("A62", 5, 1))}
    return out


def _r(v) -> float:
    v = float(v)
    return 0.0 if v == 0.0 else float(f"{v:.{SIG - 1}e}")


def _rl(a) -> list:
    return [[_r(v) for v in row] for row in np.asarray(a)]


def reflection_limit(offsets: dict, T: float, h: float, beta_deg: float) -> Dict[str, float]:
    """Short-wave asymptote of the drift of a wall-sided hull (total reflection on the illuminated side of the
    waterline; Faltinsen et al. 1980): F = −½ ρ g ∫_illuminated (k̂·n)² n dl, per unit amplitude squared, our
    axes (k̂ = the propagation direction, n the outward normal of the waterline)."""
    xs, ps, _ = _loft(offsets, T, h)
    yw = np.array([p[-1, 0] for p in ps])
    b = math.radians(beta_deg)
    k = np.array([math.cos(b), math.sin(b)])  # our axes: x forward, y starboard
    F = np.zeros(3)
    for side in (1.0, -1.0):
        P = np.column_stack([xs, side * yw])
        for i in range(len(P) - 1):
            t = P[i + 1] - P[i]
            dl = float(np.hypot(*t))
            if dl == 0.0:
                continue
            nrm = np.array([t[1], -t[0]]) / dl * side  # outward: +y side (starboard) normal points to +y
            if nrm @ np.array([0.0, side]) < 0:
                nrm = -nrm
            kn = float(k @ nrm)
            if kn < 0.0:
                f = -0.5 * RHO * G * kn ** 2 * nrm * dl
                mid = 0.5 * (P[i] + P[i + 1])
                F += [f[0], f[1], mid[0] * f[1] - mid[1] * f[0]]
    return {"X": F[0], "Y": F[1], "N": F[2]}


# --------------------------------------------------------------------------------------------- the table
H_FINE, H_COARSE, H_MSS = 1.5, 2.5, 2.0  #: panel size settings [m] (the table, check b, check a)
H_XFINE, OMEGA_XFINE, BETA_XFINE = 1.1, (2.0, 1.4), (90, 140, 180)  #: a third mesh for the short-wave drift
SYM_DOFS = ("Surge", "Heave", "Pitch")  #: the dofs free in the drift of the table
ROLL_NOTE = ("heave/pitch RAOs of the freely floating ship (the symmetric modes surge, heave, pitch; no surge "
             "stiffness); the drift of the ship free in surge, heave and pitch with sway, roll and yaw held at the wave "
             "frequency: the antisymmetric wave-frequency motions depend on GM (a run parameter of the FMU; GM 0.3 m "
             "puts the roll resonance near 0.18 rad/s) and on viscous roll damping, and move the beam-sea drift a lot "
             "(checks.drift_variants: free6 = all six dofs free with 5 % of critical viscous roll damping, an "
             "estimate); ShipX's beam-sea sway drift (check a) is close to that of the restrained ship")


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _ix(values, v) -> int:
    return int(np.argmin(np.abs(np.asarray(values, float) - v)))


def drop_omegas(res: dict, drop=OMEGA_DROPPED) -> dict:
    """The results without the frequencies `drop`."""
    keep = np.array([not any(abs(w - d) < 1e-9 for d in drop) for w in res["omega"]])
    n = len(keep)
    return {k: (v[keep] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == n and k != "theta" else v)
            for k, v in res.items()}


def derived(res: dict, T: float, KG: float, GM: float, k_xx: float, k_yy: float, k_zz: float, n_beta: int,
            zeta44: float = ZETA44) -> dict:
    """Excitation (ours), motions (ours) and drift (ours) over [n_omega, n_beta] from the raw BEM results: the
    motions of the ship floating freely (motions6; the symmetric modes surge, heave, pitch do not couple with
    the antisymmetric sway, roll, yaw of a port/starboard-symmetric hull), the drift of the ship free in
    surge, heave and pitch with sway, roll and yaw held (SYM_DOFS; drift6 = all six free, for the record)."""
    F = res["FK"] + res["diffraction"]
    ex = excitation_ours(F[:, :n_beta, :])
    xi, info = motions6(res, T, KG, GM, k_xx, k_yy, k_zz, zeta44)
    heave = np.conj(xi[:, :n_beta, I_HEAVE])
    pitch = np.conj(-xi[:, :n_beta, I_PITCH])
    sym = [DOFS.index(d) for d in SYM_DOFS]
    dr = drift(res, xi[..., sym], n_beta, dofs=SYM_DOFS)
    dr6 = drift(res, xi, n_beta, dofs=DOFS)
    return {"ex": ex, "heave": heave, "pitch": pitch, "drift": dr, "drift6": dr6, "xi": xi, "roll": info}


def _rel(a, b, scale) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / scale) if scale > 0 else 0.0


def checks_fine_coarse(fine: dict, coarse: dict, om_f, om_c, betas, betas_c=None) -> dict:
    """Max over ω and the headings 90, 135, 180° (0° too for X and drift X) of |fine − coarse| / max_ω |fine|,
    per quantity (coarse interpolated onto the fine ω when the grids differ)."""
    out = {}
    qs = {"X": fine["ex"]["X"], "Y": fine["ex"]["Y"], "K": fine["ex"]["K"], "N": fine["ex"]["N"],
          "heave": fine["heave"], "pitch": fine["pitch"], "drift_X": fine["drift"][..., 0],
          "drift_Y": fine["drift"][..., 1], "drift_N": fine["drift"][..., 2]}
    qc = {"X": coarse["ex"]["X"], "Y": coarse["ex"]["Y"], "K": coarse["ex"]["K"], "N": coarse["ex"]["N"],
          "heave": coarse["heave"], "pitch": coarse["pitch"], "drift_X": coarse["drift"][..., 0],
          "drift_Y": coarse["drift"][..., 1], "drift_N": coarse["drift"][..., 2]}
    for q in qs:
        worst = {}
        for b in (0, 90, 140, 180):
            if b in (0, 180) and q not in ("X", "heave", "pitch", "drift_X"):
                continue  # zero by symmetry there
            j = list(betas).index(b)
            jc = list(betas if betas_c is None else betas_c).index(b)
            f = qs[q][:, j]
            c = np.interp(om_f, om_c, qc[q][:, jc].real) + 1j * np.interp(om_f, om_c, np.imag(qc[q][:, jc]))
            worst[str(b)] = round(_rel(f, c, np.max(np.abs(f))), 4)
        out[q] = worst
    return out


#: headings of check (a): beam, bow-quartering (140°: 135° is not on the 10° grid of the check), head seas
MSS_BETAS = (90, 140, 180)


def mss_load(path: Path):
    import scipy.io as sio
    m = sio.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    return m["vessel"]


def mss_compare(res: dict, d: dict, mss_path: Path) -> dict:
    """Our T 9.5 m results against MSS's s175.mat at zero speed (velocity index 0), headings MSS_BETAS, at
    MSS's frequencies: amplitudes of the heave RAO (MSS: z down, so compared in amplitude), pitch RAO, force RAOs
    X, Y, K, N and the drift X, Y, N (signed)."""
    v = mss_load(mss_path)
    hd = np.degrees(v.headings)
    out = {}
    for b in MSS_BETAS:
        jm = int(np.argmin(np.abs(hd - b)))
        jo = list(res["beta_deg"]).index(b)
        rows = []
        for i, w in enumerate(res["omega"]):
            im = _ix(v.motionRAO.w, w)
            ifr = _ix(v.forceRAO.w, w)
            idr = _ix(v.driftfrc.w, w)
            row = {"omega": round(float(w), 4)}
            row["heave"] = (abs(d["heave"][i, jo]), float(v.motionRAO.amp[2][im, jm, 0]))
            row["pitch"] = (abs(d["pitch"][i, jo]), float(v.motionRAO.amp[4][im, jm, 0]))
            for q, dof in (("X", 0), ("Y", 1), ("K", 3), ("N", 5)):
                row[q] = (abs(d["ex"][q][i, jo]), float(v.forceRAO.amp[dof][ifr, jm, 0]))
            for q, dof in (("drift_X", 0), ("drift_Y", 1), ("drift_N", 2)):
                row[q] = (float(d["drift"][i, jo, dof]), float(v.driftfrc.amp[dof][idr, jm, 0]))
            rows.append(row)
        out[str(b)] = rows
    return out


#: the points of the T 9.5 m comparison with MSS asserted by tests/test_hydro_db.py, and their tolerances
#: (relative to the MSS value, plus an absolute part for near-zero values), chosen after seeing the numbers
MSS_POINTS = (0.3490659, 0.5026549, 0.6981317, 0.8975979, 1.047198, 1.256637, 1.570796)
#: (quantity, beta): (tol_rel, tol_abs, omega_min, omega_max): |ours − MSS| ≤ tol_rel |MSS| + tol_abs within
#: [omega_min, omega_max]; what is left out disagrees more (docs/MODEL.md §14.5 says by how much and why)
MSS_TOL: Dict[tuple, tuple] = {
    ("heave", 90): (0.03, 0.0, 0.0, 9.0), ("heave", 140): (0.05, 0.12, 0.0, 0.9), ("heave", 180): (0.05, 0.08, 0.0, 0.9),
    ("pitch", 90): (0.05, 0.0, 0.0, 1.1), ("pitch", 140): (0.05, 0.002, 0.0, 1.1), ("pitch", 180): (0.05, 0.002, 0.0, 1.1),
    ("X", 140): (0.25, 0.0, 0.0, 1.1), ("X", 180): (0.25, 0.0, 0.0, 0.7),
    ("Y", 90): (0.07, 0.0, 0.0, 9.0), ("Y", 140): (0.1, 6e5, 0.0, 1.1),
    ("K", 90): (0.1, 0.0, 1.0, 9.0), ("K", 140): (0.15, 2e6, 0.0, 1.3),
    ("N", 90): (0.1, 0.0, 1.0, 1.3), ("N", 140): (0.3, 0.0, 0.0, 1.3),
    ("drift_X", 140): (0.7, 0.0, 0.69, 1.3), ("drift_X", 180): (0.7, 0.0, 0.69, 1.1),
    ("drift_Y", 90): (0.05, 0.0, 1.2, 9.0), ("drift_Y", 140): (0.06, 0.0, 1.0, 9.0),
    ("drift_N", 90): (0.75, 0.0, 0.89, 9.0),
    ("drift_Y_restrained", 90): (0.45, 0.0, 0.3, 9.0), ("drift_Y_restrained", 140): (0.6, 0.0, 0.3, 9.0),
}


def mss_testdata(table: dict, mss_path: Path) -> dict:
    """tests/data/hydro_mss_s175.json: MSS's values at MSS_POINTS (with provenance) and the tolerances."""
    pairs = table["checks"]["a_mss"]["pairs_ours_mss"]
    pts = []
    for b, rows in pairs.items():
        for r in rows:
            if not any(abs(r["omega"] - w) < 1e-3 for w in MSS_POINTS):
                continue
            for (q, bq), (tr, ta, w0, w1) in MSS_TOL.items():
                if bq != int(b) or not w0 <= r["omega"] <= w1:
                    continue
                pts.append({"beta_deg": int(b), "omega": r["omega"], "quantity": q, "mss": _r(r[q][1]),
                            "ours_at_writing": _r(r[q][0]), "tol_rel": tr, "tol_abs": ta})
    return {"description": "MSS's ShipX/VERES results for the S-175 at T 9.5 m, zero speed, at a few frequencies "
                           "and headings, against which tests/test_hydro_db.py checks our Capytaine results at the "
                           "same draught (model/s175_waves.json checks.a_mss)",
            "source": {"repository": "https://github.com/cybergalactic/MSS", "path": "HYDRO/vessels_shipx/s175/s175.mat",
                       "sha256": sha256(mss_path), "licence": "MIT, Copyright (c) 2004 Thor I. Fossen",
                       "fields": "vessel.motionRAO.amp{3,5}, vessel.forceRAO.amp{1,2,4,6}, vessel.driftfrc.amp{1,2,3} "
                                 "(frequency, heading, velocity index 1 = 0 m/s); MSS axes x forward, y starboard, "
                                 "z down (heave down), headings 0 following, 90 waves to starboard, 180 head seas"},
            "units": table["conventions"]["units"],
            "comparison": "amplitudes for the RAOs and force RAOs, signed values for the drift",
            "tolerance_note": "tol_rel x |MSS| + tol_abs; ShipX is strip theory (2-D sections, its own viscous roll "
                              "damping); ours a 3-D panel method: the agreement asserted is what two such methods "
                              "should share, not more",
            "points": pts}


def condition_sr108(GM: float = GM_DEFAULT) -> dict:
    return {"L": L_PP, "draught": DRAUGHT, "KG": round(KM_MODEL - GM, 4), "GM": GM, "k_yy": K_YY}


def make_table(offsets_path: Path = OFFSETS, cache_dir: Path | None = None, mss_path: Path | None = None,
               GM: float = GM_DEFAULT, log=print, command: str = "") -> dict:
    capytaine = _capytaine()
    offsets = load_offsets(offsets_path)
    betas = list(BETA_DEG) + [270]
    nb = len(BETA_DEG)
    betas_c = list(BETA_CHECK) + [270]
    nbc = len(BETA_CHECK)
    cond = condition_sr108(GM)
    KG = cond["KG"]
    fine_all = compute(offsets, DRAUGHT, H_FINE, OMEGA, betas, cache_dir, log)
    coarse = drop_omegas(compute(offsets, DRAUGHT, H_COARSE, OMEGA, betas_c, cache_dir, log))
    fine = drop_omegas(fine_all)
    df = derived(fine, DRAUGHT, KG, GM, K_XX, K_YY, K_ZZ, nb)
    dc = derived(coarse, DRAUGHT, KG, GM, K_XX, K_YY, K_ZZ, nbc)
    om = fine["omega"]
    k = om ** 2 / G
    ms = fine["mesh"]
    ck: dict = {}
    # (b) mesh convergence
    ck["b_mesh_convergence"] = {
        "what": "max over omega of |fine - coarse| / max_omega |fine| at beta 90, 140 deg, and 0, 180 deg for X, "
                "heave, pitch, drift X (the others vanish there); the coarse mesh solved on the 10 deg headings",
        "fine": {k_: ms[k_] for k_ in ("panels", "lid_panels", "max_panel_size_m", "panel_size_setting_m", "volume_m3")},
        "coarse": {k_: coarse["mesh"].get(k_) for k_ in ("panels", "lid_panels", "max_panel_size_m",
                                                            "panel_size_setting_m", "volume_m3", "wall_time_s")},
        "relative_difference": checks_fine_coarse(df, dc, om, coarse["omega"], BETA_DEG, BETA_CHECK)}
    # (c) Haskind and symmetry
    Fd = fine["FK"] + fine["diffraction"]
    Fh = fine["FK"] + fine["haskind"]
    hk = {}
    worst = {}
    for q, dof in (("X", 0), ("Y", 1), ("heave_force", 2), ("K", 3), ("pitch_moment", 4), ("N", 5)):
        scale = np.max(np.abs(Fd[:, :nb, dof]))
        worst[q] = round(float(np.max(np.abs(Fd[:, :nb, dof] - Fh[:, :nb, dof])) / scale), 4)
    hk["max_over_table_relative_to_max_abs"] = worst
    Fa = fine_all["FK"] + fine_all["diffraction"]
    Fha = fine_all["FK"] + fine_all["haskind"]
    hk["dropped_omega"] = {str(w): {q: round(float(np.max(np.abs(Fa[i, :nb, dof] - Fha[i, :nb, dof]))
                                                   / np.max(np.abs(Fa[:, :nb, dof]))), 4)
                                    for q, dof in (("X", 0), ("heave_force", 2), ("pitch_moment", 4))}
                           for i, w in enumerate(fine_all["omega"]) if any(abs(w - d) < 1e-9 for d in OMEGA_DROPPED)}
    pts = []
    for w_, b_ in ((0.4, 180), (0.6, 140), (0.8, 90), (1.0, 140), (1.2, 180), (1.6, 90)):
        i, j = _ix(om, w_), betas.index(b_)
        pts.append({"omega": float(om[i]), "beta_deg": b_, **{
            q: round(float(abs(Fd[i, j, dof] - Fh[i, j, dof]) / abs(Fd[i, j, dof])), 4)
            for q, dof in (("X", 0), ("Y", 1), ("K", 3), ("N", 5)) if abs(Fd[i, j, dof]) > 0.02 * np.max(np.abs(Fd[:, :nb, dof]))}})
    hk["points_relative"] = pts
    ck["c_haskind"] = hk
    j90, j270 = betas.index(90), betas.index(270)
    e270 = excitation_ours(Fd[:, j270, :])
    xi270 = df["xi"][:, j270, :]
    sym = {}
    for q in ("X", "Y", "K", "N"):
        s_ = 1.0 if q == "X" else -1.0
        sym[q] = round(_rel(e270[q], s_ * df["ex"][q][:, j90], np.max(np.abs(df["ex"][q][:, j90]))), 6)
    sym["heave"] = round(_rel(np.conj(xi270[:, I_HEAVE]), df["heave"][:, j90], np.max(np.abs(df["heave"][:, j90]))), 6)
    sym["pitch"] = round(_rel(np.conj(-xi270[:, I_PITCH]), df["pitch"][:, j90], np.max(np.abs(df["pitch"][:, j90]))), 6)
    ck["c_symmetry"] = {"what": "beta = 270 deg (= -90) solved at every omega against beta = 90: max |H(270) - s H(90)| "
                                "/ max |H(90)| with s = +1 for X, heave, pitch, -1 for Y, K, N",
                        "relative_difference": sym,
                        "beta_0_180_max_abs": {q: _r(np.max(np.abs(df["ex"][q][:, [0, nb - 1]]))) for q in ("Y", "K", "N")}}
    # (d) long waves and short waves
    i0 = 0
    J0, J90, J180 = (BETA_DEG.index(b_) for b_ in (0, 90, 180))
    F3 = fine["FK"][i0, :nb, I_HEAVE]
    ld = {"omega": float(om[i0]), "k": _r(k[i0]),
          "heave_FK_over_rho_g_Awp": [round(float(abs(f) / (RHO * G * ms["A_wp_m2"])), 4) for f in F3[[J0, J90, J180]]],
          "heave_RAO_abs_beta_0_90_180": [round(float(abs(df["heave"][i0, j])), 4) for j in (J0, J90, J180)],
          "pitch_RAO_over_k_cos_beta_0_180": [round(float(abs(df["pitch"][i0, j]) / k[i0]), 4) for j in (J0, J180)],
          "X_over_rho_g_nabla_k_beta_180": round(float(abs(df["ex"]["X"][i0, J180]) / (RHO * G * ms["volume_m3"] * k[i0])), 4),
          "ratio_abs_X_omega1_over_omega0_vs_k_ratio_beta_180": [round(float(abs(df["ex"]["X"][1, J180]) / abs(df["ex"]["X"][0, J180])), 4),
                                                                 round(float(k[1] / k[0]), 4)],
          "ratio_abs_Y_omega1_over_omega0_vs_k_ratio_beta_90": [round(float(abs(df["ex"]["Y"][1, J90]) / abs(df["ex"]["Y"][0, J90])), 4),
                                                               round(float(k[1] / k[0]), 4)],
          "drift_at_lowest_omega_over_max": {q: round(float(np.max(np.abs(df["drift"][i0, :, c]))
                                                            / np.max(np.abs(df["drift"][:, :, c]))), 6)
                                             for q, c in (("X", 0), ("Y", 1), ("N", 2))}}
    refl = {str(b): {q: _r(v) for q, v in reflection_limit(offsets, DRAUGHT, H_FINE, b).items()} for b in (90, 140, 180)}
    ld["short_wave_reflection_limit_N_per_m2"] = refl
    ld["drift_at_omega_max"] = {str(b): {q: _r(df["drift"][-1, BETA_DEG.index(b), c]) for q, c in (("X", 0), ("Y", 1), ("N", 2))}
                                for b in (90, 140, 180)}
    restrained = drift(fine, None, nb)
    hp = drift(fine, motions(fine, DRAUGHT, KG, K_YY), nb)
    ld["drift_restrained_at_omega_max"] = {str(b): {q: _r(restrained[-1, BETA_DEG.index(b), c]) for q, c in (("X", 0), ("Y", 1), ("N", 2))}
                                           for b in (90, 140, 180)}
    ck["d_limits"] = ld
    var = {"what": "drift of the table (free in surge, heave, pitch) beside the ship free in all six dofs (GM, "
                   "k_xx, zeta44 of 'condition'), free in heave and pitch only, and restrained, at beta 90, 140, 180 "
                   "deg", "omega": [float(w) for w in om[::3]]}
    for b in (90, 140, 180):
        j = BETA_DEG.index(b)
        var[str(b)] = {f"{name}_{q}": [_r(v) for v in arr[::3, j, c]]
                       for name, arr in (("table", df["drift"]), ("free6", df["drift6"]), ("heave_pitch", hp),
                                         ("restrained", restrained))
                       for q, c in (("X", 0), ("Y", 1), ("N", 2))}
    ck["drift_variants"] = var
    # (b) the short-wave drift on a third, finer mesh (two frequencies, three headings)
    xf = compute(offsets, DRAUGHT, H_XFINE, OMEGA_XFINE, list(BETA_XFINE), cache_dir, log)
    xi_x, _ = motions6(xf, DRAUGHT, KG, GM, K_XX, K_YY, K_ZZ)
    dx = drift(xf, xi_x[..., [DOFS.index(d_) for d_ in SYM_DOFS]], len(BETA_XFINE), dofs=SYM_DOFS)
    seq = {"what": "drift on the meshes h = 2.5 (coarse), 1.5 (table), 1.1 m at short waves",
           "xfine_mesh": {k_: xf["mesh"].get(k_) for k_ in ("panels", "lid_panels", "max_panel_size_m",
                                                            "volume_m3", "wall_time_s")}}
    for i, w in enumerate(OMEGA_XFINE):
        ia, ic = _ix(om, w), _ix(coarse["omega"], w)
        for jb, b in enumerate(BETA_XFINE):
            j, jc = BETA_DEG.index(b), BETA_CHECK.index(b)
            seq[f"{w}_{b}"] = {q: [_r(dc["drift"][ic, jc, c]), _r(df["drift"][ia, j, c]), _r(dx[i, jb, c])]
                               for q, c in (("X", 0), ("Y", 1), ("N", 2))}
    ck["b_short_wave_drift_three_meshes"] = seq
    ck["e_added_mass"] = added_mass_checks(fine, coarse)
    if BETA_DEG[1] - BETA_DEG[0] == 5:
        ck["f_heading_grid"] = heading_grid_check(df, om)
        pr = compute(offsets, DRAUGHT, H_FINE, OMEGA_PROBE, list(BETA_PROBE), cache_dir, log)
        scales = {q: float(np.max(np.abs(v))) for q, v in (
            ("X", df["ex"]["X"]), ("Y", df["ex"]["Y"]), ("K", df["ex"]["K"]), ("N", df["ex"]["N"]),
            ("heave", df["heave"]), ("pitch", df["pitch"]), ("drift_X", df["drift"][..., 0]),
            ("drift_Y", df["drift"][..., 1]), ("drift_N", df["drift"][..., 2]))}
        ck["f_heading_grid"]["probe_2_5deg"] = heading_probe_check(pr, KG, GM, scales)
    ck["roll"] = {"omega_roll": round(df["roll"]["omega_roll"], 4), "B44_viscous": _r(df["roll"]["B44_viscous"]),
                  "zeta44": ZETA44, "k_xx": K_XX, "k_zz": K_ZZ}
    # (a) MSS at T 9.5 m
    if mss_path is not None and Path(mss_path).is_file():
        rm = compute(offsets, 9.5, H_MSS, MSS_OMEGA, betas_c, cache_dir, log)
        v = mss_load(mss_path)
        KG_m, GM_m = float(v.main.CG[2]), float(v.main.GM_T)
        kx, ky, kz = float(v.main.k44), float(v.main.k55), float(v.main.k66)
        dm = derived(rm, 9.5, KG_m, GM_m, kx, ky, kz, nbc)
        pairs = mss_compare(rm, dm, mss_path)
        restrained_m = drift(rm, None, nbc)
        for b, rows in pairs.items():  # the restrained ship's drift beside (ShipX's beam-sea drift is close to it)
            j = BETA_CHECK.index(int(b))
            for i, row in enumerate(rows):
                for q, c in (("drift_X", 0), ("drift_Y", 1), ("drift_N", 2)):
                    row[q + "_restrained"] = (float(restrained_m[i, j, c]), row[q][1])
        ck["a_mss"] = {"source": "MSS HYDRO/vessels_shipx/s175/s175.mat (ShipX/VERES strip theory, T 9.5 m, "
                                 "zero speed = velocity index 0), sha256 " + sha256(mss_path),
                       "our_condition": {"draught": 9.5, "KG": KG_m, "GM": GM_m, "k_xx": kx, "k_yy": ky, "k_zz": kz,
                                         "zeta44": ZETA44, "omega_roll": round(dm["roll"]["omega_roll"], 4),
                                         "mesh": rm["mesh"]},
                       "pairs_ours_mss": pairs}
    desc = ("Hydrodynamic database for waves of the S-175 (SR-108) hull at zero speed, deep water: first-order "
            "excitation X, Y, K, N, mean drift X, Y, N (far field; free in surge, heave, pitch) and heave/pitch RAOs, "
            "the Froude-Krylov part of the surge and sway excitation (froude_krylov) and the radiation added mass "
            "A11, A22, A42, A62 (added_mass, per omega), from the 3-D panel code Capytaine (linear potential flow). "
            "Arrays [beta][omega].")
    fk = excitation_ours(fine["FK"][:, :nb, :])
    Am = added_mass_ours(fine["A"])
    table = {
        "description": desc,
        "provenance": {"tool": "shipfmu.tools.hydro", "tool_version": TOOL_VERSION, "capytaine": capytaine.__version__,
                       "python": platform.python_version(), "numpy": np.__version__,
                       "date": time.strftime("%Y-%m-%d", time.gmtime()),
                       "offsets": "tools/data/s175_offsets.json sha256 " + sha256(offsets_path),
                       "mesh": {"panels": ms["panels"], "lid_panels": ms["lid_panels"],
                                "max_panel_size_m": ms["max_panel_size_m"], "panel_size_setting_m": ms["panel_size_setting_m"],
                                "draught_m": DRAUGHT, "trim_m": 0.0, "volume_m3": ms["volume_m3"],
                                "volume_vs_SR108_nabla": round(ms["volume_m3"] / NABLA_SR108 - 1.0, 4),
                                "x_B_m": ms["x_B_m"], "KB_m": ms["KB_m"], "A_wp_m2": ms["A_wp_m2"],
                                "wetted_area_m2": ms["wetted_area_m2"], "symmetry": "xOz (port/starboard), half solved",
                                "lid": "interior waterplane lid at z = -0.075 m (irregular frequencies; 1.9 rad/s left out, "
                                       "checks.c_haskind.dropped_omega)",
                                "wall_time_s": ms.get("wall_time_s")},
                       "command": command or "python -m shipfmu.tools.hydro"},
        "conventions": {
            "axes": "x forward, y starboard, z down; origin midship centreline calm waterline",
            "beta": "direction of wave PROPAGATION relative to the bow, measured towards starboard: 0 = following "
                    "seas, 90 = waves travelling towards starboard (coming from port), 180 = head seas; beyond 180 "
                    "use beta -> -beta: X, heave, pitch, drift X unchanged; Y, K, N, drift Y, drift N change sign",
            "phase": "incident wave elevation at O zeta(t) = a cos(omega t + eps) -> load F(t) = a Re{H exp(i(omega t "
                     "+ eps))} = a (H_re cos(omega t + eps) - H_im sin(omega t + eps)); same for the motions",
            "moments": "K about the x axis through O (positive starboard down), N about the z axis through O "
                       "(positive bow to starboard); K at G: K_G = K_O - (KG - d) Y",
            "drift": "mean force per unit amplitude squared, F = a^2 D (second order; same axes)",
            "motion": "heave positive UP [m/m], pitch positive bow UP [rad/m], at O, the ship floating freely",
            "froude_krylov": "X, Y: the Froude-Krylov part alone (incident-wave pressure on the hull) of the excitation "
                             "X, Y [beta][omega], same axes and phase; excitation - froude_krylov = the diffraction part",
            "added_mass": "[omega], our axes, radiation force F_i = -A_ij d2x_j/dt2 (+ damping): A11 surge force per "
                          "surge acceleration, A22 sway force per sway acceleration (sway to starboard), A42 roll "
                          "moment about the x axis through O per sway acceleration, A62 yaw moment about the z axis "
                          "through O per sway acceleration; A42 = -z_c A22 and A62 = x_c A22 with (x_c, z_c) the "
                          "centre of the sway added-mass force (z_c < 0 above the waterline); from Capytaine: A11, A22 "
                          "equal, A42 = -A42_capytaine, A62 = +A62_capytaine",
            "units": {"omega": "rad/s (wave frequency, deep water k = omega^2/g; zero speed: encounter = wave)",
                      "X": "N/m", "Y": "N/m", "K": "N m/m", "N": "N m/m", "drift_X": "N/m^2", "drift_Y": "N/m^2",
                      "drift_N": "N m/m^2", "heave": "m/m", "pitch": "rad/m",
                      "A11": "kg", "A22": "kg", "A42": "kg m", "A62": "kg m"}},
        "condition": {"L": L_PP, "B": 25.4, "draught": DRAUGHT, "trim": 0.0, "nabla": NABLA_SR108,
                      "nabla_mesh": ms["volume_m3"], "mass": "rho * nabla_mesh", "rho": RHO, "g": G,
                      "KG": KG, "GM": GM, "x_G": ms["x_B_m"], "k_xx": K_XX, "k_yy": K_YY, "k_zz": K_ZZ,
                      "zeta44": ZETA44, "k_xx_note": "data.py I_x'/m' (SR-108)", "k_zz_note": "data.py I_z'/m' (SR-108)",
                      "k_yy_note": "0.24 L, the ITTC S-175 seakeeping condition (an estimate for SR-108)",
                      "x_G_note": "G on the vertical of the mesh's centre of buoyancy (equilibrium at even keel)",
                      "speed": 0.0, "water_depth": "infinite", "drift_motions": ROLL_NOTE},
        "omega": [float(w) for w in om],
        "omega_left_out": list(OMEGA_DROPPED),
        "beta_deg": list(BETA_DEG),
        "excitation": {q: {"re": _rl(df["ex"][q].real.T), "im": _rl(df["ex"][q].imag.T)} for q in ("X", "Y", "K", "N")},
        "drift": {q: _rl(df["drift"][..., c].T) for q, c in (("X", 0), ("Y", 1), ("N", 2))},
        "motion": {"heave": {"re": _rl(df["heave"].real.T), "im": _rl(df["heave"].imag.T)},
                   "pitch": {"re": _rl(df["pitch"].real.T), "im": _rl(df["pitch"].imag.T)}},
        "froude_krylov": {q: {"re": _rl(fk[q].real.T), "im": _rl(fk[q].imag.T)} for q in ("X", "Y")},
        "added_mass": {q: [_r(v) for v in Am[:, a, b]] for q, a, b in (("A11", 0, 0), ("A22", 1, 1), ("A42", 3, 1),
                                                                      ("A62", 5, 1))},
        "checks": ck,
    }
    return _jsonable(table)


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.floating, float)):
        return _r(o) if isinstance(o, np.floating) else o
    if isinstance(o, np.integer):
        return int(o)
    return o


def dumps(table: dict) -> str:
    """Indented JSON with every innermost list of numbers on one line (one line per heading of a table)."""
    import re
    text = json.dumps(table, indent=1, ensure_ascii=False)
    num = r"-?[0-9][0-9.eE+-]*"
    pat = re.compile(r"\[\s*(" + num + r"(?:,\s*" + num + r")*)\s*\]")
    return pat.sub(lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text) + "\n"


# --------------------------------------------------------------------------------------------- CLI
def mss_table(ck: dict) -> str:
    """The T 9.5 m comparison with MSS (ShipX) as text."""
    a = ck.get("a_mss")
    if not a:
        return "(no MSS comparison in the table)"
    out = ["(a) T 9.5 m against MSS s175.mat (ShipX strip theory, zero speed); ours / MSS (amplitudes; drift signed)"]
    qs = ("heave", "pitch", "X", "Y", "K", "N", "drift_X", "drift_Y", "drift_N")
    for b, rows in a["pairs_ours_mss"].items():
        out.append(f" beta {b} deg")
        out.append("  omega " + " ".join(f"{q:>17s}" for q in qs))
        for r in rows:
            cells = []
            for q in qs:
                o, m = r[q]
                cells.append(f"{o:8.3g}/{m:<8.3g}")
            out.append(f"  {r['omega']:5.3f} " + " ".join(cells))
    return "\n".join(out)


def report(table: dict) -> str:
    ck = table["checks"]
    out = [f"mesh: {table['provenance']['mesh']}"]
    b = ck["b_mesh_convergence"]
    out.append(f"(b) fine {b['fine']} vs coarse {b['coarse']}")
    for q, v in b["relative_difference"].items():
        out.append(f"    {q:8s} {v}")
    out.append(f"(c) Haskind vs diffraction, max over the table / max |F|: {ck['c_haskind']['max_over_table_relative_to_max_abs']}")
    for p in ck["c_haskind"]["points_relative"]:
        out.append(f"    {p}")
    out.append(f"(c) symmetry 270 vs 90: {ck['c_symmetry']['relative_difference']}; |Y|,|K|,|N| at 0/180: "
               f"{ck['c_symmetry']['beta_0_180_max_abs']}")
    out.append("(d) long / short waves:")
    for q, v in ck["d_limits"].items():
        out.append(f"    {q}: {v}")
    out.append(mss_table(ck))
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=TABLE, help="table to write (default: model/s175_waves.json)")
    ap.add_argument("--offsets", type=Path, default=OFFSETS)
    ap.add_argument("--cache", type=Path, default=Path("hydro_cache"),
                    help="directory of the BEM results (.npz), reused when present (default ./hydro_cache)")
    ap.add_argument("--mss", type=Path, default=None,
                    help="MSS's HYDRO/vessels_shipx/s175/s175.mat for check (a) (github.com/cybergalactic/MSS)")
    ap.add_argument("--gm", type=float, default=GM_DEFAULT, help="GM of the condition [m] (KG = 10.39 - GM)")
    ap.add_argument("--mss-testdata", type=Path, default=None,
                    help="also write the MSS comparison points (tests/data/hydro_mss_s175.json) from the table")
    ap.add_argument("--check", action="store_true", help="recompute a few points (no cache) and compare with --out")
    ap.add_argument("--report", action="store_true", help="print the checks stored in --out")
    a = ap.parse_args(argv)
    if a.report:
        print(report(json.loads(a.out.read_text(encoding="utf-8"))))
        return 0
    if a.check:
        return check(a.out, a.offsets, a.gm)
    cmd = ("python -m shipfmu.tools.hydro" + (f" --mss {a.mss.name}" if a.mss else "")
           + (" --mss-testdata tests/data/" + a.mss_testdata.name if a.mss_testdata else "")
           + (f" --gm {a.gm}" if a.gm != GM_DEFAULT else ""))
    table = make_table(a.offsets, a.cache, a.mss, a.gm, command=cmd)
    a.out.write_text(dumps(table), encoding="utf-8")
    print(f"wrote {a.out}")
    if a.mss_testdata and a.mss:
        a.mss_testdata.write_text(json.dumps(mss_testdata(table, a.mss), indent=1) + "\n", encoding="utf-8")
        print(f"wrote {a.mss_testdata}")
    print(report(table))
    return 0


def check(path: Path, offsets_path: Path, GM: float) -> int:
    """Recompute three frequencies on the table's mesh and compare excitation, motions and drift (rel. 1e-4 of
    each quantity's max)."""
    table = json.loads(Path(path).read_text(encoding="utf-8"))
    offsets = load_offsets(offsets_path)
    om_all = table["omega"]
    pick = [om_all[0], om_all[len(om_all) // 2], om_all[-1]]
    res = compute(offsets, DRAUGHT, H_FINE, pick, list(BETA_DEG), None)
    c = table["condition"]
    d = derived(res, DRAUGHT, c["KG"], c["GM"], c["k_xx"], c["k_yy"], c["k_zz"], len(BETA_DEG), c["zeta44"])
    bad = 0
    idx = [om_all.index(w) for w in pick]
    for q in ("X", "Y", "K", "N"):
        t = np.array(table["excitation"][q]["re"]) + 1j * np.array(table["excitation"][q]["im"])
        err = np.max(np.abs(t[:, idx] - d["ex"][q].T)) / np.max(np.abs(t))
        print(f"excitation {q}: max rel. difference {err:.2e}")
        bad += err > 1e-4
    for q in ("heave", "pitch"):
        t = np.array(table["motion"][q]["re"]) + 1j * np.array(table["motion"][q]["im"])
        err = np.max(np.abs(t[:, idx] - d[q].T)) / np.max(np.abs(t))
        print(f"motion {q}: max rel. difference {err:.2e}")
        bad += err > 1e-4
    for q, c in (("X", 0), ("Y", 1), ("N", 2)):
        t = np.array(table["drift"][q])
        err = np.max(np.abs(t[:, idx] - d["drift"][..., c].T)) / np.max(np.abs(t))
        print(f"drift {q}: max rel. difference {err:.2e}")
        bad += err > 1e-4
    print("check: " + ("OK" if not bad else f"{bad} differences"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
