"""Run the SSP example (out/ssp/sr108.ssp, built by build_ssp.py) in fmpy's SSP support or in libcosim.

    python examples/ssp/run_ssp.py [--host fmpy|libcosim] [--gm 0.3|0.5|3.0] [--stop S] [--ssp FILE]

fmpy (fmpy.ssp.simulation.simulate_ssp) reads SystemStructure.ssd's components and connections but
applies no ParameterBinding and no DefaultExperiment: this script reads the chosen SSD's bindings
with fmpy's own SSD/SSV parser and passes them as simulate_ssp's parameter_set (names
"component.variable"), and passes the SSD's stop time and OSP fixed step. libcosim
(CosimExecution.from_ssp_file) applies the bindings and the step itself; it takes the .ssp for the
default SSD and, for a variant SSD, the path of that .ssd in the extracted archive.
Both return the ship's TRACKED outputs at the communication points t = h, 2h, ...
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "osp"))
import run_osp  # noqa: E402
from build_ssp import DEFAULT_OUT, GM_SETS, SSP_NAME, ssd_name  # noqa: E402

DEFAULT_SSP = DEFAULT_OUT / SSP_NAME

TRACKED = run_osp.TRACKED
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def _ssd_root(ssp: Path, name: str):
    from lxml import etree
    from fmpy.ssp.ssd import validate_tree
    with zipfile.ZipFile(ssp) as z:
        root = etree.parse(z.open(name)).getroot()
    validate_tree(root, "SystemStructureDescription.xsd")
    return root


def default_experiment(ssp: Path, name: str = "SystemStructure.ssd") -> tuple:
    """(stop time, OSP fixed step) of an SSD's DefaultExperiment, as libcosim reads them."""
    de = _ssd_root(ssp, name).find("ssd:DefaultExperiment", NS)
    step = de.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    return float(de.get("stopTime")), float(step.get("baseStepSize"))


def fmpy_parameter_set(ssp: Path, name: str = "SystemStructure.ssd"):
    """The components' ParameterBindings of SSD `name` as the one ParameterSet that simulate_ssp applies.

    fmpy's set_parameters matches "component.variable" names; a binding's names are relative to its
    component, so they get the component's name as prefix. fmpy sets a Boolean to `value != 0.0`
    (True for the strings "true" and "false" alike): Booleans are passed as 1.0/0.0.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, handle_system
    system = handle_system(_ssd_root(ssp, name).find("ssd:System", NS), filename=str(ssp))
    merged = ParameterSet(name=name)
    for comp in system.elements:
        for binding in comp.parameterBindings:
            if binding.prefix or binding.parameterMapping:
                raise ValueError(f"{name}: {comp.name}: a binding with a prefix or a parameter mapping "
                                 "is not supported here")
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    value = p.value
                    if p.type == "Boolean":
                        value = 1.0 if value in ("true", "1") else 0.0
                    merged.parameters.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=value))
    return merged


def run_fmpy(ssp: Path, gm: str = GM_SETS[0], stop_time=None, step_size=None) -> dict:
    """The system in fmpy's simulate_ssp with the ship's GM set `gm`: {"time": ..., name: ...}."""
    from fmpy.ssp.simulation import simulate_ssp
    name = ssd_name(gm)
    stop, step = default_experiment(ssp, name)
    stop, step = stop_time or stop, step_size or step
    res = simulate_ssp(str(ssp), stop_time=stop, step_size=step, parameter_set=fmpy_parameter_set(ssp, name))
    # simulate_ssp labels each row with the time at the START of the step whose results it holds
    out = {"time": res["time"] + step}
    for n in TRACKED:
        out[n] = np.asarray(res[f"ship.{n}"], float)
    return out


def run_libcosim(ssp: Path, gm: str = GM_SETS[0], stop_time=None, step_size=None, sample_every=None) -> dict:
    """The system in libcosim from the SSP with the ship's GM set `gm`, sampled every `sample_every` s
    (default: every step)."""
    from libcosimpy.CosimExecution import CosimExecution
    name = ssd_name(gm)
    stop, step = default_experiment(ssp, name)
    stop = stop_time or stop
    kw = {} if step_size is None else {"step_size": round(step_size * 1e9)}
    tmp = None
    try:
        if name == "SystemStructure.ssd":
            ex = CosimExecution.from_ssp_file(str(ssp), **kw)  # libcosim unzips the .ssp itself
        else:  # libcosimc loads SystemStructure.ssd of an .ssp: a variant is loaded by its path
            tmp = Path(tempfile.mkdtemp(prefix="ssp_"))
            with zipfile.ZipFile(ssp) as z:
                z.extractall(tmp)
            ex = CosimExecution.from_ssp_file(str(tmp / name), **kw)
        res = run_osp.sample(ex, stop, sample_every or step_size or step, TRACKED)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return {k: np.asarray(v, float) for k, v in res.items()}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", choices=("fmpy", "libcosim"), default="fmpy")
    ap.add_argument("--gm", default=GM_SETS[0], help=f"GM parameter set: {', '.join(GM_SETS)} (default 0.3)")
    ap.add_argument("--stop", type=float, help="stop time [s] (default: the SSD's, 900 s)")
    ap.add_argument("--ssp", type=Path, default=DEFAULT_SSP)
    a = ap.parse_args()
    if a.gm not in GM_SETS:
        sys.exit(f"run_ssp.py: --gm {a.gm}: not one of {', '.join(GM_SETS)}")
    if a.stop is not None and not (math.isfinite(a.stop) and a.stop > 0):
        sys.exit(f"run_ssp.py: --stop {a.stop}: must be finite and > 0")
    if not a.ssp.is_file():
        sys.exit(f"run_ssp.py: --ssp {a.ssp}: no such file (build it: python examples/ssp/build_ssp.py)")
    res = (run_fmpy if a.host == "fmpy" else run_libcosim)(a.ssp, a.gm, a.stop)
    print(f"{a.host}, GM {a.gm} m: t = {res['time'][-1]:.0f} s: x = {res['x'][-1]:.1f} m, y = {res['y'][-1]:.1f} m, "
          f"psi = {math.degrees(res['psi'][-1]):.2f} deg, phi = {math.degrees(res['phi'][-1]):.2f} deg")
