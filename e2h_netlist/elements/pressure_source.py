"""The pressure source: a pressure across given as a function of time."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import TIME, ElementKind, Field, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class PressureSource(ElementKind):
    """P(a) - P(b) = P, a function of t, signals and parameters."""

    type = "pressure_source"
    role = Role.PRESSURE
    fields = {"P": Field(depends=TIME, dimension="pressure")}
    example = "Pin: {type: pressure_source, nodes: [src, ground], P: p_in}"

    def pressure_across(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return f["P"]
