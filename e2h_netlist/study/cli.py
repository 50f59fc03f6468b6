"""``e2h-study STUDY.yaml [-o DIR] [--workers N] [--scheduler ADDRESS] [--keep Q1,Q2]``.

Runs a study with a progress bar (tqdm: runs done, rate, time left) on stderr, writes the
table, the indices and report.md into DIR, and prints where they are. Running it again on
the same DIR resumes the study. Bad input is one located message and exit status 2; an
analysis refused because runs failed exits 1 (the table and report are still written);
an interrupted study exits 130 and says how to resume.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from ..cli import Parser, run_guarded
from ..errors import NetlistError
from ..results import COLUMN
from . import spec as specs
from .run import run_study


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def kept_waveforms(text: str) -> dict[str, tuple[str, ...]] | None:
    """``--keep P[node],V[element]`` as ``run_study``'s ``keep=`` mapping; None if
    malformed."""
    keep: dict[str, list[str]] = {}
    for item in text.split(","):
        match = COLUMN.match(item.strip())
        if match is None:
            return None
        names = keep.setdefault(match.group(1), [])
        if match.group(2) not in names:
            names.append(match.group(2))
    return {kind: tuple(names) for kind, names in keep.items()}


def main(argv: list[str] | None = None) -> int:
    parser = Parser(prog="e2h-study",
                     description="Run a study (sweep, Monte Carlo, Sobol' or Morris) of a "
                                 "netlist: every run at its own periodic steady state; the "
                                 "table, the indices and a report go into DIR.")
    parser.add_argument("study", help="the study file (YAML)")
    parser.add_argument("-o", "--output-dir", metavar="DIR",
                        help="where the results go (default out/<study name>); a second run "
                             "on the same DIR resumes")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes on this machine (default: one per core)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on a Dask cluster: the address of its scheduler "
                             "(e.g. tcp://10.0.0.1:8786)")
    parser.add_argument("--allow-incomplete", action="store_true",
                        help="compute the indices from the complete blocks of a design with "
                             "failed runs (never imputed)")
    parser.add_argument("--no-figures", action="store_true",
                        help="write report.md without its figures")
    parser.add_argument("--keep", metavar="Q1,Q2",
                        help="waveforms each run keeps over its beat, written to DIR/traces/: "
                             "P[node], Q[element] or V[element], separated by commas")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")
    keep = None
    if args.keep is not None:
        keep = kept_waveforms(args.keep)
        if keep is None:
            parser.error(f"--keep takes quantities P[node], Q[element] or V[element] "
                         f"separated by commas, got {args.keep!r}")

    def body():
        study = specs.load(args.study)
        directory = Path(args.output_dir or Path("out") / study.name)
        client = None
        if args.scheduler:
            try:
                from dask.distributed import Client

                client = Client(args.scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise NetlistError(f"cannot reach the Dask scheduler {args.scheduler}: "
                                   f"{exc}") from None
        started = time.perf_counter()
        try:
            result = run_study(args.study, workers=args.workers, client=client,
                               output_dir=directory, allow_incomplete=args.allow_incomplete,
                               progress=not args.quiet, report_figures=not args.no_figures,
                               keep=keep)
        except KeyboardInterrupt:
            _say(f"interrupted: every finished run is in {directory}; run the same command "
                 "again to resume")
            raise
        finally:
            if client is not None:
                client.close()
        done = result.completeness
        resumed = done.total - done.missing - result.computed
        _say(f"{study.name}: {done.ok} of {done.total} runs succeeded, {done.failed} failed"
             + (f" ({resumed} from an earlier run)" if resumed else "")
             + f"; {result.computed} computed in {time.perf_counter() - started:.1f} s")
        print(f"table: {directory / 'table.parquet'} (and {directory / 'runs.csv'})")
        if result.indices is not None:
            print(f"indices: {directory / 'indices.csv'}")
        print(f"report: {result.report}")
        if result.refused:
            _say(f"error: {result.refused}")
            return 1
        return 0

    return run_guarded(body)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
