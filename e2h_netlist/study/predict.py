"""What a run knows before its first beat: where to start it, and how its beat map behaves.

Every run of a study iterates beats to its own periodic steady state; what it needs beats
for is the distance from its start to that state and how well the search models the beat
map. Both are helped by what the study computes once.

**The beat map's model** (:class:`BeatModel`): the monodromy (the beat map's Jacobian) at
the nominal periodic state, and, for a design with many runs, its parabola along each
varied parameter (through the monodromies a quarter of the parameter's spread on either
side, in the logarithm for a positive one). A run's monodromy is predicted from its own
parameters (Eye2Heart's Sobol' benchmark, bench/bench_study.py: 4.3 beats a run against 5.2
with secants on one side; each run's own monodromy would give about 3.6), and the search is a quasi-Newton one
(``periodic_steady_state(monodromy=...)``): a few beats where Anderson's needs about a
dozen. The prediction only steers: each run still converges to its own periodic state to
the study's tolerance.

**The start** (:func:`parents`): the sample points are known up front, and the designs
with structure keep neighbours together: the runs of a Saltelli block differ from its
first in one parameter each, a Morris trajectory's steps in one parameter each. Each run
starts from the periodic state of the nearest earlier run of its block (in the unit
hypercube of the design), or from the nominal state when that is nearer. The parent is a
function of the design alone, and a run whose parent is not at hand (a resumed study, a
batch sent again) computes the parent's chain first, from the nominal state, as it was
computed the first time: every run's result is the same, bit for bit, whatever the
executor, the batches or the interruptions. With the secants, the beat model also holds
each parameter's parabola of the periodic state (from the periodic states a secant's span
on either side of the nominal point), and a run's start is its parent's periodic state
moved by the change they predict (:meth:`BeatModel.start`): the parent's state alone is
as far from the run's as the parameters' change makes it, the moved one only as far as
the parabolas miss (Eye2Heart: a first change of about 3e-2 rather than 1.4e-1). A warm
start is moved onto the cold start's invariants (:func:`.warmstart.conserve`) whatever it
comes from.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NetlistError
from ..steady import monodromy, state_scale
from .sampling import Design
from .warmstart import conserve

SECANT = 0.25  # a parameter's secants reach this many of its design's std either side
SECANT_RUNS = 4  # runs per beat a parameter's secant costs, for the secants to pay
MONODROMY_RTOL = 1e-9  # the beats of a monodromy: far below its finite-difference step
START_REACH = 0.5  # a predicted start moves no state by more than this (relative)


@dataclass(frozen=True, eq=False)
class BeatModel:
    """The nominal monodromy and its secants along the varied parameters: ``at(params)``
    predicts a run's monodromy; and the periodic state's first and second derivatives
    along each: ``start(y, from_params, params)`` moves a start from one point to
    another. ``coords``: (name, logarithmic, nominal coordinate)."""

    nominal: np.ndarray
    coords: tuple[tuple[str, bool, float], ...] = ()
    slopes: np.ndarray | None = None  # (parameters, 2, n, n): d M / d x, (d2 M / d x2) / 2
    states: np.ndarray | None = None  # (parameters, 2, n): d y / d x, (d2 y / d x2) / 2

    def _offsets(self, params: dict[str, float] | None) -> np.ndarray:
        """Each coordinate's distance from the nominal point (0 where not given)."""
        out = np.zeros(len(self.coords))
        for k, (name, log, x0) in enumerate(self.coords):
            value = None if params is None else params.get(name)
            if value is None:
                continue
            x = np.log(value) if log else value
            if np.isfinite(x):
                out[k] = x - x0
        return out

    def at(self, params: dict[str, float]) -> np.ndarray:
        if not self.coords:
            return self.nominal
        d = self._offsets(params)
        return (self.nominal + np.tensordot(d, self.slopes[:, 0], axes=1)
                + np.tensordot(d * d, self.slopes[:, 1], axes=1))

    def start(self, y: np.ndarray, from_params: dict[str, float] | None,
              params: dict[str, float]) -> np.ndarray:
        """``y``, the periodic state at ``from_params`` (None: the nominal point), moved
        by the periodic state's change from there to ``params`` as the derivatives have
        it (each parameter's, a parabola in its coordinate), the move held to START_REACH
        (relative) for any state: a start nearer the run's periodic state, never one
        the prediction could throw out of the physical range."""
        if self.states is None:
            return y
        u, v = self._offsets(params), self._offsets(from_params)
        move = (np.tensordot(u - v, self.states[:, 0], axes=1)
                + np.tensordot(u * u - v * v, self.states[:, 1], axes=1))
        scale = state_scale(y)
        reach = float(np.max(np.abs(move) / scale))
        if reach > START_REACH:
            move *= START_REACH / reach
        return y + move


def _coordinate(values: np.ndarray, nominal: float) -> bool:
    """Whether a parameter's monodromy is interpolated in its logarithm."""
    return bool(nominal > 0 and np.all(values > 0))


def beat_model(model, design: Design, base: dict[str, float], y: np.ndarray, runs: int,
               solver: dict) -> BeatModel | None:
    """The study's :class:`BeatModel` at the nominal periodic state ``y``, or None where
    it would cost more beats than it saves (``runs`` to compute) or cannot be computed.

    The nominal monodromy costs n + 1 beats and saves several beats a run; each
    parameter's secants cost two periodic states and two monodromies (about 2 n + 12
    beats, at a tighter tolerance, before the workers start) and save about a beat a run
    (Eye2Heart's Sobol' benchmark: 5.2 beats a run with the secants on one side, 4.3 with
    the predicted starts and the curvatures): computed only for designs of SECANT_RUNS times
    n + 7 runs per parameter.
    """
    n = len(y)
    if runs < (n + 1) // 2:
        return None
    try:
        nominal = monodromy(model, y, base, rtol=MONODROMY_RTOL, atol=MONODROMY_RTOL)
    except NetlistError:
        return None
    varied = design.names
    if not varied or runs < SECANT_RUNS * len(varied) * (n + 7) or len(design) < 2:
        return BeatModel(nominal)
    values, _ = model.resolve(base)
    coords, slopes, states = [], [], []
    for j, name in enumerate(varied):
        column = design.values[:, j]
        x0 = float(values[name])
        log = _coordinate(column, x0)
        x = np.log(column) if log else column
        h = SECANT * float(np.std(x))
        if not h > 0:
            continue
        try:
            there = _periodic(model, base, name, x0, log, h, y, nominal, solver)
            jac = monodromy(model, there, {**base, name: _value(x0, log, h)},
                            rtol=MONODROMY_RTOL, atol=MONODROMY_RTOL)
        except NetlistError:
            continue  # no secant along this one: its runs are steered by the others
        try:  # and on the other side, for the curvatures
            below = _periodic(model, base, name, x0, log, -h, y, nominal, solver)
            jac_below = monodromy(model, below, {**base, name: _value(x0, log, -h)},
                                  rtol=MONODROMY_RTOL, atol=MONODROMY_RTOL)
            states.append(_parabola(below, y, there, h))
            slopes.append(_parabola(jac_below, nominal, jac, h))
        except NetlistError:
            states.append(_parabola(2 * y - there, y, there, h))  # a line
            slopes.append(_parabola(2 * nominal - jac, nominal, jac, h))
        coords.append((name, log, float(np.log(x0) if log else x0)))
    if not coords:
        return BeatModel(nominal)
    return BeatModel(nominal, tuple(coords), np.array(slopes), np.array(states))


def _parabola(below: np.ndarray, at: np.ndarray, above: np.ndarray, h: float) -> np.ndarray:
    """The first derivative and half the second of a quantity known at -h, 0 and h."""
    return np.array([(above - below) / (2 * h), (above - 2 * at + below) / (2 * h * h)])


def _value(x0: float, log: bool, h: float) -> float:
    """The parameter's value ``h`` away from ``x0`` in its coordinate."""
    return float(np.exp(np.log(x0) + h) if log else x0 + h)


def _periodic(model, base, name, x0, log, h, y, nominal, solver) -> np.ndarray:
    """The periodic state's start with ``name`` moved ``h`` in its coordinate."""
    params = {**base, name: _value(x0, log, h)}
    beat = model.periodic_steady_state(params=params, tol=solver["tol"], rtol=solver["rtol"],
                                       atol=solver["atol"], max_beats=solver["max_beats"],
                                       y0=conserve(model, params, y), monodromy=nominal)
    return np.array(beat.y[:, 0], dtype=float)


def parents(design: Design, nominal: dict[str, float]) -> np.ndarray:
    """Each run's parent: the index of the earlier run of its block (``design.group``
    consecutive runs) whose periodic state it starts from, or -1 for the nominal state.

    Distances are taken in the design's unit hypercube; the nominal point's coordinates
    there are its quantiles among the design's values (the fraction of runs below it).
    """
    runs = len(design)
    parent = np.full(runs, -1, dtype=np.int64)
    group = max(1, int(design.group))
    if group == 1 or runs == 0:
        return parent
    unit = np.asarray(design.unit, dtype=float)
    home = np.array([float(np.mean(design.values[:, j] < nominal[name]))
                     if name in nominal else 0.5 for j, name in enumerate(design.names)])
    for first in range(0, runs, group):
        for i in range(first + 1, min(first + group, runs)):
            best = float(np.sum((unit[i] - home) ** 2))
            for j in range(first, i):
                d = float(np.sum((unit[i] - unit[j]) ** 2))
                if d < best:
                    best, parent[i] = d, j
    return parent


def chain(parent: np.ndarray, run: int) -> list[int]:
    """The ancestors of ``run``, its block's root first, its parent last."""
    out = []
    j = int(parent[run])
    while j >= 0:
        out.append(j)
        j = int(parent[j])
    return out[::-1]
