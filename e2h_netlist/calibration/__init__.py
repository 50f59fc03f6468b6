"""Calibration: fit a netlist's parameters to measurements, with an honest account.

A calibration file (docs/calibration.md) names the free parameters (start, bounds,
log scale) and the targets: outputs over one beat at the periodic steady state, as in a
study, each with a value and a standard deviation and its own ``set:`` conditions, so
that one fit can use several experiments; parameters measured directly; waveforms over
one beat. :func:`calibrate` fits them by weighted least squares (scipy's trust-region
reflective ``least_squares``) with Jacobians of periodic steady states by finite
differences, computed in parallel through the study engine's executors and warm-started
from the previous iterate's periodic states, and returns the fitted values with residuals,
covariance, intervals, correlations, the combinations the data do not determine, and a
``variants:`` entry. The command is ``e2h-calibrate`` (:mod:`.cli`); docs/calibration.md
is the user's guide.

- :mod:`.spec`: the calibration file, read and checked (the study parser's readers);
- :mod:`.evaluate`: periodic states of the conditions through an executor;
- :mod:`.waveform`: a measured waveform against the model's beat, aligned;
- :mod:`.fit`: the least-squares problem, its warm starts, the result and its analysis;
- :mod:`.variant`: the ``variants:`` entry, and writing it into the netlist as text;
- :mod:`.report`: report.md and the figures.

scipy.optimize, pandas and matplotlib are imported when a fit runs, not with the
package, so that the other commands start no slower for them.
"""
from __future__ import annotations

import os
from typing import Any, Callable


def calibrate(source: Any, workers: int | None = None, client: Any = None, *,
              output_dir: str | os.PathLike | None = None, restart: bool = True,
              executor: Any = None, progress: Callable[[str], None] | None = None,
              report: bool = True) -> Any:
    """Fit a calibration (a path to a calibration file, or a mapping); returns a
    :class:`.fit.CalibrationResult`. See :func:`.fit.calibrate`."""
    from .fit import calibrate as fit

    return fit(source, workers, client, output_dir=output_dir, restart=restart,
               executor=executor, progress=progress, report=report)
