"""The Eye2Heart scenarios of docs/eye2heart-model.md §9 and how their points are run.

A raises IOP, B multiplies E_LS by 1, 0.9, 0.7, 0.5 (the paper's "LV compliance reduced by
0, 10, 30, 50 %"), C crosses them. A point is (IOP, E_LS factor). Each scenario is a study
file beside this module (``scenario_A.yaml`` ...), run by the study engine
(:func:`run_scenarios`, what e2h-scenarios does); :func:`run_points` runs any points with
the whole metric set through :func:`e2h_netlist.runs.run_all` (what e2h-reproduction needs).
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Iterable
from pathlib import Path

from ...errors import SimulationError
from ...runs import Run, default_workers, run_all
from ...study import spec as study_files
from ...study.run import run_study
from .model import METRICS, TRACE

HERE = Path(__file__).resolve().parent
STUDY_FILES = {name: HERE / f"scenario_{name}.yaml" for name in ("A", "B", "C")}
SENSITIVITY = HERE / "sensitivity.yaml"  # the Sobol' study of Eye2Heart

Point = tuple[float, float]  # (IOP in mmHg, E_LS factor)

IOP_VALUES = (15.0, 20.0, 25.0, 30.0)  # mmHg, scenario A
E_LS_FACTORS = (1.0, 0.9, 0.7, 0.5)  # E_LS multiplied by (1 - x), x = 0, 10, 30, 50 %; B


def point_params(iop: float, factor: float) -> dict[str, float]:
    """The parameter overrides of one scenario point."""
    return {"IOP": float(iop), "E_LS_factor": float(factor)}


SCENARIOS = {
    "A": {"title": "Scenario A: IOP raised from 15 to 30 mmHg (E_LS as baseline)",
          "points": tuple((iop, 1.0) for iop in IOP_VALUES)},
    "B": {"title": "Scenario B: LV compliance reduced by 0, 10, 30, 50 % "
                   "(E_LS x 1, 0.9, 0.7, 0.5; IOP 15 mmHg)",
          "points": tuple((15.0, f) for f in E_LS_FACTORS)},
    "C": {"title": "Scenario C: the 16 combinations of A and B",
          "points": tuple((iop, f) for f in E_LS_FACTORS for iop in IOP_VALUES)},
}


def factor_label(factor: float) -> str:
    """"baseline" or "-10 %": the paper's name for an E_LS factor."""
    x = round((1.0 - factor) * 100)
    return "baseline" if x == 0 else f"-{x} %"


def points_for(names: Iterable[str]) -> list[Point]:
    """The points of the named scenarios, each once, in the order the scenarios give them."""
    seen: dict[Point, None] = {}
    for name in names:
        for point in SCENARIOS[name]["points"]:
            seen.setdefault(point, None)
    return list(seen)


def run_points(netlist: str | os.PathLike, points: Iterable[Point], base: dict[str, float],
               workers: int | None, tol: float, backend: str, label: str = ""
               ) -> dict[Point, Run]:
    """Every point to its periodic steady state over the parameters ``base`` (a variant's),
    ``workers`` at once (default: one per processor); progress on stderr."""
    runs = {}
    for point in points:
        params = dict(base)
        params.update(point_params(*point))
        runs[point] = params
    workers = default_workers() if workers is None else workers
    started = time.perf_counter()

    def progress(done, total, run):
        iop, factor = run.key
        print(f"[{done}/{total}] {label}IOP {iop:g} mmHg, E_LS x {factor:g}: periodic state "
              f"after {run.beats} beats, {run.seconds:.1f} s "
              f"(elapsed {time.perf_counter() - started:.0f} s)", file=sys.stderr, flush=True)

    print(f"running {len(runs)} {label}point(s) on {min(workers, len(runs))} worker(s); "
          "each worker compiles the netlist once", file=sys.stderr, flush=True)
    return run_all(netlist, runs, METRICS, keep=TRACE, workers=workers, tol=tol,
                   backend=backend, progress=progress)


def run_scenarios(names: Iterable[str], netlist: str | os.PathLike, variant: str | None,
                  workers: int | None, tol: float, backend: str) -> dict[Point, Run]:
    """The points of the named scenarios through the study engine: the scenario's study file
    (C's for more than one: it holds every point), on ``netlist`` with ``variant``, each
    point to its own periodic steady state to ``tol``; a progress bar on stderr. Returns
    point -> :class:`Run` (the scenario outputs, the figures' waveforms), in the order of
    :func:`points_for`. A point that fails is an error: the paper's tables need them all."""
    names = list(names)
    study = study_files.load(STUDY_FILES[names[0] if len(set(names)) == 1 else "C"])
    study = dataclasses.replace(study, netlist=str(Path(netlist).resolve()), variant=variant,
                                solver={**study.solver, "tol": tol, "backend": backend})
    res = run_study(study, workers=workers, progress=True, keep=TRACE)
    runs = {}
    for row in res.table.to_dict("records"):
        point = (float(row["IOP"]), float(row["E_LS_factor"]))
        if row["status"] != "ok":
            raise SimulationError(f"IOP {point[0]:g} mmHg, E_LS x {point[1]:g}: "
                                  f"{row['reason']}")
        runs[point] = Run(point, point_params(*point),
                          {name: float(row[name]) for name in study.outputs},
                          res.traces[row["run"]], int(row["beats"]), float(row["seconds"]))
    return {point: runs[point] for point in points_for(names)}
