"""Warm starts that save beats without changing which periodic state is found.

A study's runs and a calibration's evaluations start from a periodic state found before (the
nominal one, or the previous iterate's) rather than from the netlist's initial state. For an
open circuit that only saves beats. A closed loop, though, conserves its blood volume, and its
periodic states form a family, one per volume: a cold start takes the volume of the netlist's
initial state under the run's own parameters (a capacitor's p0 times its C, and p0 may itself
depend on a parameter), while another point's periodic state carries that point's volume.
Started from it unchanged, a run that varies a compliance would converge to the periodic state
of the wrong volume: a biased output that no tolerance reveals.

So before a warm start is used, its conserved quantities are set to those of the cold start
(:func:`conserve`): the linear invariants of the circuit, the vectors w with w . dy/dt = 0 for
every state and time, are found from the right-hand side itself (its values at states
scattered around the start span everything else), and the start is moved by the least
relative change that gives it the cold start's invariants.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..steady import keep_invariants, run_invariants


def conserve(model: Any, params: dict[str, float], y: np.ndarray) -> np.ndarray:
    """``y`` moved (least relative change) onto the cold start's invariants under
    ``params``: the periodic state found from it is then the cold start's own."""
    values, c = model.resolve(params)
    period = model.netlist.period_value(values) or 1.0
    W = run_invariants(model, c, y, period)
    if W.shape[1] == 0:
        return y
    cold = np.asarray(model.functions.initial(c.tolist()), dtype=float)
    scale2 = np.maximum(np.abs(y), 1e-3 * np.max(np.abs(y)) + 1e-12) ** 2
    gap = W.T @ cold - W.T @ y
    DW = scale2[:, None] * W
    moved = y + DW @ np.linalg.solve(W.T @ DW, gap)
    keep_invariants(model, c, moved, period, W)  # the search from it steps along them
    return moved
