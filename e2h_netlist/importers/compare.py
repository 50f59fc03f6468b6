"""Side-by-side runs of an svZeroDSolver configuration: svZeroDSolver itself and the import.

svZeroDSolver integrates with the generalised-alpha method at a fixed step, whose error falls
as dt²; its result at a refined step, with that error estimated from two step sizes, is the
reference both are judged against. Needs the ``svzerod`` package (a test-only dependency),
imported when a function here is called.
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass

import numpy as np

from .svzerod import SvZeroDImport


@dataclass
class SvzRun:
    """svZeroDSolver's output: absolute times, and every result by its name."""

    t: np.ndarray
    values: dict
    wall: float
    points_per_cycle: int


def run_svzerod(config: dict, imp: SvZeroDImport, refine: int = 1, repeat: int = 1) -> SvzRun:
    """Run svZeroDSolver on ``config`` with its step divided by ``refine``.

    The output is taken at the times of the unrefined run (every ``refine``-th step), in
    absolute time; ``repeat`` runs are timed and the fastest kept.
    """
    import svzerod

    cfg = copy.deepcopy(config)
    sp = cfg["simulation_parameters"]
    pts = int(sp["number_of_time_pts_per_cardiac_cycle"])
    fine = (pts - 1) * refine + 1
    sp["number_of_time_pts_per_cardiac_cycle"] = fine
    sp["output_variable_based"] = True
    sp.pop("output_interval", None)
    wall = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        solver = svzerod.Solver(cfg)
        solver.run()
        wall = min(wall, time.perf_counter() - t0)
    times = np.asarray(solver.get_times(), dtype=float)
    if not sp.get("output_all_cycles", False):  # svZeroDSolver shifts its last cycle to 0
        times = times + imp.period * (imp.simulation["cycles"] - 1)
    keep = np.arange(0, len(times), refine)
    values = {}
    for name in imp.names:
        try:
            values[name] = np.asarray(solver.get_single_result(name), dtype=float).ravel()[keep]
        except Exception:  # noqa: BLE001 - svZeroDSolver raises its own types for unknown names
            continue
    return SvzRun(times[keep], values, wall, fine)


def run_ours(imp: SvZeroDImport, t_eval: np.ndarray, repeat: int = 1, **options):
    """Compile the import (the default path unless ``backend`` is given) and simulate over
    svZeroDSolver's whole run, output at ``t_eval``. Returns (values, result, compile wall,
    simulate wall)."""
    import e2h_netlist as e2h

    backend = options.pop("backend", None)
    t0 = time.perf_counter()
    model = e2h.compile(imp.netlist) if backend is None else \
        e2h.compile(imp.netlist, backend=backend)
    t_compile = time.perf_counter() - t0
    wall = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        res = model.simulate(t_end=imp.t_end, t_eval=t_eval, **options)
        wall = min(wall, time.perf_counter() - t0)
    values = {n: imp.names.values(res, n) for n in imp.names}
    return values, res, t_compile, wall


def peak(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else 0.0


def norm(x: np.ndarray, kind: str = "max") -> float:
    """The size of a sampled difference: its largest value ("max"), or its root mean square
    over the samples ("rms"), which a single sample next to a kink that a fixed step cannot
    resolve does not dominate."""
    if not x.size:
        return 0.0
    a = np.abs(x)
    return float(np.max(a)) if kind == "max" else float(np.sqrt(np.mean(a * a)))


def relative_error(x: np.ndarray, ref: np.ndarray, kind: str = "max") -> float:
    """The difference x - ref (``norm``), relative to the peak of |ref|."""
    p = peak(ref)
    d = norm(x - ref, kind)
    return d / p if p > 0 else d


def refined_error_estimate(coarse: np.ndarray, fine: np.ndarray, finer: np.ndarray,
                           kind: str = "max") -> float:
    """The remaining error of ``finer`` (step halved twice from ``coarse``), estimated from
    the observed order of convergence, clipped to [1, 2] (generalised-alpha is second order;
    where a switch costs it an order, first)."""
    d1 = norm(coarse - fine, kind)
    d2 = norm(fine - finer, kind)
    if d2 == 0.0:
        return 0.0
    order = math.log2(d1 / d2) if d1 > 0 else 2.0
    order = min(2.0, max(1.0, order))
    return d2 / (2.0 ** order - 1.0)


def restart_config(config: dict, run: SvzRun, index: int) -> dict:
    """``config`` restarted from svZeroDSolver's state in ``run`` at sample ``index`` (a
    whole number of periods in): its results there as the ``initial_condition``
    (the import takes each capacitor's pressure and each inductor's flow from them), the
    steady initialisation off, the cycles already run taken off the count.

    For comparing from a time where both agree: svZeroDSolver's first steps carry its own
    start-up (docs/svzerod-import.md, "Initial state"), which a run of ours from its state
    after them leaves out."""
    cfg = copy.deepcopy(config)
    sp = cfg["simulation_parameters"]
    pts = int(sp["number_of_time_pts_per_cardiac_cycle"])
    done, rest = divmod(index, pts - 1)
    if rest or not 0 < done < int(sp["number_of_cardiac_cycles"]):
        raise ValueError(f"sample {index} is not a whole number of periods inside the run")
    sp["number_of_cardiac_cycles"] = int(sp["number_of_cardiac_cycles"]) - done
    sp["steady_initial"] = False
    cfg["initial_condition"] = {name: float(v[index]) for name, v in run.values.items()}
    return cfg
