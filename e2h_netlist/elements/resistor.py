"""The resistor: a linear loss, whose resistance may follow the pressures (tube laws)."""
from __future__ import annotations

import sympy as sp

from .base import RESISTANCE, STATE, ElementKind, Field, Role, Values


class Resistor(ElementKind):
    """Q = (P(a) - P(b)) / R.

    R may depend on t, signals, parameters and node pressures (the tube laws); it must
    stay positive during a run.
    """

    type = "resistor"
    role = Role.RESISTIVE
    fields = {"R": Field(depends=STATE, positive=True, dimension=RESISTANCE)}
    example = "Rd: {type: resistor, nodes: [p, ground], R: Rd}"

    def resistance(self, f: Values, forward: bool) -> sp.Expr:
        return f["R"]
