"""`shipfmu` command line: build the FMU, write the curated modelDescription, run the demo."""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from pathlib import Path

from . import __version__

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


class DefaultsFormatter(argparse.HelpFormatter):
    """Every option's default in its help, unless the help already says it (or there is none to say)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        says = "%(default)" in text or re.search(r"(^|[(;,.] ?)default[: ]", text)
        if says or d in (None, False, argparse.SUPPRESS) or not action.option_strings \
                or isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            return text
        return f"{text} (default: %(default)s)" if text else "(default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """argparse with the defaults in --help (sub-commands are made of this class too)."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*a, **kw)


def _leaf(parser: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The sub-command's parser that `args` came from (`shipfmu trial turning` -> its own parser)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            chosen = action.choices.get(getattr(args, action.dest, None) or "")
            if chosen is not None:
                return _leaf(chosen, args)
    return parser


def main(argv=None) -> int:
    """`shipfmu ...`; output cut short by a closed pipe (`| head`) ends quietly."""
    try:
        return _main(argv)
    except BrokenPipeError:
        # Python's advice: point stdout at devnull so the interpreter's final flush does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell reports it


def _main(argv=None) -> int:
    ap = Parser(prog="shipfmu", description="SR-108 4-DOF manoeuvring FMU: build it, run the demo, trials, "
                                             "the IMO report, the NMEA bench and sweeps")
    ap.add_argument("--version", action="version", version=f"shipfmu {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    b = sub.add_parser("build", help="build the FMU (default dist/ship.fmu)",
                       description="Build the pythonfmu FMU (dist/ship.fmu) or, with --native, the native C FMU "
                                   "(dist/ship-native.fmu: CS + ME, linux64/win64/darwin64)")
    b.add_argument("-o", "--output", default=None, help="FMU file to write (default dist/ship.fmu, with --native "
                                                         "dist/ship-native.fmu)")
    b.add_argument("--native", action="store_true",
                   help="build the native C FMU (CS + ME, no Python at run time): needs a system cc or ziglang")
    b.add_argument("--fmi3", action="store_true",
                   help="build the FMI 3.0 FMU (dist/ship-fmi3.fmu: the native C core, CS + ME; docs/FMI3.md)")
    b.add_argument("--platform", action="append", choices=["linux64", "win64", "darwin64", "x86_64-linux",
                                                           "aarch64-linux", "x86_64-windows", "x86_64-darwin",
                                                           "aarch64-darwin"],
                   help="with --native: only these platforms (repeatable; default every one a compiler is there for); "
                        "with --fmi3 the FMI 3 tuples (x86_64-linux ...), linux64 and win64 standing for theirs")
    m = sub.add_parser("modeldescription", help="write modeldescription/modelDescription.xml from the variables",
                       description="Render the curated modelDescription.xml from the variable table "
                                   "(fmu_src/shipfmu/fmu/variables.py); the build refuses a stale copy")
    m.add_argument("-o", "--output", default="modeldescription/modelDescription.xml", help="XML file to write")
    t = sub.add_parser("nonaka-table", help="recompute the free-surface ratio table shipped in the FMU",
                       description="Recompute Nonaka's full-form ratio table (quadrature, about a minute) that the "
                                   "FMU interpolates (docs/NONAKA.md)")
    t.add_argument("-o", "--output", default=None,
                   help="JSON file to write (default: the package's own fmu_src/shipfmu/model/nonaka_table.json)")
    from .trials.cli import number, one_line_errors
    d = one_line_errors(sub.add_parser("demo", help="build the FMU, simulate a 35 deg turning circle with fmpy, "
                                                    "print metrics, plot"))
    d.add_argument("--fmu", default="dist/ship.fmu",
                   help="the FMU to run, built when missing or stale (dist/ship-native.fmu: the native one); "
                        "a missing file other than ship.fmu / ship-native.fmu, or a file that is not our FMU, "
                        "is an error")
    d.add_argument("--plot", default="out/turning_circle.png", help="PNG of the track, heading, rudder and roll")
    d.add_argument("--rudder", type=number, default=35.0,
                   help=f"rudder command [deg], |.| <= {DEMO_RUDDER_MAX_DEG:g} (the FMU's default rudder limit)")
    d.add_argument("--gm", type=number, default=0.3, help="metacentric height [m]")
    from .model.data import ROLL_MODELS
    d.add_argument("--roll-model", default="sohn_kim", choices=list(ROLL_MODELS.values()), help="roll-coupling model")
    from .model.data import RESTORING
    d.add_argument("--restoring", default="linear", choices=list(RESTORING.values()),
                   help="righting arm GZ: linear GM phi (default), wall_sided, the S-175 cross_curves")
    _linearize_parser(sub, number)
    for plugin in _plugins():
        plugin.register(sub)
    args, extra = ap.parse_known_args(argv)
    if extra:  # the sub-command's own usage, not the top level's
        leaf = _leaf(ap, args)
        if "error" in vars(leaf) or type(leaf).error is not argparse.ArgumentParser.error:
            leaf.print_usage(sys.stderr)  # a one-line-error parser: the usage, then its line
        leaf.error(f"unrecognized arguments: {' '.join(extra)}")
    if hasattr(args, "func"):
        return int(args.func(args) or 0)

    if args.cmd == "build":
        return _build(args)
    elif args.cmd == "modeldescription":
        from .fmu.modeldescription import render
        out = Path(args.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(render(), encoding="utf-8")
        print(out)
    elif args.cmd == "nonaka-table":
        from .model.free_surface import TABLE_FILE
        from .tools.nonaka_table import write_table
        print(write_table(Path(args.output) if args.output else TABLE_FILE))
    elif args.cmd == "demo":
        return _demo(d, args)
    elif args.cmd == "linearize":
        return _linearize(args)
    return 0


def _build(args) -> int:
    """`shipfmu build`: the options checked and the output refused (one line, exit 2) before anything compiles;
    a missing compiler one line, exit 1."""
    from .fmu.native import NativeBuildError
    from .fmu.output import check_fmu_output
    from .tools.files import OutputRefused
    kind = "fmi3" if args.fmi3 else "native" if args.native else "python"
    flag = {"fmi3": " --fmi3", "native": " --native", "python": ""}[kind]

    # status 2 and "error:" for a usage error; 1 for a platform it cannot build (as these two always were)
    def refuse(message: str, status: int = 2) -> int:
        print(f"shipfmu build{flag}: {'error: ' if status == 2 else ''}{message}", file=sys.stderr)
        return status
    if args.fmi3 and args.native:
        flag = ""
        return refuse("--native and --fmi3 build different FMUs (FMI 2.0 dist/ship-native.fmu, FMI 3.0 "
                      "dist/ship-fmi3.fmu): pick one")
    plats = args.platform
    if plats and kind == "python":
        return refuse("--platform is for --native or --fmi3: the pythonfmu FMU carries pythonfmu's own binaries "
                      "(no platform choice)")
    if plats and kind == "native" and not set(plats) <= {"linux64", "win64", "darwin64"}:
        return refuse("--native builds linux64, win64 and darwin64; the FMI 3 tuples are for --fmi3", 1)
    if plats and kind == "fmi3":
        if "darwin64" in plats:
            return refuse("--fmi3 has x86_64-darwin and aarch64-darwin (one binary each), not darwin64", 1)
        alias = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}
        plats = [alias.get(p, p) for p in plats]
    out = args.output or {"fmi3": "dist/ship-fmi3.fmu", "native": "dist/ship-native.fmu",
                          "python": "dist/ship.fmu"}[kind]
    try:
        check_fmu_output(out, kind, "-o")  # the builders check again; here it is said before any import of them
        if kind == "fmi3":
            from .fmu.native3 import build_fmi3
            print(build_fmi3(out, platforms=plats))
        elif kind == "native":
            from .fmu.native import build_native
            print(build_native(out, platforms=plats))
        else:
            from .fmu.build import build
            print(build(out))
    except OutputRefused as e:
        return refuse(str(e))
    except NativeBuildError as e:
        return refuse(str(e), 1)
    return 0


#: the demo runs with the FMU's default rudder limit [deg]; a larger order would stop there
DEMO_RUDDER_MAX_DEG = 35.0


def _demo(parser, args) -> int:
    import zipfile
    from .tools.drivers import FMURefused
    if abs(args.rudder) > DEMO_RUDDER_MAX_DEG:
        parser.error(f"argument --rudder: {args.rudder:g} deg is beyond the FMU's rudder limit "
                     f"{DEMO_RUDDER_MAX_DEG:g} deg (the rudder would stop there)")
    from .fmu.archive import FMUPathError, fmu_kind
    from .fmu.ensure import ensure_fmu
    try:  # the rule of every tool: only our FMU files, rebuilt when stale; a missing one only as ship*.fmu
        fmu_kind(args.fmu)
    except FMUPathError as e:
        parser.error(f"--fmu {e}")
    try:
        from .tools.drivers import simulate_turn
        from .tools.metrics import TURNING_SUMMARY, format_metrics, turning_metrics
        from .fmu.native import NativeBuildError
        from .tools.plotting import plot_run
        try:  # --fmu dist/ship-native.fmu (or any native FMU file) builds the native one there
            fmu = ensure_fmu(args.fmu, log=print)
        except NativeBuildError as e:
            print(f"{parser.prog}: error: --fmu {args.fmu}: {e}", file=sys.stderr)
            return 1
        run = simulate_turn(fmu, rudder_deg=args.rudder, GM=args.gm, roll_model=args.roll_model,
                            restoring=args.restoring)
        for w in run["fmu_warnings"]:
            print(f"{parser.prog}: FMU warning: {w}", file=sys.stderr)
        gz = "" if args.restoring == "linear" else f", restoring {args.restoring}"
        print(f"{args.rudder:g} deg turning circle, GM {args.gm:g} m, roll model {args.roll_model}{gz} "
              "(fmpy.simulate_fmu, 1200 s, 0.1 s communication step)")
        print(format_metrics(turning_metrics(run), TURNING_SUMMARY))
        print("plot:", plot_run(run, args.plot, title=f"SR-108 {args.rudder:g}° turning circle, "
                                                      f"GM {args.gm:g} m, {args.roll_model}{gz}"))
    except FMURefused as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        return 1
    except (OSError, zipfile.BadZipFile) as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        return 1
    return 0


def _linearize_parser(sub, number) -> None:
    """`shipfmu linearize`: A, B, C, D about a steady run or turn (shipfmu.tools.linearize, docs/LINEARIZE.md)."""
    from .model.data import RESTORING, ROLL_MODELS
    from .tools.linearize import DEFAULT_INPUTS, DEFAULT_OUTPUTS
    from .trials.cli import one_line_errors
    p = one_line_errors(sub.add_parser(
        "linearize", help="linear model A, B, C, D about a straight run or a steady turn; modes, course stability, "
                          "Nomoto K and T",
        description="Linearise the 4-DOF model about a steady state (dynamics.steady_state): a straight run "
                    "(--rudder 0) or a steady turn at a held rudder angle. Prints A, B, C, D, the eigenvalues with "
                    "their modes, the course-stability root and Nomoto's K, T (docs/LINEARIZE.md)."))
    p.add_argument("--fmu", default=None,
                   help="the FMU with Model Exchange (built when missing or stale; default dist/ship-native.fmu; "
                        "not with --method python)")
    p.add_argument("--method", default="auto", choices=["auto", "exact", "central", "python"],
                   help="derivatives: auto (exact when the FMU provides directional derivatives, else central), "
                        "exact, central (differences on the FMU), python (the Python core; A and B only)")
    p.add_argument("--richardson", action="store_true",
                   help="Richardson-extrapolated central differences (methods central and python; refused where the "
                        "derivatives are exact)")
    p.add_argument("--rudder", type=number, default=0.0, help="held rudder angle [deg]: 0 a straight run "
                                                              "(default: %(default)s)")
    p.add_argument("--rpm", type=number, default=70.0, help="shaft speed [rpm]")
    p.add_argument("--gm", type=number, default=0.3, help="metacentric height [m]")
    p.add_argument("--roll-model", default="sohn_kim", choices=list(ROLL_MODELS.values()), help="roll-coupling model")
    p.add_argument("--restoring", default="linear", choices=list(RESTORING.values()), help="righting arm GZ")
    p.add_argument("--free-surface", action="store_true", help="Nonaka's free-surface correction")
    p.add_argument("--rudder-max", type=number, default=35.0, help="rudder limit [deg]")
    p.add_argument("--psi", type=number, default=0.0, help="heading [deg] in [-360, 360]: of the kinematic rows; "
                                                           "with --wind, of the steady run (default: %(default)s)")
    from .trials.cli import CURRENT_HELP, WIND_HELP
    from .trials.environment import option_type, parse_speed_dir
    p.add_argument("--current", type=option_type(parse_speed_dir, "current"), default=None, metavar="SPEED,DIR",
                   help=CURRENT_HELP.replace("held over the run", "at the operating point"))
    p.add_argument("--wind", type=option_type(parse_speed_dir, "wind"), default=None, metavar="SPEED,DIR",
                   help=WIND_HELP.replace("held over the run", "at the operating point"))
    for k in ("X_ext", "Y_ext", "K_ext", "N_ext"):
        p.add_argument(f"--{k.lower().replace('_', '-')}", type=number, default=0.0, dest=k,
                       help=f"external load {k} [{'N' if k[0] in 'XY' else 'N.m'}] (default: %(default)s)")
    p.add_argument("--inputs", default=",".join(DEFAULT_INPUTS),
                   help="comma-separated inputs (also current_speed, current_direction, wind_speed, wind_direction)")
    p.add_argument("--outputs", default=None, help="comma-separated outputs (default: " + ",".join(DEFAULT_OUTPUTS)
                   + "; none with --method python, which has no C, D)")
    p.add_argument("--json", default=None, help="write the linear model, modes and checks as JSON here")
    p.add_argument("--csv-dir", default=None, help="write A.csv, B.csv, C.csv, D.csv, modes.csv here")
    p.set_defaults(func=_linearize)
    parse = p.parse_known_args  # the sub-parsers action calls this: negative exponent values rewritten first
    p.parse_known_args = lambda args=None, namespace=None: parse(_negative_values(p, args), namespace)


#: a negative number argparse takes for an option unless joined to it: -1e7, -2,90 (its own rule knows -5, -.5)
_NEGATIVE = re.compile(r"^-(\d|\.\d)")


def _negative_values(parser, args):
    """`--opt -1e7` -> `--opt=-1e7` for the options of `parser` that take one value (argparse reads -1e7 as an
    option, since the parser has none that looks like a negative number only for -5 or -.5)."""
    if args is None:
        return None
    takes = {o for a in parser._actions if a.option_strings and a.nargs is None and a.const is None
             for o in a.option_strings}
    out, i = [], 0
    while i < len(args):
        a = args[i]
        if a in takes and i + 1 < len(args) and _NEGATIVE.match(args[i + 1]):
            out.append(f"{a}={args[i + 1]}")
            i += 2
            continue
        if a == "--":
            out.extend(args[i:])
            break
        out.append(a)
        i += 1
    return out


def _linearize(args) -> int:
    import json
    import math
    from .model.data import RESTORING, ROLL_MODELS
    from .tools.linearize import (DEFAULT_OUTPUTS, LinearizeError, OperatingPoint, format_table, linearize, to_json,
                                  write_csv)
    rm = {v: k for k, v in ROLL_MODELS.items()}[args.roll_model]
    gz = {v: k for k, v in RESTORING.items()}[args.restoring]
    prog = "shipfmu linearize"
    try:
        point = OperatingPoint(rudder=math.radians(args.rudder), rpm=args.rpm, GM=args.gm, roll_model=rm,
                               restoring=gz, free_surface=args.free_surface, psi=math.radians(args.psi),
                               loads=(args.X_ext, args.Y_ext, args.K_ext, args.N_ext),
                               rudder_max=math.radians(args.rudder_max),
                               **{f"{k}_{f}": (v.speed if f == "speed" else math.radians(v.direction))
                                  for k, v in (("current", args.current), ("wind", args.wind)) if v is not None
                                  for f in ("speed", "direction")})
        from .tools.files import OutputRefused, check_output
        from .tools.linearize import output_kinds
        seen: list = []
        for path, option, kind in output_kinds(args.json, args.csv_dir):
            try:  # before anything runs: only a new file or an earlier one of its kind is replaced
                check_output(path, option, kind, inputs=[(Path(args.fmu or "dist/ship-native.fmu"), "the FMU")],
                             others=seen)
            except OutputRefused as e:
                print(f"{prog}: error: {e}", file=sys.stderr)
                return 1
            seen.append((path, f"also the {option} file"))
        fmu = None
        if args.method == "python":
            if args.fmu is not None:
                raise LinearizeError("--fmu is not used by --method python (the Python core): drop it, or choose "
                                     "a method on the FMU")
            if args.outputs is not None:
                raise LinearizeError("--outputs with --method python: the Python core gives A and B only (no "
                                     "outputs, no C, D); use --method exact or central for C, D")
        if args.richardson and args.method == "exact":
            raise LinearizeError("--richardson is for central differences (--method central or python); the exact "
                                 "derivatives have no step to extrapolate")
        args.fmu = args.fmu or "dist/ship-native.fmu"
        if args.method != "python":
            from .fmu.archive import FMUPathError, fmu_kind
            from .fmu.ensure import ensure_fmu
            from .fmu.native import NativeBuildError
            try:
                fmu_kind(args.fmu)
                fmu = ensure_fmu(args.fmu)
            except (FMUPathError, NativeBuildError) as e:
                print(f"{prog}: error: --fmu {e}", file=sys.stderr)
                return 1
        split = lambda s: tuple(x.strip() for x in s.split(",") if x.strip())  # noqa: E731
        inputs = split(args.inputs)
        if not inputs:
            raise LinearizeError(f"--inputs {args.inputs!r} names no input; choose from rudder, rpm, GM, X_ext, "
                                 "Y_ext, K_ext, N_ext, current_speed, current_direction, wind_speed, wind_direction")
        lin = linearize(point, fmu, method=args.method, inputs=inputs,
                        outputs=() if args.method == "python" else split(args.outputs or ",".join(DEFAULT_OUTPUTS)),
                        richardson=args.richardson)
        text = format_table(lin)
    except LinearizeError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 1
    print(text)
    try:
        if args.json:
            out = Path(args.json)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(to_json(lin), indent=1), encoding="utf-8")
            print("json:", out)
        if args.csv_dir:
            print("csv:", ", ".join(str(f) for f in write_csv(lin, args.csv_dir))
                  + ("" if lin.outputs else " (no C.csv, D.csv: no outputs)"))
    except OSError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
