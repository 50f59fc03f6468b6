"""What a compiled model needs to run, without sympy: the runtime-only cache entry.

A derived :class:`~e2h_netlist.codegen.program.Program` is sympy from end to end, and
unpickling it means importing sympy (a third of a second) and rebuilding its trees (about
two seconds for a vessel tree of a thousand vessels). A run needs none of that: the
generated code does the arithmetic, and the rest is names, sizes and a few numbers. So
beside the program the compile cache keeps a :class:`Runtime` (``<netlist key>.runtime``):
the names of the states, parameters, constants and outputs, the Jacobian's pattern, the
checks as output indices, the breakpoints as data and the C source of the switching
functions. A cached compile and run of the C backend reads only this, the generated C
source and the library; the program itself is loaded (from the cache) when something asks
for it: ``Model.program``, the numpy backend, a failure message that needs the equations.

The breakpoint arithmetic (:func:`breakpoints`) lives here so that the collected events
(:mod:`e2h_netlist.events`, sympy) and their frozen form share it.
"""
from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import cache

RUNTIME_FORMAT = 3  # bumped when the fields below change meaning


@dataclass
class Knots:
    """A table's breakpoints: the knots where it is not smooth, its period (None: not
    periodic) and whether it jumps at its wrap."""

    knots: np.ndarray
    span: float | None
    wrap_jumps: bool = False


@dataclass
class FrozenBreaks:
    """:class:`events.Events`' breakpoints as data: each table's knots, how many wraps and
    time switches there are, and the arithmetic of their numbers (the linear arguments, the
    periods and offsets) as the Python source of ``values(c)`` that the events module
    evaluates itself (``sympy.lambdify`` with ``math``), read from the constants ``c`` at
    ``indices``."""

    tables: list[Knots]
    n_wraps: int
    n_times: int
    n_nested: int
    source: str | None  # "def <function>(args): ... return [...]", None: no numbers
    function: str  # the name the source defines
    indices: list[int]  # the positions in c of its argument's items
    _function: Any = field(default=None, repr=False, compare=False)
    _last: tuple | None = field(default=None, repr=False, compare=False)

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_function": None, "_last": None}

    def values(self, c: Sequence[float]) -> list[float]:
        if self.source is None:
            return []
        if self._function is None:
            namespace = dict(MATH_NAMESPACE)
            exec(compile(self.source, "<e2h breakpoints>", "exec"), namespace)  # noqa: S102
            self._function = namespace[self.function]
        key = tuple(float(c[i]) for i in self.indices)
        last = self._last  # read once: threads may share the entry
        if last is None or last[0] != key:  # one parameter set, many runs
            last = (key, [float(v) for v in self._function(list(key))])
            self._last = last
        return last[1]


# what sympy.lambdify(..., modules="math") puts into a generated function's namespace
MATH_NAMESPACE: dict[str, Any] = {"math": math, **{n: getattr(math, n) for n in dir(math)
                                                   if not n.startswith("_")}}


MAX_NESTED = 1000  # wraps of a wrapped time within one period of the inner one, at most


def breakpoints(tables: Sequence[Any], n_wraps: int, n_times: int, values: Sequence[float],
                t0: float, t1: float, period: float | None = None, n_nested: int = 0
                ) -> tuple[np.ndarray, np.ndarray]:
    """The breakpoints in (t0, t1), increasing, and whether the right-hand side may jump at
    each (True: restart there) or merely has a kink (a table knot, a period end).

    ``tables``: each with ``knots``, ``span`` and ``wrap_jumps`` (:class:`Knots`);
    ``values``: the numbers of the parameter set, in order: a and b of each table's argument
    a t + b, then a, b, the period T and the offset s of each wrap (a t + b = k T + s), then
    a, b and s of each time switch (a t + b = s); with the period ends k * ``period``."""
    values = iter(values)
    out, jumps = [], []

    def add(times, jump):
        out.append(np.asarray(times, dtype=float).ravel())
        jumps.append(np.full(out[-1].shape, jump))

    for tab in tables:
        a, b = next(values), next(values)
        if a == 0 or not (math.isfinite(a) and math.isfinite(b)):
            continue
        if tab.span is None:
            add((tab.knots - b) / a, False)
            continue
        lo, hi = sorted(((a * t0 + b), (a * t1 + b)))  # arg(t) = knot + k span
        first = math.floor((lo - tab.knots[0]) / tab.span) - 1
        last = math.ceil((hi - tab.knots[0]) / tab.span) + 1
        ks = np.arange(first, last + 1, dtype=float)
        knots = tab.knots[None, :] + ks[:, None] * tab.span
        jump = np.zeros(knots.shape, dtype=bool)
        jump[:, 0] = tab.wrap_jumps
        out.append((knots.ravel() - b) / a)
        jumps.append(jump.ravel())
    for _ in range(n_wraps):
        a, b, T, s = next(values), next(values), next(values), next(values)
        if a == 0 or not (T > 0 and math.isfinite(a * b * s)):
            continue
        add(lattice(a, b, T, s, t0, t1), True)
    for _ in range(n_nested):
        a, b, T1, alpha, beta, T2, s = (next(values) for _ in range(7))
        if a == 0 or alpha == 0 or not (T1 > 0 and T2 > 0 and
                                        math.isfinite(a * b * alpha * beta * s)):
            continue
        lo, hi = sorted((beta, alpha * T1 + beta))  # w over one period of v
        ks = np.arange(math.floor((lo - s) / T2), math.ceil((hi - s) / T2) + 1)
        vs = (ks * T2 + s - beta) / alpha
        for v in vs[(vs >= 0) & (vs < T1)][:MAX_NESTED]:
            add(lattice(a, b, T1, float(v), t0, t1), True)
    for _ in range(n_times):
        a, b, s = next(values), next(values), next(values)
        if a != 0 and math.isfinite(a * b * s):
            add([(s - b) / a], True)
    if period is not None and period > 0:
        add(lattice(1.0, 0.0, period, 0.0, t0, t1), False)
    if not out:
        return np.zeros(0), np.zeros(0, dtype=bool)
    t, jump = np.concatenate(out), np.concatenate(jumps)
    order = np.lexsort((~jump, t))  # by time, a jump first among equal times
    t, jump = t[order], jump[order]
    scale = max(abs(t0), abs(t1), t1 - t0)
    inside = (t > t0 + 1e-12 * scale) & (t < t1 - 1e-12 * scale)
    t, jump = t[inside], jump[inside]
    if len(t) > 1:  # the same time reached by two routes (rounded apart): one stop
        new = np.concatenate([[True], np.diff(t) > 1e-12 * scale])
        group = np.cumsum(new) - 1
        merged = np.zeros(int(group[-1]) + 1, dtype=bool)
        np.logical_or.at(merged, group, jump)
        t, jump = t[new], merged
    return t, jump


def lattice(a: float, b: float, T: float, s: float, t0: float, t1: float) -> np.ndarray:
    """The times t in [t0, t1] where a t + b = k T + s for an integer k."""
    lo, hi = sorted((a * t0 + b, a * t1 + b))
    ks = np.arange(math.floor((lo - s) / T) - 1, math.ceil((hi - s) / T) + 2, dtype=float)
    return (ks * T + s - b) / a


class Switches:
    """Compiled switching functions ``void e2h_<name>_switches(t, y, c, out)`` from their C
    source: ``pointer`` for the CVODE driver, ``n`` of them."""

    def __init__(self, name: str, source: str, n: int) -> None:
        path = cache.shared_library(source)
        self.library = ctypes.CDLL(str(path))
        f = getattr(self.library, f"e2h_{name}_switches")
        f.argtypes = [ctypes.c_double] + [ctypes.c_void_p] * 3
        f.restype = None
        self._f = f
        self.pointer = ctypes.cast(f, ctypes.c_void_p).value
        self.n = n

    def values(self, t: float, y: np.ndarray, c: np.ndarray) -> np.ndarray:
        """The switching functions at (t, y) under the constants c."""
        out = np.empty(max(self.n, 1))
        y = np.ascontiguousarray(y, dtype=float)
        c = np.ascontiguousarray(c, dtype=float)
        self._f(float(t), y.ctypes.data, c.ctypes.data, out.ctypes.data)
        return out[:self.n]


def settle_modes(model: Any, modes: Sequence[tuple[str, int, int, int]],
                 values_of: Callable[[float, np.ndarray, np.ndarray], Any], t: float,
                 y: np.ndarray, c: np.ndarray, located: Sequence[int] | None) -> bool:
    """Set the mode of every law locked to one (``ElementKind.modes``) for going on from
    (t, y), in ``c``, and its state, in ``y`` (both in place); whether anything changed.

    ``modes``: (element, index of its mode in c, of its state, of its switching function)
    for each; ``values_of(t, y, c)``: the switching functions' values; ``located``: the
    switching functions located at t (None: a run's start, the modes from the state alone).
    Each kind decides its next mode from its switching function's value in each of its
    modes (:meth:`ElementKind.next_mode`), in the order of the elements, each seeing the
    modes decided before it."""
    changed = False
    found = set() if located is None else {int(i) for i in located}
    for name, ci, si, gi in modes:
        kind = model.netlist.elements[name].kind
        mode = int(round(c[ci]))
        trial = np.array(c, dtype=float)
        values = []
        for k in range(len(kind.modes)):
            trial[ci] = k
            values.append(float(np.asarray(values_of(t, y, trial), dtype=float)[gi]))
        new = kind.next_mode(None if located is None else mode, values, gi in found)
        x = kind.mode_state(new, float(y[si]))
        if new != mode or x != y[si]:
            changed = True
        c[ci], y[si] = float(new), x
    return changed


@dataclass
class SwitchNames:
    """What a run reads of the collected events besides the breakpoints: the element (or
    signal) of each switching function; ``switches`` has one entry per function."""

    switches: list[int]
    owners: list[str]
    # laws locked to a mode: (element, index of its mode in c, of its state, of its switch)
    modes: list[tuple[str, int, int, int]] = field(default_factory=list)


class ReadyEvents:
    """A model's events from its :class:`Runtime`, in the shape of
    :class:`events.ModelEvents` (``events``, ``c``, ``python``, :meth:`breakpoints`).

    ``python`` (the switching functions for scipy's path) is made from the program when a
    scipy run asks for it (``python_of``)."""

    def __init__(self, rt: Runtime, compiled: bool, python_of: Callable[[], Any]) -> None:
        self.events = SwitchNames(list(range(len(rt.owners))), list(rt.owners),
                                  [tuple(m) for m in rt.modes])
        self.c = Switches(rt.name, rt.switch_source, len(rt.owners)) \
            if compiled and rt.owners else None
        self._python_of = python_of
        self._python: Any = None
        self._breaks = rt.breaks

    @property
    def python(self) -> Any:
        if self._python is None and self.events.owners:
            self._python = self._python_of()
        return self._python

    def breakpoints(self, model: Any, c: np.ndarray, t0: float, t1: float,
                    values: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        period = model.netlist.period_value(values if values is not None else model.parameters)
        b = self._breaks
        return breakpoints(b.tables, b.n_wraps, b.n_times, b.values(c), t0, t1, period,
                           n_nested=b.n_nested)


@dataclass
class Runtime:
    """Everything of a program that a run reads, by name and index (no sympy object)."""

    name: str
    states: list[str]
    parameters: list[str]
    n_constants: int  # parameters, then the derived constants
    jac_rows: np.ndarray
    jac_cols: np.ndarray
    output_names: list[str]
    checks: list[tuple[str, str, int]]  # (element, field, output index) that stay > 0
    # (element, field, index into c, number) of the positive fields the parameters fix:
    # one of the constants c, or a number, or (both None) an expression of c, evaluated on
    # the program
    constant_checks: list[tuple[str, str, int | None, float | None]]
    n_blocks: int  # implicit clusters (their Newton iteration runs inside the code)
    breaks: FrozenBreaks | None  # None: the events are collected from the program
    owners: list[str] = field(default_factory=list)  # of each switching function
    switch_source: str = ""  # their C source (events.c_switch_source)
    # CVODE's linear solver for the Jacobian's pattern (cvode.linear_solver), None: not chosen;
    # for the band solver, the states' ordering and bandwidths (cvode._band_order's)
    linear_solver: int | None = None
    band_order: tuple | None = None
    # laws locked to a mode: (element, index of its mode in c, of its state, of its switch)
    modes: list[tuple[str, int, int, int]] = field(default_factory=list)
    format: int = RUNTIME_FORMAT

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_outputs(self) -> int:
        return len(self.output_names)
