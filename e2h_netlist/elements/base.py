"""What every element kind declares, so that no other module needs to know the kinds.

An element kind is one subclass of :class:`ElementKind` in one module of this package. It
owns everything about the kind:

- its fields (:class:`Field`: required or defaulted, what they may depend on, positive, the
  dimension its law needs);
- the checks of their values that need more than one field (:meth:`ElementKind.value_problems`,
  run at load time and again for every set of overrides);
- its :class:`Role` for the analyser: how it enters Kirchhoff's laws;
- its constitutive law in sympy, through the methods of its role;
- its run-time bounds (:class:`Bound`), checked on every result.

The loader, the analyser, the derivation and the run-time checks ask the kind through this
interface and never test a kind by its name; a new kind is a new module (it is found by
``elements/__init__.py`` on import) and its tests.

Only the laws are sympy, and only the derivation calls them: the kinds' modules import
sympy inside the laws that build it (or for annotations), so that loading and checking a
netlist, and running one compiled before, do without it. ``INFINITY`` (sympy's ``oo``, a
closed valve's backward resistance) is looked up when first asked for (PEP 562).
"""
from __future__ import annotations

from abc import ABC
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, ClassVar, Literal

if TYPE_CHECKING:  # annotations only
    import sympy as sp

# How much a field may depend on; each level allows everything of the levels before it.
PARAMETERS, TIME, STATE = "parameters", "time", "state"
Depends = Literal["parameters", "time", "state"]
DEPENDS_WORDS: dict[str, str] = {
    PARAMETERS: "parameters only",
    TIME: "t, signals and parameters",
    STATE: "t, signals, parameters and node pressures",
}

# What an element's state variable is, if it has one (the names the generated code shows).
StateKind = Literal["pressure", "flow", "volume"]

RESISTANCE = "pressure*time/volume"  # the dimension of every resistance field


class Role(Enum):
    """How an element enters Kirchhoff's laws, which decides how the analyser treats it."""

    PRESSURE = "pressure-fixing"  # fixes P(a) - P(b) (a state or a source): capacitor, chamber
    FLOW = "flow-fixing"  # fixes the flow a -> b (a state or a source): inductor, flow source
    RESISTIVE = "resistive"  # Q = (P(a) - P(b)) / R, one R both ways: chained in series
    SWITCHING = "switching"  # like RESISTIVE, with one R forward and another backward: a valve
    FLOW_LAW = "flow-law"  # Q = f(P(a), P(b), t, signals, parameters, pressures): explicit
    IMPLICIT = "implicit"  # a law g(Q, P(a) - P(b)) = 0 that does not give Q explicitly

    @property
    def chains(self) -> bool:
        """Whether series runs of such elements collapse into one edge (a resistance sum)."""
        return self in (Role.RESISTIVE, Role.SWITCHING)


@dataclass(frozen=True)
class Field:
    """One field of an element kind, as a netlist gives it."""

    required: bool = True
    default: float | None = None  # None with required=False: absent (e.g. an ideal valve)
    depends: Depends = PARAMETERS
    positive: bool = False  # checked on parameter values at load, per override, and in a run
    # the dimension its law needs, a product of powers of pressure, volume and time
    # ("pressure*time/volume"); checked when a netlist uses units (units.py); None: any
    dimension: str | None = None


@dataclass(frozen=True)
class FieldProblem:
    """A value of a field that the kind refuses: which field, a stable code and why."""

    field: str
    code: str
    message: str


@dataclass(frozen=True)
class Bound:
    """A bound one of the element's outputs must keep during a run.

    ``output`` is the letter of the output (``"V"`` for a volume, ``"Q"`` for a flow); the run
    stops with ``message`` (formatted with ``value`` and ``t``) once it drops below ``minimum``.
    """

    output: str
    minimum: float
    code: str
    message: str


Values = Mapping[str, "sp.Expr"]  # the sympy value of each field, defaults filled in

# The key under which a kind with discrete modes (``ElementKind.modes``) finds its mode in
# the values its laws are given: a run-time constant (0, 1 ...) that the integrators set
MODE = "mode"


def infinity() -> Any:
    """sympy's ``oo``: the resistance where no flow passes (a singleton: test it with ``is``)."""
    import sympy

    return sympy.oo


def __getattr__(name: str) -> Any:  # PEP 562: INFINITY without importing sympy with the module
    if name == "INFINITY":
        return infinity()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class ElementKind(ABC):
    """One element kind: its fields, role, law and checks, in one place.

    The law is given through the methods of the kind's role; the base class raises for the
    methods of the other roles, so a kind overrides only those of its own.

    - ``Role.PRESSURE``: :meth:`pressure_across`; with a state, :meth:`derivative`;
    - ``Role.FLOW``: :meth:`flow`; with a state, :meth:`derivative`;
    - ``Role.RESISTIVE`` and ``Role.SWITCHING``: :meth:`resistance` (forward and backward);
      a switching kind that blocks backward flow altogether says so in :meth:`is_one_way`;
    - ``Role.FLOW_LAW``: :meth:`flow_of_pressures`;
    - ``Role.IMPLICIT``: :meth:`residual`.
    """

    type: ClassVar[str]  # the name a netlist gives in ``type:``
    role: ClassVar[Role]
    state: ClassVar[StateKind | None] = None
    fields: ClassVar[dict[str, Field]] = {}
    initial_field: ClassVar[str | None] = None  # the field holding the initial state
    # states of its own beyond ``state``, for a law that needs more than one (a chamber
    # whose wall moves): each state's name -> the field holding its initial value. Such a
    # kind's laws receive ``x`` as a mapping of every state's name (``state`` included)
    # to its symbol, and its :meth:`derivative` returns one of every state's rate; the
    # model's states are then the element's name (``state``) and ``element:name``
    internal_states: ClassVar[dict[str, str]] = {}
    # whether sources alone may fix its state (a capacitor across pressure sources, an
    # inductor in series with flow sources): it then holds none (:meth:`driven`)
    can_be_driven: ClassVar[bool] = False
    bounds: ClassVar[tuple[Bound, ...]] = ()
    example: ClassVar[str] = ""  # one netlist line, for documentation
    # the discrete modes of a law locked between events (an inertial valve: closed, open),
    # mode k being the number k its laws read as ``f[MODE]``; () for a law without
    modes: ClassVar[tuple[str, ...]] = ()

    # --- values ------------------------------------------------------------------------
    def field_problems(self, given: Collection[str]) -> list[FieldProblem]:
        """What the set of fields a netlist gives breaks, beyond a required field missing
        (e.g. two fields of which exactly one must be given)."""
        return []

    def specialised(self, given: Collection[str]) -> ElementKind:
        """The kind that holds the law of an element with these fields given: this one, or
        a variant with another role (a resistor given its flow ``Q`` instead of ``R``)."""
        return self

    def value_problems(self, values: Mapping[str, float]) -> list[FieldProblem]:
        """What these field values (those the parameters fix) break, beyond one field being
        positive (``Field.positive``, checked by the loader for every kind)."""
        return []

    # --- the law, by role ----------------------------------------------------------------
    def pressure_across(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        """P(a) - P(b), from the fields and the state ``x``."""
        raise NotImplementedError(f"a {self.type} does not fix a pressure")

    def flow(self, f: Values, x: sp.Expr | None) -> sp.Expr:
        """The flow a -> b, from the fields and the state ``x``."""
        raise NotImplementedError(f"a {self.type} does not fix a flow")

    def resistance(self, f: Values, forward: bool) -> sp.Expr:
        """The resistance when the pressure across is positive (forward) or not; ``INFINITY``
        where no flow passes."""
        raise NotImplementedError(f"a {self.type} is not resistive")

    def is_one_way(self, given: Mapping[str, object]) -> bool:
        """Whether, with these fields given, the backward resistance is infinite."""
        return False

    def flow_of_pressures(self, f: Values, across: sp.Expr) -> sp.Expr:
        """The flow a -> b as an explicit function of the pressure across (and the fields,
        which may use node pressures)."""
        raise NotImplementedError(f"a {self.type} has no flow law")

    def residual(self, f: Values, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        """A law that is zero for the element's flow and pressure across, not solved for
        either."""
        raise NotImplementedError(f"a {self.type} has no implicit law")

    def derivative(self, f: Values, x: sp.Expr, flow: sp.Expr, across: sp.Expr) -> sp.Expr:
        """d(state)/dt from the element's flow and the pressure across it (with
        ``internal_states``: a mapping of every state's name to its rate)."""
        raise NotImplementedError(f"a {self.type} has no state")

    def bound_outputs(self, f: Values, flow: sp.Expr, across: sp.Expr) -> dict[str, sp.Expr]:
        """The outputs its ``bounds`` name that are neither a pressure, a flow nor a volume,
        by the letter of the bound (e.g. a stenosis's margin of flow, ``"D"``)."""
        return {}
    def driven(self, f: Values, rate: sp.Expr) -> sp.Expr:
        """Where sources fix what its state would be (``can_be_driven``): the other quantity
        of its law from that one's time derivative ``rate`` (a capacitor's flow from the
        rate of its pressure across, an inductor's pressure across from its flow's)."""
        raise NotImplementedError(f"a {self.type} cannot be driven by sources")

    # --- a law locked to a discrete mode between events (``modes``) ------------------
    # Discontinuity locking: where a law jumps at its own state (a valve that closes when
    # its flow stops), comparisons evaluated live at every Newton iterate can leave no
    # implicit step a solution. Its laws then read the mode ``f[MODE]`` instead, the
    # integrators locate where the mode must change (:meth:`mode_switch`) and restart there
    # in the mode :meth:`next_mode` gives, the state set by :meth:`mode_state`.
    def mode_switch(self, f: Values, x: sp.Expr, across: sp.Expr) -> sp.Expr:
        """The switching function in the mode ``f[MODE]``: where it changes sign the mode
        may have to change."""
        raise NotImplementedError(f"a {self.type} has no modes")

    def next_mode(self, mode: int | None, values: Sequence[float], located: bool) -> int:
        """The mode to go on in at a (re)start: from ``mode`` (None: at a run's start, from
        the state alone), ``values[k]`` the switching function's value in mode k at the
        state, ``located`` whether this element's switch was located just now."""
        raise NotImplementedError(f"a {self.type} has no modes")

    def mode_state(self, mode: int, x: float) -> float:
        """The state on going on in ``mode`` (from the state ``x``)."""
        return x

    def mode_of_state(self, f: Values, x: sp.Expr, across: sp.Expr) -> sp.Expr:
        """The mode the state alone calls for, as an expression: the law as it reads where
        it is printed without the integrators that lock it (the standalone module)."""
        raise NotImplementedError(f"a {self.type} has no modes")

    def volume(self, f: Values, x: sp.Expr | None) -> sp.Expr | None:
        """The volume the element holds, for those that hold one."""
        return None
