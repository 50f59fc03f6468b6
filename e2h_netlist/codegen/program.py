"""What every backend generates from: the equations split by what they depend on.

Work that depends on parameters only is done once per run (``constants``); what depends
on time and the state is done at every right-hand-side call. The straight-line program
of the derivation is inlined into expressions here, so that common-subexpression
elimination sees the whole right-hand side at once.

A big circuit (``STRAIGHT_FROM`` assignments or more: vessel trees of a few hundred
vessels) keeps the derivation's straight line instead (``Program.steps``): inlining and
then finding the common subexpressions again costs sympy time that grows faster than the
circuit, for a program whose sharing the derivation already made explicit. Its right-hand
side, Jacobian and outputs are then expressions of the steps, and the backends print the
steps as they are (:mod:`.straight`); :func:`inlined` gives the other form when a printer
needs it (the standalone module).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..equations import Equations


@dataclass
class Program:
    eq: Equations
    constants: list[tuple[sp.Symbol, sp.Expr]]  # in parameters (and earlier constants)
    c: list[sp.Symbol]  # run-time inputs: parameters, then constants
    rhs: list[sp.Expr]
    jac_rows: np.ndarray
    jac_cols: np.ndarray
    jac_values: list[sp.Expr]
    initial: list[sp.Expr]  # in c
    output_names: list[str]  # "P[node]", "Q[element]", "V[element]", "R[element]"
    outputs: list[sp.Expr]
    checks: list[tuple[str, str, int]]  # (element, field, output index) that must stay > 0
    # (element, field, expression in c) of the fields that must be > 0 and that the
    # parameters alone fix, however the netlist spells them ("1 + t - t" is one)
    constant_checks: list[tuple[str, str, sp.Expr]] = field(default_factory=list)
    # the straight line (symbol, expression) of what depends on time or the state, in
    # order, when the expressions above are written in its symbols (a big circuit); None
    # when they are inlined
    steps: list[tuple[sp.Symbol, sp.Expr]] | None = None


# Assignments from which the derivation's straight line is kept rather than inlined: five
# times the biggest shipped circuit (Eye2Heart: 97), below a tree of 255 vessels (1151)
STRAIGHT_FROM = 500


def inlined(prog: Program) -> Program:
    """``prog`` with its expressions inlined (itself when they are)."""
    return prog if prog.steps is None else build(prog.eq, straight=False)


def build(eq: Equations, straight: bool | None = None) -> Program:
    """The program of ``eq``; ``straight`` keeps the straight line (default: for a big one)."""
    if straight is None:
        straight = len(eq.assignments) >= STRAIGHT_FROM
    params = set(eq.p)
    constants, const_syms = [], set()
    known = set(params)  # parameters and the constants so far (one set, not a union a step)
    value: dict[sp.Symbol, sp.Expr] = {}
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    for sym, expr in eq.assignments:
        free = expr.free_symbols
        if free <= known:
            constants.append((sym, expr))
            const_syms.add(sym)
            known.add(sym)
            continue
        if straight:
            steps.append((sym, expr))
        else:
            value[sym] = expr.xreplace(value)

    def inline(expr):
        return sp.sympify(expr) if straight else sp.sympify(expr).xreplace(value)

    rhs = [inline(r) for r in eq.rhs]
    entries = sorted(eq.jacobian)
    jac_values = [inline(eq.jacobian[k]) for k in entries]
    rows = np.array([i for i, _ in entries], dtype=np.intp)
    cols = np.array([j for _, j in entries], dtype=np.intp)
    c = list(eq.p) + [s for s, _ in constants]

    names, outputs = [], []
    for node, e in eq.pressures.items():
        names.append(f"P[{node}]"), outputs.append(inline(e))
    for el, e in eq.flows.items():
        names.append(f"Q[{el}]"), outputs.append(inline(e))
    for el, e in eq.volumes.items():
        names.append(f"V[{el}]"), outputs.append(inline(e))
    checks, constant_checks = [], []
    for el, fname, e in eq.positive:
        if e.free_symbols <= known:  # checked once a run, on c
            constant_checks.append((el, fname, sp.sympify(e)))
            continue
        checks.append((el, fname, len(outputs)))
        names.append(f"{fname}[{el}]"), outputs.append(inline(e))
    initial = [sp.sympify(e) for e in eq.initial]
    return Program(eq, constants, c, rhs, rows, cols, jac_values, initial, names, outputs, checks,
                   constant_checks, steps if straight else None)
