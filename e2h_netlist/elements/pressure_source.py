"""The pressure source: a pressure across given as a function of time, or following the
pressure of a node that the states fix (a controlled source: the intramyocardial pressure of
a coronary bed, a fraction of its ventricle's pressure).

Where its P reads node pressures, those nodes and the source must be joined to ground through
pressure-fixing elements alone (the analyser checks it): their pressures are known from the
states before the source's is needed. Such a source drives no capacitor across it (its
pressure has no time derivative known from the signals alone): that is a pressure loop.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import STATE, ElementKind, Field, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class PressureSource(ElementKind):
    """P(a) - P(b) = P, a function of t, signals and parameters.

    P may also read the pressures of nodes that the states fix: the source then follows
    them (the module docstring says where the analyser allows it).
    """

    type = "pressure_source"
    role = Role.PRESSURE
    fields = {"P": Field(depends=STATE, dimension="pressure")}
    example = "Pin: {type: pressure_source, nodes: [src, ground], P: p_in}"

    def pressure_across(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return f["P"]
