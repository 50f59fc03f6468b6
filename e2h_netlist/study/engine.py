"""One engine, many executors: a study's runs through the ``concurrent.futures`` interface.

The engine cuts the design into batches and hands each batch to an executor's ``submit``;
whatever implements that interface runs them: this process (:class:`InProcessExecutor`,
one worker), a process pool on this machine (the default, one worker per core), or a Dask
cluster (``Client.get_executor()``: the same code from a laptop to many nodes). A batch
goes with a :class:`WorkerSpec`, everything a worker needs: the netlist (its path and its
text, for workers that do not share this file system), the fixed overrides, the outputs,
the solver options and the nominal periodic state. A worker compiles the netlist once (a
process pool's initializer does it as the worker starts; a Dask worker at its first batch)
and keeps the model for every batch after; parameters are run-time inputs, so nothing is
recompiled between runs. Batches amortise what a submit costs (pickling, a round trip).

Every run starts from a periodic state found before (the nominal one, the fixed overrides
alone, computed once here; or its design parent's, :mod:`.predict`) and iterates beats
until its own periodic steady state is reached to the study's tolerance
(``periodic_steady_state``, steered by the study's predicted monodromy): never a fixed number
of warm-up beats, never a state that depends on which runs a worker happened to run before.
A run that fails keeps its row with the reason.

Rows come back to this process, which writes them as they arrive (:mod:`.table`); a worker
that dies takes only its batch with it: that batch is sent again one run at a time, and a
run that kills a worker a second time is recorded as failed.
"""
from __future__ import annotations

import hashlib
import math
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np

from ..compiler import compile as compile_model
from ..errors import Issue, NetlistError
from ..metrics import beat_mean, quantity
from ..netlist import load
from ..runs import Trace
from .predict import BeatModel
from .spec import Output, Study, check_against
from .warmstart import conserve

MAX_BATCH = 64  # runs per batch at most ...
BATCHES_PER_WORKER = 8  # ... and at least this many batches for each worker, for balance
IN_FLIGHT_PER_WORKER = 3  # batches submitted ahead, per worker
PARENT_POLL = 0.5  # s: how often a pool worker checks that its main process is alive
TRACE = "trace"  # the key of a row's waveforms (not a column of the table)
STATE = "state"  # the key of a row's periodic state, its children's start (not a column)
RETRIES = 1  # how often a run may take a worker down before it is recorded as failed


@dataclass(frozen=True)
class WorkerSpec:
    """Everything a worker needs to run a study's batches (small, picklable)."""

    netlist: str
    text: str
    backend: str
    base: tuple[tuple[str, float], ...]  # the variant's and the study's fixed overrides
    outputs: tuple[Output, ...]
    tol: float
    rtol: float
    atol: float
    max_beats: int
    y0: tuple[float, ...]  # the nominal periodic state, where every run starts
    keep: tuple[tuple[str, tuple[str, ...]], ...] = ()  # waveforms each run sends back
    beat_model: BeatModel | None = None  # the runs' monodromy, predicted (:mod:`.predict`)

    @property
    def key(self) -> str:
        return hashlib.sha256(f"{self.netlist}\n{self.backend}\n{self.text}".encode()
                              ).hexdigest()


# --- in a worker ---------------------------------------------------------------------------

_models: dict = {}  # (WorkerSpec.key, thread) -> compiled model


def worker_model(spec: WorkerSpec):
    """The worker's compiled model for this spec (compiled at the first call). A model
    keeps work arrays between runs, so threads that share a process (a Dask worker with
    several threads) each get their own; the compile cache makes that cheap."""
    key = (spec.key, threading.get_ident())
    model = _models.get(key)
    if model is None:
        if os.path.isfile(spec.netlist):
            net = load(spec.netlist)
        else:  # a worker on another machine: the text travelled with the spec
            net = load(spec.text, file=spec.netlist)
        model = _models[key] = compile_model(net, backend=spec.backend)
    return model


def start_worker(spec: WorkerSpec) -> None:
    """A process pool's initializer: compile before the first batch arrives. Ctrl-C is
    the main process's to handle (it keeps what finished and stops the pool); a worker
    that took it too would only print a traceback. A worker whose main process is gone
    (``kill -9``) exits: its siblings hold the pool's pipes open, so it would otherwise
    wait for work forever."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="e2h-parent-watch").start()
    worker_model(spec)


def output_value(beat, output: Output) -> float:
    """One output over one beat (docs/studies.md; definitions of docs/eye2heart-model.md section 6)."""
    if output.kind is not None:
        q = quantity(beat, output.kind, output.target)
        value = {"mean": lambda: beat_mean(beat, q), "max": lambda: float(q.max()),
                 "min": lambda: float(q.min()),
                 "amplitude": lambda: float(q.max() - q.min())}[output.what]()
        return value * output.scale
    v = quantity(beat, "V", output.target)
    edv, esv = float(v.max()), float(v.min())
    sv = edv - esv
    period = float(beat.t[-1] - beat.t[0])
    value = {"end_diastolic_volume": edv, "end_systolic_volume": esv, "stroke_volume": sv,
             "ejection_fraction": 100.0 * sv / edv if edv else math.nan,
             "cardiac_output": sv * 60.0 / period / 1000.0}[output.what]
    return value * output.scale


def run_one(model, spec: WorkerSpec, run: int, params: dict[str, float],
            start_state: np.ndarray | None = None,
            start_params: dict[str, float] | None = None) -> dict:
    """One run to its periodic steady state, as a row of the table (and, under STATE, that
    state). ``start_state``: a parent's periodic state (default: the nominal one), found
    under the varied parameters ``start_params``. The start is moved by the periodic
    state's change the beat model predicts from there (:meth:`.predict.BeatModel.start`);
    a search that fails from that start is run again from the parent's state itself, and
    only a run that fails from both is recorded as failed."""
    row = {"run": run, **params}
    overrides = dict(spec.base)
    overrides.update(params)
    start = time.perf_counter()
    try:
        warm = np.array(spec.y0 if start_state is None else start_state, dtype=float)
        bm = spec.beat_model
        jac = bm.at(overrides) if bm is not None else None

        def search(y):
            return model.periodic_steady_state(params=overrides, tol=spec.tol, rtol=spec.rtol,
                                               atol=spec.atol, max_beats=spec.max_beats,
                                               y0=conserve(model, overrides, y), monodromy=jac)

        beat = None
        if bm is not None and bm.states is not None:
            moved = bm.start(warm, None if start_state is None
                             else {**dict(spec.base), **(start_params or {})}, overrides)
            try:
                beat = search(moved)
            except FAILURES:
                beat = None  # the parent's own state, below
        if beat is None:
            beat = search(warm)
        for out in spec.outputs:
            row[out.name] = output_value(beat, out)
        row.update(status="ok", reason="", beats=int(beat.beats))
        row[STATE] = np.array(beat.y[:, 0], dtype=float)
        if spec.keep:
            row[TRACE] = Trace.of(beat, dict(spec.keep))
    except FAILURES as exc:
        for out in spec.outputs:
            row[out.name] = math.nan
        reason = str(exc) if isinstance(exc, NetlistError) else f"{type(exc).__name__}: {exc}"
        row.update(status="failed", reason=" | ".join(reason.splitlines()), beats=0)
    row["seconds"] = time.perf_counter() - start
    return row


# what a run's failure raises (a bad override, a solver failure, no periodic state)
FAILURES = (NetlistError, ArithmeticError, ValueError, np.linalg.LinAlgError)

Item = tuple  # (run, params) or (run, params, ancestors: ((run, params), ...), root first)


def run_batch(spec: WorkerSpec, batch: list[Item]) -> list[dict]:
    """Run a batch of (run index, varied parameters[, ancestors]); what every executor is
    handed. A run with ancestors starts from its parent's periodic state; an ancestor not
    run in this batch before is run first (its row is not returned: it is another batch's,
    or recorded already), from its own parent's state, exactly as it ran the first time."""
    model = worker_model(spec)
    states: dict[int, np.ndarray | None] = {}
    rows = []

    def start_of(ancestors) -> tuple[np.ndarray | None, dict | None]:
        state, at = None, None  # the nominal state
        for run, params in ancestors:
            if run not in states:
                states[run] = run_one(model, spec, run, params, state, at).get(STATE)
            state, at = states[run], params
            if state is None:  # a failed parent: the nominal state
                at = None
        return state, at

    for item in batch:
        run, params = item[0], item[1]
        ancestors = item[2] if len(item) > 2 else ()
        row = run_one(model, spec, run, params, *start_of(ancestors))
        states[run] = row.pop(STATE, None)
        rows.append(row)
    return rows


# --- executors -----------------------------------------------------------------------------

class InProcessExecutor(Executor):
    """The executor interface, run here and now: one worker, no processes, no pickling."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller via the future
            if isinstance(exc, KeyboardInterrupt):
                raise
            future.set_exception(exc)
        return future


def process_pool(spec: WorkerSpec, workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes, each compiling the netlist as it starts.

    Forked where the platform allows it: a worker then starts with the modules (and the
    compiled code's cache) of this process, in milliseconds rather than seconds.
    """
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else None)
    return ProcessPoolExecutor(max_workers=workers, mp_context=context,
                               initializer=start_worker, initargs=(spec,))


def batch_size(remaining: int, workers: int, group: int = 1) -> int:
    """Runs a batch: enough for the submits to cost little, few enough for balance; a
    whole number of the design's blocks (``group`` runs), so that a block's runs find
    their parents' states in their own batch."""
    size = max(1, min(MAX_BATCH, math.ceil(remaining / (workers * BATCHES_PER_WORKER))))
    return group * math.ceil(size / group) if group > 1 else size


def batches(runs: list[tuple[int, dict]], size: int) -> list[list[tuple[int, dict]]]:
    return [runs[i:i + size] for i in range(0, len(runs), size)]


def dispatch(executor: Executor, spec: WorkerSpec, work: Iterable[list[tuple[int, dict]]],
             record: Callable[[list[dict]], None], workers: int,
             restart: Callable[[], Executor] | None = None) -> Executor:
    """Send every batch of ``work`` through ``executor`` and ``record`` the rows of each
    as it comes back. At most a few batches per worker are in flight, so that an
    interruption loses little and memory stays flat. ``restart`` makes a new executor
    when a worker process died (a broken process pool); the batches lost with it are sent
    again one run at a time. Returns the executor in use at the end."""
    queue = list(work)[::-1]  # pop() takes the first batch
    strikes: dict[int, int] = {}
    inflight: dict[Future, list] = {}

    def fill():
        while queue and len(inflight) < IN_FLIGHT_PER_WORKER * workers:
            batch = queue.pop()
            inflight[executor.submit(run_batch, spec, batch)] = batch

    fill()
    while inflight:
        done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
        lost = []
        for future in done:
            batch = inflight.pop(future)
            try:
                rows = future.result()
            except BrokenProcessPool:
                lost.append(batch)
                continue
            record(rows)
        if lost:
            if restart is None:
                raise NetlistError("a worker died, and this executor cannot be restarted; run "
                                   "the study again to resume")
            lost += list(inflight.values())  # a broken pool fails every pending future
            inflight.clear()
            executor.shutdown(wait=False, cancel_futures=True)
            executor = restart()
            failed = []
            for batch in lost:
                for item in batch:
                    run, params = item[0], item[1]
                    strikes[run] = strikes.get(run, 0) + (1 if len(batch) == 1 else 0)
                    if strikes[run] > RETRIES:
                        failed.append(_died(spec, run, params))
                    else:
                        queue.append([item])
            if failed:
                record(failed)
        fill()
    return executor


def _died(spec: WorkerSpec, run: int, params: dict) -> dict:
    row = {"run": run, **params, **{o.name: math.nan for o in spec.outputs}}
    row.update(status="failed", reason="the worker process died during this run (twice)",
               beats=0, seconds=math.nan)
    return row


# --- the nominal point ------------------------------------------------------------------------

def prepare(study: Study, keep: dict[str, tuple[str, ...]] | None = None):
    """Load and compile the netlist here, check the study's names against it, and find
    the nominal periodic state. ``keep`` names the waveforms each run sends back
    ({"P": nodes, "Q": elements, "V": elements}). Returns (model, base overrides,
    WorkerSpec)."""
    net = load(study.netlist)
    model = compile_model(net, backend=study.solver["backend"])
    check_against(study, net, model.program.output_names)
    for kind, names in (keep or {}).items():
        for name in names:
            if f"{kind}[{name}]" not in model.program.output_names:
                raise NetlistError(f"keep: {study.netlist} has no {kind}[{name}]")
    base = dict(net.variants[study.variant].parameters) if study.variant else {}
    base.update(study.fixed)
    if net.period is None:
        raise NetlistError(Issue(f"the netlist {study.netlist} has no 'period': a study's "
                                 "outputs are taken at the periodic steady state", study.file,
                                 code="study-no-period"))
    solver = study.solver
    try:
        nominal = model.periodic_steady_state(params=base, tol=solver["tol"],
                                              rtol=solver["rtol"], atol=solver["atol"],
                                              max_beats=solver["max_beats"])
    except NetlistError as exc:
        raise NetlistError(Issue(f"the nominal point (the netlist's parameters with the "
                                 f"variant and set: of the study) has no periodic steady state,"
                                 f" where every run would start: {exc}", study.file,
                                 code="study-nominal-failed")) from None
    with open(study.netlist, encoding="utf-8") as fh:
        text = fh.read()
    spec = WorkerSpec(study.netlist, text, study.solver["backend"], tuple(base.items()),
                      tuple(study.outputs.values()), solver["tol"], solver["rtol"],
                      solver["atol"], solver["max_beats"],
                      tuple(float(v) for v in nominal.y[:, 0]),
                      tuple((kind, tuple(names)) for kind, names in (keep or {}).items()))
    _models[(spec.key, threading.get_ident())] = model  # an in-process worker uses this one
    return model, base, spec
