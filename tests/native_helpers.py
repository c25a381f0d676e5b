"""Shared by the tests of the native FMU: building it once, and a small logging host for either FMU."""
from __future__ import annotations

import shutil
import sys
import time

import pytest

from fmihost import Host, unzipped  # noqa: F401 - the one test host, for either FMU
from shipfmu.fmu import native

REASON = native.have_compiler()
needs_compiler = pytest.mark.skipif(REASON is not None, reason=f"native FMU not buildable here: {REASON}")


_BUILT: dict = {}
#: every platform this machine builds: linux64, and win64 and darwin64 where the ziglang wheel cross-compiles
ALL_PLATFORMS = ("linux64",) + (("win64", "darwin64") if native.zig_cc() else ())
#: the pytest config (tests/conftest.py sets it), for saying what a long build is doing
CONFIG = None
#: whether the running test may cross-compile (tests/conftest.py: in the full tier, or a test of it)
CROSS_OK = True


def say(line: str) -> None:
    """`line` on the terminal now, also under pytest -q and while a test's output is captured."""
    tr = CONFIG.pluginmanager.get_plugin("terminalreporter") if CONFIG is not None else None
    capman = CONFIG.pluginmanager.get_plugin("capturemanager") if CONFIG is not None else None
    if tr is None or capman is None:
        print(line, file=sys.__stderr__, flush=True)
        return
    with capman.global_and_fixture_disabled():
        if getattr(getattr(tr, "_tw", None), "width_of_current_line", 0):  # after the progress dots of -q
            tr.write_line("")
        tr.write_line(line)


def build_once(tmp_path_factory, platforms=("linux64",)):
    """The native FMU for `platforms`, built once per test session; each caller gets its own copy (a test
    may unzip, patch or delete what it was given without touching another test's FMU). Any platform beyond
    linux64 is a build of every platform (ALL_PLATFORMS: the cross-compiled FMU, built once, for the full tier
    only; the quick tier refuses it, tests/conftest.py), announced on the terminal before it starts."""
    key = ("linux64",) if tuple(platforms) == ("linux64",) else ALL_PLATFORMS
    if not set(platforms) <= set(key):
        pytest.skip(f"{sorted(set(platforms) - set(key))} not buildable here (the ziglang wheel cross-compiles them)")
    cross = [p for p in key if p != "linux64"]
    if cross and not CROSS_OK:
        pytest.fail(f"the quick tier does not cross-compile ({', '.join(cross)}): a test that needs the "
                    "cross-compiled FMU belongs in tests/conftest.py FULL_TIER", pytrace=False)
    if key not in _BUILT:
        if cross:
            say(f"building the native FMU for {', '.join(key)} ({'/'.join(cross)} with zig; the first build with a "
                "new zig, as in a new .venv, compiles the mingw C runtime: up to ~20 min) ...")
        t0 = time.monotonic()
        _BUILT[key] = native.build_native(tmp_path_factory.mktemp("native-built") / "ship-native.fmu",
                                          platforms=list(key), log=lambda *a: None)
        if cross:
            say(f"built the native FMU for {', '.join(key)} in {time.monotonic() - t0:.0f} s")
    copy = tmp_path_factory.mktemp("native") / "ship-native.fmu"
    shutil.copyfile(_BUILT[key], copy)
    return copy
