"""What a run returns, and the constants every integrator shares.

This module imports nothing of the package, so that the model (``solve.py``), the
periodic-steady-state search (``steady.py``) and the compiled integrators
(``integrators/``) can all use :class:`Result` and these constants without importing one
another in a circle.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

METHODS = ("BDF", "LSODA", "Radau", "CVODE")  # CVODE: integrators/cvode.py, backend "c"
AUTO = "auto"  # the fastest accurate path available: C + CVODE, else numpy + scipy's BDF
LOG = logging.getLogger("e2h_netlist")
_told: set[str] = set()


def notice(message: str) -> None:
    """Say once per process, as one line on stderr, which path a run takes instead of the
    fastest one and why (through :mod:`logging`: no source line, and a program that
    configures logging decides where it goes)."""
    if message not in _told:
        _told.add(message)
        LOG.warning("e2h-netlist: %s", message)
SPARSE_FROM = 60  # states; from here on the Jacobian is handed over as a sparse matrix


@dataclass
class Result:
    """A simulated trajectory: every node pressure, element flow and volume by name."""

    t: np.ndarray
    y: np.ndarray  # states x times
    states: list[str]
    P: dict[str, np.ndarray]
    Q: dict[str, np.ndarray]
    V: dict[str, np.ndarray]
    params: dict[str, float]
    stats: dict = field(default_factory=dict)

    @property
    def final_state(self) -> dict[str, float]:
        """The state at the last time, ready to pass as ``y0`` to restart."""
        return {name: float(v) for name, v in zip(self.states, self.y[:, -1])}

    def state_at(self, index: int) -> dict[str, float]:
        """The state at sample ``index``, by state name."""
        return {name: float(v) for name, v in zip(self.states, self.y[:, index])}
