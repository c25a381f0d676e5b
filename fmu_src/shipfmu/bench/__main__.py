"""`python -m shipfmu.bench ARGS` = `shipfmu bench ARGS` (the same parser, through register())."""
import argparse
import sys

from . import register


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="shipfmu")
    register(ap.add_subparsers(dest="cmd", required=True))
    try:
        args = ap.parse_args(["bench", *(sys.argv[1:] if argv is None else argv)])
    except SystemExit as e:  # a bad argument (the message is printed) or --help
        return int(e.code or 0)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
