"""Studies: sweeps, sensitivity and uncertainty over a netlist's parameters.

A study file (CONTRACT.md section 6) names the parameters that vary and how, the outputs
taken over one beat at each run's own periodic steady state, and a method (grid, Monte
Carlo or Latin hypercube, Sobol', Morris). :func:`run_study` runs it through any
``concurrent.futures`` executor (this process, a process pool, a Dask cluster), writes
each row as it arrives, resumes an interrupted study, and analyses the table with SALib.
The command is ``e2h-study`` (:mod:`.cli`); docs/studies.md is the user's guide.
"""
from .run import StudyResult, run_study

__all__ = ["run_study", "StudyResult"]
