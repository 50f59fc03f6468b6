"""``e2h.run_study``: a study file in, its table and indices out (docs/studies.md).

The steps: read and check the study (:mod:`.spec`), compile the netlist and find the
nominal periodic state (:mod:`.engine`), make the design (:mod:`.sampling`), skip the runs
the directory already holds (:mod:`.table`), run the rest through an executor, then analyse
(:mod:`.analysis`) and report (:mod:`.report`).
"""
from __future__ import annotations

import os
import sys
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import NetlistError
from ..runs import Trace
from . import analysis, engine, predict, report, sampling
from . import spec as specs
from .table import Journal

INDICES = "indices.csv"
SUMMARY = "summary.csv"


@dataclass
class StudyResult:
    """What a study gives: ``table`` (one row per run: ``run``, a column per varied
    parameter and per output, ``status``, ``reason``, ``beats``, ``seconds``), ``indices``
    (sensitivity methods; None when refused, see ``refused``), ``summary`` (statistics of
    each output), how complete the design is, and where it was written."""

    study: specs.Study
    design: sampling.Design
    table: pd.DataFrame
    indices: pd.DataFrame | None
    summary: pd.DataFrame
    completeness: analysis.Completeness
    refused: str | None = None
    directory: Path | None = None
    report: Path | None = None
    computed: int = 0  # runs computed by this call (the rest were resumed)
    seconds: float = 0.0  # wall time of the runs of this call (their predicted monodromy too)
    traces: dict[int, Trace] = field(default_factory=dict)  # run -> waveforms, with keep=
    # (in DIR/traces/ too, one Parquet file a run)

    @property
    def failed(self) -> pd.DataFrame:
        return self.table[self.table["status"] != "ok"]


def _executor(spec: engine.WorkerSpec, workers: int | None, client):
    """(executor, worker count, restart) for this call."""
    if client is not None:
        nthreads = sum(client.nthreads().values()) or 1
        return client.get_executor(pure=False), nthreads, None
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise NetlistError(f"workers must be at least 1, got {workers}")
    if workers == 1:
        return engine.InProcessExecutor(), 1, None
    return engine.process_pool(spec, workers), workers, lambda: engine.process_pool(spec, workers)


def run_study(source, workers: int | None = None, client=None, *,
              output_dir: str | os.PathLike | None = None, allow_incomplete: bool = False,
              progress: bool = False, executor: Executor | None = None,
              keep: dict[str, tuple[str, ...]] | None = None,
              report_figures: bool = True) -> StudyResult:
    """Run a study: a path to a study file or a mapping of the same content.

    ``workers``: processes on this machine (default: one per core; 1 runs here); ``client``:
    a ``dask.distributed.Client`` whose cluster runs the study instead; ``executor``: any
    ``concurrent.futures.Executor`` (its workers must be able to import e2h_netlist).
    ``output_dir``: where the table, the indices and the report go; a study run again on
    the same directory resumes, computing only what is not there. ``allow_incomplete``:
    analyse a design with failed or missing runs from its complete blocks. ``keep``: the
    waveforms each run sends back ({"P": nodes, "Q": elements, "V": elements}), in
    ``.traces`` by run, and with ``output_dir`` in ``DIR/traces/`` (one Parquet file a run;
    a resumed study reads those of the runs it does not compute again). ``report_figures``:
    False writes report.md without its figures (they take seconds for many outputs).
    """
    study = specs.load(source)
    model, base, spec = engine.prepare(study, keep)
    design = sampling.design(study)
    journal = Journal(study, output_dir)
    if keep:  # the files of the runs done before must hold the waveforms asked for now
        journal.check_traces(sorted(journal.done), keep)
    todo = [i for i in range(len(design)) if i not in journal.done]
    started = time.perf_counter()  # the runs' wall time, what is computed for them included
    if todo:  # the starts and the beat map's model (:mod:`.predict`): from the design alone
        spec = replace(spec, beat_model=predict.beat_model(
            model, design, base, np.asarray(spec.y0), len(design), study.solver))
        parent = predict.parents(design, model.resolve(base)[0])
        todo = [(i, design.params(i), tuple((j, design.params(j))
                                            for j in predict.chain(parent, i)))
                for i in todo]
    traces: dict[int, Trace] = {}
    try:
        if todo:
            if executor is not None:
                pool, nworkers, restart = executor, workers or os.cpu_count() or 1, None
            else:
                pool, nworkers, restart = _executor(spec, workers, client)
            bar = _progress(progress, len(design), len(design) - len(todo))
            failed = [int((journal.frame()["status"] != "ok").sum())] if journal.rows else [0]

            def record(rows):
                for row in rows:
                    if engine.TRACE in row:
                        traces[row["run"]] = row.pop(engine.TRACE)
                        journal.write_trace(row["run"], traces[row["run"]])  # before its row
                journal.append(rows)
                failed[0] += sum(r["status"] != "ok" for r in rows)
                if bar is not None:
                    bar.update(len(rows))
                    if failed[0]:
                        bar.set_postfix(failed=failed[0], refresh=False)

            size = engine.batch_size(len(todo), nworkers, design.group)
            own = executor is None and client is None  # a pool of ours: shut it down
            try:
                pool = engine.dispatch(pool, spec, engine.batches(todo, size), record, nworkers,
                                       restart)
            except BaseException:  # Ctrl-C included: what finished is kept, the rest dropped
                if own:
                    pool.shutdown(wait=False, cancel_futures=True)
                raise
            else:
                if own:
                    pool.shutdown(wait=True)  # all done: the workers exit and are reaped
            finally:
                if bar is not None:
                    bar.close()
    finally:
        journal.close()
        journal.write_table()
    seconds = time.perf_counter() - started
    table = journal.frame()
    if keep:  # the waveforms of the runs an earlier call computed, from DIR
        traces.update(journal.read_traces(r for r in table["run"] if r not in traces))
    done = analysis.completeness(design, table)
    indices, refused = None, None
    if study.method.sensitivity:
        try:
            indices, done = analysis.indices(study, design, table, allow_incomplete)
        except NetlistError as exc:
            refused = str(exc)
    summary = analysis.summary(study, table)
    result = StudyResult(study, design, table, indices, summary, done, refused,
                         Path(output_dir) if output_dir is not None else None,
                         computed=len(todo), seconds=seconds, traces=traces)
    if output_dir is not None:
        directory = Path(output_dir)
        if indices is not None:
            indices.to_csv(directory / INDICES, index=False)
        summary.to_csv(directory / SUMMARY, index=False)
        result.report = report.write(directory, study, table, done, indices,
                                     _reason_only(refused), summary, seconds, report_figures)
    return result


def _reason_only(refused: str | None) -> str | None:
    """The refusal without the file name the error carries in front."""
    if refused is None:
        return None
    return refused.split(": ", 1)[1] if ": " in refused else refused


def _progress(enabled: bool, total: int, initial: int):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", file=sys.stderr, smoothing=0.05,
                dynamic_ncols=True, desc="runs")
