"""The valve: a diode, one resistance forward and another (infinite by default) backward."""
from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from .base import RESISTANCE, ElementKind, Field, FieldProblem, Role, Values, infinity

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class Valve(ElementKind):
    """A diode: Q = dp/R when P(a) > P(b), else dp/R_closed (no flow at all by default)."""

    type = "valve"
    role = Role.SWITCHING
    fields = {"R": Field(positive=True, dimension=RESISTANCE),
              "R_closed": Field(required=False, positive=True, dimension=RESISTANCE)}
    example = "inlet_valve: {type: valve, nodes: [atrium, ventricle], R: R_in}"

    def value_problems(self, values: Mapping[str, float]) -> list[FieldProblem]:
        r, closed = values.get("R", 0), values.get("R_closed", 0)
        if r > 0 and closed > 0 and not r < closed:
            return [FieldProblem("R_closed", "valve-closed-below-open",
                                 f"R_closed must be larger than R (R = {r:g}, R_closed = "
                                 f"{closed:g})")]
        return []

    def resistance(self, f: Values, forward: bool) -> sp.Expr:
        if forward:
            return f["R"]
        return f.get("R_closed", infinity())

    def is_one_way(self, given: Mapping[str, object]) -> bool:
        return "R_closed" not in given
