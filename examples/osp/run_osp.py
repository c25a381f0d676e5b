"""Build the OSP example's FMUs and run the system in libcosim (libcosimpy).

    python examples/osp/run_osp.py [--stop 900] [--dir examples/osp] [--native | --fmu FMU]

Ship.fmu (this project), Autopilot.fmu and CurrentLoad.fmu (small pythonfmu examples) are built
next to OspSystemStructure.xml; libcosim reads Ship_OspModelDescription.xml beside Ship.fmu.
Ship.fmu is the pythonfmu FMU by default; --native makes it the native FMU (shipfmu build --native,
modelIdentifier ShipNative: no Python needed by the ship), --fmu copies any ship FMU file there.
"""
from __future__ import annotations

import argparse
import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent
TRACKED = ("x", "y", "psi", "phi", "rudder_angle", "U")


def build(directory: Path = HERE, native: bool = False, fmu=None) -> Path:
    """Write Ship.fmu, Autopilot.fmu, CurrentLoad.fmu (and the XMLs, if elsewhere) into `directory`.

    Ship.fmu: the pythonfmu FMU, or the native one (`native`, linux64 binary), or a copy of `fmu`.
    """
    from pythonfmu import FmuBuilder
    from shipfmu.build import build as build_ship
    from shipfmu.native import build_native

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    if fmu is not None:
        if Path(fmu).resolve() != (directory / "Ship.fmu").resolve():
            shutil.copyfile(fmu, directory / "Ship.fmu")
    elif native:
        build_native(directory / "Ship.fmu", platforms=["linux64"], log=lambda *a: None)
    else:
        build_ship(directory / "Ship.fmu")
    for script in ("autopilot_fmu.py", "current_fmu.py"):
        FmuBuilder.build_FMU(HERE / script, dest=directory)
    for name in ("OspSystemStructure.xml", "Ship_OspModelDescription.xml", "CurrentLoad_OspModelDescription.xml"):
        if (directory / name).resolve() != (HERE / name):
            shutil.copy2(HERE / name, directory / name)
    return directory


def run(directory: Path = HERE, stop_time: float = 900.0, sample_every: float = 1.0) -> dict:
    """Run the system to stop_time; return {"time": [...], name: [...]} of the ship's outputs."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_osp_config_file(str(Path(directory) / "OspSystemStructure.xml"))
    ship = ex.slave_index_from_instance_name("ship")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(ship)}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    vrs = [refs[n] for n in TRACKED]
    out = {"time": []} | {n: [] for n in TRACKED}
    t = 0.0
    while t < stop_time - 1e-9:
        t = min(stop_time, t + sample_every)
        assert ex.simulate_until(round(t * 1e9)), f"libcosim failed at t = {t}"  # libcosim counts ns
        for n, val in zip(TRACKED, obs.last_real_values(ship, vrs)):
            out[n].append(val)
        out["time"].append(t)
    del CosimVariableType  # imported to fail early if libcosimpy is incomplete
    return out


if __name__ == "__main__":
    import math
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=900.0)
    ap.add_argument("--dir", type=Path, default=HERE)
    ship = ap.add_mutually_exclusive_group()
    ship.add_argument("--native", action="store_true", help="the ship is the native FMU (built for linux64)")
    ship.add_argument("--fmu", type=Path, help="the ship FMU file to use (copied to DIR/Ship.fmu)")
    a = ap.parse_args()
    res = run(build(a.dir, native=a.native, fmu=a.fmu), a.stop)
    print(f"t = {res['time'][-1]:.0f} s: x = {res['x'][-1]:.1f} m, y = {res['y'][-1]:.1f} m, "
          f"psi = {math.degrees(res['psi'][-1]):.2f} deg, rudder = {math.degrees(res['rudder_angle'][-1]):.2f} deg")
