"""Units and dimensions of a netlist: what pint parses, converted to the netlist's system.

A lumped circuit is made of three quantities: pressure, volume and time. Every dimension a
netlist can meet is a product of their powers (flow = volume/time, resistance =
pressure*time/volume, ...); the three are independent (they span pint's mass, length and
time), so a :class:`Dimension` is three rational exponents and messages can say
"pressure*time/volume" rather than "[mass] / [length] ** 4 / [time]".

pint (imported only when a netlist uses units, so that plain netlists do not pay its
import time) reads the unit strings of the netlist (``units:`` and a parameter's ``unit:``),
gives their dimensionality and the factor to the netlist's system. The dimension of an
expression is found by propagating dimensions through its tree (each node's ``dimension``
method, with the rules of :class:`Rules`): parameters with a unit have its dimension, a
parameter without one has an unknown dimension (taken as it is), a number is a pure
number (a dimensionless factor, or a value already in the netlist's units where a dimension
is needed), ``t`` is a time and ``P(x)`` a pressure.
"""
from __future__ import annotations

import functools
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

from . import expressions as ex
from .functions import Function
from .yamlsource import Located

BASES = ("pressure", "volume", "time")
CONVENTION: dict[str, str] = {"pressure": "mmHg", "volume": "ml", "time": "s"}
MAX_UNIT_LENGTH = 200
PARAMETER_KEYS = ("value", "unit")  # a parameter given as {value: ..., unit: ...}


class UnitError(ValueError):
    """A unit pint cannot read, or one that is no product of pressure, volume and time."""


class DimensionError(ValueError):
    """Dimensions that do not fit together in one expression; ``column`` is 1-based."""

    def __init__(self, message: str, column: int | None = None):
        super().__init__(message)
        self.column = column


@dataclass(frozen=True)
class Dimension:
    """pressure**p * volume**v * time**t, with rational exponents."""

    exponents: tuple[Fraction, Fraction, Fraction]

    def __mul__(self, other: Dimension) -> Dimension:
        return Dimension(tuple(a + b for a, b in zip(self.exponents, other.exponents)))

    def __truediv__(self, other: Dimension) -> Dimension:
        return Dimension(tuple(a - b for a, b in zip(self.exponents, other.exponents)))

    def __pow__(self, n: Fraction) -> Dimension:
        return Dimension(tuple(a * n for a in self.exponents))

    @property
    def dimensionless(self) -> bool:
        return not any(self.exponents)

    def __str__(self) -> str:
        def power(name, n):
            return name if n == 1 else f"{name}**{n}" if n.denominator == 1 else f"{name}**({n})"

        up = [power(b, n) for b, n in zip(BASES, self.exponents) if n > 0]
        down = [power(b, -n) for b, n in zip(BASES, self.exponents) if n < 0]
        if not up and not down:
            return "dimensionless"
        text = "*".join(up) or "1"
        if down:
            text += "/" + (down[0] if len(down) == 1 else "(" + "*".join(down) + ")")
        return text


def base(name: str) -> Dimension:
    return Dimension(tuple(Fraction(int(b == name)) for b in BASES))


DIMENSIONLESS = Dimension((Fraction(0),) * 3)
PRESSURE, VOLUME, TIME = base("pressure"), base("volume"), base("time")


class _Number:
    """The dimension of a pure number: a dimensionless factor, or a value in the netlist's
    units where a dimension is needed."""

    def __repr__(self) -> str:
        return "NUMBER"


NUMBER = _Number()
Dim = Dimension | _Number | None  # None: unknown (a parameter without a unit, a table)


def _known(d: Dim) -> Dimension | None:
    return d if isinstance(d, Dimension) else None


# --- the netlist's entries --------------------------------------------------------------


def parameter_entry(value: Located) -> tuple[Located | None, Located | None, str | None]:
    """A parameter's entry, a value or ``{value: ..., unit: ...}``: (value, unit, problem).

    The one place that reads the format: the loader (``netlist.py``) and the flattening of
    subcircuits (``subcircuits.py``, which renames the expression inside) use it;
    ``problem`` says what is wrong with a malformed mapping.
    """
    if not isinstance(value.value, dict):
        return value, None, None
    spec = value.value
    unknown = [k for k in spec if k not in PARAMETER_KEYS]
    if unknown:
        return None, None, (f"unknown key {unknown[0]!r} in a parameter (a value, or "
                            "{value: ..., unit: ...})")
    if "value" not in spec:
        return None, None, "a parameter given as a mapping needs 'value' (and 'unit')"
    return spec["value"], spec.get("unit"), None


# --- the rules of propagation ------------------------------------------------------------


class Rules:
    """How the nodes of an expression combine dimensions (called by ``Node.dimension``).

    ``+ - %``, comparisons, and the arguments of min, max and where need one dimension (a
    pure number or an unknown one fits any) and keep it; ``*`` and ``/`` combine; ``**``
    needs a dimensionless exponent, a constant one where the base has a dimension; the
    functions of the registry say what they take and give (``Function.dimensions``).
    """

    def __init__(self, name_dimension: Callable[[str], Dim]):
        self.name_dimension = name_dimension

    def number(self) -> Dim:
        return NUMBER

    def name(self, name: str) -> Dim:
        return self.name_dimension(name)

    def time(self) -> Dim:
        return TIME

    def pressure(self) -> Dim:
        return PRESSURE

    def same(self, dims: Sequence[Dim], what: str, column: int | None = None) -> Dim:
        known = [d for d in dims if isinstance(d, Dimension)]
        for d in known[1:]:
            if d != known[0]:
                raise DimensionError(f"{what} needs one dimension, got {known[0]} and {d}",
                                     column)
        if known:
            return known[0]
        return None if any(d is None for d in dims) else NUMBER

    def chain(self, first: Dim, rest: Sequence[tuple[str, Dim]]) -> Dim:
        acc = first
        for op, d in rest:
            if op in "+-%":
                acc = self.same([acc, d], f"'{op}'")
            elif acc is None or d is None:
                acc = None
            elif d is NUMBER:
                continue
            elif acc is NUMBER:
                acc = d if op == "*" else DIMENSIONLESS / d
            else:
                acc = acc * d if op == "*" else acc / d
        return acc

    def power(self, base_dim: Dim, exponent: ex.Node, exponent_dim: Dim, column: int) -> Dim:
        if isinstance(exponent_dim, Dimension) and not exponent_dim.dimensionless:
            raise DimensionError(f"an exponent must be dimensionless, got {exponent_dim}",
                                 column)
        if base_dim is NUMBER:
            return NUMBER
        if not isinstance(base_dim, Dimension) or base_dim.dimensionless:
            return base_dim
        if not isinstance(exponent, ex.Number):
            raise DimensionError(f"a base of dimension {base_dim} needs a constant exponent",
                                 column)
        return base_dim ** Fraction(exponent.value).limit_denominator(1000)

    def call(self, function: Function, dims: Sequence[Dim], column: int) -> Dim:
        rule = function.dimensions
        if rule == "same":
            return self.same(dims, f"{function.name}()", column)
        if rule == "root":  # sqrt: the square root of the dimension
            d = dims[0]
            return d ** Fraction(1, 2) if isinstance(d, Dimension) else d
        if rule == "dimensionless":
            for d in dims:
                if isinstance(d, Dimension) and not d.dimensionless:
                    raise DimensionError(f"{function.name}() needs a dimensionless argument, "
                                         f"got {d} (a number in a product is a pure number: "
                                         "give a constant with a unit a parameter of its own)",
                                         column)
            return NUMBER
        *takes, gives = (parse_dimension(text) for text in rule)
        for i, (want, d) in enumerate(zip(takes, dims), 1):
            if isinstance(d, Dimension) and d != want:
                raise DimensionError(f"{function.name}() needs a {want} as argument {i}, "
                                     f"got {d}", column)
        return gives


def dimension_of(expr: ex.Expression, name_dimension: Callable[[str], Dim]) -> Dim:
    """The dimension of an expression; raises :class:`DimensionError` where it has none."""
    return expr.tree.dimension(Rules(name_dimension))


@functools.lru_cache(maxsize=None)
def parse_dimension(text: str) -> Dimension:
    """A dimension written as a product of powers of pressure, volume and time
    (``"pressure*time**2/volume**2"``; ``"1"`` is dimensionless), as element kinds declare
    their fields' dimensions."""
    bases = {"pressure": PRESSURE, "volume": VOLUME, "time": TIME}

    def name(n):
        if n not in bases:
            raise ValueError(f"{text!r}: {n!r} is not one of {', '.join(BASES)}")
        return bases[n]

    d = dimension_of(ex.parse(text), name)
    return DIMENSIONLESS if d is NUMBER else d


# --- pint ------------------------------------------------------------------------------

_UNIT_TEXT = re.compile(r"[A-Za-z0-9_\s.*/^()+-]*\Z")
_UNIT_NAME = re.compile(r"(?<![\d.])[A-Za-z_][A-Za-z0-9_]*")  # not the e of 1e-3


@functools.lru_cache(maxsize=None)
def _registry():
    import pint  # lazily: only netlists with units pay its import time

    return pint.UnitRegistry()


def _quantity(text: object):
    if not isinstance(text, (str, int, float)) or isinstance(text, bool):
        raise UnitError(f"a unit is a text such as 'mmHg*s/ml', got {text!r}")
    text = str(text)
    refused = UnitError(f"{text!r} is not a unit pint reads (products and quotients of unit "
                        "names with number powers, such as 'dyn*s/cm**5')")
    if len(text) > MAX_UNIT_LENGTH or not _UNIT_TEXT.match(text) or not text.strip():
        raise refused
    try:  # pint computes the numbers of a unit text with Python's own arithmetic: a power
        # tower (10**10**10) would not end; our parser folds them with overflow refused
        ex.parse(_UNIT_NAME.sub("u", text.replace("^", "**")))
    except ex.ExpressionError:
        raise refused from None
    registry = _registry()
    try:
        q = registry.parse_expression(text)
    except Exception as exc:  # pint raises many kinds; each means the text is no unit
        raise UnitError(f"{text!r} is not a unit pint reads ({type(exc).__name__}: {exc})") \
            from None
    if not isinstance(q, registry.Quantity):
        q = registry.Quantity(q)
    return q


def _dimension_of_quantity(q, text: str) -> Dimension:
    dims = dict(q.dimensionality)
    extra = sorted(set(dims) - {"[mass]", "[length]", "[time]"})
    if extra:
        raise UnitError(f"{text!r} has the dimension {q.dimensionality}, which is no product of "
                        "pressure, volume and time")
    m = Fraction(dims.get("[mass]", 0)).limit_denominator(1000)
    length = Fraction(dims.get("[length]", 0)).limit_denominator(1000)
    time = Fraction(dims.get("[time]", 0)).limit_denominator(1000)
    # pressure = M L^-1 T^-2, volume = L^3: M^m L^l T^t = p^m v^((l+m)/3) t^(t+2m)
    return Dimension((m, (length + m) / 3, time + 2 * m))


def unit_dimension(text: str) -> Dimension:
    """The dimension of a unit text; raises :class:`UnitError`."""
    return _dimension_of_quantity(_quantity(text), str(text))


@dataclass(frozen=True)
class UnitSystem:
    """The netlist's units of pressure, volume and time (``units:``)."""

    units: tuple[tuple[str, str], ...]  # (base, unit text), in BASES order

    @classmethod
    def of(cls, spec: Mapping[str, str]) -> UnitSystem:
        """The system of a ``units:`` mapping (missing bases take the convention's unit);
        raises :class:`UnitError` naming the base at fault."""
        chosen = {**CONVENTION, **spec}
        for b in BASES:
            got = unit_dimension(chosen[b])
            if got != base(b):
                raise UnitError(f"the unit of {b} must be a {b}, but {chosen[b]!r} is a {got}")
        return cls(tuple((b, str(chosen[b])) for b in BASES))

    def as_dict(self) -> dict[str, str]:
        return dict(self.units)

    def unit(self, d: Dimension):
        """The unit of the system for a dimension, as a pint quantity."""
        out = _registry().Quantity(1)
        for (_, text), n in zip(self.units, d.exponents):
            if n:
                out = out * _quantity(text) ** float(n)
        return out

    def factor_to(self, other: UnitSystem, d: Dimension) -> float:
        """What a quantity of dimension ``d`` in this system is multiplied by in ``other``."""
        return float((self.unit(d) / other.unit(d)).to("dimensionless").magnitude)

    def convert(self, value: float, unit: str) -> tuple[float, Dimension]:
        """``value`` in ``unit``, expressed in this system, and the unit's dimension."""
        q = _quantity(unit)
        d = _dimension_of_quantity(q, str(unit))
        ratio = (value * q / self.unit(d)).to("dimensionless")
        return float(ratio.magnitude), d
