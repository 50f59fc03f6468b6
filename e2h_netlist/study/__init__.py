"""Studies: sweeps, sensitivity and uncertainty over a netlist's parameters.

A study file (docs/studies.md) names the parameters that vary and how, the outputs taken
over one beat at each run's own periodic steady state, and a method (grid, Monte Carlo or
Latin hypercube, Sobol', Morris). :func:`.run.run_study` (``e2h.run_study``) runs it
through any ``concurrent.futures`` executor (this process, a process pool, a Dask cluster),
writes each row as it arrives, resumes an interrupted study, and analyses the table with
SALib. The command is ``e2h-study`` (:mod:`.cli`).

The modules, in the order a study goes through them: :mod:`.spec` (the file, checked),
:mod:`.sampling` (the design), :mod:`.engine` (the runs and the executors), :mod:`.table`
(the resumable journal), :mod:`.analysis` (SALib's indices), :mod:`.report`.
"""
