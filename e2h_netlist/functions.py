"""The functions of the netlist expression language, each defined once.

One :class:`Function` per name holds everything the package knows about it: how many
arguments it takes (the parser), its value on floats (the evaluator of parameters and the
constant folder), its sympy form (the equations, hence the Jacobian and every generated
program), the names sympy's C and Python printers call it by (``None`` for the functions
whose sympy form is a ``Piecewise`` or plain arithmetic: they print as conditionals), and
how many cases it splits its operands into (the guard against non-smooth functions nested
so deeply that sympy's canonical form explodes). Adding a function is one entry here.

``P`` (the pressure of a node) and ``where`` are entries too, so that the parser knows their
names and arities; the parser makes nodes of their own of them (``P`` takes a node name, not
a value; ``where`` evaluates only the branch its condition selects).

The sympy forms are imported when first called (:func:`_sympy`, :func:`_symbolic`): the
registry is read by the parser, which a netlist from the compile cache runs without sympy.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # annotations only
    import sympy as sp


def _sympy(name: str) -> Callable[..., Any]:
    """``sympy.<name>``, imported when first called."""
    def build(*args: Any) -> Any:
        import sympy

        return getattr(sympy, name)(*args)

    build.__name__ = name
    return build


def _symbolic(name: str) -> Callable[..., Any]:
    """``e2h_netlist.symbolic.<name>``, imported when first called."""
    def build(*args: Any) -> Any:
        from . import symbolic

        return getattr(symbolic, name)(*args)

    build.__name__ = name
    return build


def laplace_tube(dp: float, k0: float, kp: float, kl: float) -> float:
    """Laplace tube law (Guidoboni 2014): R = (1/k0)(1 + dp/(Kp Kl))^-4."""
    return (1.0 / k0) * (1.0 + dp / (kp * kl)) ** (-4)


def starling_tube(dp: float, k0: float, kp: float, kl: float) -> float:
    """Starling law: Laplace when distended (dp >= 0), (1/k0)(1 - dp/Kp)^(4/3) collapsing."""
    if dp >= 0:
        return laplace_tube(dp, k0, kp, kl)
    return (1.0 / k0) * (1.0 - dp / kp) ** (4.0 / 3.0)


def _smooth(counts: Sequence[int]) -> tuple[int, int | None]:
    return math.prod(counts), None


def _abs_cases(counts: Sequence[int]) -> tuple[int, int | None]:
    return 2 * math.prod(counts), counts[0]


def _extreme_cases(counts: Sequence[int]) -> tuple[int, int | None]:
    # every argument is compared with every later one
    return len(counts) * math.prod(counts), math.prod(counts)


def _starling_cases(counts: Sequence[int]) -> tuple[int, int | None]:
    # two branches, each carrying powers: weighed double
    return 4 * math.prod(counts), counts[0]


def _where_cases(counts: Sequence[int]) -> tuple[int, int | None]:
    # the comparison in the condition counts itself
    return counts[0] * (counts[1] + counts[2]), None


@dataclass(frozen=True, repr=False)
class Function:
    """One function of the expression language.

    ``cases(counts)`` takes how many cases each argument splits into and returns how many
    the call splits into and how many cases of its operands it compares (``None`` when it
    compares nothing): see :func:`e2h_netlist.expressions.parse`.
    """

    name: str
    min_args: int
    max_args: int | None  # None: any number from min_args on
    to_float: Callable[..., float] | None  # None: not a function of values (P, where)
    to_sympy: Callable[..., sp.Basic] | None
    c_name: str | None = None  # what sympy's C printer calls, None: printed as conditionals
    python_name: str | None = None  # the same for the Python printer (the math module)
    numpy_name: str | None = None  # and for numpy's
    cases: Callable[[Sequence[int]], tuple[int, int | None]] = _smooth
    smooth: bool = True
    # what it takes and gives in dimensions (units.py): "dimensionless" (dimensionless
    # arguments, a pure number), "same" (one dimension, kept), "root" (the square root of its
    # argument's), or the dimension of each argument and of the result
    dimensions: str | tuple[str, ...] = "dimensionless"

    def __repr__(self) -> str:
        return f"Function({self.name!r})"

    def __reduce__(self) -> tuple:  # pickled by name: the registry's own entry comes back
        return registered, (self.name,)

    def arity_error(self, got: int) -> str | None:
        """The message for a call with ``got`` arguments, or None when that is right."""
        lo, hi = self.min_args, self.max_args
        if got >= lo and (hi is None or got <= hi):
            return None
        want = str(lo) if lo == hi else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
        noun = "argument" if want == "1" else "arguments"
        return f"{self.name}() takes {want} {noun}, got {got}"


def _math(name: str, f: Callable[[float], float], g: Callable[..., sp.Basic],
          c_name: str | None = None, dimensions: str = "dimensionless") -> Function:
    """A function of one argument that C, math and numpy all have under one name."""
    return Function(name, 1, 1, f, g, c_name or name, f"math.{name}", f"numpy.{name}",
                    dimensions=dimensions)


# a tube law takes (dp, k0, Kp, Kl) and gives a resistance
_TUBE_DIMENSIONS = ("pressure", "volume/(pressure*time)", "pressure", "1", "pressure*time/volume")

REGISTRY: dict[str, Function] = {f.name: f for f in [
    _math("sin", math.sin, _sympy("sin")),
    _math("cos", math.cos, _sympy("cos")),
    _math("tan", math.tan, _sympy("tan")),
    _math("exp", math.exp, _sympy("exp")),
    _math("log", math.log, _sympy("log")),
    # sympy's sqrt is a power of 1/2: printed as sqrt()
    _math("sqrt", math.sqrt, _sympy("sqrt"), dimensions="root"),
    _math("tanh", math.tanh, _sympy("tanh")),
    Function("abs", 1, 1, abs, _symbolic("absolute"), cases=_abs_cases, smooth=False,
             dimensions="same"),
    Function("min", 2, None, min, _symbolic("minimum"), cases=_extreme_cases, smooth=False,
             dimensions="same"),
    Function("max", 2, None, max, _symbolic("maximum"), cases=_extreme_cases, smooth=False,
             dimensions="same"),
    Function("where", 3, 3, None, _symbolic("where"), cases=_where_cases, smooth=False,
             dimensions="same"),  # of its two values; the condition compares its own sides
    Function("laplace_tube", 4, 4, laplace_tube, _symbolic("laplace_tube"),
             dimensions=_TUBE_DIMENSIONS),
    Function("starling_tube", 4, 4, starling_tube, _symbolic("starling_tube"),
             cases=_starling_cases, smooth=False, dimensions=_TUBE_DIMENSIONS),
    Function("P", 1, 1, None, None),
]}


def registered(name: str) -> Function:
    """The registry's entry of ``name``."""
    return REGISTRY[name]


def printer_functions(attribute: str) -> dict[str, str]:
    """sympy function class name -> printed name, for one printer (``"c_name"``,
    ``"python_name"``): what the code printers take as their known functions."""
    out = {}
    for f in REGISTRY.values():
        printed = getattr(f, attribute)
        if printed is not None and f.to_sympy is not None:
            out[f.name] = printed
    return out
