"""Independent periodic-steady-state runs of one netlist, in parallel.

Each worker process compiles the netlist once, when it starts, and then runs any number of
parameter sets with it: parameters are run-time inputs, so nothing is recompiled between
runs. A run returns its metrics and a light copy of the quantities the figures need.

How many processes run at once is the caller's choice; by default one per processor the
machine has (:func:`default_workers`).
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable, Hashable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .compiler import compile as compile_model
from .metrics import MetricSet, compute
from .netlist import load


def default_workers() -> int:
    """One worker per processor of this machine (``os.cpu_count()``; 1 if it cannot tell)."""
    return os.cpu_count() or 1


@dataclass
class Trace:
    """Part of a beat, kept for the figures: times from the beat's start, and named arrays."""

    t: np.ndarray
    P: dict[str, np.ndarray] = field(default_factory=dict)
    Q: dict[str, np.ndarray] = field(default_factory=dict)
    V: dict[str, np.ndarray] = field(default_factory=dict)
    period: float = 0.0

    @classmethod
    def of(cls, beat: Any, keep: Mapping[str, tuple[str, ...]]) -> Trace:
        """The quantities ``keep`` names ({"P": nodes, "Q": elements, "V": elements}) of
        ``beat``, copied, with times from the beat's start."""
        t = np.asarray(beat.t)
        tables = {kind: {name: np.asarray(getattr(beat, kind)[name]).copy()
                         for name in keep.get(kind, ())} for kind in ("P", "Q", "V")}
        return cls(t - t[0], tables["P"], tables["Q"], tables["V"], float(t[-1] - t[0]))


@dataclass
class Run:
    """The outcome of one parameter set at its periodic steady state."""

    key: object
    params: dict[str, float]
    metrics: dict[str, float]
    trace: Trace
    beats: int
    seconds: float


_worker: dict = {}


def _start_worker(netlist, backend, metric_set, keep, tol):
    net = load(str(netlist))
    _worker.update(model=compile_model(net, backend=backend), metric_set=metric_set, keep=keep,
                   tol=tol)


def _run(key, params) -> Run:
    model = _worker["model"]
    start = time.perf_counter()
    beat = model.periodic_steady_state(params=params, tol=_worker["tol"])
    metrics = compute(beat, model, _worker["metric_set"])
    return Run(key, dict(params), metrics, Trace.of(beat, _worker["keep"]), beat.beats,
               time.perf_counter() - start)


def run_all(netlist: str | os.PathLike, runs: Mapping[Hashable, dict[str, float]],
            metric_set: MetricSet, keep: Mapping[str, tuple[str, ...]] | None = None,
            workers: int | None = None, tol: float = 1e-6, backend: str = "numpy",
            progress: Callable[[int, int, Run], None] | None = None) -> dict[Hashable, Run]:
    """Run every parameter set of ``runs`` (key -> overrides) to its periodic steady state.

    ``keep`` names what each run keeps of its beat ({"P": nodes, "Q": elements, "V":
    elements}); ``progress(done, total, run)`` is called as each run finishes. Returns
    key -> :class:`Run`, in the order of ``runs``. ``workers``: processes at once, by default
    :func:`default_workers`; with ``workers=1`` everything runs in this process.
    """
    keep = keep or {}
    workers = default_workers() if workers is None else workers
    init = (netlist, backend, metric_set, keep, tol)
    done: dict = {}
    total = len(runs)
    if workers <= 1 or total <= 1:
        _start_worker(*init)
        for key, params in runs.items():
            done[key] = _run(key, params)
            if progress:
                progress(len(done), total, done[key])
        return {key: done[key] for key in runs}
    with ProcessPoolExecutor(max_workers=min(workers, total), initializer=_start_worker,
                             initargs=init) as pool:
        futures = [pool.submit(_run, key, params) for key, params in runs.items()]
        try:
            for future in as_completed(futures):
                run = future.result()
                done[run.key] = run
                if progress:
                    progress(len(done), total, run)
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    return {key: done[key] for key in runs}
