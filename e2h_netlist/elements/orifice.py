"""The orifice: a one-way opening whose flow grows with the square root of the pressure drop.

Its law is a flow of the pressures (``Role.FLOW_LAW``), the hook that the resistance-based
kinds do not use: Bernoulli's law through a sharp-edged opening, Q = CQ sqrt(P(a) - P(b)),
closed when the pressure drop is not positive (an orifice valve). Where both end pressures
are known before its flow is needed (its two nodes in one pressure group, e.g. two
compliances to ground) the flow is explicit; into a compliance-free node it joins that
node's implicit algebra, solved by Newton's method.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import TIME, ElementKind, Field, Role, Values

if TYPE_CHECKING:  # annotations only: the law builds sympy, the module needs none
    import sympy as sp


class Orifice(ElementKind):
    """Q = CQ sqrt(P(a) - P(b)) when P(a) > P(b), else no flow (an orifice valve)."""

    type = "orifice"
    role = Role.FLOW_LAW
    fields = {"CQ": Field(positive=True, depends=TIME,
                          dimension="volume/(time*pressure**(1/2))")}
    example = "outlet: {type: orifice, nodes: [tank, outflow], CQ: CQ}"

    def flow_of_pressures(self, f: Values, across: sp.Expr) -> sp.Expr:
        # the root of the drop where it is positive: its argument never leaves the root's
        # domain, and the slope's infinity at the kink is regularised where the Jacobian is
        # derived (equations._regularised), not here
        import sympy as sp

        from .. import symbolic

        return f["CQ"] * sp.sqrt(symbolic.maximum(across, sp.Integer(0)))
