"""Current and wind: a 35 deg turning circle drifting in a current, and the heel in a beam wind.

    python examples/environment.py [--current 1.0] [--wind 20] [--fmu FMU] [--out-dir out]

Both runs go through the FMU (fmpy's simulate_fmu, inputs held at their start values). The first
figure shows the track over the ground in a current of --current m/s flowing towards East beside the
still-water circle, which it equals after subtracting V_c t. The second shows roll, sway velocity and
the wind's heeling moment for a ship on a straight course (rudder 0) meeting a true wind of --wind m/s
from port (from West): it heels and drifts to leeward (starboard).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from fmpy import simulate_fmu

from shipfmu.build import ensure_fmu

DEG = math.pi / 180.0
OUTS = ["x", "y", "psi", "phi", "v", "sog", "K_wind", "Y_wind"]


def _sim(fmu, stop, **start):
    return simulate_fmu(str(fmu), start_time=0.0, stop_time=stop, output_interval=1.0, start_values=start,
                        output=OUTS)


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
    calm = _sim(fmu, 300.0)
    beam = _sim(fmu, 300.0, wind_speed=wind, wind_direction=-90 * DEG)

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

    fig, axs = plt.subplots(3, 1, figsize=(7.5, 7.0), sharex=True)
    tb = beam["time"]
    axs[0].plot(calm["time"], [math.degrees(a) for a in calm["phi"]], color="0.4", label="calm")
    axs[0].plot(tb, [math.degrees(a) for a in beam["phi"]], color="C0", label=f"wind {wind:g} m/s from port")
    axs[0].set_ylabel("roll φ [°]\n(+ = starboard down)")
    axs[1].plot(calm["time"], calm["v"], color="0.4")
    axs[1].plot(tb, beam["v"], color="C0")
    axs[1].set_ylabel("sway v [m/s]\n(+ = to starboard)")
    axs[2].plot(tb, beam["K_wind"] / 1e6, color="C3", label="K_wind")
    axs[2].set_ylabel("heeling moment\nK_wind [MN·m]")
    axs[2].set_xlabel("time [s]")
    for a in axs:
        a.grid(alpha=0.3)
    axs[0].legend(loc="lower right", fontsize=9)
    axs[0].set_title("SR-108 on a straight course (rudder 0, 70 rpm, GM 0.3 m) in a beam wind")
    fig.tight_layout()
    p2 = out / "environment_beam_wind.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    print(f"turning circle in a {current:g} m/s current: drift after 900 s "
          f"{math.hypot(drift['x'][-1] - still['x'][-1], drift['y'][-1] - still['y'][-1]):.1f} m "
          f"(V_c t = {current * 900:.1f} m); plot {p1}")
    k30 = min(range(len(tb)), key=lambda k: abs(tb[k] - 30.0))
    print(f"beam wind {wind:g} m/s from port: roll {math.degrees(beam['phi'][k30]):+.2f} deg and sway "
          f"{beam['v'][k30]:+.3f} m/s at 30 s (to leeward); plot {p2}")
    return {"still": still, "drift": drift, "calm": calm, "beam": beam, "plots": (p1, p2)}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--current", type=float, default=1.0, help="current speed [m/s], towards East")
    ap.add_argument("--wind", type=float, default=20.0, help="true wind speed [m/s], from West (port beam)")
    ap.add_argument("--out-dir", default="out")
    ap.add_argument("--fmu", help="dist/ship.fmu (default) or dist/ship-native.fmu; built when missing or stale")
    a = ap.parse_args()
    run(fmu=ensure_fmu(a.fmu) if a.fmu else None, current=a.current, wind=a.wind, out_dir=a.out_dir)
