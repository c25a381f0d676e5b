"""A heading autopilot designed from the linear model (LQR with integral action), run through the native FMU.

    python examples/autopilot_lqr.py [--gm 0.3] [--roll-model sohn_kim] [--rpm 70] [--fmu dist/ship-native.fmu]

Design (docs/LINEARIZE.md): `shipfmu.tools.linearize` about the straight run gives the sway-yaw-roll-rudder
model, states v, r, psi, p, phi, δ (the steering gear's δ̇ = δ_c - δ) and the rudder order δ_c; an integral
z = ∫(psi - psi_d) dt is appended; the LQR gain minimises ∫ (x'Qx + R δ_c²) dt (scipy.linalg.solve_continuous_are)
and the law is δ_c = -K [v, r, psi - psi_d, p, phi, δ, z]. The heading order passes a critically damped
second-order reference filter (ω_ref), as autopilots do, so that the rudder order moves within the steering
gear's 5 °/s: the linear model knows no rate limit. The same law closes the loop around the FMU (CS, 0.1 s steps,
the full state read from its outputs) and around the linear model (the prediction); the figure shows both.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from shipfmu.fmu.ensure import ensure_fmu, script_fmu
from shipfmu.model.data import ROLL_MODELS
from shipfmu.tools.drivers import Stepper, start_values
from shipfmu.tools.linearize import LinearizeError, OperatingPoint, linearize

STATES = ("v", "r", "psi", "p", "phi", "rudder_angle")  #: the design model's states, then z = ∫(psi - psi_d)
#: heading orders [deg] from these times [s]: steps of +10°, -10°, +20°, -20°
ORDERS = ((0.0, 10.0), (300.0, 0.0), (600.0, 20.0), (900.0, 0.0))
STOP = 1200.0  #: [s]
STEP = 0.1  #: communication step [s]
#: LQR weights, each the size that costs 1: heading error 2°, its integral 2° for 40 s, yaw rate 0.3 °/s, roll 2°
#: (SR-108 at GM 0.3 m heels outwards a few degrees in a turn), rudder order 10°
WEIGHTS = {"psi": math.radians(2.0), "z": math.radians(2.0) * 40.0, "r": math.radians(0.3),
           "phi": math.radians(2.0), "delta_c": math.radians(10.0)}
OMEGA_REF = 0.08  #: reference filter's natural frequency [rad/s] (critically damped)
#: the FMU's heading may depart from the linear prediction by this much [deg] (docs/LINEARIZE.md: measured 0.23°
#: at GM 0.3 m, 70 rpm; the test's bound); beyond it the linear design is outside its range: a warning
HEADING_BOUND_DEG = 0.5


def design(lin) -> dict:
    """The augmented model (A, B over STATES + z) and the LQR gain K of δ_c = -K x (x: deviations, z appended)."""
    from scipy.linalg import solve_continuous_are
    n = len(STATES)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = lin.block(STATES, STATES)
    A[n, STATES.index("psi")] = 1.0  # ż = psi - psi_d
    B = np.zeros((n + 1, 1))
    B[:n, 0] = lin.block(STATES, ["rudder"], "B")[:, 0]
    Q = np.zeros((n + 1, n + 1))
    for name, scale in WEIGHTS.items():
        if name != "delta_c":
            i = n if name == "z" else STATES.index(name)
            Q[i, i] = 1.0 / scale ** 2
    R = np.array([[1.0 / WEIGHTS["delta_c"] ** 2]])
    P = solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    return {"A": A, "B": B, "K": K, "closed_loop_eigenvalues": np.linalg.eigvals(A - B @ K)}


def reference(t: np.ndarray) -> tuple:
    """(order, psi_d) [rad] at times t: the stepped order through the critically damped filter
    psi_d'' + 2 ω psi_d' + ω² psi_d = ω² order, integrated exactly over each step (the order is held)."""
    order = np.zeros_like(t)
    for t0, deg in ORDERS:
        order[t >= t0 - 1e-9] = math.radians(deg)
    from scipy.linalg import expm
    w = OMEGA_REF
    F = np.array([[0.0, 1.0], [-w * w, -2.0 * w]])
    G = np.array([0.0, w * w])
    dt = t[1] - t[0]
    Phi = expm(F * dt)
    Gam = np.linalg.solve(F, (Phi - np.eye(2)) @ G)
    s = np.zeros(2)
    psi_d = np.zeros_like(t)
    for k in range(len(t)):
        psi_d[k] = s[0]
        s = Phi @ s + Gam * order[k]
    return order, psi_d


def fly(fmu, lin, K: np.ndarray, t: np.ndarray, psi_d: np.ndarray, setup: dict) -> dict:
    """The closed loop through the FMU: after each step read the state, set δ_c = -K x (the integral by the
    trapezoid rule). Returns the columns of the run."""
    x0 = lin.x0_of
    cols = {k: [] for k in ("psi", "r", "phi", "rudder_angle", "rudder_cmd", "u", "v", "p")}
    z = 0.0
    e_prev = None
    with Stepper(fmu, setup) as s:
        for k in range(len(t)):
            o = s.outputs()
            e = o["psi"] - psi_d[k]
            if e_prev is not None:
                z += 0.5 * (e + e_prev) * STEP
            e_prev = e
            x = np.array([o["v"] - x0["v"], o["r"] - x0["r"], e, o["p"] - x0["p"], o["phi"] - x0["phi"],
                          o["rudder_angle"] - x0["rudder_angle"], z])
            cmd = float(-(K @ x)[0])
            for name in cols:
                cols[name].append(cmd if name == "rudder_cmd" else o[name])
            if k + 1 < len(t):
                s.set("rudder", cmd)
                s.step(STEP)
                s.t = (k + 1) * STEP
        warnings = s.warnings()
    out = {k: np.asarray(v) for k, v in cols.items()}
    out["time"], out["fmu_warnings"] = t, warnings
    return out


def predict(des: dict, t: np.ndarray, psi_d: np.ndarray) -> dict:
    """The linear closed loop with the same law and the same psi_d: ẋ = (A - BK) x + b psi_d, where psi_d enters
    through e = psi - psi_d in the law (-B K_psi) and in ż (-1)."""
    from scipy.signal import lsim
    A, B, K = des["A"], des["B"], des["K"]
    n = len(STATES)
    ip = STATES.index("psi")
    Acl = A - B @ K
    # the law's psi term acts on e = psi - psi_d: + B K_psi psi_d; ż = psi - psi_d: -psi_d
    b = B[:, 0] * K[0, ip]
    b[n] -= 1.0
    C = np.vstack([np.eye(n + 1), -K])
    D = np.zeros((n + 2, 1))
    D[n + 1, 0] = K[0, ip]
    _, y, _ = lsim((Acl, b[:, None], C, D), psi_d, t)
    out = {name: y[:, i] for i, name in enumerate(STATES)}
    out["rudder_cmd"] = y[:, n + 1]
    return out


def step_metrics(t, psi, order, band_deg: float = 1.0) -> list:
    """Per heading order: overshoot [deg] beyond it (away from where it came from), the time [s] after the
    order at which |psi - order| last exceeded band_deg (the settling time), and the final error [deg]."""
    out = []
    times = [t0 for t0, _ in ORDERS] + [t[-1] + STEP]
    prev = 0.0
    for (t0, deg), t1 in zip(ORDERS, times[1:]):
        sel = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
        e = np.degrees(psi[sel]) - deg
        sign = 1.0 if deg > prev else -1.0
        over = max(0.0, float(np.max(sign * e)))
        outside = np.nonzero(np.abs(e) > band_deg)[0]
        settle = float(t[sel][outside[-1]] - t0 + STEP) if len(outside) else 0.0
        out.append({"order_deg": deg, "change_deg": deg - prev, "overshoot_deg": over, "settling_s": settle,
                    "final_error_deg": float(e[-1])})
        prev = deg
    return out


def run(show_plot: bool = False, fmu=None, GM: float = 0.3, roll_model: str = "sohn_kim", rpm: float = 70.0,
        out="out/examples/autopilot_lqr.png") -> dict:
    """Design, fly, predict, plot; return {"design", "run", "linear", "metrics", "linear_metrics", "plot"}."""
    check_out(out)  # before the 1200 s run, not after it in matplotlib
    if roll_model == "frozen_roll":
        raise ValueError("the design model holds roll (p, phi): use sohn_kim or son_nomoto")
    fmu = fmu or ensure_fmu("dist/ship-native.fmu")
    rm = {v: k for k, v in ROLL_MODELS.items()}[roll_model]
    lin = linearize(OperatingPoint(GM=GM, roll_model=rm, rpm=rpm), fmu)
    des = design(lin)
    t = np.round(np.arange(0.0, STOP + STEP / 2, STEP), 9)
    order, psi_d = reference(t)
    res = fly(fmu, lin, des["K"], t, psi_d, start_values(roll_model=roll_model, GM=GM, rpm=rpm))
    pred = predict(des, t, psi_d)
    m, ml = step_metrics(t, res["psi"], order), step_metrics(t, pred["psi"], order)
    dt_cmd = np.diff(res["rudder_cmd"]) / STEP
    summary = {"max_rudder_deg": float(np.degrees(np.max(np.abs(res["rudder_angle"])))),
               "max_rudder_order_rate_deg_s": float(np.degrees(np.max(np.abs(dt_cmd)))),
               "max_roll_deg": float(np.degrees(np.max(np.abs(res["phi"])))),
               "max_heading_difference_to_linear_deg": float(np.degrees(np.max(np.abs(res["psi"] - pred["psi"])))),
               "min_speed_m_s": float(np.min(res["u"])), "approach_speed_m_s": float(res["u"][0])}
    print(f"LQR heading autopilot, GM {GM:g} m, {roll_model}, {rpm:g} rpm: K = "
          + ", ".join(f"{n} {k:.4g}" for n, k in zip(STATES + ("z",), des["K"][0])))
    ev = sorted(des["closed_loop_eigenvalues"], key=lambda l: -l.real)
    print("  closed-loop eigenvalues: " + ", ".join(f"{l.real:.4f}{l.imag:+.4f}i" for l in ev))
    for a, b in zip(m, ml):
        print(f"  order {a['order_deg']:+5.0f} deg ({a['change_deg']:+.0f}): overshoot {a['overshoot_deg']:.2f} deg "
              f"(linear {b['overshoot_deg']:.2f}), within 1 deg after {a['settling_s']:.0f} s "
              f"(linear {b['settling_s']:.0f} s), final error {a['final_error_deg']:+.3f} deg")
    print("  " + ", ".join(f"{k} {v:.3g}" for k, v in summary.items()))
    png = _plot(t, order, psi_d, res, pred, out, f"SR-108 LQR heading autopilot from the linear model, GM {GM:g} m, "
                                                f"{roll_model}, {rpm:g} rpm: the FMU (native, CS) and the linear loop")
    print(f"  plot: {png}")
    summary["warnings"] = departures(summary, lin.point.rudder_max)
    for w in summary["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    if show_plot:
        import webbrowser
        webbrowser.open(png.resolve().as_uri())
    return {"design": des, "linearization": lin, "run": res, "linear": pred, "order": order, "psi_d": psi_d,
            "metrics": m, "linear_metrics": ml, "summary": summary, "plot": png}


def check_out(out) -> None:
    """Refuse (ValueError) a figure file whose extension matplotlib cannot write."""
    from matplotlib.backend_bases import FigureCanvasBase
    ext = Path(out).suffix.lower().lstrip(".")
    kinds = FigureCanvasBase.get_supported_filetypes()
    if ext not in kinds:
        raise ValueError(f"--out {out}: {'.' + ext if ext else 'no extension'} is not a figure format matplotlib "
                         f"writes; use .png (or {', '.join('.' + k for k in sorted(kinds) if k != 'png')})")


def departures(summary: dict, rudder_max: float) -> list:
    """Why the FMU's run is outside the linear design (each a line), [] when within HEADING_BOUND_DEG of the
    linear prediction and off the rudder limit."""
    out = []
    d = summary["max_heading_difference_to_linear_deg"]
    if d > HEADING_BOUND_DEG:
        out.append(f"the FMU's heading departs {d:.3g} deg from the linear prediction, beyond the "
                   f"{HEADING_BOUND_DEG:g} deg of docs/LINEARIZE.md: the linear design does not hold here")
    if summary["max_rudder_deg"] >= math.degrees(rudder_max) - 0.01:
        out.append(f"the rudder reached its limit {math.degrees(rudder_max):g} deg (saturated): the linear model "
                   "knows no limit")
    return out


def main(argv=None) -> int:
    """The command line: one line on stderr and exit 2 for what cannot be designed or written."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gm", type=float, default=0.3, help="metacentric height [m] (default: 0.3)")
    ap.add_argument("--roll-model", default="sohn_kim", choices=["sohn_kim", "son_nomoto"])
    ap.add_argument("--rpm", type=float, default=70.0, help="shaft speed [rpm] (default: 70)")
    ap.add_argument("--out", default="out/examples/autopilot_lqr.png",
                    help="PNG to write (default: out/examples/autopilot_lqr.png; the manual's figure is "
                         "docs/img/autopilot_lqr.png)")
    ap.add_argument("--fmu", default="dist/ship-native.fmu", help="an FMU with Model Exchange and Co-Simulation "
                                                                 "(the native one); built when missing or stale")
    a = ap.parse_args(argv)
    try:
        check_out(a.out)
        run(fmu=script_fmu(ap.prog, a.fmu), GM=a.gm, roll_model=a.roll_model, rpm=a.rpm, out=a.out)
    except (LinearizeError, ValueError) as e:
        print(f"{ap.prog}: error: {e}", file=sys.stderr)
        return 2
    return 0


def _plot(t, order, psi_d, res, pred, out, title):
    from shipfmu.tools.plotting import pyplot, save_figure
    plt = pyplot()
    fig, ax = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    d = np.degrees
    ax[0].plot(t, d(order), color="0.6", lw=1, ls="--", label="order")
    ax[0].plot(t, d(psi_d), color="0.3", lw=1, label="filtered order ψ_d")
    ax[0].plot(t, d(res["psi"]), color="C0", lw=1.8, label="FMU")
    ax[0].plot(t, d(pred["psi"]), color="C1", lw=1.2, ls=":", label="linear model")
    ax[0].set_ylabel("heading ψ [deg]")
    ax[1].plot(t, d(res["rudder_angle"]), color="C0", lw=1.5, label="FMU rudder angle")
    ax[1].plot(t, d(res["rudder_cmd"]), color="C2", lw=0.8, label="FMU rudder order")
    ax[1].plot(t, d(pred["rudder_angle"]), color="C1", lw=1.2, ls=":", label="linear rudder angle")
    ax[1].set_ylabel("rudder [deg]")
    ax[2].plot(t, d(res["r"]), color="C0", lw=1.5, label="FMU")
    ax[2].plot(t, d(pred["r"]), color="C1", lw=1.2, ls=":", label="linear model")
    ax[2].set_ylabel("yaw rate r [deg/s]")
    ax[3].plot(t, d(res["phi"]), color="C0", lw=1.5, label="FMU")
    ax[3].plot(t, d(pred["phi"]), color="C1", lw=1.2, ls=":", label="linear model")
    ax[3].set_ylabel("roll φ [deg]")
    ax[3].set_xlabel("time [s]")
    for a, where in zip(ax, ("center right", "upper right", "upper right", "upper right")):
        a.grid(alpha=0.3)
        a.legend(loc=where, fontsize=8, ncol=4)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out)


if __name__ == "__main__":
    sys.exit(main())
