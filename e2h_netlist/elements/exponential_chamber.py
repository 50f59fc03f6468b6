"""The exponential chamber: a heart chamber (an atrium) whose pressure is an active linear
elastance plus a passive exponential one, a law nonlinear in its volume.

P(a) - P(b) = E (V - V0) + Kp (exp(Kv (V - V0)) - 1), dV/dt = Q; the state is V. E and Kp
follow the activation (with an activation A(t): E = A Emax, Kp = (1 - A) Kxp, the atria of
svZeroDSolver's ClosedLoopHeartPulmonary). V0 may also read node pressures, those that the
states fix (a capacitor's, a chamber's: nodes joined to ground through pressure-fixing
elements alone; the analyser refuses any other): the volume the law sees may then be the
state plus another compartment's volume, V0 = Vaso - C P(x). That is how the import writes
svZeroDSolver's left atrium, whose volume, as svZeroDSolver integrates it, counts the
pulmonary compliance's as well (docs/svzerod-import.md).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import PARAMETERS, STATE, TIME, Field, Values
from .chamber import Chamber

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class ExponentialChamber(Chamber):
    """P(a) - P(b) = E (V - V0) + Kp (exp(Kv (V - V0)) - 1), dV/dt = Q. The state is V; its
    checks, bounds, derivative and volume are the chamber's."""

    type = "exponential_chamber"
    fields = {
        "E": Field(depends=TIME, dimension="pressure/volume"),
        "Kp": Field(required=False, default=0.0, depends=TIME, dimension="pressure"),
        "Kv": Field(required=False, default=0.0, depends=PARAMETERS, dimension="1/volume"),
        "V0": Field(required=False, default=0.0, depends=STATE, dimension="volume"),
        "v0": Field(dimension="volume"),
    }
    example = ("atrium: {type: exponential_chamber, nodes: [la, ground], E: act*Emax, "
               "Kp: (1 - act)*Kxp, Kv: Kxv, V0: Vaso, v0: 40}")

    def pressure_across(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        import sympy as sp

        stretch = x - f["V0"]
        return f["E"] * stretch + f["Kp"] * (sp.exp(f["Kv"] * stretch) - 1)
