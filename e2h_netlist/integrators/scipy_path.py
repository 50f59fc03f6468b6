"""scipy's stiff solvers, piece by piece between breakpoints, with the switches located.

The reference path (``method="BDF"``, ``"Radau"``, ``"LSODA"``), and the fallback where
CVODE cannot run. It does what the CVODE driver does, in Python, with scipy's step-by-step
solvers (``scipy.integrate.BDF`` ...) rather than ``solve_ivp``:

- each piece between two breakpoints where the right-hand side may jump
  (:mod:`e2h_netlist.events`) is integrated by a solver of its own, started at the piece's
  start: no step straddles a jump (a table's knots, mere kinks, are stepped over: a new
  scipy solver starts without history, so a restart there costs more than it gains);
- the switching functions are evaluated after every step; where one changes sign, the
  switch is located on the step's interpolant (``scipy.optimize.brentq``) and a new solver
  starts there, on the other side. A switch that changes sign ``CHATTER_ROOTS`` times in a
  row within a tiny span is no longer located until the next breakpoint, and if the solver
  cannot get past it either, the run stops with the element named (as the driver does);
- the failure checks run on the steps chunk by chunk, and only what the caller asked for
  is kept: the states at ``t_eval`` (or at the steps when it is None), and the step
  interpolants only with ``dense_output=True``. A run's memory is what it returns.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import BDF, LSODA, OdeSolution, Radau
from scipy.optimize import brentq

from .. import events, failures
from ..runtime import settle_modes
from .cvode import CHATTER_SPAN, CheckFailed, Sliding, Solution

SOLVERS = {"BDF": BDF, "Radau": Radau, "LSODA": LSODA}
CHATTER_ROOTS = 8  # as the CVODE driver's
CRAWL_STEPS = 2000
CHECK_CHUNK = 1 << 20  # doubles of states and outputs checked at once


class StepFailed(Exception):
    """The solver could not take a step; ``sol`` holds the steps not yet checked."""

    def __init__(self, message: str, sol: Solution) -> None:
        super().__init__(message)
        self.sol = sol


class _Checker:
    """The failure checks of the steps, a chunk at a time."""

    def __init__(self, model: Any, c: np.ndarray) -> None:
        self.model, self.c = model, list(c)
        n = model.functions.n
        width = n + len(model.runtime.output_names)
        self.capacity = max(16, CHECK_CHUNK // max(width, 1))
        self.t: list[float] = []
        self.y: list[np.ndarray] = []

    def add(self, t: float, y: np.ndarray) -> None:
        self.t.append(t)
        self.y.append(y)
        if len(self.t) >= self.capacity:
            self.flush()

    def pending(self) -> Solution:
        y = np.array(self.y).T if self.y else np.zeros((self.model.functions.n, 0))
        return Solution(np.array(self.t), y, 0, 0, 0, "", -1)

    def flush(self) -> None:
        if not self.t:
            return
        t, y = np.array(self.t), np.array(self.y).T
        with np.errstate(all="ignore"):
            out = self.model.functions.outputs(t, y, self.c)
        if failures.first_violation(self.model, t, y, out) is not None:
            raise CheckFailed(t, y.T)  # the chunk: its earliest violation is told
        self.t, self.y = self.t[-1:], self.y[-1:]  # the step before the next chunk


def _jumps(fun: Callable, dense: Any, t: float, h: float, rtol: float, atol: float) -> bool:
    """Whether the right-hand side jumps at the switch t: its values just before and after
    differ by more than a step of size h can carry within the tolerances (as the CVODE
    driver's jumps_at)."""
    d = 1e-10 * (abs(t) + abs(h))
    y = dense(t)
    with np.errstate(all="ignore"):
        before, after = np.asarray(fun(t - d, dense(t - d))), np.asarray(fun(t + d, y))
    weight = 1.0 / (atol + rtol * np.abs(y))
    return not bool(np.all(np.abs(after - before) * abs(h) * weight <= 1.0))


def run(model: Any, c: np.ndarray, t0: float, t_end: float, y0: np.ndarray,
        t_eval: np.ndarray | None, rtol: float, atol: float, method: str,
        max_step: float, dense_output: bool, fun: Callable, jac: Callable,
        values: dict[str, float] | None = None, live: list | None = None) -> Solution:
    """One run of ``model`` with scipy's ``method``; the result like ``solve_ivp``'s.

    ``live``: the list of constants that ``fun`` and ``jac`` read, where the modes of laws
    locked to one are set at every (re)start (``ElementKind.modes``; a copy of c if None).
    Raises :class:`CheckFailed` (a step left the domain), :class:`Sliding` (a switch that
    chatters holds the solver) or :class:`StepFailed` (the solver stopped)."""
    model.functions.forget()  # implicit clusters: Newton from this run's start alone
    ev = events.of(model)
    breaks, jumps = ev.breakpoints(model, c, t0, t_end, values)
    # a new solver where the right-hand side may jump; a kink (a table's knot, a period's
    # end) is stepped over, as a new scipy solver, unlike CVODE, starts without history
    bounds = [t0, *breaks[jumps].tolist(), t_end]
    g = ev.python
    cl = live if live is not None else list(c)
    n_sw = len(ev.events.switches)
    locked = ev.events.modes
    mode_switches = {gi for *_, gi in locked}

    def settle(t, y, located):
        """The modes for going on from (t, y), in cl, and the state, in y (in place)."""
        cm = np.array(cl, dtype=float)
        settle_modes(model, locked, lambda ts, ys, cs: g(ts, list(ys), list(cs)), t, y, cm,
                     located)
        cl[:] = cm.tolist()
    span = CHATTER_SPAN * (t_end - t0)
    times = np.asarray(t_eval, dtype=float) if t_eval is not None else None
    out = np.empty((len(times), len(y0))) if times is not None else None
    done = 0
    if times is not None:
        while done < len(times) and times[done] <= t0:
            out[done] = y0
            done += 1
    steps_t, steps_y = ([t0], [np.array(y0, dtype=float)]) if times is None else (None, None)
    dense_ts, dense_fs = [t0], []
    check = _Checker(model, cl)
    check.add(t0, np.array(y0, dtype=float))
    nfev = njev = nlu = 0
    y = np.array(y0, dtype=float)
    t = t0
    cls = SOLVERS[method]
    located: list[int] | None = None  # a run's start: the modes from the state alone

    def switches(ts, ys):
        return np.asarray(g(ts, list(ys), cl), dtype=float) if n_sw else np.zeros(0)

    for piece in range(len(bounds) - 1):
        b = bounds[piece + 1]
        masked = np.zeros(n_sw, dtype=bool)
        burst = np.zeros(n_sw, dtype=int)
        last_root = np.full(n_sw, -np.inf)
        crawl_from, crawl_steps, crawl_index = None, 0, -1
        while t < b:
            if locked:
                settle(t, y, located)
            located = []
            solver = cls(fun, t, y, b, rtol=rtol, atol=atol, jac=jac, max_step=max_step)
            with np.errstate(all="ignore"):
                g_old = switches(t, y)
            restart = False
            while solver.status == "running":
                with np.errstate(all="ignore"):
                    message = solver.step()
                if solver.status == "failed":
                    nfev, njev, nlu = nfev + solver.nfev, njev + solver.njev, nlu + solver.nlu
                    raise StepFailed(message or "the step failed", check.pending())
                t_old, t_new, y_new = solver.t_old, solver.t, solver.y
                dense = None
                with np.errstate(all="ignore"):
                    g_new = switches(t_new, y_new)
                crossed = np.flatnonzero(~masked & (np.sign(g_new) != np.sign(g_old))
                                         & np.isfinite(g_new) & np.isfinite(g_old)
                                         & (g_old != 0))
                if crawl_from is not None:
                    if t_new - crawl_from > span:
                        crawl_from = None
                    else:
                        crawl_steps += 1
                        if crawl_steps > CRAWL_STEPS:
                            raise Sliding(crawl_index, t_new, y_new)
                roots = []
                if len(crossed):
                    dense = solver.dense_output()
                    for i in crossed:
                        def gi(s, i=i):
                            return switches(s, dense(s))[i]
                        try:
                            eps = 4 * np.finfo(float).eps  # to the last bits: runs of
                            # circuits equal but for rounding switch at the same time
                            roots.append((brentq(gi, t_old, t_new, rtol=eps,
                                                 xtol=eps * max(1.0, abs(t_new))), i))
                        except ValueError:  # no bracket on the interpolant: at its end
                            roots.append((t_new, i))
                    t_root, first = min(roots)
                    if not {i for _, i in roots} & mode_switches and \
                            not _jumps(fun, dense, t_root, t_new - t_old, rtol, atol):
                        # continuous there (an ideal valve opening): the solver's error
                        # control handles the kink, as the CVODE driver goes on with its
                        # history; no restart
                        roots = []
                if roots:
                    # the far side of the switch, where the new law holds
                    t_new = min(t_new, t_root + 4 * np.finfo(float).eps * max(1.0, abs(t_root)))
                    y_new = dense(t_new)
                    located = [int(i) for t_i, i in roots if t_i <= t_new]
                    for t_i, i in roots:
                        if t_i - t_root <= span:
                            burst[i] = burst[i] + 1 if t_root - last_root[i] <= span else 1
                            last_root[i] = t_root
                            if burst[i] >= CHATTER_ROOTS and not masked[i]:
                                masked[i] = True
                                crawl_from, crawl_steps, crawl_index = t_root, 0, int(i)
                    restart = True
                # what was asked for, within (t_old, t_new]
                if times is not None and done < len(times) and times[done] <= t_new:
                    dense = dense or solver.dense_output()
                    k = int(np.searchsorted(times, t_new, side="right"))
                    out[done:k] = dense(times[done:k]).T
                    done = k
                if times is None:
                    steps_t.append(t_new)
                    steps_y.append(np.array(y_new, dtype=float))
                if dense_output and t_new > dense_ts[-1]:
                    dense_ts.append(t_new)
                    dense_fs.append(dense or solver.dense_output())
                check.add(t_new, np.array(y_new, dtype=float))
                t, y, g_old = t_new, np.array(y_new, dtype=float), g_new
                if restart:
                    break
            nfev, njev, nlu = nfev + solver.nfev, njev + solver.njev, nlu + solver.nlu
            if not restart:
                t, y = b, np.array(solver.y, dtype=float)
    check.flush()
    if times is not None:
        while done < len(times):  # at t_end exactly
            out[done] = y
            done += 1
    sol = None
    if dense_output:
        sol = OdeSolution(np.array(dense_ts), dense_fs)
    message = f"{method}: {len(bounds) - 2} breakpoints, switches located"
    if times is None:
        return Solution(np.array(steps_t), np.array(steps_y).T, nfev, njev, nlu, message,
                        sol=sol)
    return Solution(times, out.T, nfev, njev, nlu, message, sol=sol)
