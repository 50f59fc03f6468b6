"""What every backend generates from: the equations split by what they depend on.

Work that depends on parameters only is done once per run (``constants``); what depends
on time and the state is done at every right-hand-side call. The straight-line program
of the derivation is inlined into expressions here, so that common-subexpression
elimination sees the whole right-hand side at once.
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
    # implicit clusters: (first index into z, residuals, Newton step and the residuals'
    # scales, in t, y, c, z)
    blocks: list[tuple[int, list[sp.Expr]]] = field(default_factory=list)
    guesses: list[list[sp.Expr]] = field(default_factory=list)  # each block's cold start

    @property
    def z(self) -> list[sp.Symbol]:
        """The unknowns of the implicit clusters: inputs of rhs, jac and outputs with them."""
        return self.eq.z


def _signed_infinity(expr: sp.Expr) -> sp.Expr:
    """sympy's complex infinity (1/0, where a slope regularised to 0 at a kink is inverted
    in an implicit cluster's Newton step or Jacobian) as the real one: no target prints zoo,
    and the branch that holds it is a degenerate point, where IEEE arithmetic gives inf."""
    return expr.xreplace({sp.zoo: sp.oo}) if expr.has(sp.zoo) else expr


def build(eq: Equations) -> Program:
    params = set(eq.p)
    constants, const_syms = [], set()
    value: dict[sp.Symbol, sp.Expr] = {}
    for sym, expr in eq.assignments:
        free = expr.free_symbols
        if free <= params | const_syms:
            constants.append((sym, expr))
            const_syms.add(sym)
            continue
        value[sym] = expr.xreplace(value)

    def inline(expr):
        return _signed_infinity(sp.sympify(expr).xreplace(value))

    rhs = [inline(r) for r in eq.rhs]
    blocks, first = [], 0
    for block in eq.blocks:
        local = dict(value)
        for sym, expr in block.step_assignments:
            local[sym] = expr.xreplace(local)
        blocks.append((first, [inline(g) for g in block.residuals]
                       + [_signed_infinity(sp.sympify(e).xreplace(local)) for e in block.step]
                       + [inline(e) for e in block.scales]))
        first += len(block.z)
    guesses = [[inline(g) for g in block.guess] for block in eq.blocks]
    for sym, expr in eq.jac_assignments:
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
        if e.free_symbols <= params | const_syms:  # checked once a run, on c
            constant_checks.append((el, fname, sp.sympify(e)))
            continue
        checks.append((el, fname, len(outputs)))
        names.append(f"{fname}[{el}]"), outputs.append(inline(e))
    initial = [sp.sympify(e) for e in eq.initial]
    return Program(eq, constants, c, rhs, rows, cols, jac_values, initial, names, outputs, checks,
                   constant_checks, blocks, guesses)
