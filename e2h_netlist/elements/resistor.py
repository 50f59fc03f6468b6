"""The resistor: a loss given as a resistance (which may follow the pressures: tube laws) or,
with ``Q`` instead of ``R``, as its flow.

A resistance is the common case and keeps the resistive role: runs of resistors in series
collapse into one edge. A flow law (``Q: "CQ*sqrt(max(P(a) - P(b), 0))"``, an orifice valve)
cannot be summed with other resistances, so a resistor given ``Q`` is its own kind of the
``FLOW_LAW`` role (:class:`FlowLawResistor`, chosen by :meth:`Resistor.specialised`); where
its ends are not both known its flow joins the implicit algebra solved by Newton's method.
"""
from __future__ import annotations

from collections.abc import Collection
from typing import TYPE_CHECKING

from .base import RESISTANCE, STATE, ElementKind, Field, FieldProblem, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp

_FIELDS = {"R": Field(required=False, depends=STATE, positive=True, dimension=RESISTANCE),
           "Q": Field(required=False, depends=STATE, dimension="volume/time")}


class Resistor(ElementKind):
    """Q = (P(a) - P(b)) / R.

    R may depend on t, signals, parameters and node pressures (the tube laws); it must
    stay positive during a run. Given Q instead of R, the resistor is a
    :class:`FlowLawResistor`.
    """

    type = "resistor"
    role = Role.RESISTIVE
    fields = _FIELDS
    example = "Rd: {type: resistor, nodes: [p, ground], R: Rd}"

    def field_problems(self, given: Collection[str]) -> list[FieldProblem]:
        has_r, has_q = "R" in given, "Q" in given
        if has_r == has_q:
            what = "both" if has_r else "neither"
            return [FieldProblem("R" if has_r else "", "resistor-law",
                                 f"a resistor has exactly one of R (its resistance) or Q (its "
                                 f"flow a -> b), got {what}")]
        return []

    def specialised(self, given: Collection[str]) -> ElementKind:
        return FLOW_LAW_RESISTOR if "Q" in given and "R" not in given else self

    def resistance(self, f: Values, forward: bool) -> sp.Expr:
        return f["R"]


class FlowLawResistor(Resistor):
    """The flow a -> b is Q, an expression of node pressures, t, signals and parameters.

    Not listed as a kind of its own (no ``type``): a resistor with ``Q`` is one.
    """

    type = ""  # reached through Resistor.specialised, not by a type name
    role = Role.FLOW_LAW

    def specialised(self, given: Collection[str]) -> ElementKind:
        return self

    def flow_of_pressures(self, f: Values, across: sp.Expr) -> sp.Expr:
        return f["Q"]


FLOW_LAW_RESISTOR = FlowLawResistor()
