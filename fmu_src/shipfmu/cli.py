"""`shipfmu` command line: build the FMU, write the curated modelDescription, run the demo."""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

#: modules that add their own sub-commands: each has register(subparsers), and every parser it adds
#: sets a default `func(args) -> int` (trials: `shipfmu trial ...`, `shipfmu report`; bench; sweep)
PLUGINS = ("shipfmu.trials", "shipfmu.bench", "shipfmu.sweep")


def _plugins():
    for name in PLUGINS:
        try:
            yield importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name is None or not name.startswith(e.name):
                raise  # a real missing dependency inside the plugin


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="shipfmu", description="SR-108 4-DOF manoeuvring FMU")
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="build the FMU (default dist/ship.fmu)")
    b.add_argument("-o", "--output", default=None, help="default dist/ship.fmu, with --native dist/ship-native.fmu")
    b.add_argument("--native", action="store_true",
                   help="build the native C FMU (CS + ME, no Python at run time): needs a system cc or ziglang")
    b.add_argument("--platform", action="append", choices=["linux64", "win64", "darwin64"],
                   help="with --native: only these platforms (repeatable; default every one a compiler is there for)")
    m = sub.add_parser("modeldescription", help="write modeldescription/modelDescription.xml from the variables")
    m.add_argument("-o", "--output", default="modeldescription/modelDescription.xml")
    t = sub.add_parser("nonaka-table", help="recompute the free-surface ratio table shipped in the FMU (needs scipy)")
    t.add_argument("-o", "--output", default=None)
    from .trials.cli import number, one_line_errors
    d = one_line_errors(sub.add_parser("demo", help="build the FMU, simulate a 35 deg turning circle with fmpy, "
                                                    "print metrics, plot"))
    d.add_argument("--fmu", default="dist/ship.fmu", help="the FMU to build and run (dist/ship-native.fmu: the native one)")
    d.add_argument("--plot", default="out/turning_circle.png")
    d.add_argument("--rudder", type=number, default=35.0,
                   help=f"rudder command [deg], |.| <= {DEMO_RUDDER_MAX_DEG:g} (the FMU's default rudder limit)")
    d.add_argument("--gm", type=number, default=0.3, help="metacentric height [m]")
    from .data import ROLL_MODELS
    d.add_argument("--roll-model", default="sohn_kim", choices=list(ROLL_MODELS.values()))
    for plugin in _plugins():
        plugin.register(sub)
    args = ap.parse_args(argv)
    if hasattr(args, "func"):
        return int(args.func(args) or 0)

    if args.cmd == "build" and args.native:
        from .native import NativeBuildError, build_native
        try:
            print(build_native(args.output or "dist/ship-native.fmu", platforms=args.platform))
        except NativeBuildError as e:
            print(f"shipfmu build --native: {e}", file=sys.stderr)
            return 1
    elif args.cmd == "build":
        from .build import build
        print(build(args.output or "dist/ship.fmu"))
    elif args.cmd == "modeldescription":
        from .modeldescription import render
        out = Path(args.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(render(), encoding="utf-8")
        print(out)
    elif args.cmd == "nonaka-table":
        from .free_surface import TABLE_FILE, write_table
        print(write_table(Path(args.output) if args.output else TABLE_FILE))
    elif args.cmd == "demo":
        return _demo(d, args)
    return 0


#: the demo runs with the FMU's default rudder limit [deg]; a larger order would stop there
DEMO_RUDDER_MAX_DEG = 35.0


def _demo(parser, args) -> int:
    import zipfile
    from .fmi import FMURefused
    if abs(args.rudder) > DEMO_RUDDER_MAX_DEG:
        parser.error(f"argument --rudder: {args.rudder:g} deg is beyond the FMU's rudder limit "
                     f"{DEMO_RUDDER_MAX_DEG:g} deg (the rudder would stop there)")
    try:
        from .build import build
        from .fmi import simulate_turn
        from .metrics import TURNING_SUMMARY, format_metrics, turning_metrics
        from .native import NativeBuildError, build_native, is_native
        from .plotting import plot_run
        try:  # --fmu dist/ship-native.fmu (or any native FMU file) builds the native one there
            fmu = build_native(args.fmu, log=lambda *a: None) if is_native(args.fmu) else build(args.fmu)
        except NativeBuildError as e:
            print(f"{parser.prog}: error: --fmu {args.fmu}: {e}", file=sys.stderr)
            return 1
        print(f"built {fmu}")
        run = simulate_turn(fmu, rudder_deg=args.rudder, GM=args.gm, roll_model=args.roll_model)
        for w in run["fmu_warnings"]:
            print(f"{parser.prog}: FMU warning: {w}", file=sys.stderr)
        print(f"{args.rudder:g} deg turning circle, GM {args.gm:g} m, roll model {args.roll_model} "
              "(fmpy.simulate_fmu, 1200 s, 0.1 s communication step)")
        print(format_metrics(turning_metrics(run), TURNING_SUMMARY))
        print("plot:", plot_run(run, args.plot, title=f"SR-108 {args.rudder:g}° turning circle, "
                                                      f"GM {args.gm:g} m, {args.roll_model}"))
    except FMURefused as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        return 1
    except (OSError, zipfile.BadZipFile) as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
