"""A measured waveform against the model's beat, after aligning the beat.

A waveform target is a time series over one beat; its clock seldom starts where the
model's period does (a recording starts anywhere in the cycle). With ``align: best`` the
measured samples are shifted by the time s (taken modulo the model's period) that makes
the sum of squared differences smallest, a shift found afresh at every evaluation:
the residuals are those of the best alignment, a smooth function of the parameters
(the shift is a smooth minimiser), which is what least squares and its finite differences
need. With ``align: none`` the sample times are the time since the start of the period.

The model's beat is sampled at many points; between them it is a periodic cubic spline,
so that the misfit is smooth in the shift as well (a piecewise-linear interpolant has
kinks at the samples where a minimiser would stick).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from .spec import Waveform

GRID = 512  # shifts tried over one period before refining the best


def periodic_spline(t: np.ndarray, values: np.ndarray) -> tuple[CubicSpline, float]:
    """The beat (times from its start) as a periodic spline, and the period."""
    t = np.asarray(t, dtype=float)
    v = np.array(values, dtype=float)
    v[-1] = v[0]  # the beat is periodic to the solver's tolerance; make it exactly so
    return CubicSpline(t, v, bc_type="periodic"), float(t[-1] - t[0])


def align(wave: Waveform, t_model: np.ndarray, v_model: np.ndarray) -> tuple[np.ndarray, float]:
    """The model at the measured samples (after the shift), and the shift (s)."""
    spline, period = periodic_spline(t_model, v_model)
    t = np.asarray(wave.t, dtype=float)
    measured = np.asarray(wave.value, dtype=float)
    if wave.align == "none":
        return spline(np.mod(t, period)), 0.0
    rel = t - t[0]

    def misfit(s: float) -> float:
        return float(np.sum((spline(np.mod(rel + s, period)) - measured) ** 2))

    grid = np.linspace(0.0, period, GRID, endpoint=False)
    table = spline(np.mod(rel[None, :] + grid[:, None], period))
    best = grid[int(np.argmin(np.sum((table - measured) ** 2, axis=1)))]
    width = period / GRID
    found = minimize_scalar(misfit, bounds=(best - width, best + width), method="bounded",
                            options={"xatol": period * 1e-13, "maxiter": 200})
    shift = float(np.mod(found.x, period))
    # the shift of the table's own clock: model time of the first sample minus its time
    return spline(np.mod(rel + shift, period)), float(np.mod(shift - t[0], period))
