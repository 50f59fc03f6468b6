"""A derived program frozen into what a run needs of it (:class:`~e2h_netlist.runtime.Runtime`).

This is the one place that reads a sympy :class:`~e2h_netlist.codegen.program.Program` to
make the runtime-only cache entry: the names, the checks by index, the breakpoints'
arithmetic as generated Python source (the function :mod:`e2h_netlist.events` evaluates,
``sympy.lambdify``'s own text), the switching functions' C source and CVODE's linear
solver for the Jacobian's pattern (choosing it takes scipy.sparse). It runs once per
netlist, on a cold compile; a cached one reads its result without importing sympy.
"""
from __future__ import annotations

import builtins
import inspect
from typing import TYPE_CHECKING, Any

import numpy as np

from . import events
from .integrators import cvode
from .runtime import MATH_NAMESPACE, FrozenBreaks, Knots, Runtime

if TYPE_CHECKING:  # annotations only
    from .codegen.program import Program


def runtime_of(prog: Program, with_events: bool = True) -> Runtime:
    """What a run needs of ``prog`` (:class:`Runtime`): its names, sizes and checks, and
    ``with_events``, its breakpoints as data and the C source of its switching functions
    (without: the layout of its functions alone, and the events left to the program)."""
    eq = prog.eq
    index = {sym: i for i, sym in enumerate(prog.c)}
    constant_checks = [(el, fname, index.get(expr), float(expr) if expr.is_number else None)
                       for el, fname, expr in prog.constant_checks]
    breaks, owners, switch_source, solver, band, modes = None, [], "", None, None, []
    if with_events:
        if eq.x:  # (a circuit without a state has nothing to integrate)
            solver = cvode.linear_solver(len(eq.x), prog.jac_rows, prog.jac_cols)
        if solver == cvode.BAND:
            band = cvode._band_order(len(eq.x), np.asarray(prog.jac_rows, dtype=np.int64),
                                     np.asarray(prog.jac_cols, dtype=np.int64))
        ev = events.collect(prog)
        symbols, f = ev.numeric()
        source, name = (inspect.getsource(f), f.__name__) if f is not None else (None, "")
        if all(s in index for s in symbols) and _runs_on_math(f):
            breaks = FrozenBreaks([Knots(tab.knots, tab.span, tab.wrap_jumps)
                                   for tab in ev.tables], len(ev.wraps), len(ev.times),
                                  len(ev.nested), source, name, [index[s] for s in symbols])
        owners, modes = list(ev.owners), list(ev.modes)
        switch_source = events.c_switch_source(prog, ev.switches) if ev.switches else ""
    return Runtime(eq.name, list(eq.states), list(eq.parameters), len(prog.c), prog.jac_rows,
                   prog.jac_cols, list(prog.output_names), list(prog.checks), constant_checks,
                   len(eq.blocks), breaks, owners, switch_source, solver, band, modes=modes)


def _runs_on_math(f: Any) -> bool:
    """Whether the generated function ``f`` (or None) reads no name but its arguments, the
    builtins and :data:`runtime.MATH_NAMESPACE`: then its source runs without sympy."""
    if f is None:
        return True
    known = set(MATH_NAMESPACE) | set(dir(builtins))

    def names(code: Any) -> set[str]:
        found = set(code.co_names)
        for const in code.co_consts:
            if inspect.iscode(const):
                found |= names(const)
        return found

    return names(f.__code__) <= known
