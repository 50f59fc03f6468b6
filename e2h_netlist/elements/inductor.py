"""The inductor: the inertia of blood, whose state is the flow through it."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import ElementKind, Field, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class Inductor(ElementKind):
    """L dQ/dt = P(a) - P(b). The state is the flow."""

    type = "inductor"
    role = Role.FLOW
    state = "flow"
    fields = {"L": Field(positive=True, dimension="pressure*time**2/volume"),
              "q0": Field(required=False, default=0.0, dimension="volume/time")}
    initial_field = "q0"
    can_be_driven = True
    example = "Lp: {type: inductor, nodes: [p, q], L: L, q0: 0}"

    def flow(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return x

    def derivative(self, f: Values, x: sp.Expr, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        return across / f["L"]

    def driven(self, f: Values, rate: sp.Expr) -> sp.Expr:
        return f["L"] * rate
