"""The inertial valve: a valve with the inertia of the blood through it, whose flow stops and
stays stopped when it closes.

While open, L dQ/dt = P(a) - P(b) - R Q, an inductor and a resistor in series. It closes
where its flow falls to 0 with the pressure across not positive, and is closed where the
pressure across is not positive and no flow goes forward (P(a) <= P(b) and Q <= 0): there
it passes no flow and its state does not move (dQ/dt = 0), until the pressure across turns
positive and accelerates the flow again. This is the continuous law of svZeroDSolver's heart
valves (ClosedLoopHeartPulmonary), which sets the flow to 0 while closed.

That law jumps at the valve's own state: closed at Q = 0 against a negative pressure across,
a state a few ulps above 0 is open, and its law pulls Q below 0 at once. Evaluated live at
every Newton iterate, a valve closed since the start could be left at Q = 4e-19 (an iterate
that saw the pressure across positive moved it), from where no implicit step longer than
about 4e-19 L / |dp| has a solution: CVODE stopped with repeated convergence failures. So
the law is locked to a mode between events (discontinuity locking, docs/events.md): open
(mode 1), L dQ/dt = dp - R Q and the flow passed is Q; closed (mode 0), dQ/dt = 0 and no
flow, Q held at exactly 0. Both are smooth in the state, their Jacobians exact. The switching
function is Q while open (it closes where Q falls to 0) and dp while closed (it opens where
dp rises above 0); at a located closing the state is set to Q = 0. A run starts open where
Q > 0 or dp > 0, else closed. Starting from q0 >= 0 the flow passed is the state wherever the
valve is open and 0 where it is closed, without drift.

Its flow is fixed by its state (``Role.FLOW``, like an inductor); only its derivative reads
the pressure across.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from .base import MODE, RESISTANCE, ElementKind, Field, FieldProblem, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


CLOSED, OPEN = 0, 1  # its modes


class InertialValve(ElementKind):
    """L dQ/dt = P(a) - P(b) - R Q while open; closed (P(a) <= P(b) and Q <= 0): dQ/dt = 0
    and no flow. The state is the flow; q0 >= 0. Locked to its mode between events."""

    type = "inertial_valve"
    role = Role.FLOW
    state = "flow"
    fields = {"L": Field(positive=True, dimension="pressure*time**2/volume"),
              "R": Field(required=False, default=0.0, dimension=RESISTANCE),
              "q0": Field(required=False, default=0.0, dimension="volume/time")}
    initial_field = "q0"
    modes = ("closed", "open")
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
        # closed (mode 0): no flow, and its (frozen) state is not coupled into the balances
        # it feeds, so that nothing moves it off 0
        return f[MODE] * x

    def derivative(self, f: Values, x: sp.Expr, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        return f[MODE] * (across - f["R"] * x) / f["L"]

    def mode_switch(self, f: Values, x: sp.Expr, across: sp.Expr) -> sp.Expr:
        # open: the flow, which falls to 0 where it closes; closed: the pressure across
        return f[MODE] * x + (1 - f[MODE]) * across

    def next_mode(self, mode: int | None, values: Sequence[float], located: bool) -> int:
        across, q = values[CLOSED], values[OPEN]
        if mode == CLOSED:  # opens where the pressure across has risen above 0
            return OPEN if across > 0 or (located and across >= 0) else CLOSED
        # open, or a start: stays open while flow goes forward or the pressure pushes it;
        # where the flow's fall to 0 was located, it has stopped
        return OPEN if (q > 0 and not located) or across > 0 else CLOSED

    def mode_state(self, mode: int, x: float) -> float:
        return 0.0 if mode == CLOSED else x

    def mode_of_state(self, f: Values, x: sp.Expr, across: sp.Expr) -> sp.Expr:
        import sympy as sp

        return sp.Piecewise((OPEN, sp.Gt(x, 0)), (OPEN, sp.Gt(across, 0)), (CLOSED, True))
