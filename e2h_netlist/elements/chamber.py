"""The heart chamber: a time-varying elastance whose state is its volume."""
from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from .base import TIME, Bound, ElementKind, Field, FieldProblem, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class Chamber(ElementKind):
    """Time-varying elastance: P(a) - P(b) = E (V - V0) + U, dV/dt = Q. The state is V."""

    type = "chamber"
    role = Role.PRESSURE
    state = "volume"
    fields = {
        "E": Field(depends=TIME, dimension="pressure/volume"),
        "U": Field(required=False, default=0.0, depends=TIME, dimension="pressure"),
        "V0": Field(required=False, default=0.0, depends=TIME, dimension="volume"),
        "v0": Field(dimension="volume"),
    }
    initial_field = "v0"
    bounds = (Bound("V", 0.0, "negative-volume",
                    "the chamber volume became negative ({value:.6g}) at t = {t:.6g}"),)
    example = ("ventricle: {type: chamber, nodes: [ventricle, ground], E: E_min + (E_max - E_min)*act, "
               "v0: 120}")

    def value_problems(self, values: Mapping[str, float]) -> list[FieldProblem]:
        if values.get("v0", 0) < 0:
            return [FieldProblem("v0", "negative-initial-volume", "v0 (the initial volume) must "
                                 f"not be negative, got {values['v0']:g}")]
        return []

    def pressure_across(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return f["E"] * (x - f["V0"]) + f["U"]

    def derivative(self, f: Values, x: sp.Expr, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        return flow

    def volume(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return x
