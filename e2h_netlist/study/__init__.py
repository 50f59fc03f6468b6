"""Studies: sweeps, sensitivity and uncertainty over a netlist's parameters.

A study file (docs/studies.md) names the parameters that vary and how, the outputs
taken over one beat at each run's own periodic steady state, and a method (grid, Monte
Carlo or Latin hypercube, Sobol', Morris). :func:`run_study` runs it through any
``concurrent.futures`` executor (this process, a process pool, a Dask cluster), writes
each row as it arrives, resumes an interrupted study, and analyses the table with SALib.
The command is ``e2h-study`` (:mod:`.cli`); docs/studies.md is the user's guide.

pandas, SALib and their kin are imported when a study runs, not with the package: the
other commands start no slower for them.
"""
from __future__ import annotations


def run_study(source, workers: int | None = None, client=None, **options):
    """Run a study (a path to a study file, or a mapping); see :func:`.run.run_study`."""
    from .run import run_study as run

    return run(source, workers, client, **options)
