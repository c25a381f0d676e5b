"""Shared fixtures: the FMU is built once per test session, from the working tree."""
from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Optional

import numpy as np
import pytest

DATA = Path(__file__).parent / "data" / "reference"


# Two tiers (README "Tests", docs/DEVELOPING.md). The quick tier, the default, touches every part (both FMUs through
# fmpy, twin agreement on a sample, the reference runs, hostile calls, CLI errors) in minutes; the full
# tier (`bash tools/run test --full`, what CI runs) adds what FULL_TIER names, each with why it waits for
# the full tier. A test file or test named on the command line (tests/x.py, tests/x.py::name) runs whatever
# its tier.
FULL_TIER = {
    # builds and archives
    "test_archives.py::test_native_fmu_documents_each_binary": "cross-compiles all three platforms (~2 min)",
    "test_native_build.py::test_cross_compiled_binaries_for_win64_and_darwin64": "cross-compiles win64 and darwin64",
    "test_native_build.py::test_fmpy_builds_a_working_binary_from_sources": "a second compile, by fmpy",
    "test_native_tools.py::test_a_stale_native_fmu_is_rebuilt_native": "rebuilds the native FMU",
    "test_packaging.py::test_an_installed_wheel_builds_the_native_fmu": "pip installs a wheel into a new venv",
    "test_packaging.py::test_pip_install_without_a_c_compiler": "pip installs into a new venv",
    "test_readme_commands.py": "every command of the README and docs/ in a fresh directory (435 s at load 2, 2026-12-23)",
    # third-party consumers and hosts
    "test_bench_gpsd.py": "gpsd reads the bench (a consumer)",
    "test_bench_signalk.py": "Signal K reads the bench (a consumer)",
    "test_native_c_host.py::test_wine_runs_the_win64_binary": "wine runs the win64 binary",
    "test_fmi3_hosts.py::test_wine_runs_the_windows_binary_as_linux_runs_its_own":
        "cross-compiles the five FMI 3 platforms, wine runs the x86_64-windows binary (72 s, zig cached)",
    "test_fmi3_hosts.py::test_every_platform_tuple_has_its_binary": "cross-compiles the five FMI 3 platforms",
    "test_null_pointers.py": "compiles and runs a C host per null-pointer case",
    "test_osp.py::test_autopilot_course_change_under_side_load_current_and_wind": "the OSP system in libcosim",
    "test_osp.py::test_libcosim_run_matches_a_plain_python_master": "the OSP system in libcosim and in Python",
    "test_osp.py::test_the_native_ship_in_libcosim_sails_the_same_track": "the OSP system, native FMU",
    "test_osp.py::test_a_steady_sea_reaches_the_ship_through_the_osp_file[pythonfmu":
        "800 s of the waves system, pythonfmu ship (23 s; the native ship runs it quick, bit-identical)",
    "test_osp.py::test_the_storm_grows_the_elevation_with_the_factor[pythonfmu":
        "800 s of the waves system, pythonfmu ship (the native ship runs it quick)",
    "test_ssp.py::test_fmpy_ssp_run_gives_the_osp_tracks": "each SSP parameter set through fmpy",
    "test_ssp.py::test_libcosim_ssp_run_gives_the_osp_tracks_exactly": "each SSP parameter set through libcosim",
    "test_ssp.py::test_a_bad_binding_is_refused_before_the_run_in_one_line": "five bad SSP files (one bad SSD stays)",
    "test_ssp.py::test_libcosim_runs_the_waves_ssp_as_the_osp_file": "800 s of the waves system three times (pythonfmu)",
    "test_ssp.py::test_fmpy_runs_the_waves_ssp_close_to_libcosim": "800 s of the waves system three times (pythonfmu)",
    # soak-like and long fuzzing
    "test_fmi_hostile.py::test_reusing_a_state_handle_leaks_little": "thousands of state cycles, memory measured",
    "test_fmi_hostile.py::test_plain_fmpy_process_exits_without_touching_freed_memory": "a process per exit path",
    "test_fmi_hostile.py::test_ctrl_c_in_a_python_host_reaches_the_host_and_the_instance_survives": "signals",
    "test_fmi_inputs.py::test_random_input_sequences_never_fail": "long fuzzing (hypothesis)",
    # every reference run and every trial (the quick tier keeps one of each through each FMU)
    "test_reference.py::test_zigzag_matches_reference[pythonfmu]": "the native FMU runs it in the quick tier",
    "test_reference.py::test_turning_circle_matches_reference[pythonfmu-turn_d10": "the 35° turn stays quick",
    "test_trials.py::test_zigzag_trial_reproduces_reference_metrics": "trials: the turning trial stays quick",
    "test_trials.py::test_spiral_of_course_stable_ship_has_no_hysteresis": "the unstable ship's spiral stays quick",
    "test_trials_cli.py::test_gm_study_example": "the GM study example",
    "test_trials_cli.py::test_imo_criteria_values_and_limits": "the eleven trials of the IMO report",
    "test_trials_cli.py::test_report_pdf_is_a_multi_page_pdf": "the eleven trials of the IMO report",
    "test_trials_errors.py::test_commands_exit_cleanly[report": "the IMO report",
    "test_trials_errors.py::test_commands_exit_cleanly[demo": "the demo's plot",
    "test_trials_environment.py::test_cli_coasting_stop_in_a_current_gives_the_reach_inside_the_model_relative_to_"
    "the_water": "a coasting stop to the validity limit",
    "test_roll_models.py::test_readme_shows_the_table_the_example_prints": "the roll-model example in full",
    "test_roll_models.py::test_quick_form_runs_four_manoeuvres_at_one_gm": "four manoeuvres per roll model",
    "test_sweep.py::test_gm_sweep_example_reuses_rows_only_from_the_same_fmu": "the GM sweep example twice",
    "test_sweep.py::test_gm_sweep_example": "the GM sweep example",
    "test_parametric_roll.py::test_the_table_is_what_the_tool_makes": "the righting-lever table remade (100 s)",
    "test_sweep_cli.py::test_the_example_of_a_user_trial": "a user trial's sweep",
    "test_sweep_waves.py::test_every_run_of_the_wave_sweep_is_ok[pythonfmu":
        "the wave sweep, pythonfmu ship (15 runs, 60 s; the native ship runs it quick, 3.5 s)",
    "test_sweep_waves.py::test_calm_rows_are_the_calm_run_whatever_the_direction[pythonfmu":
        "the wave sweep, pythonfmu ship (15 runs, 60 s; the native ship runs it quick, 3.5 s)",
    "test_sweep_waves.py::test_the_mean_drift_grows_as_hs_squared[pythonfmu":
        "the wave sweep, pythonfmu ship (15 runs, 60 s; the native ship runs it quick, 3.5 s)",
    "test_sweep_waves.py::test_port_and_starboard_seas_are_mirror_images[pythonfmu":
        "the wave sweep, pythonfmu ship (15 runs, 60 s; the native ship runs it quick, 3.5 s)",
    "test_sweep_waves.py::test_the_elevation_has_std_hs_over_4_and_the_ship_responds[pythonfmu":
        "the wave sweep, pythonfmu ship (15 runs, 60 s; the native ship runs it quick, 3.5 s)",
    "test_sweep_dask.py::test_dying_worker_is_recorded_and_the_fmu_reaches_new_workers": "a dask worker killed",
    "test_examples.py::test_environment_example": "an example (turning_circle.py stays quick)",
    "test_examples.py::test_zigzag_example_port_first": "an example (turning_circle.py stays quick)",
    "test_bench_run.py::test_closed_loop_course_change_with_an_external_controller": "a long closed loop",
    "test_bench_orders.py::test_track_mode_converges_onto_the_track_in_still_water": "a long track run",
    "test_bench_fanout.py::test_two_hundred_native_ships_run_two_seconds_and_every_sentence_decodes":
        "200 FMU instances to unpack (30 s); the 5- and 50-ship fan-out tests stay quick",
    "test_bench_orders.py::test_track_mode_allows_for_a_beam_current[current1": "one beam current stays quick",
    "test_bench_orders.py::test_track_mode_allows_for_a_beam_current[current2": "one beam current stays quick",
    "test_bench_orders.py::test_track_mode_allows_for_a_beam_current[current3": "one beam current stays quick",
    # the pythonfmu FMU's long physics runs (the same physics runs in the native FMU, bit-identical, quick)
    "test_environment.py::test_a_changing_uniform_current_carries_the_ship_and_does_not_turn_it[pythonfmu":
        "the native FMU runs these in the quick tier",
    "test_environment.py::test_head_wind_lowers_the_steady_speed[pythonfmu": "the native FMU runs it quick",
    "test_environment.py::test_uniform_current_adds_Vc_t_to_the_still_water_track[pythonfmu": "native: quick",
    "test_native_fmu.py::test_bit_identical_to_the_pythonfmu_fmu_in_one_process[0]": "a sample of the twin runs",
    "test_native_fmu.py::test_bit_identical_to_the_pythonfmu_fmu_in_one_process[2]": "a sample of the twin runs",
    "test_native_fmu.py::test_bit_identical_to_the_pythonfmu_fmu_in_one_process[3]": "a sample of the twin runs",
    "test_fmi_inputs.py::test_constant_side_force_gives_the_predicted_drift_and_heel[1]": "one roll model stays",
    "test_fmi_inputs.py::test_constant_side_force_gives_the_predicted_drift_and_heel[2]": "one roll model stays",
    "test_free_surface.py::test_at_the_standard_start_the_correction_changes_little": "long runs both ways",
    "test_free_surface.py::test_high_speed_turn_differs_in_the_direction_the_ratios_predict": "long runs",
    "test_physics.py::test_smaller_gm_heels_more_and_turns_tighter": "a GM series of turns",
    "test_physics.py::test_sohn_kim_close_to_son_nomoto": "turns under both roll models",
    "test_physics.py::test_result_does_not_depend_on_communication_step": "the same turn at several steps",
    "test_ssp.py::test_the_gm_sets_are_applied": "the OSP system run at each GM set",
    "test_hydrostatics.py::test_the_tool_regenerates_the_table_exactly": "integrates the heeled hull at 91 angles",
    "test_trials_cli.py::test_report_markdown_and_self_contained_html": "the eleven trials of the IMO report",
    "test_native_binaries.py::test_every_binary_exports_exactly_the_fmi2_api": "cross-compiles all platforms",
    "test_native_binaries.py::test_the_sources_are_the_same_bytes_in_two_builds": "two more builds",
    "test_roll_models.py::test_35_deg_turn_barely_depends_on_the_roll_model": "turns under each roll model",
    "test_fmi_hostile.py::test_setup_experiment_edges": "a process per edge case",
    "test_native_tools.py::test_examples_give_the_pythonfmu_metrics": "the examples through the native FMU",
    "test_trials.py::test_spiral_finds_the_loop_of_a_course_unstable_ship": "a spiral (the turning trial stays)",
    "test_trials_cli.py::test_cli_report_prints_and_writes": "the eleven trials of the IMO report",
    "test_native_binaries.py::test_darwin_install_name_is_rpath_relative": "cross-compiles darwin64",
    "test_roll_models.py::test_small_rudder_at_low_gm_turns_tighter_with_sohn_kim": "turns under each roll model",
    "test_roll_models.py::test_markdown_table": "the roll-model table's runs",
    "test_osp.py::test_son_nomoto_chosen_in_an_osp_file_sails_the_reference_turn[pythonfmu]": "native: quick",
    "test_native_binaries.py::test_darwin_signature_identifier_is_the_model_identifier": "cross-compiles darwin64",
    "test_trials_cli.py::test_cli_html_report_is_one_file": "the eleven trials of the IMO report",
    "test_roll_models.py::test_the_models_converge_at_high_gm": "turns under each roll model at high GM",
    "test_fmi_inputs.py::test_speed_decay_to_zero_warns_and_stays_finite": "a long coast to U_min",
    "test_physics.py::test_propeller_stop_from_full_speed_coasts_down": "a long coast",
    "test_fmi_inputs.py::test_heeling_moment_gives_the_static_heel[1]": "one roll model stays quick",
    "test_sweep.py::test_declared_metrics_are_what_the_trials_return": "every trial of the sweep",
}


def _in_full_tier(nodeid: str) -> Optional[str]:
    """The FULL_TIER entry naming this test (a file, file::test or file::test[param-prefix]), if any."""
    rel = nodeid.split("tests/", 1)[-1]
    for entry in FULL_TIER:
        if rel == entry or (rel.startswith(entry) and ("[" in entry or rel[len(entry)] in "[:")):
            return entry
    return None


def pytest_addoption(parser):
    parser.addoption("--full", action="store_true", default=False,
                     help="the full tier: also the tests marked full (CI runs it: bash tools/run test --full)")


def pytest_configure(config):
    config.addinivalue_line("markers", "full: only in the full tier (bash tools/run test --full)")
    import native_helpers
    native_helpers.CONFIG = config
    _no_cross_builds_in_the_quick_tier()


def _no_cross_builds_in_the_quick_tier() -> None:
    """zig, as the tests call it (shipfmu.fmu.native.zig_cc), refuses a cross-build (win64, darwin64) in a test of
    the quick tier (tests/zig_guard.py): the first one on a machine compiles the mingw C runtime, ~20 min. The
    full tier, and a test of it named on the command line, cross-compile (native_helpers.build_once, once)."""
    import sys
    import native_helpers
    from shipfmu.fmu import native
    real = native.zig_cc
    if real() is None:
        return
    guard = [sys.executable, str(Path(__file__).parent / "zig_guard.py")]
    native.zig_cc = lambda: real() if native_helpers.CROSS_OK else guard + real()[3:]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    import native_helpers
    native_helpers.CROSS_OK = _tier(item.config) == "full" or item.get_closest_marker("full") is not None
    yield


def _tier(config) -> str:
    return "full" if config.getoption("--full") else "quick"


def pytest_sessionstart(session):
    import time
    session.config._shipfmu_t0 = time.monotonic()


@pytest.hookimpl(trylast=True)  # after -k and -m have deselected theirs: the count below is of what they kept
def pytest_collection_modifyitems(config, items):
    used = set()
    for it in items:
        entry = _in_full_tier(it.nodeid)
        if entry is not None:
            it.add_marker(pytest.mark.full)
            used.add(entry)
    if config.getoption("--full"):
        whole = (config.args_source == pytest.Config.ArgsSource.TESTPATHS and not config.option.keyword
                 and not config.option.markexpr)
        stale = [e for e in FULL_TIER if e not in used]
        if whole and stale:  # an entry that names no test (renamed, removed) would keep nothing out of the quick tier
            pytest.exit(f"tests/conftest.py FULL_TIER names no collected test: {stale}", pytest.ExitCode.USAGE_ERROR)
        _say(config, "shipfmu test tier: full")
        return
    # a test file or test named on the command line runs whatever its tier
    named = [a.replace("\\", "/") for a in config.args if a.endswith(".py") or "::" in a]

    def asked_for(item):
        path, _, name = item.nodeid.partition("::")
        for a in named:
            a_path, _, a_name = a.partition("::")
            if (a_path == path or a_path.endswith("/" + path) or path.endswith(a_path)) and (
                    not a_name or name == a_name or name.startswith(a_name + "[")):
                return True
        return False
    keep = [it for it in items if it.get_closest_marker("full") is None or asked_for(it)]
    dropped = len(items) - len(keep)
    if dropped:
        kept = set(map(id, keep))
        config.hook.pytest_deselected(items=[it for it in items if id(it) not in kept])
        items[:] = keep
    config._shipfmu_full_deselected = dropped
    _say(config, f"shipfmu test tier: quick ({dropped} tests of the full tier left out: bash tools/run test --full)"
         if dropped else "shipfmu test tier: quick")


def _say(config, line: str) -> None:
    tr = config.pluginmanager.get_plugin("terminalreporter")
    if tr is not None:
        tr.write_line(line)


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    import time
    n = getattr(config, "_shipfmu_full_deselected", 0)
    t = time.monotonic() - getattr(config, "_shipfmu_t0", time.monotonic())
    more = f"; {n} tests of the full tier left out (bash tools/run test --full runs them)" if n else ""
    terminalreporter.write_line(f"shipfmu test tier: {_tier(config)}, {t:.0f} s{more}")


@pytest.fixture(scope="session")
def fmu(tmp_path_factory) -> Path:
    from shipfmu.fmu.build import build
    return build(tmp_path_factory.mktemp("fmu") / "ship.fmu")


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def any_fmu(request, fmu, tmp_path_factory):
    """Each built FMU in turn (the native one skips, saying why, where it cannot be built)."""
    if request.param == "pythonfmu":
        return fmu
    from native_helpers import REASON, build_once
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    return build_once(tmp_path_factory)


@pytest.fixture(scope="session")
def turn(fmu):
    """turn(rudder_deg, **params) -> run dict, cached for the session (runs are deterministic)."""
    from shipfmu.tools.drivers import simulate_turn

    @functools.lru_cache(maxsize=None)
    def _turn(rudder_deg=35.0, **kw):
        return simulate_turn(fmu, rudder_deg=rudder_deg, **kw)

    def call(rudder_deg=35.0, **kw):
        return _turn(rudder_deg, **{k: kw[k] for k in sorted(kw)})
    return call


@pytest.fixture(scope="session")
def reference_metrics() -> dict:
    return json.loads((DATA / "metrics.json").read_text())


def load_reference(name: str) -> dict:
    a = np.genfromtxt(DATA / "runs" / f"{name}.csv", delimiter=",", names=True)
    return {k: a[k] for k in a.dtype.names}


# noise-level metrics (1e-6 relative drift of r, 5e-4 deg std of heel): absolute tolerances
ABSOLUTE = {"r_rel_change_prev_window": 1e-7, "heel_std_in_window_deg": 1e-6}
NOT_METRICS = ("rudder_cmd_deg", "GM_m", "delta_max_deg", "duration_s", "heading_switch_deg")


def check_metrics(ours: dict, ref: dict, rel: float) -> int:
    """Every numeric metric of a reference entry within `rel` (ABSOLUTE ones within their bound),
    and the list-valued ones element by element; returns how many scalars were checked."""
    n = 0
    for k, v in ref.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or k in NOT_METRICS:
            continue
        assert k in ours, f"metric {k} missing"
        if k in ABSOLUTE:
            assert abs(ours[k] - v) <= ABSOLUTE[k], (k, ours[k], v)
        else:
            assert ours[k] == pytest.approx(v, rel=rel, abs=1e-12), k
        n += 1
    for k in ("steady_window_s", "rudder_reversal_times_s", "periods_s"):
        if k in ref:
            assert ours[k] == pytest.approx(ref[k], rel=rel), k
    return n


# pythonfmu 0.7.0 writes into freed heap memory at process exit whenever its binary created an
# instance and pyState was not reset (docs/HOSTS.md, the pythonfmu exit crash): its static
# shared_ptr<PyState> is released by its C++ static destructor and again by the library destructor.
# shipfmu.tools.drivers.release (our drivers, tests/fmihost.py) resets it, but tests that call fmpy directly
# do not, and glibc may then abort the process after all its output was written ("corrupted
# double-linked list"). Once pytest has reported, leave without the C exit handlers so its verdict is
# the exit code. SHIPFMU_HARD_EXIT=0 turns this off.
def pytest_sessionfinish(session, exitstatus):
    session.config._shipfmu_exitstatus = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    import os
    import sys
    status = getattr(config, "_shipfmu_exitstatus", None)
    if status is not None and os.environ.get("SHIPFMU_HARD_EXIT", "1") == "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
