"""Where a circuit's right-hand side is not smooth: breakpoints and switching functions.

Real 0D models are non-smooth everywhere: measured inflows are tables (a kink at every
sample), valves open and close, ``where``, ``min``, ``max``, ``abs`` and ``starling_tube``
switch between laws, ``t % T`` wraps around. An integrator that steps across such a point
pays for it with many rejected steps, or worse, with an error it does not see (a valve's
switch stepped over, not found). So every such point is found, the integration stops there,
and goes on from the other side (restarted at order one where the right-hand side jumps):

- **Breakpoints**, known before the run from the parameters alone: the knots of every
  table (periodic ones repeated, phase-locked to their first time), the wraps of every
  ``u % T`` with u linear in t, and the switches of conditions on time alone (``t % Tc <
  Ts`` switches at k Tc + Ts). They are kept as data of the program (:class:`Events`:
  expressions of the run-time constants) and turned into times per parameter set by
  :meth:`Events.breakpoints`. The integrators stop exactly there (CVODE's stop time, one
  scipy run per piece) and restart cleanly.
- **Switching functions**, the conditions that depend on the state (a valve's pressure
  across, the argument of ``abs``, the difference of ``max``'s arguments): each is the
  difference of a comparison's two sides, so its sign change is the switch. CVODE's
  rootfinding (or scipy's events) locates each one and the run restarts there. A condition
  on time alone that is not of the simple forms above is a switching function too.

- **Modes**: a law locked to a discrete mode between events (an inertial valve, open or
  closed: ``ElementKind.modes``, ``Equations.modes``) reads its mode as a run-time
  constant; its switching function in that mode is one of the above, and the integrators
  set the mode (``runtime.settle_modes``) at every start and restart (docs/events.md).

Every comparison lives in a ``Piecewise`` condition (:mod:`e2h_netlist.symbolic` turns
every non-smooth function of the expression language into one), so this module finds them
all by walking the right-hand side; the element kinds need not be asked.

Chattering (a switch that would flip back and forth without end, e.g. an ideal valve held
at zero pressure across) is detected by the CVODE driver: a switching function that changes
sign ``CHATTER_ROOTS`` times in a row, each within a tiny span of time of the last, is
masked until the next breakpoint, the solver stepping over it with its error control as
without events (see ``integrators/cvode_driver.c``); the scipy path stops locating a
switch after as many such sign changes. Either way the run ends, and ``stats`` counts it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp
from sympy.core.function import ArgumentIndexError

from . import runtime, symbolic
from .codegen import c_backend
from .codegen.c_templates import C_PRELUDE
from .codegen.numpy_backend import table_function
from .codegen.program import Program

SLOPE_TOLERANCE = 1e-12  # a table knot where the slope changes by less (relative) is no kink


@dataclass(frozen=True)
class Linear:
    """u = a t + b, a and b expressions of the run-time constants."""

    a: sp.Expr
    b: sp.Expr


@dataclass
class TableKnots:
    knots: np.ndarray  # the table's times where it is not smooth
    span: float | None  # its period (periodic tables), else None
    arg: Linear  # the table is read at arg(t)
    wrap_jumps: bool = False  # a periodic table whose last value is not its first


@dataclass
class Wrap:
    """u % T wraps around (u = arg(t)) where u = k T + offset, for every integer k."""

    arg: Linear
    period: sp.Expr
    offset: sp.Expr = sp.Integer(0)


@dataclass
class NestedWrap:
    """w % T2 with w = alpha v + beta and v = arg(t) % T1 (``((t % T) - s) % T``, a shifted
    activation): besides v's own wraps it wraps where w = k T2 + offset, that is where v
    takes the values (k T2 + offset - beta) / alpha in [0, T1), once in each of v's periods."""

    arg: Linear
    inner: sp.Expr  # T1
    alpha: sp.Expr
    beta: sp.Expr
    period: sp.Expr  # T2
    offset: sp.Expr = sp.Integer(0)


@dataclass
class Events:
    tables: list[TableKnots] = field(default_factory=list)
    wraps: list[Wrap] = field(default_factory=list)  # wraps and switches on time alone
    nested: list[NestedWrap] = field(default_factory=list)  # likewise, of a wrapped time
    times: list[tuple[Linear, sp.Expr]] = field(default_factory=list)  # a t + b = s
    switches: list[sp.Expr] = field(default_factory=list)  # g(t, y, c): a sign change each
    owners: list[str] = field(default_factory=list)  # the element (or signal) of each
    # laws locked to a mode: (element, index of its mode in c, of its state, of its switch)
    modes: list[tuple[str, int, int, int]] = field(default_factory=list)
    _numeric: object = None
    _last: tuple | None = None  # (constants, values) of the last parameter set

    @property
    def smooth(self) -> bool:
        return not (self.tables or self.wraps or self.nested or self.times or self.switches)

    def numeric(self) -> tuple[list, Any]:
        """(symbols, f): f([values of symbols]) is the list of the breakpoints' numbers, in
        the order :func:`runtime.breakpoints` reads them (f is None when there are none)."""
        if self._numeric is None:
            exprs = []
            for tab in self.tables:
                exprs += [tab.arg.a, tab.arg.b]
            for w in self.wraps:
                exprs += [w.arg.a, w.arg.b, w.period, w.offset]
            for w in self.nested:
                exprs += [w.arg.a, w.arg.b, w.inner, w.alpha, w.beta, w.period, w.offset]
            for lin, s in self.times:
                exprs += [lin.a, lin.b, s]
            symbols = sorted(set().union(*(sp.sympify(e).free_symbols for e in exprs)),
                             key=lambda s: s.name) if exprs else []
            f = sp.lambdify([symbols], exprs, modules="math") if exprs else None
            self._numeric = (symbols, f)
        return self._numeric

    def _values(self, c):
        symbols, f = self.numeric()
        if f is None:
            return []
        key = tuple(c[s] for s in symbols)
        last = self._last  # read once: threads may share the events
        if last is None or last[0] != key:  # one parameter set, many runs
            last = (key, [float(v) for v in f(list(key))])
            self._last = last
        return last[1]

    def breakpoints(self, c_by_symbol: dict, t0: float, t1: float,
                    period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The breakpoints in (t0, t1), increasing, for the run-time constants given as
        {symbol: value} (:meth:`Model.resolve`'s ``c`` by ``Program.c``), with the period
        ends k * period when a period is given; and whether the right-hand side may jump
        at each (True: restart there) or merely has a kink (a table knot, a period end)."""
        return runtime.breakpoints(self.tables, len(self.wraps), len(self.times),
                                   self._values(c_by_symbol), t0, t1, period,
                                   n_nested=len(self.nested))


def _linear(u, t, states) -> Linear | None:
    u = sp.sympify(u)
    if u.free_symbols & states:
        return None
    a = sp.diff(u, t)
    if a.free_symbols & ({t} | states) or a.has(symbolic.FlooredMod, symbolic.Table):
        return None
    b = sp.expand(u - a * t)
    if t in b.free_symbols or b.has(symbolic.FlooredMod, symbolic.Table):
        return None
    return Linear(a, b)


def _kinks(ts, vs, periodic):
    """The knots of a piecewise-linear table where it is not smooth."""
    ts, vs = np.asarray(ts, dtype=float), np.asarray(vs, dtype=float)
    slopes = np.diff(vs) / np.diff(ts)
    scale = max(float(np.max(np.abs(slopes))), 1e-300)
    change = np.abs(np.diff(slopes)) > SLOPE_TOLERANCE * scale
    keep = np.concatenate([[True], change, [True]])
    if periodic:  # the wrap: a jump, or a kink between the last and the first slope
        smooth = vs[0] == vs[-1] and abs(slopes[-1] - slopes[0]) <= SLOPE_TOLERANCE * scale
        keep[0] = keep[-1] = not smooth
        if not keep.any():
            return np.zeros(0)
        return ts[keep][:-1] if keep[-1] else ts[keep]
    return ts[keep]


def _affine(e, u, t, states):
    """(alpha, beta) with e = alpha u + beta, both free of t, u and the states; or None."""
    if (e.free_symbols & ({t} | states)) or e.has(symbolic.Table, symbolic.FlooredMod):
        return None
    alpha = sp.diff(e, u)
    if u in alpha.free_symbols or alpha == 0:
        return None
    beta = sp.expand(e - alpha * u)
    return None if u in beta.free_symbols else (alpha, beta)


def _wrap_of(m, t, states, offset=sp.Integer(0)) -> Wrap | NestedWrap | None:
    """Where ``m`` (a FlooredMod) reaches ``offset`` (0: its wraps): u % T with u linear in
    t, or u = alpha (v % T1) + beta with v linear in t; None for any other form."""
    arg, T = m.args
    if T.free_symbols & ({t} | states) or T.has(symbolic.FlooredMod, symbolic.Table):
        return None
    lin = _linear(arg, t, states)
    if lin is not None:
        return Wrap(lin, T, offset)
    inner = list(arg.atoms(symbolic.FlooredMod))
    if len(inner) != 1:  # none, two, or nested deeper: located as roots if compared
        return None
    v = inner[0]
    vlin = _linear(v.args[0], t, states)
    T1 = v.args[1]
    if vlin is None or T1.free_symbols & ({t} | states) or T1.has(symbolic.FlooredMod):
        return None
    u = sp.Dummy("u")
    coeffs = _affine(arg.xreplace({v: u}), u, t, states)
    return None if coeffs is None else NestedWrap(vlin, T1, *coeffs, T, offset)


def _time_switch(d, t, states, events: Events) -> bool:
    """Record d(t) = 0 (d of time and constants) as breakpoints if it has a simple form:
    alpha u + beta with u = t, u = (a t + b) % T or u = (alpha' ((a t + b) % T') + beta') % T,
    alpha and beta constants."""
    mods = d.atoms(symbolic.FlooredMod)
    outer = [m for m in mods if not any(m in o.args[0].atoms(symbolic.FlooredMod)
                                        for o in mods if o != m)]
    if len(outer) > 1:
        return False
    u = sp.Dummy("u")
    e = d.xreplace({outer[0]: u}) if outer else d.xreplace({t: u})
    coeffs = _affine(e, u, t, states)
    if coeffs is None:
        return False
    alpha, beta = coeffs
    s = -beta / alpha
    if not outer:
        events.times.append((Linear(sp.Integer(1), sp.Integer(0)), s))
        return True
    w = _wrap_of(outer[0], t, states, s)
    if w is None:
        return False
    (events.wraps if isinstance(w, Wrap) else events.nested).append(w)
    return True


def _canonical(d):
    d = sp.expand(d) if d.is_Add else d
    return -d if d.could_extract_minus_sign() else d


def collect(prog: Program) -> Events:
    """The breakpoints and switching functions of a program's right-hand side.

    The comparisons are read from the derivation's assignments, before they are inlined
    into the right-hand side: there a valve's pressure across is one expression (with the
    activation's ``where`` inside it), where the inlined form would hold a copy of it for
    each branch of every ``Piecewise`` it contains, each a spurious switch.
    """
    eq = prog.eq
    t, states = eq.t, set(eq.x)
    params = set(eq.p)
    defined = {}
    constant = set(params)
    for sym, expr in eq.assignments:
        if expr.free_symbols <= constant:
            constant.add(sym)  # a run-time constant of the program: stays a symbol
        else:
            defined[sym] = expr
    inlined: dict = {}

    def inline(expr):
        expr = sp.sympify(expr)
        todo = [s for s in expr.free_symbols if s in defined]
        if not todo:
            return expr
        return expr.xreplace({s: inline_symbol(s) for s in todo})

    def inline_symbol(sym):
        if sym not in inlined:
            inlined[sym] = inline(defined[sym])
        return inlined[sym]

    known = {t} | states | set(prog.c)
    events = Events()
    exprs = [(sym.name, sp.sympify(e)) for sym, e in eq.assignments]
    exprs += [(name, sp.sympify(e)) for name, e in zip(eq.states, eq.rhs)]
    tables_seen, wraps_seen, switches_seen, slopes_seen = set(), set(), set(), set()
    for owner, e in exprs:
        for tab in e.atoms(symbolic.Table):
            key = (int(tab.args[0]), tab.args[1])
            if key in tables_seen:
                continue
            tables_seen.add(key)
            lin = _linear(inline(tab.args[1]), t, states)
            ts, vs, periodic = eq.tables[key[0]]
            knots = _kinks(ts, vs, periodic)
            if lin is None or not len(knots):
                continue  # read at a state (no signal is: signals depend on time only)
            events.tables.append(TableKnots(
                knots, float(ts[-1] - ts[0]) if periodic else None, lin,
                bool(periodic and ts[0] in knots and vs[0] != vs[-1])))
        for m in e.atoms(symbolic.FlooredMod):
            m = inline(m)
            if m in wraps_seen:
                continue
            wraps_seen.add(m)
            w = _wrap_of(m, t, states)
            if w is not None:
                (events.wraps if isinstance(w, Wrap) else events.nested).append(w)
        sides = [rel.lhs - rel.rhs for rel in e.atoms(sp.core.relational.Relational)
                 if isinstance(rel, (sp.Gt, sp.Ge, sp.Lt, sp.Le))]
        for f in e.atoms(sp.Function):
            if f not in slopes_seen:
                slopes_seen.add(f)
                sides += _unbounded_slopes(f)
        for side in sides:
            d = _canonical(inline(side))
            if d in switches_seen or d.is_number:
                continue
            if not d.free_symbols <= known:  # of an implicit unknown solved inside the
                continue  # right-hand side (a Newton cluster): stepped over, as before
            switches_seen.add(d)
            if not (d.free_symbols & states) and _time_switch(d, t, states, events):
                continue
            events.switches.append(d)
            # the derivation names its quantities Q_<element>, G_<element>, sig_<signal> ...
            events.owners.append(owner.partition("_")[2] or owner)
    for name, mode, state, switch, _ in eq.modes:  # each kind says where its mode may change
        events.modes.append((name, prog.c.index(mode), state, len(events.switches)))
        events.switches.append(inline(switch))
        events.owners.append(name)
    return events


def _unbounded_slopes(f: sp.Expr) -> list[sp.Expr]:
    """The switching functions of a function of the derivation whose slope is unbounded
    where an argument's ``Abs`` inside it is 0 (a stenosis without linear loss: its flow is
    sign(dp) sqrt(|dp| / S), its slope 1 / sqrt(4 S |dp|)).

    Such a point is no switch of the law's value, but no step may straddle it: a tank that
    drains through it reaches dp = 0 in finite time, and an implicit step that lands a
    little beside it oscillates about it (Newton's iteration on a square root maps x to
    -x), which CVODE's error test sees as noise of the step's own size, so that its steps
    stay tiny thereafter. Located as a root, the run restarts on dp = 0 and goes on with
    steps of the solution's scale. Where the slope there depends on parameters, the
    function is dp while that slope is unbounded and 1 (no switch) else."""
    if isinstance(f, (sp.Piecewise, sp.Abs, symbolic.Table, symbolic.FlooredMod)):
        return []
    out = []
    for i in range(1, len(f.args) + 1):
        try:
            slope = f.fdiff(i)
        except (NotImplementedError, ArgumentIndexError, TypeError, ValueError):
            continue
        for a in sp.sympify(slope).atoms(sp.Abs):
            at = slope.xreplace({a: sp.Integer(0)})
            if at.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
                out.append(a.args[0])
            elif not at.is_number:
                out.append(sp.Piecewise((a.args[0], sp.Eq(1 / at, 0)), (sp.Integer(1), True)))
    return out


# --- the switching functions, compiled ---------------------------------------------------
def c_switch_source(prog: Program, switches: list[sp.Expr]) -> str:
    """A C source of ``void e2h_<name>_switches(t, y, c, out)``: out[i] = switches[i], with
    the tables and helpers it may need, printed as the circuit's own source is. A library
    of its own beside the circuit's, so that the generated solver (``e2h-compile``) stays
    what it is."""
    name = prog.eq.name
    gen = c_backend.CGenerator(prog)
    body = gen.assignments(list(switches), "out[{}]".format,
                           [f"switch {i}" for i in range(len(switches))])
    parts = [f"/* the switching functions of the netlist \"{name}\" (e2h_netlist.events) */",
             C_PRELUDE.format(math_macros=c_backend._math_macros()), *gen.tables(),
             gen.function(f"void e2h_{name}_switches(double t, const double *y, "
                          "const double *c, double *out)", ["t", "y", "c", "out"], body)]
    return "\n".join(parts)


class CSwitches(runtime.Switches):
    """The compiled switching functions: ``pointer`` for the CVODE driver, ``n`` of them."""

    def __init__(self, prog: Program, switches: list[sp.Expr]) -> None:
        super().__init__(prog.eq.name, c_switch_source(prog, switches), len(switches))


def numpy_switches(prog: Program, switches: list[sp.Expr]) -> Any:
    """The switching functions as one Python callable g(t, y, c) -> list (scipy's events)."""
    eq = prog.eq
    tables = {f"table_{i}": table_function(*tab, vectorised=False)
              for i, tab in enumerate(eq.tables)}
    return sp.lambdify([eq.t, list(eq.x), prog.c], list(switches), modules=[tables, "math"],
                       cse=True)


@dataclass
class ModelEvents:
    """A compiled model's events: the collected :class:`Events`, and its switching
    functions compiled for the model's backend (``c``: a :class:`CSwitches`, else None;
    ``python``: g(t, y, c) for scipy)."""

    events: Events
    c: CSwitches | None
    python: object

    def breakpoints(self, model: Any, c: np.ndarray, t0: float, t1: float,
                    values: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        period = model.netlist.period_value(values if values is not None else model.parameters)
        return self.events.breakpoints(dict(zip(model.program.c, c)), t0, t1, period)


def of(model: Any) -> ModelEvents:
    """The events of a model, collected (and compiled) on first use."""
    found = getattr(model, "_events", None)
    if found is None:
        ev = collect(model.program)
        compiled = None
        if ev.switches and getattr(model.functions, "rhs_pointer", None) is not None:
            compiled = CSwitches(model.program, ev.switches)
        python = numpy_switches(model.program, ev.switches) if ev.switches else None
        found = model._events = ModelEvents(ev, compiled, python)
    return found
