"""The thin layer between the compiler and sympy.

Every non-smooth function of the expression language becomes a ``Piecewise`` here, so
that differentiation (the analytic Jacobian) and every code printer treat it alike;
the few functions sympy lacks (floored modulo, tables) are small ``Function`` classes
that know how to print themselves for Python and C. Which name of the expression language
means which of these is the function registry's business (:mod:`e2h_netlist.functions`).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import sympy as sp

T = sp.Symbol("t", real=True)


def symbol(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def where(cond: sp.Basic, a: sp.Basic, b: sp.Basic) -> sp.Piecewise:
    return sp.Piecewise((a, cond), (b, True))


def _extreme(args: Sequence[sp.Basic], beats: Callable) -> sp.Piecewise:
    """max or min as one flat Piecewise: the first argument that ``beats`` every later one.

    Nesting two-argument Piecewise instead would put each partial result into the next
    condition, and sympy's canonical form of a Piecewise inside a condition grows
    exponentially with the number of arguments.
    """
    args = list(args)
    clauses = [(a, sp.And(*[beats(a, b) for b in args[i + 1:]])) for i, a in enumerate(args[:-1])]
    return sp.Piecewise(*clauses, (args[-1], True))


def minimum(*args: sp.Basic) -> sp.Piecewise:
    return _extreme(args, sp.Le)


def maximum(*args: sp.Basic) -> sp.Piecewise:
    return _extreme(args, sp.Ge)


def absolute(x: sp.Basic) -> sp.Piecewise:
    return sp.Piecewise((x, sp.Ge(x, 0)), (-x, True))


def laplace_tube(dp: sp.Basic, k0: sp.Basic, kp: sp.Basic, kl: sp.Basic) -> sp.Basic:
    """Laplace tube law (Guidoboni 2014): R = (1/k0)(1 + dp/(Kp Kl))^-4."""
    return (1 / k0) * (1 + dp / (kp * kl)) ** (-4)


def starling_tube(dp: sp.Basic, k0: sp.Basic, kp: sp.Basic, kl: sp.Basic) -> sp.Piecewise:
    """Starling law: Laplace when distended (dp >= 0), (1/k0)(1 - dp/Kp)^(4/3) when collapsing."""
    collapsed = (1 / k0) * (1 - dp / kp) ** sp.Rational(4, 3)
    return sp.Piecewise((laplace_tube(dp, k0, kp, kl), sp.Ge(dp, 0)), (collapsed, True))


class FlooredMod(sp.Function):
    """a % b with the sign of b, as the contract says (``t % T`` lies in [0, T))."""

    nargs = 2

    def fdiff(self, argindex=1):
        a, b = self.args
        return sp.Integer(1) if argindex == 1 else -sp.floor(a / b)

    def _pythoncode(self, printer):
        a, b = (printer._print(x) for x in self.args)
        return f"(({a}) % ({b}))"

    _numpycode = _pythoncode

    def _ccode(self, printer):
        a, b = (printer._print(x) for x in self.args)
        return f"e2h_fmod_floor({a}, {b})"


def floored_mod(a: sp.Basic, b: sp.Basic) -> FlooredMod:
    return FlooredMod(a, b)


class Table(sp.Function):
    """Linear interpolation in the table with index ``args[0]`` at ``args[1]``.

    Its derivative is its slope (:class:`TableSlope`): only time enters tables (signals do
    not depend on pressures), so it is needed only for the rate of a source's signal.
    """

    nargs = 2

    def fdiff(self, argindex=1):
        if argindex != 2:
            raise ValueError("a table's index is not a variable")
        return TableSlope(*self.args)

    def _pythoncode(self, printer):
        return f"table_{int(self.args[0])}({printer._print(self.args[1])})"

    _numpycode = _pythoncode

    def _ccode(self, printer):
        return f"e2h_table_{int(self.args[0])}({printer._print(self.args[1])})"


class TableSlope(sp.Function):
    """The slope of the table with index ``args[0]`` at ``args[1]``: piecewise constant.

    At a knot it is the slope of the segment being entered (that to the right of the knot,
    as time runs forward); before the first and from the last knot of a table that holds its
    end values, zero. Its own derivative is zero between the knots.
    """

    nargs = 2

    def fdiff(self, argindex=1):
        return sp.Integer(0)

    def _pythoncode(self, printer):
        return f"table_slope_{int(self.args[0])}({printer._print(self.args[1])})"

    _numpycode = _pythoncode

    def _ccode(self, printer):
        return f"e2h_table_slope_{int(self.args[0])}({printer._print(self.args[1])})"


def depends_on(expr: sp.Basic, symbols: set) -> bool:
    return bool(expr.free_symbols & symbols)
