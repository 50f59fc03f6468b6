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
needs it (the standalone module). Implicit clusters take this path too: each cluster's
Newton step is a step of the line where its residuals are complete, so a big tree with a
stenosis at every junction costs its compile about what the plain tree does, where
inlining every cluster's step and finding its common subexpressions took minutes.
"""
from __future__ import annotations

import functools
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
    # implicit clusters: (first index into z, residuals, Newton step and the residuals'
    # scales, in t, y, c, z)
    blocks: list[tuple[int, list[sp.Expr]]] = field(default_factory=list)
    guesses: list[list[sp.Expr]] = field(default_factory=list)  # each block's cold start
    # the straight line (symbol, expression) of what depends on time, the state or the
    # clusters' unknowns, in order, when the expressions above are written in its symbols
    # (a big circuit, its clusters' Newton steps included); None when they are inlined
    steps: list[tuple[sp.Symbol, sp.Expr]] | None = None

    @property
    def z(self) -> list[sp.Symbol]:
        """The unknowns of the implicit clusters: inputs of rhs, jac and outputs with them."""
        return self.eq.z

    def __getstate__(self) -> dict:
        """What is pickled (the compile cache keeps programs): not the indexes below."""
        return {k: v for k, v in self.__dict__.items() if k not in _INDEXES}

    @functools.cached_property
    def step_index(self) -> dict[sp.Symbol, int]:
        """Where each symbol of the straight line is assigned in :attr:`steps`."""
        return {sym: k for k, (sym, _) in enumerate(self.steps or ())}

    @functools.cached_property
    def step_uses(self) -> list[list[int]]:
        """The steps each step uses, by their indexes in :attr:`steps`."""
        at = self.step_index
        return [[at[s] for s in expr.free_symbols if s in at] for _, expr in self.steps or ()]

    @functools.cached_property
    def input_names(self) -> dict[sp.Symbol, str]:
        """The printed name of every input of the functions at (t, y): ``t``, ``y[i]``,
        ``c[i]`` and the clusters' unknowns ``z[i]``, whatever the user called them."""
        names = {self.eq.t: "t"}
        names.update({x: f"y[{i}]" for i, x in enumerate(self.eq.x)})
        names.update({s: f"c[{i}]" for i, s in enumerate(self.c)})
        names.update({z: f"z[{i}]" for i, z in enumerate(self.z)})
        return names


_INDEXES = ("step_index", "step_uses", "input_names")  # Program's cached properties


def _signed_infinity(expr: sp.Expr) -> sp.Expr:
    """sympy's complex infinity (1/0, where a slope regularised to 0 at a kink is inverted
    in an implicit cluster's Newton step or Jacobian) as the real one: no target prints zoo,
    and the branch that holds it is a degenerate point, where IEEE arithmetic gives inf."""
    return expr.xreplace({sp.zoo: sp.oo}) if expr.has(sp.zoo) else expr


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
    # a law's slopes follow it; a straight line holds each cluster's Newton step where its
    # residuals are complete
    after = {n: list(assigned) for n, assigned in eq.slopes.items()}
    if straight:
        for block in eq.blocks:
            after.setdefault(block.end, []).extend(block.step_assignments)
    for n, (sym, expr) in enumerate(eq.assignments, start=1):
        for sym, expr in [(sym, expr), *after.get(n, ())]:
            free = expr.free_symbols
            if free <= known:
                constants.append((sym, expr))
                const_syms.add(sym)
                known.add(sym)
            elif straight:
                steps.append((sym, _signed_infinity(expr)))
            else:
                value[sym] = expr.xreplace(value)

    def inline(expr):
        return _signed_infinity(sp.sympify(expr) if straight else sp.sympify(expr).xreplace(value))

    rhs = [inline(r) for r in eq.rhs]
    blocks, first = [], 0
    for block in eq.blocks:
        if straight:  # the Newton step's assignments are steps
            step = [inline(e) for e in block.step]
        else:
            local = dict(value)
            for sym, expr in block.step_assignments:
                local[sym] = expr.xreplace(local)
            step = [_signed_infinity(sp.sympify(e).xreplace(local)) for e in block.step]
        blocks.append((first, [inline(g) for g in block.residuals] + step
                       + [inline(e) for e in block.scales]))
        first += len(block.z)
    guesses = [[inline(g) for g in block.guess] for block in eq.blocks]
    for sym, expr in eq.jac_assignments:
        if straight:
            steps.append((sym, _signed_infinity(expr)))
        else:
            value[sym] = expr.xreplace(value)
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
    for name, e in eq.bound_outputs.items():
        names.append(name), outputs.append(inline(e))
    checks, constant_checks = [], []
    for el, fname, e in eq.positive:
        if e.free_symbols <= known:  # checked once a run, on c
            constant_checks.append((el, fname, sp.sympify(e)))
            continue
        checks.append((el, fname, len(outputs)))
        names.append(f"{fname}[{el}]"), outputs.append(inline(e))
    initial = [sp.sympify(e) for e in eq.initial]
    return Program(eq, constants, c, rhs, rows, cols, jac_values, initial, names, outputs, checks,
                   constant_checks, blocks, guesses, steps if straight else None)
