"""What every code generator shares: naming the inputs, CSE, and printing one expression.

The C source (``c_backend``) and the standalone Python module (``standalone``) print the
same common-subexpression program: the time ``t``, the state ``y[i]`` and the run-time
constants ``c[i]`` (parameters first, then the constants derived from them) named alike
whatever the user called them, temporaries ``x0, x1, ...`` from ``sympy.cse`` with sympy's
defaults (as ``lambdify(cse=True)`` uses them, so that every backend rounds alike). This
module owns that, and the printing of a symbol by its given name; a target is a sympy code
printer mixed with :class:`NamedSymbolPrinter` plus a :class:`CodeGenerator` subclass that
knows how its language spells a statement and a function, and its templates in one module.
The functions of the expression language are called by the names the function registry
(:mod:`e2h_netlist.functions`) gives each target; the non-smooth ones are ``Piecewise``
(:mod:`e2h_netlist.symbolic`) and print as conditionals, so no target keeps a function
table of its own.
"""
from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..functions import printer_functions
from ..symbolic import TableSlope
from .program import Program


def table_slopes(prog: Program) -> list[int]:
    """The tables whose slope the program uses (the rate of a driven element's sources):
    only those get a slope function, so that other programs print as they always did."""
    used: set[int] = set()
    for expr in [*prog.rhs, *prog.jac_values, *prog.outputs, *prog.initial,
                 *(e for _, e in prog.constants), *(e for _, e in prog.steps or ())]:
        used.update(int(s.args[0]) for s in sp.sympify(expr).atoms(TableSlope))
    return sorted(used)


def input_names(prog: Program) -> dict[sp.Symbol, str]:
    """The printed name of every symbol the right-hand side, Jacobian and outputs may use."""
    return dict(prog.input_names)


def parameter_names(prog: Program) -> dict[sp.Symbol, str]:
    """The printed name of every parameter, as the constants see them: ``p[i]``."""
    return {s: f"p[{i}]" for i, s in enumerate(prog.eq.p)}


def inlined_constants(prog: Program) -> dict[sp.Symbol, sp.Expr]:
    """The run-time constants as expressions of the parameters only (earlier ones inlined)."""
    inlined: dict[sp.Symbol, sp.Expr] = {}
    for sym, expr in prog.constants:
        inlined[sym] = expr.xreplace(inlined)
    return inlined


def straight_line(exprs: Sequence, names: dict[sp.Symbol, str]
                  ) -> tuple[list[tuple[str, sp.Basic]], list[sp.Basic]]:
    """Common-subexpression elimination: ([(temporary name, expr)], [expr]), names extended.

    ``names`` gains the temporaries; every free symbol must be named (an unnamed one is a
    bug of the derivation, reported rather than printed as an undefined identifier).
    """
    exprs = [sp.sympify(e) for e in exprs]
    unknown = set().union(*(e.free_symbols for e in exprs)) - set(names) if exprs else set()
    if unknown:
        raise AssertionError(f"unnamed symbols in generated code: {sorted(map(str, unknown))}")
    # sympy's defaults, as lambdify(cse=True) uses them: the temporaries' names decide the
    # order of factors, hence the rounding; so the backends agree to the last bit
    replacements, reduced = sp.cse(exprs)
    block = []
    for sym, expr in replacements:
        names[sym] = sym.name
        block.append((sym.name, expr))
    return block, reduced


def is_boolean(expr: sp.Basic) -> bool:
    return isinstance(expr, sp.logic.boolalg.Boolean)


class NamedSymbolPrinter:
    """Mixed into a sympy code printer: every symbol printed by the name it was given.

    ``line`` prints one expression and refuses what the target cannot print (sympy's
    printers otherwise leave a comment or an undefined name in the text). The functions
    of the expression language are called by the names the registry gives them for this
    target (``function_names``, an attribute of :class:`e2h_netlist.functions.Function`).
    """

    language = "code"
    function_names = "c_name"

    def __init__(self, names: dict[sp.Symbol, str], settings: dict):
        super().__init__(settings)
        self.known_functions.update(printer_functions(self.function_names))
        self.names = names
        self._not_supported, self._number_symbols = set(), set()  # doprint() would set these

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self.names[expr]

    _print_Dummy = _print_Symbol

    def line(self, expr: sp.Basic) -> str:
        text = self._print(expr)
        if self._not_supported or self._number_symbols:
            missing = self._not_supported | {n for n, _ in self._number_symbols}
            raise AssertionError(f"not printable as {self.language}: "
                                 f"{sorted(map(str, missing))}")
        return text


class CodeGenerator:
    """The program of one circuit printed in one language.

    A subclass names its printer and spells the statement of a temporary;
    :meth:`statements` is the straight line of common subexpressions every generated
    function is made of.
    """

    printer_class: type[NamedSymbolPrinter]

    def __init__(self, prog: Program):
        self.prog = prog

    def printer(self, names: dict[sp.Symbol, str]) -> NamedSymbolPrinter:
        return self.printer_class(names)

    def temporary(self, name: str, expr: sp.Basic, text: str) -> str:
        """The statement that defines one common subexpression."""
        raise NotImplementedError

    def statements(self, exprs: Sequence, names: dict[sp.Symbol, str] | None = None
                   ) -> tuple[list[str], list[str]]:
        """(statements of the temporaries, the printed expressions); ``names`` defaults to
        :func:`input_names`."""
        names = dict(input_names(self.prog) if names is None else names)
        block, reduced = straight_line(exprs, names)
        printer = self.printer(names)
        return ([self.temporary(temp, e, printer.line(e)) for temp, e in block],
                [printer.line(e) for e in reduced])

    def jacobian_comments(self) -> list[str]:
        """What each Jacobian entry is, in the order of ``jac_rows``/``jac_cols``."""
        states = self.prog.eq.states
        return [f"d {states[i]}' / d {states[j]}"
                for i, j in zip(self.prog.jac_rows.tolist(), self.prog.jac_cols.tolist())]
