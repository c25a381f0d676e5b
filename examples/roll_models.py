"""How far the default roll coupling (sohn_kim) is from Son & Nomoto's (son_nomoto), per manoeuvre and GM.

    python examples/roll_models.py [--fmu dist/ship-native.fmu] [--gm 0.3,0.5,1,3] [--quick] [--markdown] [--coupling]

Runs through the FMU, with shipfmu.trials, for each GM (default 0.3, 0.5, 1.0 and 3.0 m) and both
roll models: the 35° and 10° turning circles (advance at 90°, tactical diameter, steady heel), the
10°/10° and 20°/20° zigzags (first and second overshoot) and the steady yaw rate at 1° and 5°
rudder (a one-point spiral: held until r and U are steady). Prints sohn_kim, son_nomoto and the
difference sohn_kim − son_nomoto: in percent of son_nomoto, for heel in degrees. `--quick`: GM
0.3 m only and four manoeuvres (35° and 10° turns, 10°/10° zigzag, 1° rudder); `--markdown`: the
table as in docs/VALIDATION.md; `--coupling`: instead, why they differ (each model's heel-dependent yaw
moment at sohn_kim's steady turns, as a share of the hull's sway-yaw moment). The default FMU is
the native one (`shipfmu build --native`): ~35x faster than dist/ship.fmu with the same physics;
the whole table takes 27 s with it (measured 2026-12-23, two cores, docs/VALIDATION.md).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from shipfmu.model.data import SOHN_KIM, SON_NOMOTO, Coefficients
from shipfmu.model.hull import N_H_sway, roll_coupling
from shipfmu.trials import L, TrialSetup, spiral_trial, turning_trial, zigzag_trial
from shipfmu.trials.cli import one_line_errors

MODELS = ("sohn_kim", "son_nomoto")
GMS = (0.3, 0.5, 1.0, 3.0)
FMU = Path("dist") / "ship-native.fmu"

#: manoeuvre key -> (label, [(metric key, label, unit)])
MANOEUVRES = {
    "turn35": ("35° turning circle", [("advance_90_m", "advance", "m"),
                                      ("tactical_diameter_180_m", "tactical diameter", "m"),
                                      ("steady_heel_deg", "steady heel", "°")]),
    "turn10": ("10° turning circle", [("advance_90_m", "advance", "m"),
                                      ("tactical_diameter_180_m", "tactical diameter", "m"),
                                      ("steady_heel_deg", "steady heel", "°")]),
    "zz10": ("10°/10° zigzag", [("first_overshoot_deg", "1st overshoot", "°"),
                                ("second_overshoot_deg", "2nd overshoot", "°")]),
    "zz20": ("20°/20° zigzag", [("first_overshoot_deg", "1st overshoot", "°"),
                                ("second_overshoot_deg", "2nd overshoot", "°")]),
    "r1": ("steady turn, 1° rudder", [("r_deg_s", "yaw rate", "°/s")]),
    "r5": ("steady turn, 5° rudder", [("r_deg_s", "yaw rate", "°/s")]),
}
QUICK = ("turn35", "turn10", "zz10", "r1")


def measure(fmu, kind: str, setup: TrialSetup) -> dict:
    """The metrics of one manoeuvre `kind` (a MANOEUVRES key) for one roll model and GM."""
    if kind.startswith("turn"):
        return turning_trial(fmu, setup, float(kind[4:]), plot=False).metrics
    if kind.startswith("zz"):
        a = float(kind[2:])
        return zigzag_trial(fmu, setup, a, a, plot=False).metrics
    # one spiral point from a straight run; the settling tolerance is a fifth of the trial's
    # (5e-4 °/s is 0.4 % of r at 1° rudder), the hold long enough for the surge to recover
    m = spiral_trial(fmu, setup, rudders_deg=(float(kind[1:]),), tol_deg_s=1e-4, hold_max=3000.0,
                     progress=False, plot=False).metrics
    point = m["branches"]["down"][0]
    if not point["settled"]:
        raise RuntimeError(f"{kind}: the yaw rate did not settle in {point['hold_s']:g} s ({setup.label()})")
    return point


def run(fmu=FMU, gms=GMS, kinds=tuple(MANOEUVRES), log=None) -> list:
    """Run every (GM, manoeuvre, model); return rows
    {"GM", "kind", "manoeuvre", "key", "quantity", "unit", "sohn_kim", "son_nomoto", "diff", "diff_unit"}."""
    rows = []
    for gm in gms:
        for kind in kinds:
            label, quantities = MANOEUVRES[kind]
            if log:
                log(f"GM {gm:g} m: {label}")
            got = {model: measure(fmu, kind, TrialSetup(roll_model=model, GM=gm)) for model in MODELS}
            for key, name, unit in quantities:
                a, b = (got[model][key] for model in MODELS)
                heel = key.endswith("heel_deg")
                rows.append({"GM": gm, "kind": kind, "manoeuvre": label, "key": key, "quantity": name, "unit": unit,
                             "sohn_kim": a, "son_nomoto": b, "diff": a - b if heel else 100.0 * (a - b) / b,
                             "diff_unit": "°" if heel else "%"})
    return rows


def coupling(fmu=FMU, gms=(0.3, 3.0), rudders=(1.0, 10.0, 35.0)) -> list:
    """Why the models differ: the heel-dependent yaw moment N_roll of each model, evaluated at the
    same state, sohn_kim's steady starboard turn (v', r', φ measured through the FMU), as a share
    of the hull's own sway-yaw moment N_v v' + N_r r' + cubic terms there (a negative share: it
    acts against that moment, with the rudder). Rows {"GM", "rudder_deg", "v", "r", "phi_deg",
    "sohn_kim", "son_nomoto"} (v', r' non-dimensional, shares as fractions)."""
    c, rows = Coefficients(), []
    for gm in gms:
        for d in rudders:
            m = turning_trial(fmu, TrialSetup(GM=gm), d, duration=3000.0, plot=False).metrics
            U = m["U_steady_m_s"]
            v, r, phi = m["v_steady_m_s"] / U, m["r_steady_rad_s"] * L / U, math.radians(m["steady_heel_deg"])
            hull = N_H_sway(c, v, r, c.N_v, c.N_r)
            share = {name: roll_coupling(c, v, r, phi, model)[1] / hull
                     for name, model in (("sohn_kim", SOHN_KIM), ("son_nomoto", SON_NOMOTO))}
            rows.append({"GM": gm, "rudder_deg": d, "v": v, "r": r, "phi_deg": m["steady_heel_deg"], **share})
    return rows


def coupling_table(rows: list) -> str:
    head = f"{'GM [m]':>6} {'rudder':>6} {'v_prime':>8} {'r_prime':>8} {'heel':>7}  N_roll/N_hull: {'sohn_kim':>8} {'son_nomoto':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(_minus(f"{r['GM']:>6g} {r['rudder_deg']:>5g}° {r['v']:>8.4f} {r['r']:>8.4f} {r['phi_deg']:>6.2f}°"
                            f"  {'':>14} {100 * r['sohn_kim']:>6.1f} % {100 * r['son_nomoto']:>8.1f} %"))
    return "\n".join(lines)


def _minus(text: str) -> str:
    return text.replace("-", "\u2212")


def _value(row: dict, model: str) -> str:
    digits = {"°/s": 4, "m": 1}.get(row["unit"], 3 if row["key"].endswith("heel_deg") else 2)
    return _minus(f"{row[model]:.{digits}f}")


def _diff(row: dict) -> str:
    return _minus(f"{row['diff']:+.3f}°" if row["diff_unit"] == "°" else f"{row['diff']:+.1f} %")


def text_table(rows: list) -> str:
    head = f"{'GM [m]':>6}  {'manoeuvre':<23} {'quantity':<22} {'sohn_kim':>9} {'son_nomoto':>10}  difference"
    lines = [head, "-" * len(head)]
    for r in rows:
        q = f"{r['quantity']} [{r['unit']}]"
        lines.append(f"{r['GM']:>6g}  {r['manoeuvre']:<23} {q:<22} {_value(r, 'sohn_kim'):>9} "
                     f"{_value(r, 'son_nomoto'):>10}  {_diff(r)}")
    return "\n".join(lines)


def markdown_table(rows: list) -> str:
    """The table of docs/VALIDATION.md: one row per manoeuvre and quantity, one column per GM, each cell
    'sohn_kim / son_nomoto (difference)'."""
    gms = sorted({r["GM"] for r in rows})
    by = {(r["kind"], r["key"], r["GM"]): r for r in rows}
    order = list(dict.fromkeys((r["kind"], r["key"]) for r in rows))
    lines = ["| manoeuvre | quantity | " + " | ".join(f"GM {g:g} m" for g in gms) + " |",
             "|---|---|" + "---|" * len(gms)]
    for kind, key in order:
        first = next(r for r in rows if (r["kind"], r["key"]) == (kind, key))
        cells = []
        for g in gms:
            r = by.get((kind, key, g))
            cells.append("" if r is None else f"{_value(r, 'sohn_kim')} / {_value(r, 'son_nomoto')} ({_diff(r)})")
        lines.append(f"| {first['manoeuvre']} | {first['quantity']} [{first['unit']}] | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _gms(text: str) -> tuple:
    try:
        out = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--gm {text!r}: expected comma-separated numbers in m, e.g. 0.3,0.5")
    bad = [g for g in out if not (0.0 < g <= 10.0)]
    if bad:
        raise argparse.ArgumentTypeError(f"--gm {bad[0]:g} m must be in (0, 10] m")
    return out


def main(argv=None) -> list:
    p = one_line_errors(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    p.add_argument("--fmu", type=Path, default=FMU,
                   help=f"the FMU to run (default {FMU}: build it with `shipfmu build --native`)")
    p.add_argument("--gm", type=_gms, default=None, help="metacentric heights [m], comma-separated "
                   "(default 0.3,0.5,1,3; with --quick 0.3)")
    p.add_argument("--quick", action="store_true", help="GM 0.3 m (unless --gm) and four manoeuvres: "
                   + ", ".join(MANOEUVRES[k][0] for k in QUICK))
    p.add_argument("--markdown", action="store_true", help="print the table of docs/VALIDATION.md")
    p.add_argument("--coupling", action="store_true", help="instead: each model's heel-dependent yaw moment at "
                   "sohn_kim's steady turns (1°, 10°, 35° rudder), as a share of the hull's sway-yaw moment")
    a = p.parse_args(argv)
    if not a.fmu.is_file():
        p.exit(2, f"{p.prog}: error: --fmu {a.fmu}: no such file (build it: shipfmu build --native)\n")
    gms = a.gm or ((0.3,) if a.quick else GMS)
    kinds = QUICK if a.quick else tuple(MANOEUVRES)
    try:
        if a.coupling:
            rows = coupling(a.fmu, a.gm or (0.3, 3.0))
            print(coupling_table(rows))
            return rows
        rows = run(a.fmu, gms, kinds, log=lambda s: print(s, file=sys.stderr, flush=True))
    except Exception as e:  # a file that is not this FMU, a run the FMU refused: one line, no traceback
        p.exit(1, f"{p.prog}: error: {a.fmu}: {type(e).__name__}: {e}\n")
    print(markdown_table(rows) if a.markdown else text_table(rows))
    return rows


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        sys.exit(130)
