"""The flow source: a flow a -> b given as a function of time."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import TIME, ElementKind, Field, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class FlowSource(ElementKind):
    """The flow from a to b through the source is Q, a function of t, signals and parameters."""

    type = "flow_source"
    role = Role.FLOW
    fields = {"Q": Field(depends=TIME, dimension="volume/time")}
    example = "inflow: {type: flow_source, nodes: [ground, in], Q: q_in}"

    def flow(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        return f["Q"]
