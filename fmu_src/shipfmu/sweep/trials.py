"""Trials a sweep can run, by name.

A trial is a function ``trial(fmu_path: str, params: dict) -> Mapping[str, Any]``: it runs the
FMU at `fmu_path` (instantiating it itself, in the calling process) with the run's parameters
and returns its metrics (scalars; anything else is stored as JSON text). It raises on failure;
the runner records the error and goes on.

A spec names a trial; the name is looked up here and nowhere else (`get_trial`):
  1. the registry: ``turning``, ``zigzag`` and ``straight`` below, and the trials of the Python files given
     with ``shipfmu sweep --trials-from FILE`` (`load_trials_file`), which register theirs with
     ``@register_trial(name, metrics=[...])``; ``"trials.<name>"`` skips it;
  2. the trials library, ``shipfmu.trials``: its ``<name>_trial`` functions (LIBRARY_METRICS),
     called the library's way, ``<name>_trial(fmu, setup=TrialSetup(**fields), **keywords,
     plot=False)`` returning an object with ``.metrics``: parameters named like TrialSetup's
     fields build the setup, the others are keywords of the function.
A name is never imported or executed: a spec is data, so `trial = "pydoc:pipepager"` is an
unknown trial like any other. Every trial declares the metric names it returns, so that a
misspelt metric, an unknown parameter or a value of the wrong type (`GM = true`) is refused
before anything runs. Workers resolve the name themselves, so a trial is never pickled, only its
name is sent (and a --trials-from file's text, which each worker loads once).
"""
from __future__ import annotations

import dataclasses
import hashlib
import importlib
import inspect
import math
import re
import sys
import traceback
import types
import typing
from collections.abc import Sequence as _SequenceABC
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Union

from ..tools.metrics import TURNING_POSITIONS, TURNING_SUMMARY, ZIGZAG_SUMMARY
from .spec import SpecError

TrialFunc = Callable[[str, dict], Mapping[str, Any]]

#: most communication steps (stop_time / step) one run of a built-in trial may take: a run holds
#: its whole output in memory (about 160 MB at the limit) and must end in a sensible time
MAX_STEPS = 1_000_000

_TRIAL_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,99}")


class TrialError(RuntimeError):
    """A run could not be completed (the FMU refused it, or a parameter is unusable)."""


@dataclass(frozen=True)
class Trial:
    """A registered trial: its function, the metrics it returns and keeps by default, and the
    checks of a spec's parameters made before any run."""

    name: str
    func: TrialFunc
    #: every metric name the trial may return, or a function (spec -> names) when they depend on it
    metrics: Union[frozenset, Callable[[Any], frozenset]] = frozenset()
    default_metrics: tuple = ()
    #: names -> messages for parameter names the trial does not know
    check_names: Optional[Callable[[Iterable[str]], list]] = None
    #: (name, value) -> message when the value cannot be that parameter (wrong type, out of range)
    check_value: Optional[Callable[[str, Any], Optional[str]]] = None
    #: params of one run -> message when the combination is unusable (e.g. too many steps)
    check_run: Optional[Callable[[Mapping[str, Any]], Optional[str]]] = None
    #: (file name, text) of the --trials-from file that registered it: sent to dask workers
    source: Optional[tuple] = None

    def known_metrics(self, spec=None) -> frozenset:
        return frozenset(self.metrics(spec) if callable(self.metrics) else self.metrics)


_REGISTRY: dict = {}
_BUILTIN = ("turning", "zigzag", "straight")
_loading: Optional[tuple] = None  # (file name, text) while a --trials-from file runs


def register_trial(name: str, default_metrics: Iterable[str] = (),
                   check_names: Optional[Callable[[Iterable[str]], list]] = None, *,
                   metrics: Optional[Iterable[str]] = None,
                   check_value: Optional[Callable[[str, Any], Optional[str]]] = None,
                   check_run: Optional[Callable[[Mapping[str, Any]], Optional[str]]] = None):
    """Decorator: make `func(fmu_path, params) -> metrics` available to sweeps as `name`.

    `metrics`: every metric name the trial returns (required: a spec's metrics are checked
    against it); `default_metrics`: those kept when a spec lists none (default: all).
    `check_names(names) -> [messages]`, `check_value(name, value) -> message or None` and
    `check_run(params) -> message or None` refuse a spec before anything runs.
    """
    if not isinstance(name, str) or not _TRIAL_NAME.fullmatch(name):
        raise ValueError(f"trial name {name!r}: letters, digits and '_', starting with a letter or '_'")
    default_metrics = tuple(default_metrics)
    known = frozenset(metrics if metrics is not None else default_metrics)
    if not known:
        raise ValueError(f"trial {name!r}: declare the metric names it returns (register_trial(..., metrics=[...]))")
    if set(default_metrics) - known:
        raise ValueError(f"trial {name!r}: default metrics {sorted(set(default_metrics) - known)} are not in its metrics")

    def deco(func: TrialFunc) -> TrialFunc:
        if not callable(func):
            raise TypeError(f"trial {name!r} is not callable: {func!r}")
        old = _REGISTRY.get(name)
        if _loading is not None and (name in _BUILTIN or name in _library_names()
                                     or old is not None and (old.source or (None, None))[1] != _loading[1]):
            raise ValueError(f"trial name {name!r} is taken (a built-in, library or other file's trial); "
                             "choose another")
        _REGISTRY[name] = Trial(name, func, known, default_metrics or tuple(sorted(known)), check_names,
                                check_value, check_run, _loading)
        return func
    return deco


def load_trials_file(path) -> list:
    """Run the Python file `path` (given on the command line, never named by a spec) so that it
    registers its trials; returns their names. Raises SpecError when it cannot be read, fails,
    or registers none."""
    from ..tools.files import DataFileError, read_text
    path = Path(path)
    try:  # a regular file of bounded size: a FIFO or /dev/zero would hang the sweep before it starts
        source = read_text(path)
    except DataFileError as e:
        raise SpecError(f"--trials-from {path}: {e}") from None
    return load_trials_source(str(path), source)


def load_trials_source(filename: str, source: str) -> list:
    """Register the trials of a --trials-from file's text (also how dask workers load it).
    Loading the same text again (from any path) is a no-op that returns the same names."""
    global _loading
    sha = hashlib.sha256(source.encode("utf-8")).hexdigest()[:16]
    key = (filename, source)
    mine = [n for n, t in _REGISTRY.items() if t.source is not None and t.source[1] == source]
    if mine:
        return mine
    modname = f"shipfmu_user_trials_{sha}"
    mod = types.ModuleType(modname)
    mod.__file__ = filename
    before = dict(_REGISTRY)
    sys.modules[modname] = mod  # dataclasses and pickling look the module up by name
    _loading = key
    try:
        exec(compile(source, filename, "exec"), mod.__dict__)
    except Exception as e:  # the user's own file: one line that says where, not a traceback
        sys.modules.pop(modname, None)
        _REGISTRY.clear()
        _REGISTRY.update(before)
        lines = [f.lineno for f in traceback.extract_tb(e.__traceback__) if f.filename == filename]
        where = f"line {lines[-1]}: " if lines and not isinstance(e, SyntaxError) else ""
        raise SpecError(f"--trials-from {filename}: {where}{type(e).__name__}: {e}") from e
    finally:
        _loading = None
    names = [n for n, t in _REGISTRY.items() if t.source == key]
    if not names:
        sys.modules.pop(modname, None)
        raise SpecError(f"--trials-from {filename}: registers no trial (decorate a function "
                        "fn(fmu_path, params) -> metrics with @shipfmu.sweep.register_trial(name, metrics=[...]))")
    return names


def _library():
    """The trials library module, or None while it does not exist."""
    try:
        return importlib.import_module("shipfmu.trials")
    except ModuleNotFoundError as e:
        if e.name not in ("shipfmu.trials", "shipfmu"):
            raise  # the library exists but lacks one of its own dependencies: say so
        return None


def _library_names() -> list:
    """Trials of the library: its functions `<name>_trial` whose metrics are declared below."""
    lib = _library()
    if lib is None:
        return []
    return sorted(n for n in LIBRARY_METRICS if callable(getattr(lib, f"{n}_trial", None)))


def get_trial(name: str) -> Trial:
    """The trial called `name` (lookup in the module docstring); KeyError if there is none.
    Nothing is imported by name: an unknown name, a module path included, is only refused."""
    if not isinstance(name, str):
        raise KeyError(f"unknown trial {name!r}")
    library_only = name.startswith("trials.")
    if name in _REGISTRY and not library_only:
        return _REGISTRY[name]
    short = name[len("trials."):] if library_only else name
    if short in _library_names():
        return _adapt(short, getattr(_library(), f"{short}_trial"), getattr(_library(), "TrialSetup", None))
    raise KeyError(f"unknown trial {name!r}; available: {', '.join(available_trials())} ('trials.<name>': "
                   "the library's own). A spec names a registered trial, never a module: your own trials "
                   "come from `shipfmu sweep --trials-from FILE`")


def available_trials() -> list:
    """Names get_trial resolves."""
    return sorted(set(_REGISTRY) | set(_library_names()))


# --- value checks ---------------------------------------------------------------------------------

def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _what(v: Any) -> str:
    return {bool: "a boolean", str: "text", list: "a list", dict: "a table"}.get(
        type(v), "a number" if _is_number(v) else type(v).__name__)


def _expect(kind: str, v: Any) -> Optional[str]:
    """None when `v` is of `kind`, else what was expected and what came."""
    from ..tools.drivers import RESTORING, ROLL_MODEL
    if kind == "any":
        return None
    if kind in ("number", "finite", "positive"):
        if not _is_number(v):
            return f"expected a number, got {_what(v)}"
        if kind == "finite" and not math.isfinite(v):
            return "expected a finite number"
        if kind == "positive" and not (math.isfinite(v) and v > 0):
            return "expected a finite number > 0"
        return None
    if kind in ("integer", "count"):
        if not isinstance(v, int) or isinstance(v, bool):
            return f"expected an integer, got {_what(v)}"
        return "expected an integer >= 1" if kind == "count" and v < 1 else None
    if kind == "side":
        return None if v in (1, -1) and not isinstance(v, bool) else "expected 1 (starboard first) or -1 (port)"
    if kind == "bool":
        return None if isinstance(v, bool) else f"expected true or false, got {_what(v)}"
    if kind == "str":
        return None if isinstance(v, str) else f"expected text, got {_what(v)}"
    if kind == "roll_model":  # a name, or a raw enumeration value the FMU judges (7 is refused there)
        if isinstance(v, str):
            return None if v in ROLL_MODEL else f"expected one of {', '.join(ROLL_MODEL)}"
        return None if isinstance(v, int) and not isinstance(v, bool) else \
            f"expected one of {', '.join(ROLL_MODEL)} or an integer, got {_what(v)}"
    if kind == "restoring":  # as roll_model: a name, or a raw value the FMU judges
        if isinstance(v, str):
            return None if v in RESTORING else f"expected one of {', '.join(RESTORING)}"
        return None if isinstance(v, int) and not isinstance(v, bool) else \
            f"expected one of {', '.join(RESTORING)} or an integer, got {_what(v)}"
    if kind == "restoring_name":
        return None if v in RESTORING else f"expected one of {', '.join(RESTORING)}"
    if kind == "roll_model_name":
        return None if v in ROLL_MODEL else f"expected one of {', '.join(ROLL_MODEL)}"
    if kind == "numbers":
        ok = isinstance(v, list) and v and all(_is_number(x) and math.isfinite(x) for x in v)
        return None if ok else f"expected a non-empty list of finite numbers, got {_what(v)}"
    if kind == "list":
        return None if isinstance(v, list) else f"expected a list, got {_what(v)}"
    raise ValueError(kind)


def _fmu_kinds() -> dict:
    """Parameter kinds of the FMU's inputs and parameters (and the trials' rudder_max_deg)."""
    from ..fmu.variables import VARIABLES
    kinds = {"Real": "number", "Boolean": "bool", "Integer": "integer", "Enumeration": "integer"}
    out = {v.name: kinds[v.type] for v in VARIABLES if v.causality != "output"}
    out.update(roll_model="roll_model", restoring="restoring", rudder_max_deg="number")
    return out


# --- the trials library, adapted ---------------------------------------------------------------------

_META = ("roll_model", "restoring", "GM_m", "rpm", "delta_max_deg", "rudder_rate_deg_s", "h_max_s", "L_m",
         # with current or wind on (trials.runs._meta): the environment, and the frame of the metrics
         "environment", "metrics_frame", "current_speed_m_s", "current_towards_deg", "wind_speed_m_s",
         "wind_from_deg")
#: keywords of library trials that are about the session, not the run: the adapter sets or leaves them
_SESSION_KEYWORDS = {"fmu", "setup", "plot", "out", "progress", "stop", "feedback"}


def _initial_turning_metrics(spec) -> frozenset:
    """Its metric names carry the heading change (time_to_10deg_s): the spec's values of heading_deg."""
    base = {"turn_direction", "heading_change_deg", "reached", *_META, "rudder_cmd_deg", "duration_s", "step_s",
            "validity"}
    headings = [10.0]
    if spec is not None:
        src = {k: v for k, _, v in spec.value_sources()}
        if "heading_deg" in src:
            headings = [h for h in (src["heading_deg"] or []) if _is_number(h)]
    for h in headings:
        k = f"{h:g}deg"
        base |= {f"time_to_{k}_s", f"distance_run_{k}_m", f"advance_{k}_m", f"transfer_{k}_m",
                 f"speed_at_{k}_m_s", f"distance_run_{k}_L"}
        base |= {f"water_distance_run_{k}_m", f"water_distance_run_{k}_L", f"water_advance_{k}_m",
                 f"water_transfer_{k}_m"}  # in a current: relative to the water
    return frozenset(base)


#: metric names of the library's trials (shipfmu.trials.runs and shipfmu.tools.metrics); a test runs
#: each trial and checks that it returns no other name
LIBRARY_METRICS: dict = {
    "turning": lambda spec: frozenset(TURNING_METRICS + _META + (
        "rudder_cmd_deg", "duration_s", "step_s", "steady_turning_diameter_L", "status", "validity",
        "water_steady_turning_diameter_pathfit_m")
        + tuple(f"{pre}{k[:-2]}{suf}" for k in TURNING_POSITIONS for pre in ("", "water_") for suf in ("_m", "_L"))),
    "zigzag": lambda spec: frozenset(ZIGZAG_METRICS + _META + (
        "rudder_cmd_deg", "heading_switch_deg", "first_side", "duration_s", "step_s", "interrupted", "validity")),
    "spiral": lambda spec: frozenset(_META + (
        "r_zero_tol_deg_s", "n_points", "branches", "jump_down_branch_rudder_deg", "jump_up_branch_rudder_deg",
        "hysteresis_width_deg", "loop_height_deg_s", "loop_height_at_rudder_deg",
        "rudder_with_two_steady_turns_deg", "course_stable", "dr_ddelta_small_rudder_per_s", "rudders_deg",
        "hold_min_s", "hold_max_s", "window_s", "settle_tol_deg_s", "settle_tol_U_m_s", "step_s", "duration_s",
        "interrupted", "complete", "all_settled", "validity")),
    "pullout": lambda spec: frozenset(_META + (
        "turn_direction", "t_release_s", "r_before_deg_s", "r_residual_deg_s", "residual_ratio", "heel_before_deg",
        "heel_residual_deg", "r_half_time_s", "r_decay_time_constant_s", "rudder_cmd_deg", "hold_s", "after_s",
        "step_s", "course_stable", "validity")),
    "initial_turning": _initial_turning_metrics,
    "stopping": lambda spec: frozenset(_META + (
        "approach_speed_m_s", "approach_rpm", "stop_rpm", "U_min_m_s", "stopped", "time_to_stop_s",
        "track_reach_m", "head_reach_m", "lateral_deviation_m", "heading_change_deg", "reached_validity_limit",
        "time_to_validity_limit_s", "track_reach_valid_m", "head_reach_valid_m", "distance_outside_model_m",
        "time_shaft_reverses_s", "duration_s", "final_speed_m_s", "track_reach_L", "head_reach_L",
        "track_reach_valid_L", "max_time_s", "step_s", "reverse_rpm", "end_reason", "validity_statement",
        "validity", "water_track_reach_m", "water_track_reach_L", "water_head_reach_m", "water_head_reach_L",
        "water_lateral_deviation_m", "water_track_reach_valid_m", "water_track_reach_valid_L",
        "water_head_reach_valid_m", "water_distance_outside_model_m")),
}


def _hint_kind(hint: Any, default: Any) -> str:
    """The value kind of a keyword from its annotation (Optional[...] unwrapped), else its default."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Union:
        rest = [a for a in args if a is not type(None)]
        return _hint_kind(rest[0], default) if len(rest) == 1 else "any"
    if hint is bool:
        return "bool"
    if hint is float:
        return "finite"
    if hint is int:
        return "integer"
    if hint is str:
        return "str"
    if origin in (list, tuple, _SequenceABC):
        return "numbers" if args and args[0] in (float, int) else "list"
    if default is inspect.Parameter.empty or default is None or hint not in (inspect.Parameter.empty, None):
        return "any"
    return _hint_kind(type(default), None) if isinstance(default, (bool, int, float, str)) else "any"


def _adapt(name: str, fn, setup_cls) -> Trial:
    """A library function ``fn(fmu, setup=..., **kw, plot=...) -> result.metrics`` as a sweep trial."""
    sig = inspect.signature(fn)
    use_setup = "setup" in sig.parameters and dataclasses.is_dataclass(setup_cls)
    fields = {f.name for f in dataclasses.fields(setup_cls)} if use_setup else set()
    keywords = set(sig.parameters) - _SESSION_KEYWORDS
    quiet = {k: False for k in ("plot", "progress") if k in sig.parameters}  # no PNG, no bar per run
    try:
        hints = typing.get_type_hints(fn)
        hints.update({f"setup.{k}": v for k, v in typing.get_type_hints(setup_cls).items()} if use_setup else {})
    except Exception:  # an annotation that does not resolve: fall back to the defaults' types
        hints = {}
    kinds = {k: _hint_kind(hints.get(k, inspect.Parameter.empty), sig.parameters[k].default) for k in keywords}
    if use_setup:
        kinds.update({f.name: _hint_kind(hints.get(f"setup.{f.name}", inspect.Parameter.empty), f.default)
                      for f in dataclasses.fields(setup_cls)})
        if "roll_model" in fields:
            kinds["roll_model"] = "roll_model_name"
        if "restoring" in fields:
            kinds["restoring"] = "restoring_name"

    def run(fmu_path: str, params: dict) -> Mapping[str, Any]:
        kw = {k: v for k, v in params.items() if k not in fields}
        if fields:
            kw["setup"] = setup_cls(**{k: v for k, v in params.items() if k in fields})
        result = fn(fmu_path, **kw, **quiet)
        if getattr(result, "interrupted", False):  # its own Ctrl-C handler cut the run short
            raise KeyboardInterrupt
        metrics = dict(getattr(result, "metrics", result))
        metrics.pop("fmu_warnings", None)  # the FMU's warning lines, a list: not a metric
        return metrics

    def check(names: Iterable[str]) -> list:
        return [f"unknown parameter {n!r} (shipfmu.trials.{fn.__name__} takes setup fields "
                f"{', '.join(sorted(fields))} and keywords {', '.join(sorted(keywords))})"
                for n in names if n not in fields | keywords]

    def check_value(n: str, v: Any) -> Optional[str]:
        return _expect(kinds.get(n, "any"), v)
    run.__doc__ = f"shipfmu.trials.{fn.__name__} adapted to (fmu_path, params) -> metrics"
    return Trial(name, run, LIBRARY_METRICS[name], tuple(getattr(fn, "default_metrics", ()) or ()), check,
                 check_value)


# --- the built-in trials, on the drivers of shipfmu.tools.drivers and shipfmu.tools.metrics -------

def _name_checker(trial_keys: Iterable[str], command: str):
    keys = set(trial_keys)

    def check(names: Iterable[str]) -> list:
        known = keys | set(_fmu_kinds())
        return [f"parameter 'rudder' is the trial's own command (set {command} instead)" if n == "rudder"
                else f"unknown parameter {n!r} (trial keys: {', '.join(sorted(keys))}; or an FMU input/parameter)"
                for n in names if n not in known or n == "rudder"]
    return check


def _value_checker(trial_kinds: Mapping[str, str]):
    def check(name: str, v: Any) -> Optional[str]:
        kind = trial_kinds.get(name) or _fmu_kinds().get(name)
        return None if kind is None else _expect(kind, v)
    return check


def _steps_checker(stop_time: float, step: float, interval: Optional[str] = None):
    """Refuses a run of more than MAX_STEPS communication steps; `interval`: the key that, when given, is the
    communication step instead of step (turning's output_interval: simulate_fmu steps at it)."""
    def check(params: Mapping[str, Any]) -> Optional[str]:
        key = interval if interval and params.get(interval) is not None else "step"
        h = params.get(key, step)
        n = float(params.get("stop_time", stop_time)) / float(h)
        if n > MAX_STEPS:
            return (f"stop_time / {key} = {params.get('stop_time', stop_time):g} / {h:g} "
                    f"is {n:.3g} communication steps, more than {MAX_STEPS} per run")
        return None
    return check


#: FMU start values that are trial-setup fields too (shipfmu.trials.TrialSetup): checked as `shipfmu trial`
#: checks them, by TrialSetup itself, so that rpm = 1e200 is a failed run naming it, not a run at the FMU's
#: 160 rpm saturation recorded as ok (roll_model is left to the FMU: a sweep may give its raw number)
SETUP_CHECKED = ("GM", "rpm", "rudder_max_deg", "h_max", "U_min")


def prepare(fmu_path: str) -> None:
    """What every run of the built-in trials on this FMU needs once per process (the native FMU extracted and
    bound, the C loops compiled or loaded): done before a run's clock starts, so that its wall_time_s is the
    run's. Never raises (a run that then fails says why)."""
    try:
        from ..tools import fastrun
        fastrun.native_binary(fmu_path)
    except Exception:
        pass


def check_setup_values(params: Mapping[str, Any]) -> None:
    """TrialError naming the parameter and its value when TrialSetup (what `shipfmu trial` runs with) refuses
    one of `params`' SETUP_CHECKED values; the other keys are not looked at."""
    from ..trials.common import TrialSetup
    given = {k: params[k] for k in SETUP_CHECKED if k in params}
    if given:
        try:
            TrialSetup(**given)
        except ValueError as e:
            raise TrialError(str(e)) from None


def fmu_start_values(params: Mapping[str, Any]) -> dict:
    """FMU arguments of shipfmu.tools.drivers.start_values, typed by the FMU variable.

    TOML writes 1 for 1.0; passing a Python int for a Real variable would make the fmpy stepper
    call setInteger on it, so every value is converted to its variable's type here (a plan has
    refused values of the wrong kind before: a boolean GM never becomes 1.0).
    """
    kinds = _fmu_kinds()
    out = {}
    check_setup_values({k: v for k, v in params.items() if _is_number(v)})  # (types: the loop below says)
    for k, v in params.items():
        kind = kinds.get(k)
        if kind is None:
            raise TrialError(f"{k!r} is neither a trial key nor an FMU input/parameter")
        problem = _expect(kind, v)
        if problem:
            raise TrialError(f"{k} = {v!r}: {problem}")
        out[k] = v if kind in ("roll_model", "restoring", "bool", "integer") else float(v)
    return out


def _split(params: Mapping[str, Any], trial_keys: Iterable[str]) -> tuple:
    keys = set(trial_keys)
    trial = {k: v for k, v in params.items() if k in keys}
    return trial, fmu_start_values({k: v for k, v in params.items() if k not in keys})


TURNING_KEYS = ("rudder_deg", "stop_time", "step", "output_interval", "window")
ZIGZAG_KEYS = ("A_deg", "stop_time", "step", "record_every", "first", "strides")
_TURNING_KINDS = {"rudder_deg": "finite", "stop_time": "positive", "step": "positive",
                  "output_interval": "positive", "window": "positive"}
_ZIGZAG_KINDS = {"A_deg": "finite", "stop_time": "positive", "step": "positive", "record_every": "count",
                 "first": "side", "strides": "bool"}

#: every name shipfmu.tools.metrics.turning_metrics / zigzag_metrics may return (some only when the
#: run reaches them: time_to_180deg_s, period_s, ...); a test checks them against full runs
TURNING_METRICS = (
    "turn_direction", "time_to_90deg_s", "advance_90_m", "transfer_90_m", "time_to_180deg_s",
    "tactical_diameter_180_m", "advance_180_m", "steady_window_s", "r_steady_rad_s", "r_steady_deg_s",
    "U_steady_m_s", "u_steady_m_s", "v_steady_m_s", "drift_angle_steady_deg", "steady_turning_diameter_m",
    "steady_turning_diameter_pathfit_m", "steady_heel_deg", "heel_std_in_window_deg", "r_rel_change_prev_window",
    "max_outward_heel_deg", "time_max_outward_heel_s", "max_inward_heel_deg", "time_max_inward_heel_s",
    "max_transient_heel_deg", "time_max_transient_heel_s", "steady_speed_loss_frac", "steady_speed_loss_percent",
    "max_rudder_deg")
ZIGZAG_METRICS = (
    "rudder_reversal_times_s", "heading_extrema", "first_overshoot_deg", "time_first_overshoot_peak_s",
    "second_overshoot_deg", "time_to_first_execute_s", "period_s", "periods_s", "max_abs_heel_deg",
    "max_abs_rudder_deg")


def turning(fmu_path: str, params: dict) -> dict:
    """Turning circle (rudder stepped at t = 0, held) through shipfmu.tools.drivers.simulate_turn.

    Trial keys: rudder_deg [deg] (35), stop_time [s] (1200), step [s] communication step (0.1),
    output_interval [s] (= step), window [s] steady window of the metrics (100). Any other key is
    an FMU start value (GM [m], rpm, roll_model or restoring name or number, h_max [s], rudder_max_deg [deg], ...).
    Returns shipfmu.tools.metrics.turning_metrics. Raises TrialError when the FMU stops short.
    The native FMU runs in shipfmu.tools.fastrun's C loop (the same values to the bit, about 12x faster).
    """
    from fmpy.fmi1 import FMICallException
    from ..tools import fastrun
    from ..tools.drivers import FMURefused, simulate_turn
    from ..tools.metrics import turning_metrics
    trial, fmu = _split(params, TURNING_KEYS)
    kw = {k: float(trial[k]) for k in ("rudder_deg", "stop_time", "step", "output_interval") if k in trial}
    try:
        b = fastrun.native_binary(fmu_path)
        run = fastrun.turn(b, **kw, **fmu) if b is not None else simulate_turn(fmu_path, **kw, **fmu)
    except (FMICallException, FMURefused) as e:
        raise TrialError(f"FMU refused the run: {e}") from e
    return turning_metrics(run, window=float(trial.get("window", 100.0)))


STRAIGHT_KEYS = ("rudder_deg", "stop_time", "step", "window")
_STRAIGHT_KINDS = {"rudder_deg": "finite", "stop_time": "positive", "step": "positive", "window": "positive"}
#: what `straight` returns: the sea and the ship's response over the window, the mean drift loads, the track
STRAIGHT_METRICS = (
    "wave_elevation_std_m", "heave_std_m", "pitch_std_deg", "roll_std_deg", "roll_max_deg", "roll_mean_deg",
    "X_drift_mean_N", "Y_drift_mean_N", "N_drift_mean_Nm", "U_mean_m_s", "heading_change_deg", "x_end_m", "y_end_m",
    "sideways_drift_m")


#: the outputs `straight` reads
STRAIGHT_OUTPUTS = ("wave_elevation", "heave", "pitch", "phi", "X_drift", "Y_drift", "N_drift", "U", "psi", "x", "y")


def straight(fmu_path: str, params: dict) -> dict:
    """A run with the rudder held (a straight run at rudder_deg 0), for seakeeping sweeps over the wave_* parameters.

    Trial keys: rudder_deg [deg] (0), stop_time [s] (300), step [s] communication step (0.1), window [s] the
    last part of the run the statistics are taken over (default: all of it after t = 0). Other keys are FMU start
    values as for `turning` (wave_Hs [m], wave_Tp [s], wave_direction [rad, from, clockwise from North], ...).
    Returns the standard deviations of the wave elevation at the ship, heave [m], pitch and roll [deg], the largest
    |roll| and the mean roll, the mean drift loads X_drift, Y_drift [N] and N_drift [N m], the mean speed, and the
    track: heading change [deg], final x, y [m] and sideways_drift_m, the distance run to starboard of the initial
    heading. Raises TrialError when the FMU stops short.
    """
    import numpy as np
    from fmpy.fmi1 import FMICallException
    from ..tools.drivers import FMURefused, simulate_turn
    from ..tools import fastrun
    trial, fmu = _split(params, STRAIGHT_KEYS)
    stop, step = float(trial.get("stop_time", 300.0)), float(trial.get("step", 0.1))
    kw = dict(rudder_deg=float(trial.get("rudder_deg", 0.0)), stop_time=stop, step=step)
    try:
        b = fastrun.native_binary(fmu_path)
        run = fastrun.turn(b, outputs=STRAIGHT_OUTPUTS, **kw, **fmu) if b is not None else \
            simulate_turn(fmu_path, **kw, **fmu)
    except (FMICallException, FMURefused) as e:
        raise TrialError(f"FMU refused the run: {e}") from e
    t = run["time"]
    w = (t > 0.0) & (t >= t[-1] - float(trial.get("window", stop)) - 1e-9 * stop)
    deg = math.degrees
    psi0 = float(run["psi"][0])
    x, y = float(run["x"][-1] - run["x"][0]), float(run["y"][-1] - run["y"][0])
    return {
        "wave_elevation_std_m": float(np.std(run["wave_elevation"][w])), "heave_std_m": float(np.std(run["heave"][w])),
        "pitch_std_deg": deg(float(np.std(run["pitch"][w]))), "roll_std_deg": deg(float(np.std(run["phi"][w]))),
        "roll_max_deg": deg(float(np.max(np.abs(run["phi"][w])))), "roll_mean_deg": deg(float(np.mean(run["phi"][w]))),
        "X_drift_mean_N": float(np.mean(run["X_drift"][w])), "Y_drift_mean_N": float(np.mean(run["Y_drift"][w])),
        "N_drift_mean_Nm": float(np.mean(run["N_drift"][w])), "U_mean_m_s": float(np.mean(run["U"][w])),
        "heading_change_deg": deg(float(run["psi"][-1]) - psi0), "x_end_m": float(run["x"][-1]),
        "y_end_m": float(run["y"][-1]), "sideways_drift_m": -x * math.sin(psi0) + y * math.cos(psi0)}


def zigzag(fmu_path: str, params: dict) -> dict:
    """A/A zigzag, rudder switched on heading, through shipfmu.tools.drivers.simulate_zigzag.

    Trial keys: A_deg [deg] rudder angle and switching heading (20), stop_time [s] (600),
    step [s] communication step (0.01), record_every [steps] (10), first (+1 starboard first,
    -1 port), strides (true: the native FMU takes up to 0.1 s per doStep where no reversal and no kink of the
    steering gear can fall, in calm water, shipfmu.tools.fastrun; the same reversals, metrics within 5e-8 of the step-by-step
    run; false: step by step, the pythonfmu FMU's results to the bit). Other keys are FMU start values as for
    `turning`. Returns shipfmu.tools.metrics.zigzag_metrics.
    """
    from fmpy.fmi1 import FMICallException
    from ..tools import fastrun
    from ..tools.drivers import FMURefused, simulate_zigzag
    from ..tools.metrics import zigzag_metrics
    trial, fmu = _split(params, ZIGZAG_KEYS)
    A = float(trial.get("A_deg", 20.0))
    kw = {k: float(trial[k]) for k in ("stop_time", "step") if k in trial}
    kw.update({k: int(trial[k]) for k in ("record_every", "first") if k in trial})
    try:
        b = fastrun.native_binary(fmu_path)
        if b is not None:
            run, reversals = fastrun.zigzag(b, A_deg=A, strides=bool(trial.get("strides", True)), **kw, **fmu)
        else:
            run, reversals = simulate_zigzag(fmu_path, A_deg=A, **kw, **fmu)
    except (FMICallException, FMURefused) as e:
        raise TrialError(f"FMU refused the run: {e}") from e
    return zigzag_metrics(run, reversals, A)


register_trial("turning", TURNING_SUMMARY, _name_checker(TURNING_KEYS, "rudder_deg"), metrics=TURNING_METRICS,
               check_value=_value_checker(_TURNING_KINDS), check_run=_steps_checker(1200.0, 0.1, "output_interval"))(turning)
register_trial("zigzag", ZIGZAG_SUMMARY, _name_checker(ZIGZAG_KEYS, "A_deg"), metrics=ZIGZAG_METRICS,
               check_value=_value_checker(_ZIGZAG_KINDS), check_run=_steps_checker(600.0, 0.01))(zigzag)
register_trial("straight", STRAIGHT_METRICS, _name_checker(STRAIGHT_KEYS, "rudder_deg"), metrics=STRAIGHT_METRICS,
               check_value=_value_checker(_STRAIGHT_KINDS), check_run=_steps_checker(300.0, 0.1))(straight)
