"""Periodic steady state: the beat a periodically driven circuit settles into.

The beat map F takes the state at the start of a beat to the state one period later; the
periodic steady state is its fixed point. Iterating F (brute force) converges only as fast
as the circuit's slowest mode decays: Eye2Heart's slowest, its retinal venous outlet,
shrinks by a factor 0.73 a beat, so brute force needs about 40 beats to reach 1e-6.

Anderson acceleration (Walker & Ni, SIAM J. Numer. Anal. 49, 2011) uses the last few beats
instead: the changes of the residual F(y) - y from one beat to the next form a secant model
of the beat map on the few slow modes that matter (Eye2Heart has four above 0.1, none above
0.01 after them, and the neutral one of its conserved volume), and the next start is the
state that model says is periodic. Those starts are combinations of beat ends, so a
conserved quantity (a closed loop's blood volume) stays what brute force would keep.
Safeguards, because far from the periodic state the beat map is far from linear (a vein
collapsing, valves changing their timing): plain beats until their changes shrink steadily
(:func:`_linear_regime`); an extrapolation reaches at most ``REACH`` times the beat's own
change; and a start whose beat does not change less than the one it came from is dropped,
with the secant history, for a plain beat from the last start kept. Eye2Heart: about 12
beats, most of them coarse.

Beats far from the periodic state are integrated at looser tolerances (``COARSE``): their
errors stay far below the distance still to go. When a coarse beat's change falls to the
size of its own error, its start is integrated again at the finer tolerance.

Converged (as the library promises, README): the returned beat's start state changes by less than
``tol`` (relative) over that beat, measured by integrating it, as brute force requires; and
the distance from it to the periodic state is estimated below ``tol`` too (by the secant
model, and as change / (1 - rho) for the slowest contraction rho the plain beats showed),
so the state found is the periodic one to ``tol``, closer than brute force's (which stops
about rho / (1 - rho) * tol away). ``beat.beats`` counts every beat integrated, the
returned one included. ``accelerate=False`` iterates F plainly (the brute-force reference).

Given the monodromy (F's Jacobian) at a nearby periodic state (``monodromy=``: a study's
nominal point, :func:`monodromy`), the search is a quasi-Newton shooting instead
(:func:`_newton`): Anderson's secant model knows only what the last beats showed, and needs
a few plain beats before it may extrapolate, while a Jacobian known up front steers from the
first beat; Broyden's update corrects it beat by beat for the run's own parameters. Its steps
keep the start's linear invariants exactly (they move only across them). A step that does
not shrink the change went beyond where the model holds: its secant corrects the model and a
shorter step is tried, in a trust region that grows again as the model proves itself; only
after BACKTRACKS such steps in a row does Anderson's search take over. Its beats are coarse
while the change is large (``NEWTON_COARSE``: a Newton step corrects all but a beat's own
error). Eye2Heart from a nearby periodic state: about 5 beats where Anderson's search needs 11.
"""
from __future__ import annotations

import math
import threading
from collections import deque

import numpy as np

from typing import Any, Callable, Protocol

from . import failures
from .errors import Issue, NetlistError, SimulationError
from .integrators import cvode
from .results import Result


SAMPLES_PER_BEAT = 2000  # the returned beat is sampled at period / this
HISTORY = 5  # secant pairs Anderson keeps (Eye2Heart: four slow modes)
# (rtol, while the change is above): a beat's integration error (about 20 rtol) stays far
# below the distance still to go, so the coarse beats steer as well as exact ones would
COARSE = ((1e-5, 1e-2), (1e-7, 1e-4))
# the quasi-Newton search's: its step corrects all but a beat's own error, so a beat may
# be coarser the larger the change still to correct
NEWTON_COARSE = ((1e-5, 3e-2),)
TRUST = 100  # a coarse beat's change below this times its rtol is within its own error
RHO_UNKNOWN = 0.5  # the slowest mode's contraction a beat, until plain beats show it ...
RHO_MAX = 0.95  # ... and at most this
GATE_BEATS = 3  # plain beats whose change ratios must agree ...
GATE_SPREAD = 0.1  # ... to within this, before extrapolating
REACH = 10.0  # an extrapolation goes at most this many times the beat's change beyond it
RCOND = 1e-10  # singular values of the (column-normalised) secant matrix below this are cut
SCALE_FLOOR = 1e-3  # a state's scale is at least this times the largest state
NOISE_MARGIN = 30  # the beats are integrated at an rtol of at most tol / this ...
CVODE_FACTOR = 0.1  # ... CVODE's tightened by this (cvode.tolerances), as calibrated
STALL_WINDOW = 15  # beats over which the best change so far must shrink ...
STALL_RHO = 0.999  # ... by more than this a beat (geometric mean), or the search stops


class PeriodicModel(Protocol):
    """What the search needs of a compiled model: public methods of :class:`solve.Model`
    (named here rather than imported, since the model imports this module)."""

    name: str
    netlist: Any
    functions: Any

    def resolve(self, params: dict[str, float] | None = None
                ) -> tuple[dict[str, float], np.ndarray]: ...

    def start_vector(self, y0: dict[str, float] | np.ndarray | None, c: np.ndarray
                     ) -> np.ndarray: ...

    def integrate(self, c: np.ndarray, t0: float, t_end: float, y_start: np.ndarray,
                  t_eval: np.ndarray | None, rtol: float, atol: float, method: str,
                  max_step: float | None, dense_output: bool, values: dict[str, float]
                  ) -> Any: ...

    def result_of(self, sol: Any, c: np.ndarray, values: dict[str, float]) -> Result: ...


class Beat(Result):
    """One whole cycle [t0, t0 + period] at the periodic steady state."""

    beats: int = 0  # beats integrated to find it, this one included
    period: float = 0.0
    change: float = 0.0  # relative change of the beat-start state over this beat
    method: str = ""  # the integrator: "CVODE", "BDF", ...
    accelerated: bool = True


def state_scale(y: np.ndarray) -> np.ndarray:
    """Each state's scale for relative changes: its size, at least SCALE_FLOOR of the
    largest state's."""
    return np.maximum(np.abs(y), SCALE_FLOOR * np.max(np.abs(y)) + 1e-300)


def relative_change(y_old: np.ndarray, y_new: np.ndarray) -> float:
    """Largest change of any state, relative to its size (floored by the largest state)."""
    return float(np.max(np.abs(y_new - y_old) / state_scale(y_old)))


def integrator(model: PeriodicModel, method: str) -> str:
    """The integrator a run uses: ``"auto"`` is CVODE where it can run, else scipy's BDF."""
    if method == "auto":
        return "CVODE" if cvode.unavailable(model.functions) is None else "BDF"
    if method == "CVODE":
        reason = cvode.unavailable(model.functions)
        if reason is not None:
            cvode.warn_fallback(model.name, reason, "BDF")
            return "BDF"
    return method


class _BeatMap:
    """y(t0) -> y(t0 + period) for the k-th beat integrated (t0 = k * period)."""

    def __init__(self, model, c, values, period, method, rtol, atol, max_order=None):
        self.model, self.c, self.values, self.period = model, c, values, period
        self.method, self.rtol, self.atol = method, rtol, atol
        self.max_order = max_order  # CVODE's cap (None: its automatic choice ...)
        self.orders = None  # ... by one period after another: cvode.BeatOrders
        self.beats = 0

    def levels(self, table):
        """The levels of ``table`` looser than the run's own tolerance (a level no looser
        would only integrate a start twice at the same tolerance)."""
        return tuple(level for level in table if level[0] > self.rtol)

    def __call__(self, y, sampled=False, coarse=None):
        """(end state, solution) of a beat from ``y``; ``coarse``: a looser rtol for it
        (atol in proportion), None: the run's own tolerance."""
        t0 = self.beats * self.period
        t1 = t0 + self.period
        rtol, atol = self.rtol, self.atol
        if coarse is not None:
            rtol, atol = coarse, atol * coarse / rtol
        t_eval = np.linspace(t0, t1, SAMPLES_PER_BEAT + 1) if sampled else np.array([t1])
        self.beats += 1
        if self.method == "CVODE":
            return self._cvode(y, t0, t1, t_eval, rtol, atol, sampled,
                               False)
        sol = self.model.integrate(self.c, t0, t1, y, t_eval, rtol, atol, self.method,
                                    self.period / 100.0, False, self.values)
        return sol.y[:, -1].copy(), sol

    def _cvode(self, y, t0, t1, t_eval, rtol, atol, sampled, coarse):
        # straight to the compiled solver: only the returned (sampled) beat is checked, in
        # the driver at every step. A coarse beat steers, its error far below the distance
        # still to go: it steps over the switches (the breakpoints still stop it), which
        # costs it less than a restart at each one.
        model, c = self.model, self.c
        try:
            out, _, _, st = cvode.beat(model, c, t0, t1, y, rtol, atol, self.period / 100.0,
                                       t_eval, values=self.values, checked=sampled,
                                       factor=CVODE_FACTOR, switches=not coarse,
                                       max_order=self.max_order, orders=self.orders)
        except cvode.CvodeError as exc:
            raise cvode.failure(model, c, t0, y, exc) from None
        except cvode.CheckFailed as exc:
            raise cvode.violation(model, c, exc) from None
        sol = cvode.Solution(t_eval, out.T, st["nfev"], st["njev"], st["nlu"],
                             f"CVODE: {st['steps']} steps", stats=st)
        return out[-1].copy(), sol

    def check(self, sol):
        """The returned beat is checked at every solver step, as scipy's runs are."""
        steps = getattr(sol, "steps", None)
        if steps is not None:
            f = self.model.functions
            with np.errstate(all="ignore"):
                failures.check_run(self.model, steps[0], steps[1].T,
                                   f.outputs(steps[0], steps[1].T, self.c))


def _anderson_step(y, f, g, pairs):
    """The start state the secant model of the beat map says is periodic (g alone: none).

    The step beyond g is held to REACH times the beat's own change: far from the periodic
    state the secant model can be far off, and a wild step can throw a state across a
    law's kink (a collapsing vein's resistance) into a region where it then relaxes only
    slowly. Near it the exact step is rho / (1 - rho) times the change for a mode that
    shrinks by rho a beat, 2.7 for Eye2Heart's slowest, well inside the bound.
    """
    if not pairs:
        return g
    scale = state_scale(y)
    d_f = np.column_stack([p[0] for p in pairs]) / scale[:, None]
    d_g = np.column_stack([p[1] for p in pairs])
    norms = np.linalg.norm(d_f, axis=0)
    norms[norms == 0] = 1.0
    gamma = np.linalg.lstsq(d_f / norms, f / scale, rcond=RCOND)[0]
    step = -(d_g @ (gamma / norms))
    reach = np.max(np.abs(step) / scale)
    limit = REACH * np.max(np.abs(f) / scale)
    if reach > limit:
        step *= limit / reach
    return g + step


def periodic_steady_state(model: PeriodicModel, params: dict[str, float] | None = None,
                          tol: float = 1e-6, max_beats: int = 500, rtol: float = 1e-8,
                          atol: float = 1e-8, method: str = "auto",
                          y0: dict[str, float] | np.ndarray | None = None,
                          progress: Callable[[int, float], None] | None = None,
                          accelerate: bool = True,
                          monodromy: np.ndarray | None = None,
                          max_order: int | None = None) -> Beat:
    """One whole beat at the periodic steady state; see the module docstring.

    ``method``: ``"auto"`` (CVODE with the C backend when available, else BDF), ``"CVODE"``
    or one of scipy's. ``rtol`` and ``atol`` are those of the last beats; both are scaled
    down as far as needed for rtol to stay below tol / NOISE_MARGIN. ``progress(beats,
    change)`` is called after every beat integrated. ``monodromy``: the beat map's Jacobian
    at a nearby periodic state (:func:`monodromy`, e.g. a study's nominal point): the
    search is then a quasi-Newton one (:func:`_newton`), which needs a few beats where
    Anderson's needs a dozen. ``max_order``: CVODE's highest BDF order (1 to 5; None: its
    automatic choice, see :mod:`e2h_netlist.integrators.stability`).
    """
    values, c = model.resolve(params)
    period = model.netlist.period_value(values)
    if period is None:
        raise NetlistError(f"{model.name}: periodic_steady_state needs a 'period' in the netlist")
    if not tol > 0:
        raise NetlistError(f"tol must be positive, got {tol}")
    if not (isinstance(max_beats, int) and max_beats >= 1):
        raise NetlistError(f"max_beats must be a positive whole number, got {max_beats!r}")
    _check_periods(model, period)
    method = integrator(model, method)
    max_order = cvode.check_max_order(max_order, method)
    # beats integrated well below tol, so that the change measured is not integration noise
    tighten = min(1.0, tol / NOISE_MARGIN / rtol)
    beat_map = _BeatMap(model, c, values, period, method, rtol * tighten, atol * tighten,
                        max_order)
    beat_map.watch = _Progress(model, tol, max_beats)
    beat_map.orders = cvode.BeatOrders() if method == "CVODE" else None
    y = model.start_vector(y0, c)
    if not accelerate:
        y, sol, change = _brute_force(model, beat_map, y, tol, max_beats, progress)
    elif monodromy is not None:
        jac = np.asarray(monodromy, dtype=float)
        if jac.shape != (len(y), len(y)):
            raise NetlistError(f"{model.name}: monodromy must be a {len(y)} x {len(y)} "
                               f"matrix (one row and column per state), got {jac.shape}")
        y, sol, change = _newton(model, beat_map, y, tol, max_beats, progress, jac)
    else:
        y, sol, change = _accelerated(model, beat_map, y, tol, max_beats, progress)
    beat_map.check(sol)
    res = model.result_of(sol, c, values)
    beat = Beat(res.t, res.y, res.states, res.P, res.Q, res.V, res.params, res.stats)
    beat.beats, beat.period, beat.change = beat_map.beats, period, change
    beat.method, beat.accelerated = method, accelerate
    return beat


def _check_periods(model, period: float) -> None:
    """A periodic table must repeat a whole number of times in the netlist's period, or no
    state repeats from beat to beat: refused before the first beat, with the signal."""
    net = model.netlist
    for name, sig in net.signals.items():
        if not (sig.is_table and sig.periodic):
            continue
        span = float(sig.table_t[-1] - sig.table_t[0])
        k = period / span
        if round(k) < 1 or abs(k - round(k)) > 1e-9 * max(k, 1.0):
            raise NetlistError(Issue(
                f"its table repeats every {span:g} s, which does not divide the netlist's "
                f"period {period:g} s ({k:.6g} repetitions a beat): no state repeats from "
                "beat to beat, so there is no periodic steady state; make the table span a "
                "period (or a whole fraction of one)", net.file, sig.line, f"signal '{name}'",
                name, code="period-mismatch"))


class _Progress:
    """The changes of every beat, to tell a search that converges slowly from one that will
    not: the best change so far must shrink by more than STALL_RHO a beat over the last
    STALL_WINDOW beats, and at that rate reach tol within max_beats. Changes are measured
    against the scale of the first start (a state that drifts by the same amount every
    beat changes less and less relative to itself, but no less against a fixed scale)."""

    def __init__(self, model, tol: float, max_beats: int):
        self.model, self.tol, self.max_beats = model, tol, max_beats
        self.best: list[float] = []
        self.scale = None

    def add(self, beats: int, y: np.ndarray, y_next: np.ndarray) -> None:
        if self.scale is None:  # (the first end too: a start from rest has no scale)
            self.scale = state_scale(np.maximum(np.abs(y), np.abs(y_next)))
        change = float(np.max(np.abs(y_next - y) / self.scale))
        self.best.append(min(change, self.best[-1]) if self.best else change)
        if len(self.best) <= STALL_WINDOW or self.best[-1] < self.tol:
            return
        now, then = self.best[-1], self.best[-1 - STALL_WINDOW]
        rho = (now / then) ** (1.0 / STALL_WINDOW) if then > 0 else 0.0
        if rho < STALL_RHO:
            needed = math.log(self.tol / now) / math.log(rho)
            if beats + needed <= self.max_beats:
                return
            why = (f"at the rate of the last {STALL_WINDOW} beats ({rho:.4f} a beat) it needs "
                   f"about {needed:.0f} more beats than max_beats = {self.max_beats} allows")
        else:
            why = f"its change has not shrunk over the last {STALL_WINDOW} beats"
        raise SimulationError(Issue(
            f"{self.model.name}: the periodic steady state is not converging: after {beats} "
            f"beats the beat-start state still changes by {now:.3g} a beat (tol {self.tol:g}); "
            f"{why}. Likely causes: an input whose period is not the netlist's 'period', a "
            "volume that drifts (a leak out of a closed loop), or a very slow mode (raise "
            "max_beats)", self.model.netlist.file, code="not-converging"))


def _too_many(model, max_beats, change, tol):
    return SimulationError(f"{model.name}: no periodic steady state within {max_beats} beats "
                           f"(last relative change {change:.3g}, tol {tol:g})")


def _sampled(beat_map, y, sol, change, progress):
    """The converged beat's solution, integrated again with samples if it came without."""
    if len(sol.t) > 1:
        return sol
    _, sol = beat_map(y, sampled=True)  # converged sooner than expected
    if progress is not None:
        progress(beat_map.beats, change)
    return sol


def _brute_force(model, beat_map, y, tol, max_beats, progress):
    change = np.inf
    while True:
        if beat_map.beats >= max_beats:
            raise _too_many(model, max_beats, change, tol)
        # sample every beat that may be the last: once the change is near tol
        y_next, sol = beat_map(y, sampled=change < 10 * tol)
        change = relative_change(y, y_next)
        if progress is not None:
            progress(beat_map.beats, change)
        beat_map.watch.add(beat_map.beats, y, y_next)
        if change < tol:
            return y, _sampled(beat_map, y, sol, change, progress), change
        y = y_next


def _trial_beat(beat_map, y, sampled, coarse, level, progress, may_fail, change):
    """(end, solution, change) of a beat from ``y`` at the level ``level`` of the search's
    table ``coarse`` (past its end: the run's own tolerance), counted and watched; a start
    that ``may_fail`` (one the search proposed) and that the solver cannot integrate gives
    (None, None, the last change): the search rejects it."""
    try:
        g, sol = beat_map(y, sampled=sampled,
                          coarse=coarse[level][0] if level < len(coarse) else None)
    except SimulationError:
        if not may_fail:
            raise
        return None, None, change
    change = relative_change(y, g)
    if progress is not None:
        progress(beat_map.beats, change)
    beat_map.watch.add(beat_map.beats, y, g)
    return g, sol, change


def _ratios(changes, k):
    """The last k ratios of consecutive changes (fewer if there are fewer)."""
    c = np.asarray(changes[-k - 1:], dtype=float)
    return c[1:] / c[:-1]


def _linear_regime(changes) -> bool:
    """Whether plain beats shrink the change steadily: the iteration has left the start-up
    transient, where the beat map is far from linear and extrapolating from it misleads."""
    if len(changes) < GATE_BEATS + 1:
        return False
    ratios = _ratios(changes, GATE_BEATS)
    return bool(ratios.max() < 1.0 and ratios.max() - ratios.min() < GATE_SPREAD)


def _accelerated(model, beat_map, y, tol, max_beats, progress):
    """Anderson acceleration, safeguarded.

    Plain beats until they shrink the change steadily (:func:`_linear_regime`); from then
    on each extrapolated start is kept only if its beat changes less than the beat it came
    from. Otherwise the secant history is dropped and plain beats resume from the last
    start kept (from which brute force would have gone on).
    """
    pairs = deque(maxlen=HISTORY)
    base = None  # the last start kept: (residual, beat end, change, tolerance level)
    plain = []  # the changes of the plain beats since the last rejection
    accelerating = False  # the plain beats showed the linear regime
    rho = RHO_UNKNOWN  # the slowest contraction a beat, as the plain beats showed it
    extrapolated = False  # whether y came from the secant model
    coarse = beat_map.levels(COARSE)
    level = 0  # index into coarse; len(coarse): the run's own tolerance
    change = np.inf
    while True:
        if beat_map.beats >= max_beats:
            raise _too_many(model, max_beats, change, tol)
        final = level == len(coarse)
        g, sol, change = _trial_beat(beat_map, y, final and change < 100 * tol, coarse, level,
                                     progress, extrapolated, change)
        if extrapolated and (g is None or change >= base[2]):
            # the secant model misled: step plainly from the last start kept
            pairs.clear(), plain.clear()
            y, extrapolated, accelerating = base[1], False, False
            continue
        finer = level
        while finer < len(coarse) and change < coarse[finer][1]:
            finer += 1
        if finer > level and change < TRUST * coarse[level][0]:
            # a change this small is within the coarse beat's own error: the beat tells
            # nothing, and its end is no better a start than y. Integrate y again, finer.
            level = finer
            continue
        if not extrapolated:
            plain.append(change)
        f = g - y
        if base is not None and base[3] == level:  # secants only between like tolerances
            pairs.append((f - base[0], g - base[1]))
        base = (f, g, change, level)
        estimate = _anderson_step(y, f, g, pairs)  # of the periodic state
        # converged: the change over this beat is below tol, and so is the distance to the
        # periodic state, both as the slowest mode puts it (change / (1 - rho)) and as the
        # secant model does
        if final and change < tol * (1.0 - rho) and relative_change(y, estimate) < tol:
            return y, _sampled(beat_map, y, sol, change, progress), change
        level = finer
        if not accelerating and _linear_regime(plain):
            accelerating, rho = True, float(_ratios(plain, GATE_BEATS).max())
        elif not accelerating and len(plain) > 1:
            rho = float(np.clip(_ratios(plain, 1)[0], RHO_UNKNOWN, RHO_MAX))
        extrapolated = accelerating and bool(pairs)
        y = estimate if extrapolated else g


# --- quasi-Newton shooting from a known monodromy ----------------------------------------

INVARIANT_RCOND = 1e-9  # singular values of the scaled right-hand sides below this: invariant
SPREAD = 0.05  # the states the right-hand side is sampled at: the start +- this, relative
FD_STEP = 1e-4  # finite-difference step of :func:`monodromy`, relative to each state's scale
NEAR = 100  # a Newton step below this times tol: its beat may well be the last, sampled
SHRINK = 0.5  # a step after a rejected one reaches at most this times as far ...
BACKTRACKS = 2  # ... and after this many rejected in a row Anderson's search takes over
GOOD = 0.5  # a step whose beat changes less than this times the last beat's ...
GROW = 2.0  # ... lets the next reach this times as far


def invariants(model: PeriodicModel, c: np.ndarray, y: np.ndarray, period: float
               ) -> np.ndarray:
    """The circuit's linear invariants near ``y`` (columns w: w . f(t, y) = 0), in the
    states' own units; an empty (n, 0) array for a circuit that conserves nothing.

    The right-hand side at 2 n + 4 states scattered around ``y`` (and times across a period)
    spans every direction but the invariant ones; a direction it never reaches at all
    (a chamber between two valves that stay shut) is taken as invariant too, which only
    makes a step a little more cautious, never the periodic state another one.
    """
    n = len(y)
    scale = np.maximum(np.abs(y), 1e-3 * np.max(np.abs(y)) + 1e-12)
    normals, unit = _draws(n)
    states = y + (SPREAD * scale) * normals
    times = period * unit  # rng.uniform(0, period), to the bit
    cl = c.tolist()
    with np.errstate(all="ignore"):
        f = np.array([model.functions.rhs(float(t), ys, cl) for t, ys in zip(times, states)],
                     dtype=float).reshape(len(unit), n)
    samples = f[np.isfinite(f).all(axis=1)]
    if len(samples) < n:
        return np.zeros((n, 0))
    # d(y / scale)/dt, a column per sample
    U, s, _ = np.linalg.svd(np.ascontiguousarray((samples / scale).T), full_matrices=True)
    top = s[0] if len(s) and s[0] > 0 else 1.0
    s_full = np.zeros(n)
    s_full[:len(s)] = s
    null = U[:, s_full <= INVARIANT_RCOND * top]
    return null / scale[:, None]  # w . f = (w_s / scale) . f


_DRAWS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _draws(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The random numbers :func:`invariants` samples ``n`` states with, drawn once: the same
    every time (seed 0), so evaluations repeat. Per sample, in the generator's order, n
    normal deviates (the state's spread) and a uniform one in [0, 1) (the time, over a
    period)."""
    got = _DRAWS.get(n)
    if got is None:
        rng = np.random.default_rng(0)
        m = 2 * n + 4
        normals, unit = np.empty((m, n)), np.empty(m)
        for i in range(m):
            normals[i] = rng.standard_normal(n)
            unit[i] = rng.uniform(0.0, 1.0)
        normals.setflags(write=False)
        unit.setflags(write=False)
        got = _DRAWS[n] = (normals, unit)
    return got


_last_invariants = threading.local()  # .key, .value: the last parameter set asked, per thread


def run_invariants(model: PeriodicModel, c: np.ndarray, y: np.ndarray, period: float
                   ) -> np.ndarray:
    """:func:`invariants` under the constants ``c`` at ``y``, reused when the last ones
    computed or kept in this thread (:func:`keep_invariants`) are for this very model,
    constants and state: a warm start moved onto the invariants, then searched from along
    them, costs one computation, and every result depends on its own arguments alone."""
    memo = _last_invariants
    if (getattr(memo, "functions", None) is not model.functions
            or memo.key != _invariants_key(c, y, period)):
        keep_invariants(model, c, y, period, invariants(model, c, y, period))
    return memo.value


def keep_invariants(model: PeriodicModel, c: np.ndarray, y: np.ndarray, period: float,
                    value: np.ndarray) -> None:
    """Keep ``value`` as the invariants under ``c`` at ``y`` (linear invariants found at
    one state hold at every state: those of the state a start was moved from)."""
    memo = _last_invariants
    memo.functions, memo.value = model.functions, value
    memo.key = _invariants_key(c, y, period)


def _invariants_key(c: np.ndarray, y: np.ndarray, period: float) -> tuple:
    """The constants, state and period invariants were found for, exactly."""
    return (np.asarray(c, dtype=float).tobytes(), np.asarray(y, dtype=float).tobytes(),
            float(period))


def monodromy(model: PeriodicModel, y: np.ndarray, params: dict[str, float] | None = None,
              rtol: float = 1e-9, atol: float = 1e-9, method: str = "auto") -> np.ndarray:
    """The beat map's Jacobian dF/dy at the beat-start state ``y`` (forward differences:
    n + 1 beats). At a periodic state its eigenvalues are the modes' contractions a beat
    (1 for a conserved quantity); given to :func:`periodic_steady_state` for points nearby
    (a study's runs around its nominal point), it turns the search into a quasi-Newton one.
    """
    values, c = model.resolve(params)
    period = model.netlist.period_value(values)
    if period is None:
        raise NetlistError(f"{model.name}: monodromy needs a 'period' in the netlist")
    y = np.asarray(y, dtype=float)
    beat_map = _BeatMap(model, c, values, period, integrator(model, method), rtol, atol)

    def beat(start):
        beat_map.beats = 0  # every beat from t = 0: the same forcing, phase for phase
        return beat_map(start)[0]

    f0 = beat(y)
    scale = state_scale(y)
    jac = np.empty((len(y), len(y)))
    for j in range(len(y)):
        step = np.zeros(len(y))
        step[j] = FD_STEP * scale[j]
        jac[:, j] = (beat(y + step) - f0) / step[j]
    return jac


class _Shooting:
    """The quasi-Newton model of the residual r(y) = (F(y) - y) / scale, on the states
    that keep every invariant of the start: y = y_start + scale * (Q z).

    Q spans the (scaled) directions orthogonal to the invariants, so every start the
    search tries carries the start's blood volume exactly, as brute force's beats do. A
    beat keeps the invariants too, so the residual lies in Q's span as well: the model is
    the square A = Q^T (M - I) Q in z (M the monodromy, scaled), the given one's to begin
    with, corrected after every beat by Broyden's (good) secant update.
    """

    def __init__(self, model, beat_map, y, jac):
        self.scale = scale = state_scale(y)
        n = len(y)
        W = run_invariants(model, beat_map.c, y, beat_map.period) * scale[:, None]
        if W.shape[1]:
            full = np.linalg.qr(W, mode="complete")[0]
            self.Q = full[:, W.shape[1]:]
        else:
            self.Q = np.eye(n)
        m = jac * scale[None, :] / scale[:, None] - np.eye(n)
        self.A = self.Q.T @ m @ self.Q

    def residual(self, y, g):
        """The beat's residual, in z."""
        return self.Q.T @ ((g - y) / self.scale)

    def update(self, dz, dr):
        norm = float(dz @ dz)
        if norm > 0:
            self.A += np.outer(dr - self.A @ dz, dz) / norm

    def step(self, r):
        """The Newton step in z, and its size in y (relative, as ``relative_change``)."""
        try:
            dz = np.linalg.solve(self.A, -r)
        except np.linalg.LinAlgError:
            dz = None
        if dz is None or not np.all(np.isfinite(dz)):  # singular: the least-squares step
            dz = np.linalg.lstsq(self.A, -r, rcond=RCOND)[0]
        return dz, float(np.max(np.abs(self.Q @ dz)))

    def contraction(self) -> float:
        """The slowest mode's contraction a beat, as the model has it (on the invariants'
        complement: the conserved directions do not contract)."""
        m = self.A + np.eye(self.A.shape[0])
        return float(np.max(np.abs(np.linalg.eigvals(m)), initial=0.0))


def _newton(model, beat_map, y, tol, max_beats, progress, jac):
    """Quasi-Newton shooting on the beat map, safeguarded by a trust region.

    From the start, each beat's residual gives a Newton step through the model's Jacobian
    (:class:`_Shooting`, corrected by each beat's secant), held to REACH times the beat's
    change. A start whose beat does not change less than the one it came from means the
    step went beyond where the model holds (far from the periodic state the beat map is
    far from linear): its secant still corrects the model along that step, and a shorter
    step (at most SHRINK times the one rejected) is tried from the beat kept. After
    BACKTRACKS such steps in a row, or when the model shows no contracting periodic
    state, Anderson's search (:func:`_accelerated`, with its own start-up) takes over
    from the last beat kept. The first beat is coarse (``NEWTON_COARSE``'s first level) when
    it is far from the periodic state, its step correcting all but its own error; every beat
    after it runs at the run's own tolerance. Converged: the beat's change is below
    tol (1 - rho), rho the slowest contraction the model shows, and the Newton step (the
    model's distance to the periodic state) below tol.
    """
    shooting = _Shooting(model, beat_map, y, jac)
    if shooting.contraction() >= 1.0:  # no contracting periodic state in that model
        return _accelerated(model, beat_map, y, tol, max_beats, progress)
    scale = shooting.scale
    coarse = beat_map.levels(NEWTON_COARSE)
    final = len(coarse)
    level = 0  # index into coarse; final: the run's own tolerance
    base = None  # the last beat kept: (beat end, change)
    prev = None  # the last beat kept: (z, residual, level, its secant spans levels)
    z = np.zeros(shooting.Q.shape[1])  # y = y_start + scale * Q z
    y_start = y
    change = np.inf
    near = False  # the last step was small: this beat may well be the last
    size = np.inf  # the last step's size (relative, as relative_change)
    radius = np.inf  # the trust region: how far a step may reach (relative)
    rejected = 0  # steps rejected in a row
    while True:
        if beat_map.beats >= max_beats:
            raise _too_many(model, max_beats, change, tol)
        g, sol, change = _trial_beat(beat_map, y, level == final and near, coarse, level,
                                     progress, base is not None, change)
        r = None if g is None else shooting.residual(y, g)
        if base is not None and (g is None or change >= base[1]):
            # the step went beyond where the model holds: its secant corrects the model,
            # and a shorter one is tried from the beat kept
            rejected += 1
            if rejected > BACKTRACKS:  # a new search, watched from its own first beat
                beat_map.watch = _Progress(model, tol, max_beats)
                return _accelerated(model, beat_map, base[0], tol, max_beats, progress)
            if r is not None and (prev[2] == level or prev[3]):
                shooting.update(z - prev[0], r - prev[1])
            z, radius, change = prev[0], SHRINK * size, base[1]
            dz, size = shooting.step(prev[1])
        else:
            if (base is not None and rejected == 0
                    and (change < GOOD * base[1] or size >= radius)):
                # the model held that far (or the region held the step back): trust it more
                radius = max(radius, GROW * size)
            rejected = 0
            if prev is not None and (prev[2] == level or prev[3]):
                shooting.update(z - prev[0], r - prev[1])
            if level < final and change < TRUST * coarse[level][0]:
                level, prev = final, None  # within the coarse beat's own error: again, finer
                continue
            # a coarse beat kept makes a secant with the next, finer one too: its change is
            # above its error (TRUST), and the step from it far larger
            prev = (z, r, level, level < final)
            base = (g, change)
            dz, size = shooting.step(r)
            if (level == final and size < tol and change < tol
                    and (change < tol * (1.0 - RHO_MAX)  # then whatever the contraction
                         or change < tol * (1.0 - min(shooting.contraction(), RHO_MAX)))):
                return y, _sampled(beat_map, y, sol, change, progress), change
        reach = min(radius, REACH * change)
        if size > reach:
            dz, size = dz * (reach / size), reach
        while level < final and base[1] < coarse[level][1]:
            level += 1  # the coarsest level the change still to correct allows
        z = z + dz
        y = y_start + scale * (shooting.Q @ z)
        near = size < NEAR * tol
