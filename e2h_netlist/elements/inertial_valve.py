"""The inertial valve: a valve with the inertia of the blood through it, whose flow stops and
stays stopped when it closes.

While open, L dQ/dt = P(a) - P(b) - R Q, an inductor and a resistor in series. It is closed
where the pressure across is not positive and no flow goes forward (P(a) <= P(b) and Q <= 0):
there the flow it passes is 0 and the state does not move (dQ/dt = 0), so it waits at 0
until the pressure across turns positive and accelerates the flow again. This is the
continuous law of svZeroDSolver's heart valves (ClosedLoopHeartPulmonary), which sets the
flow to 0 while closed. Starting from q0 >= 0 the state never goes below the root where it
closed (the switch is located as a state event, docs/events.md: the two comparisons of the
law are its switching functions), so the flow passed, max(Q, 0), is the state wherever the
valve is open and 0 where it is closed, without drift.

Its flow is fixed by its state (``Role.FLOW``, like an inductor); only its derivative reads
the pressure across.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from .base import RESISTANCE, ElementKind, Field, FieldProblem, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


class InertialValve(ElementKind):
    """L dQ/dt = P(a) - P(b) - R Q while open; closed (P(a) <= P(b) and Q <= 0): dQ/dt = 0
    and no flow. The state is the flow; q0 >= 0."""

    type = "inertial_valve"
    role = Role.FLOW
    state = "flow"
    fields = {"L": Field(positive=True, dimension="pressure*time**2/volume"),
              "R": Field(required=False, default=0.0, dimension=RESISTANCE),
              "q0": Field(required=False, default=0.0, dimension="volume/time")}
    initial_field = "q0"
    example = "outlet_valve: {type: inertial_valve, nodes: [chamber, artery], L: L_v, R: R_v}"

    def value_problems(self, values: Mapping[str, float]) -> list[FieldProblem]:
        problems = []
        if values.get("R", 0.0) < 0:
            problems.append(FieldProblem("R", "negative-resistance", "R must not be negative, "
                                         f"got {values['R']:g}"))
        if values.get("q0", 0.0) < 0:
            problems.append(FieldProblem("q0", "negative-valve-flow", "q0 (the initial flow "
                                         "of a valve that blocks backward flow) must not be "
                                         f"negative, got {values['q0']:g}"))
        return problems

    def flow(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        import sympy as sp

        # max(Q, 0) with the slope 0 at Q = 0: a valve closed at Q = 0 exactly does not
        # couple its (frozen) state into the balances it feeds
        return sp.Piecewise((x, sp.Gt(x, 0)), (sp.Integer(0), True))

    def derivative(self, f: Values, x: sp.Expr, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        import sympy as sp

        open_law = (across - f["R"] * x) / f["L"]
        return sp.Piecewise((open_law, sp.Gt(x, 0)), (open_law, sp.Gt(across, 0)),
                            (sp.Integer(0), True))
