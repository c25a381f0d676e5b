"""Current and wind: a 35 deg turning circle drifting in a current, and the heel in a beam wind.

    python examples/environment.py [--current 1.0] [--wind 20] [--fmu FMU] [--out-dir out]

Both runs go through the FMU (fmpy's simulate_fmu, inputs held at their start values). The first
figure shows the track over the ground in a current of --current m/s flowing towards East beside the
still-water circle, which it equals after subtracting V_c t. The second shows a ship holding its
course North (a PD heading autopilot on the rudder, stepped through fmi.Stepper) when a true wind of
--wind m/s from port (from West) sets in: it heels and drifts to leeward (starboard) and needs a
little rudder to hold the heading.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from fmpy import simulate_fmu

from shipfmu.fmu.ensure import ensure_fmu, script_fmu
from shipfmu.tools.drivers import Stepper

DEG = math.pi / 180.0
OUTS = ["x", "y", "psi", "phi", "v", "sog", "K_wind", "Y_wind"]


def _sim(fmu, stop, **start):
    return simulate_fmu(str(fmu), start_time=0.0, stop_time=stop, output_interval=1.0, start_values=start,
                        output=OUTS)


def hold_course(fmu, stop: float, h: float = 0.5, K: float = 2.0, T_d: float = 30.0, **start) -> dict:
    """Heading 0 held by rudder = -K (psi + T_d r), saturated at 35 deg; returns the columns every h."""
    cols = {k: [] for k in ("time", "psi", "phi", "v", "rudder_angle", "K_wind", "Y_wind")}
    with Stepper(fmu, start) as s:
        o = s.outputs()
        while True:
            for k in cols:
                cols[k].append(s.t if k == "time" else o[k])
            if s.t >= stop - 1e-9:
                return cols
            s.set("rudder", max(-35 * DEG, min(35 * DEG, -K * (o["psi"] + T_d * o["r"]))))
            s.step(h)
            o = s.outputs()


def run(fmu=None, current: float = 1.0, wind: float = 20.0, out_dir="out") -> dict:
    """Simulate both cases and write the figures; return the runs and the PNG paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fmu = fmu or ensure_fmu()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    still = _sim(fmu, 900.0, rudder=35 * DEG)
    drift = _sim(fmu, 900.0, rudder=35 * DEG, current_speed=current, current_direction=90 * DEG)
    calm = hold_course(fmu, 300.0)
    beam = hold_course(fmu, 300.0, wind_speed=wind, wind_direction=-90 * DEG)

    fig, ax = plt.subplots(figsize=(9.0, 4.6))
    ax.plot(still["y"], still["x"], color="0.4", label="still water")
    ax.plot(drift["y"], drift["x"], color="C0", label=f"current {current:g} m/s towards East")
    t = drift["time"]
    ax.plot(drift["y"] - current * t, drift["x"], "--", color="C1", lw=1,
            label="the same minus $V_c t$ (= still water)")
    for k in range(0, len(t), 150):
        ax.plot(drift["y"][k], drift["x"][k], "o", ms=3, color="C0")
        ax.annotate(f"{t[k]:.0f} s", (drift["y"][k], drift["x"][k]), fontsize=8, xytext=(5, -10),
                    textcoords="offset points")
    ax.set_aspect("equal")
    ax.set_xlabel("East y [m]")
    ax.set_ylabel("North x [m]")
    ax.set_title("SR-108, 35° starboard turn, 70 rpm, GM 0.3 m: track over the ground", pad=24)
    ax.margins(x=0.04, y=0.1)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    p1 = out / "environment_current_turn.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)

    fig, axs = plt.subplots(4, 1, figsize=(7.5, 8.5), sharex=True)
    tb = beam["time"]
    deg = lambda xs: [math.degrees(a) for a in xs]  # noqa: E731
    axs[0].plot(calm["time"], deg(calm["phi"]), color="0.4", label="calm")
    axs[0].plot(tb, deg(beam["phi"]), color="C0", label=f"true wind {wind:g} m/s from port (West)")
    axs[0].set_ylabel("roll φ [°]\n(+ = starboard down)")
    axs[1].plot(calm["time"], calm["v"], color="0.4")
    axs[1].plot(tb, beam["v"], color="C0")
    axs[1].set_ylabel("sway v [m/s]\n(+ = to starboard)")
    axs[2].plot(tb, deg(beam["psi"]), color="C0", label="heading ψ")
    axs[2].plot(tb, deg(beam["rudder_angle"]), color="C2", label="rudder δ")
    axs[2].set_ylabel("[°]")
    axs[2].legend(loc="center right", fontsize=8, ncol=2)  # between the rudder (above) and the heading
    axs[3].plot(tb, [k / 1e6 for k in beam["K_wind"]], color="C3")
    axs[3].set_ylabel("heeling moment\nK_wind [MN·m]")
    axs[3].set_xlabel("time [s]")
    for a in axs:
        a.grid(alpha=0.3)
    axs[0].legend(loc="lower right", fontsize=8)
    axs[0].set_title("SR-108 holding course North (PD autopilot, 70 rpm, GM 0.3 m) in a beam wind")
    fig.tight_layout()
    p2 = out / "environment_beam_wind.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    print(f"turning circle in a {current:g} m/s current: drift after 900 s "
          f"{math.hypot(drift['x'][-1] - still['x'][-1], drift['y'][-1] - still['y'][-1]):.1f} m "
          f"(V_c t = {current * 900:.1f} m); plot {p1}")
    k30 = min(range(len(tb)), key=lambda k: abs(tb[k] - 30.0))
    print(f"beam wind {wind:g} m/s from port, course held: roll {math.degrees(beam['phi'][k30]):+.2f} deg and "
          f"sway {beam['v'][k30]:+.3f} m/s at 30 s; after 300 s roll {math.degrees(beam['phi'][-1]):+.2f} deg, "
          f"sway {beam['v'][-1]:+.3f} m/s, rudder {math.degrees(beam['rudder_angle'][-1]):+.2f} deg, heading "
          f"{math.degrees(beam['psi'][-1]):+.2f} deg (the bow a little to windward: the hull's drift moment outweighs the wind's, docs/INTERFACE.md); "
          f"plot {p2}")
    return {"still": still, "drift": drift, "calm": calm, "beam": beam, "plots": (p1, p2)}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--current", type=float, default=1.0, help="current speed [m/s], towards East")
    ap.add_argument("--wind", type=float, default=20.0, help="true wind speed [m/s], from West (port beam)")
    ap.add_argument("--out-dir", default="out")
    ap.add_argument("--fmu", help="dist/ship.fmu (default) or dist/ship-native.fmu; built when missing or stale")
    a = ap.parse_args()
    run(fmu=script_fmu(ap.prog, a.fmu), current=a.current, wind=a.wind, out_dir=a.out_dir)
