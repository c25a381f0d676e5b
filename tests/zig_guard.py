"""`python -m ziglang` as the quick tier runs it (tests/conftest.py puts it in place of shipfmu.fmu.native.zig_cc):
a build for this machine (no -target, or an x86_64 Linux one) goes through to zig; a cross-build (win64, darwin64)
is refused in one line. The first cross-build on a machine compiles the mingw C runtime (~20 min): it belongs in
the full tier (tests/conftest.py FULL_TIER, or native_helpers.build_once with platforms beyond linux64 there)."""
import os
import sys

args = sys.argv[1:]
target = args[args.index("-target") + 1] if "-target" in args[:-1] else None
if target is not None and not target.startswith("x86_64-linux"):
    print(f"tests/zig_guard.py: the quick tier does not cross-compile (zig cc -target {target}): the test that asked "
          "for it belongs in the full tier (tests/conftest.py FULL_TIER)", file=sys.stderr)
    sys.exit(3)
os.execv(sys.executable, [sys.executable, "-m", "ziglang", *args])
