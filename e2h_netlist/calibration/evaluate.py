"""Periodic states of a calibration's conditions, through the study engine's executors.

An evaluation is one periodic steady state: the free parameters' values under one target
condition (``set:``), converged to the calibration's tolerance from the start state it is
given. The fit asks for many at once (every condition at a trial point; every condition at
every finite-difference point of a Jacobian), and they are independent, so they go
together through any ``concurrent.futures`` executor, as a study's runs do: this process,
the study engine's process pool (each worker compiles the netlist once, or inherits the
compiled model when forked) or a Dask cluster. The worker side reuses the engine's model
cache (:func:`e2h_netlist.study.engine.worker_model`) and its output definitions
(:func:`e2h_netlist.study.engine.output_value`); what it adds is the start state given per
evaluation (a warm start) and the end state returned (the next warm start), plus the
sampled waveforms a waveform target compares with.

A warm start must not change which periodic state is found: before one is used, its
conserved quantities (a closed loop's blood volume) are set to the cold start's
(:func:`e2h_netlist.study.warmstart.conserve`), so that it only saves beats.

An evaluation that fails keeps its reason; it is never replaced by a neighbour's value.
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import Executor, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import NetlistError
from ..metrics import quantity
from ..study import engine
from ..study.engine import WorkerSpec
from ..study.spec import Output
from ..study.warmstart import conserve


@dataclass(frozen=True)
class Job:
    """One evaluation: the overrides of one condition at one point, and where to start."""

    condition: int
    params: tuple[tuple[str, float], ...]
    y0: tuple[float, ...] | None  # None: the netlist's initial state
    outputs: tuple[Output, ...]
    waveforms: tuple[tuple[str, str, float], ...] = ()  # (kind, target, scale)


@dataclass
class Solution:
    """What an evaluation gives back: the outputs, the state at the start of the periodic
    beat (the next warm start), the waveforms sampled over that beat (times from its
    start), or the reason it failed."""

    ok: bool
    outputs: dict[str, float] = field(default_factory=dict)
    state: np.ndarray | None = None
    waveforms: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    beats: int = 0
    seconds: float = 0.0
    reason: str = ""


def solve(spec: WorkerSpec, job: Job) -> Solution:
    """One evaluation, in a worker (or here)."""
    model = engine.worker_model(spec)
    overrides = dict(spec.base)
    overrides.update(job.params)
    start = time.perf_counter()
    try:
        y0 = None
        if job.y0 is not None:
            y0 = conserve(model, overrides, np.asarray(job.y0, dtype=float))
        beat = model.periodic_steady_state(
            params=overrides, tol=spec.tol, rtol=spec.rtol, atol=spec.atol,
            max_beats=spec.max_beats, y0=y0)
        outputs = {out.name: engine.output_value(beat, out) for out in job.outputs}
        t = np.asarray(beat.t) - beat.t[0]
        waves = {f"{k}[{n}]": (t, np.asarray(quantity(beat, k, n), dtype=float) * s)
                 for k, n, s in job.waveforms}
        bad = [name for name, v in outputs.items() if not math.isfinite(v)]
        if bad:
            return Solution(False, beats=int(beat.beats), seconds=time.perf_counter() - start,
                            reason=f"output {bad[0]} is not finite")
        return Solution(True, outputs, np.array(beat.y[:, 0], dtype=float), waves,
                        int(beat.beats), time.perf_counter() - start)
    except (NetlistError, ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        reason = str(exc) if isinstance(exc, NetlistError) else f"{type(exc).__name__}: {exc}"
        return Solution(False, seconds=time.perf_counter() - start,
                        reason=" | ".join(reason.splitlines()))


def solve_batch(spec: WorkerSpec, jobs: list[Job]) -> list[Solution]:
    """What every executor is handed: a few evaluations, run in turn."""
    return [solve(spec, job) for job in jobs]


class Evaluator:
    """Runs lists of evaluations through an executor and counts them.

    ``restart`` makes a new executor when a worker process died (a broken pool); the
    evaluations lost with it run again once, and one that takes a worker down twice is a
    failed evaluation.
    """

    def __init__(self, spec: WorkerSpec, executor: Executor, workers: int,
                 restart: Callable[[], Executor] | None = None):
        self.spec, self.executor, self.workers, self.restart = spec, executor, workers, restart
        self.evaluations = 0
        self.beats = 0
        self.seconds = 0.0  # summed over evaluations (worker time)

    def run(self, jobs: list[Job]) -> list[Solution]:
        results: list[Solution | None] = [None] * len(jobs)
        size = max(1, math.ceil(len(jobs) / (2 * self.workers)))
        pending = [list(range(i, min(i + size, len(jobs)))) for i in range(0, len(jobs), size)]
        strikes: dict[int, int] = {}
        while pending:
            futures: dict[Future, list[int]] = {
                self.executor.submit(solve_batch, self.spec, [jobs[i] for i in idx]): idx
                for idx in pending}
            pending = []
            wait(list(futures))
            broken = False
            for future, idx in futures.items():
                try:
                    for i, sol in zip(idx, future.result()):
                        results[i] = sol
                except BrokenProcessPool:
                    broken = True
                    for i in idx:
                        strikes[i] = strikes.get(i, 0) + 1
                        if strikes[i] > 1:
                            results[i] = Solution(False, reason="the worker process died "
                                                  "during this evaluation (twice)")
                        else:
                            pending.append([i])
            if broken:
                if self.restart is None:
                    raise NetlistError("a worker process died and this executor cannot be "
                                       "restarted; run the calibration again to restart it "
                                       "from its last iterate")
                self.executor.shutdown(wait=False, cancel_futures=True)
                self.executor = self.restart()
        out = [r for r in results if r is not None]
        self.evaluations += len(out)
        self.beats += sum(r.beats for r in out)
        self.seconds += sum(r.seconds for r in out)
        return out


def executor_for(spec: WorkerSpec, workers: int | None, client: Any = None, jobs: int = 1
                 ) -> tuple[Executor, int, Callable[[], Executor] | None, bool]:
    """(executor, workers, restart, owned) for a calibration: a Dask client's executor, the
    study engine's process pool, or this process when one worker is enough."""
    if client is not None:
        nthreads = sum(client.nthreads().values()) or 1
        return client.get_executor(pure=False), nthreads, None, False
    workers = min(workers or os.cpu_count() or 1, max(1, jobs))
    if workers < 1:
        raise NetlistError(f"workers must be at least 1, got {workers}")
    if workers == 1:
        return engine.InProcessExecutor(), 1, None, True
    return (engine.process_pool(spec, workers), workers,
            lambda: engine.process_pool(spec, workers), True)
