"""The orifice: a one-way opening whose flow grows with the square root of the pressure drop.

Its law is a flow of the pressures (``Role.FLOW_LAW``), the hook that the resistance-based
kinds do not use: Bernoulli's law through a sharp-edged opening, Q = CQ sqrt(P(a) - P(b)),
closed when the pressure drop is not positive (an orifice valve). The derivation evaluates
it where both end pressures are known before its flow is needed (its two nodes in one pressure
group, e.g. two compliances to ground); elsewhere the analyser reports ``implicit-algebra``.
"""
from __future__ import annotations

import sympy as sp

from .base import TIME, ElementKind, Field, Role, Values


class Orifice(ElementKind):
    """Q = CQ sqrt(P(a) - P(b)) when P(a) > P(b), else no flow (an orifice valve)."""

    type = "orifice"
    role = Role.FLOW_LAW
    fields = {"CQ": Field(positive=True, depends=TIME,
                          dimension="volume/(time*pressure**(1/2))")}
    example = "outlet: {type: orifice, nodes: [tank, outflow], CQ: CQ}"

    def flow_of_pressures(self, f: Values, across: sp.Expr) -> sp.Expr:
        opened = sp.Gt(across, 0)
        # the drop where it is positive, 1 elsewhere: the generated code may take the square
        # root (and its derivative's 1/sqrt) before it knows the branch (common subexpressions
        # are computed first), so the root's argument must stay positive on both sides
        drop = sp.Abs(across) + sp.Piecewise((sp.Integer(0), opened), (sp.Integer(1), True))
        return sp.Piecewise((f["CQ"] * sp.sqrt(drop), opened), (sp.Integer(0), True))
