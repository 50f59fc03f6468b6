"""The capacitor: a compliance whose state is the pressure across it."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import ElementKind, Field, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class Capacitor(ElementKind):
    """C d(P(a) - P(b))/dt = Q. The state is the pressure across; volume = C (P(a) - P(b))."""

    type = "capacitor"
    role = Role.PRESSURE
    state = "pressure"
    fields = {"C": Field(positive=True, dimension="volume/pressure"),
              "p0": Field(required=False, default=0.0, dimension="pressure")}
    initial_field = "p0"
    can_be_driven = True
    example = "Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 80}"

    def pressure_across(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return x

    def derivative(self, f: Values, x: sp.Expr, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        return flow / f["C"]

    def driven(self, f: Values, rate: sp.Expr) -> sp.Expr:
        return f["C"] * rate

    def volume(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return f["C"] * x
