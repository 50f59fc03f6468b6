"""The standalone numpy module: the circuit's solver as plain Python, numpy and math only.

What ``e2h-compile`` writes as ``<name>_numpy.py``: it runs without the netlist, sympy or
this package. Its right-hand side is printed exactly as the numpy backend's (sympy's
Python printer after the same common-subexpression elimination, :mod:`.base`), so both
agree to the last bit; the parameters, derived ones included, and the period are printed
from the netlist's expressions. The fixed text of the module is in :mod:`.python_templates`.

A circuit with implicit clusters (:mod:`.newton`) gets the same Newton iteration the
library runs: the text of :mod:`.newton`'s Python functions is copied into the module as it
is (one source, so the module cannot drift from the library), each cluster's step function
and cold start are printed beside the right-hand side, and ``rhs``, ``jac_values`` and
``outputs`` solve the clusters first, from the last solution, as the numpy backend does. Its
arithmetic is IEEE's, as the numpy backend's and C's: ``math`` in such a module holds numpy's
functions (NaN and inf where the math module raises: Newton's trial points may leave a law's
domain, and a common subexpression of a branch not taken is computed too). An explicit
circuit's module is unchanged by this.
"""
from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Sequence

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..version import __version__
from .. import expressions as ex
from ..netlist import Netlist, parameter_order
from . import newton, straight
from .base import (CodeGenerator, NamedSymbolPrinter, inlined_constants, parameter_names,
                   table_slopes)
from .numpy_backend import IEEE_FUNCTIONS
from .program import Program
from .python_templates import (IEEE_MATH, IMPLICIT, INTERP, MODULE_HEAD, SLOPE, TABLE,
                               TABLE_SLOPE, TAIL)

# what the module copies of newton.py: its constants and its Python functions, as they are
NEWTON_CONSTANTS = ("RTOL", "MAX_ITERATIONS", "MAX_HALVINGS", "BALANCE", "PROBE", "NARROWEST")
NEWTON_FUNCTIONS = (newton.evaluate, newton.balanced, newton._norm, newton.newton,
                    newton.scale_of)


class PythonPrinter(NamedSymbolPrinter, PythonCodePrinter):
    """sympy's Python printer (``math.`` functions) with our names for every symbol."""

    language = "Python"
    function_names = "python_name"

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__(names, {"fully_qualified_modules": True})


class PythonGenerator(CodeGenerator):
    """The standalone module of one netlist; deterministic (same netlist, same bytes)."""

    printer_class = PythonPrinter

    def __init__(self, net: Netlist, prog: Program):
        super().__init__(prog)
        self.net = net

    def temporary(self, name: str, expr: sp.Basic, text: str) -> str:
        return f"{name} = {text}"

    @staticmethod
    def function(signature: str, doc: str, body: list[str]) -> str:
        return "\n".join([f"def {signature}:", f'    """{doc}"""']
                         + [f"    {b}" for b in body]) + "\n"

    def list_function(self, signature: str, doc: str, exprs: Sequence, comments: Sequence[str],
                      wrap: str = "np.array([{}], dtype=float)", floats: bool = True) -> str:
        """``floats``: the state as plain floats first (an explicit circuit's functions);
        an implicit circuit's inner functions take the IEEE scalars they are given."""
        if self.prog.steps is not None:  # a big program: its straight line, as the backend
            body, _ = straight.statements(self.prog, exprs, "python", "out[{}]".format)
            body.insert(0, f"out = [0.0] * {len(exprs)}")
            if "y" in signature:
                body.insert(0, "y = np.asarray(y, dtype=float).tolist()")
            body.append("return " + wrap.format("*out"))
            return self.function(signature, doc, body)
        body, values = self.statements(exprs)
        if "y" in signature and floats:  # plain floats: faster than numpy scalars, and as the backend rounds
            body.insert(0, "y = np.asarray(y, dtype=float).tolist()")
        items = "".join(f"\n        {v},  # {c}" for v, c in zip(values, comments))
        body.append("return " + wrap.format(items + "\n    " if items else ""))
        return self.function(signature, doc, body)

    def parameter_expr(self, expr: ex.Expression) -> sp.Expr:
        eq = self.prog.eq
        symbols = dict(zip(eq.parameters, eq.p))

        def no_pressure(node):
            raise AssertionError("parameters do not depend on pressures")

        return sp.sympify(ex.to_sympy(expr, symbols.__getitem__, no_pressure, eq.t))

    def head(self, defaults: dict[str, float], derived: dict[str, str]) -> str:
        prog, eq = self.prog, self.prog.eq
        return MODULE_HEAD.format(
            name=eq.name, version=__version__, states=list(eq.states),
            state_kinds=list(eq.state_kinds),
            parameters=", ".join(f"{n!r}: {defaults[n]!r}" for n in eq.parameters),
            derived=derived, outputs=list(prog.output_names), jac_rows=prog.jac_rows.tolist(),
            jac_cols=prog.jac_cols.tolist(), n_constants=len(prog.c))

    def parameters_function(self, defaults: dict[str, float]) -> str:
        net, eq = self.net, self.prog.eq
        index = {n: i for i, n in enumerate(eq.parameters)}
        p_printer = self.printer(parameter_names(self.prog))
        body = ["values = dict(overrides or {})",
                "unknown = sorted(set(values) - set(PARAMETERS))",
                "if unknown:",
                "    raise ValueError(f'unknown parameters {unknown} (known: {list(PARAMETERS)})')",
                f"p = [0.0] * {len(eq.parameters)}"]
        for pname in parameter_order(net.parameters):
            expr = net.parameters[pname].expr
            value = repr(defaults[pname]) if expr.is_number else \
                p_printer.line(self.parameter_expr(expr))
            body.append(f"p[{index[pname]}] = float(values[{pname!r}]) if {pname!r} in values "
                        f"else {value}  # {pname}")
        body.append("return p")
        return self.function("parameters(overrides=None)",
                             "Every parameter value (PARAMETERS order); derived ones follow "
                             "the overrides.", body)

    def period_function(self) -> str:
        if self.net.period is None:
            body = ["return None"]
        else:
            printer = self.printer(parameter_names(self.prog))
            body = [f"return float({printer.line(self.parameter_expr(self.net.period))})"]
        return self.function("period(p)", "The cycle length, or None.", body)

    def constants_function(self) -> str:
        if self.prog.steps is not None:  # a big program: its straight line, as the backend
            body = [f"c = [float(v) for v in p] + [0.0] * {len(self.prog.constants)}"]
            body += straight.constants_statements(self.prog, "python") + ["return c"]
            return self.function("constants(p)", "The run-time constants c: the parameters, "
                                                 "then what depends on them only.", body)
        inlined = inlined_constants(self.prog)
        body, values = self.statements(list(inlined.values()), parameter_names(self.prog))
        items = "".join(f"\n        {v},  # {s.name}" for v, s in zip(values, inlined))
        body.append(f"return [float(v) for v in p] + [{items}\n    ]" if items else
                    "return [float(v) for v in p]")
        return self.function("constants(p)", "The run-time constants c: the parameters, "
                                             "then what depends on them only.", body)

    def implicit_functions(self) -> list[str]:
        """The Newton iteration (newton.py's text), each cluster's step function and cold
        start, the right-hand side, Jacobian and outputs in the unknowns z, and the
        wrappers that solve for z first (python_templates.IMPLICIT)."""
        prog, eq = self.prog, self.prog.eq
        out = ["\n\n# --- the implicit clusters: newton.py's iteration, as the library runs it\n"]
        out += [f"{name} = {getattr(newton, name)!r}\n" for name in NEWTON_CONSTANTS]
        out += ["\n\n" + inspect.getsource(f) for f in NEWTON_FUNCTIONS]
        clusters = []
        for k, ((first, exprs), block, guess) in enumerate(zip(prog.blocks, eq.blocks,
                                                               prog.guesses)):
            n = len(block.z)
            comments = ([f"residual at {node}" for node in block.nodes]
                        + [f"Newton step of P[{node}]" for node in block.nodes]
                        + [f"scale of the residual at {node}" for node in block.nodes])
            out.append("\n\n" + self.list_function(
                f"cluster_{k}(t, y, c, z)", f"Cluster {k} ({', '.join(block.elements)}): its "
                "residuals, Newton step and the residuals' scales.", exprs, comments,
                wrap="[{}]", floats=False))
            out.append("\n\n" + self.list_function(
                f"guess_{k}(t, y, c, z)", f"Cluster {k}'s cold start: the pressures around.",
                guess, [f"P[{node}]" for node in block.nodes], wrap="[{}]", floats=False))
            clusters.append(f"(cluster_{k}, guess_{k}, {first}, {n})")
        for name, doc, exprs, comments in [
                ("rhs_z", "dy/dt at the clusters' solution z.", prog.rhs, eq.states),
                ("jac_values_z", "The Jacobian's entries at z (JAC_ROWS, JAC_COLS).",
                 prog.jac_values, self.jacobian_comments()),
                ("outputs_z", "Every output of OUTPUTS at z.", prog.outputs,
                 prog.output_names)]:
            out.append("\n\n" + self.list_function(f"{name}(t, y, c, z)", doc, exprs,
                                                    comments, wrap="[{}]", floats=False))
        out.append(IMPLICIT.format(clusters=", ".join(clusters), nz=len(prog.z)))
        return out

    def ieee_math(self) -> str:
        """The ``math`` of an implicit module: the math module's names, numpy's functions."""
        names = ", ".join(f"{k}=np.{f.__name__}" for k, f in sorted(IEEE_FUNCTIONS.items()))
        return IEEE_MATH.format(functions=names)

    def source(self) -> str:
        net, prog, eq = self.net, self.prog, self.prog.eq
        defaults = net.resolve_parameters()
        derived = {n: " ".join(p.expr.text.split()) for n, p in net.parameters.items()
                   if not p.expr.is_number}
        out = [self.head(defaults, derived)]
        if prog.blocks:
            out.append(self.ieee_math())
        out.append(INTERP)
        for k, (ts, vs, periodic) in enumerate(eq.tables):
            data = f"{[float(v) for v in ts]!r}, {[float(v) for v in vs]!r}, {bool(periodic)!r}"
            out.append(TABLE.format(k=k, data=data))
        slopes = table_slopes(prog)
        if slopes:
            out.append(SLOPE)
        out += [TABLE_SLOPE.format(k=k) for k in slopes]
        out += ["\n\n" + self.parameters_function(defaults), "\n\n" + self.period_function(),
                "\n\n" + self.constants_function(),
                "\n\n" + self.list_function("initial(c)", "The initial state.", prog.initial,
                                            eq.states)]
        if prog.blocks:
            return "".join(out + self.implicit_functions() + [TAIL])
        out += ["\n\n" + self.list_function("rhs(t, y, c)", "dy/dt.", prog.rhs, eq.states),
                "\n\n" + self.list_function("jac_values(t, y, c)",
                                            "The Jacobian's entries at (JAC_ROWS, JAC_COLS).",
                                            prog.jac_values, self.jacobian_comments()),
                "\n\n" + self.list_function("outputs(t, y, c)",
                                            "Every output of OUTPUTS at one time point.",
                                            prog.outputs, prog.output_names, wrap="[{}]"),
                TAIL]
        return "".join(out)


def module_source(net: Netlist, prog: Program) -> str:
    """The whole module text; deterministic (same netlist, same bytes)."""
    return PythonGenerator(net, _live_modes(prog)).source()


def _live_modes(prog: Program) -> Program:
    """``prog`` with the mode of every law locked to one (``ElementKind.modes``) replaced by
    the mode its state calls for, evaluated live: the module runs solve_ivp, without the
    events that set the modes in the library's runs (docs/events.md)."""
    eq = prog.eq
    if not eq.modes:
        return prog
    live = {mode: expr for _, mode, _, _, expr in eq.modes}
    if prog.steps is None:  # inlined: the live modes too, through the derivation's line
        constant = set(eq.p) | {sym for sym, _ in prog.constants}
        value: dict = {}
        for sym, expr in eq.assignments:
            if sym not in constant:
                value[sym] = expr.xreplace(value)
        live = {mode: sp.sympify(expr).xreplace(value) for mode, expr in live.items()}

    def sub(exprs):
        return [sp.sympify(e).xreplace(live) for e in exprs]

    return dataclasses.replace(
        prog, rhs=sub(prog.rhs), jac_values=sub(prog.jac_values), outputs=sub(prog.outputs),
        blocks=[(first, sub(exprs)) for first, exprs in prog.blocks],
        steps=None if prog.steps is None else [(sym, sub([e])[0]) for sym, e in prog.steps])
