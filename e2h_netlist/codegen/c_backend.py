"""The C backend's generator: the program printed as C99 source and header text.

One C source per circuit (``c_source``) holds every run-time function: the constants from
the parameters, the initial state, the right-hand side, the sparse Jacobian values (in the
order of ``Program.jac_rows/jac_cols``) and the outputs. Each function is a straight line of
common subexpressions (:mod:`.base`) printed by sympy's C99 printer, the inputs named
``t``, ``y[i]`` and ``c[i]`` whatever the user called them. The same text is compiled and
loaded by :mod:`e2h_netlist.c_runtime` and written by ``e2h-compile``; this module only
prints, it never builds or loads anything.

No -ffast-math and no contraction of multiply-adds: the results must equal the numpy
backend's to rounding, not merely to a tolerance.

A big program (its straight line kept, :mod:`.program`) is printed by :mod:`.straight`
instead: no common-subexpression elimination, every function in parts, the source in
translation units that :mod:`e2h_netlist.cache` may compile apart.
"""
from __future__ import annotations

import re
from collections.abc import Callable, Sequence

import sympy as sp
from sympy.printing.c import C99CodePrinter, get_math_macros

from ..version import __version__
from . import straight
from .base import (CodeGenerator, NamedSymbolPrinter, inlined_constants, is_boolean,
                   table_slopes)
from .c_templates import (C_FILE_COMMENT, C_HEADER, C_HEADER_DEFAULTS, C_HEADER_IMPLICIT,
                          C_NEWTON, C_PRELUDE, C_SOLVE, C_TABLE, C_TABLE_PERIODIC,
                          C_TABLE_SLOPE, c_number_list, c_string_list)
from .newton import BALANCE, MAX_HALVINGS, MAX_ITERATIONS, NARROWEST, PROBE, RTOL
from .program import Program


class CPrinter(NamedSymbolPrinter, C99CodePrinter):
    """sympy's C99 printer with our names for every symbol and a one-line Piecewise."""

    language = "C"

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__(names, {"allow_unknown_functions": False})

    def _print_Pow(self, expr: sp.Pow) -> str:
        # as Python's printer does (cbrt and x*x round differently from pow): see module doc
        base, exp = expr.base, expr.exp
        if exp == sp.S.Half:
            return f"sqrt({self._print(base)})"
        if exp == -sp.S.Half:
            return f"(1.0/sqrt({self._print(base)}))"
        if exp == -1:
            return f"(1.0/{self.parenthesize(base, 50)})"
        return f"pow({self._print(base)}, {self._print(exp)})"

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        *branches, (last, cond) = expr.args
        text = self._print(last) if cond == sp.true else "NAN"
        if cond != sp.true:
            branches.append((last, cond))
        for value, condition in reversed(branches):
            text = f"(({self._print(condition)}) ? ({self._print(value)}) : ({text}))"
        return text


def _math_macros() -> str:
    values = {}
    for expr, macro in get_math_macros().items():  # several spellings of one constant
        values.setdefault(macro, expr)
    return "\n".join(f"#ifndef {macro}\n#define {macro} {sp.N(expr, 21)}\n#endif"
                     for macro, expr in sorted(values.items()))


class CGenerator(CodeGenerator):
    """The C source and header of one circuit; deterministic (same program, same bytes)."""

    printer_class = CPrinter

    def temporary(self, name: str, expr: sp.Basic, text: str) -> str:
        ctype = "int" if is_boolean(expr) else "double"
        return f"const {ctype} {name} = {text};"

    def assignments(self, exprs: Sequence, target: Callable[[int], str],
                    comments: Sequence[str]) -> list[str]:
        """The temporaries, then ``target(k) = exprs[k];`` with its comment, a line each."""
        body, values = self.statements(exprs)
        return body + [f"{target(k)} = {text};  /* {comment} */"
                       for k, (text, comment) in enumerate(zip(values, comments))]

    @staticmethod
    def function(signature: str, arguments: list[str], body: list[str]) -> str:
        """A C function; the ``arguments`` its body does not use are marked as such."""
        text = "\n".join(body)
        unused = [a for a in arguments if not re.search(rf"\b{a}\b", text)]
        lines = [signature, "{"] + [f"    (void){u};" for u in unused] + [f"    {b}" for b in body]
        return "\n".join(lines + ["}", ""])

    def tables(self) -> list[str]:
        out = []
        slopes = table_slopes(self.prog)
        for k, (ts, vs, periodic) in enumerate(self.prog.eq.tables):
            last = len(ts) - 1
            out.append(C_TABLE.format(
                index=k, n=len(ts), last=last, ts=c_number_list(ts), vs=c_number_list(vs),
                ends="repeated with period t[-1] - t[0]" if periodic else "end values held",
                periodic=C_TABLE_PERIODIC.format(last=last) if periodic else ""))
            if k in slopes:
                out.append(C_TABLE_SLOPE.format(
                    index=k, n=len(ts), last=last, ts=c_number_list(ts), vs=c_number_list(vs),
                    ends="repeated with period t[-1] - t[0]" if periodic else "zero where the "
                    "end values are held",
                    periodic=C_TABLE_PERIODIC.format(last=last) if periodic else ""))
        return out

    def comment(self) -> str:
        prog, eq = self.prog, self.prog.eq
        constants = list(eq.parameters) + [sym.name for sym, _ in prog.constants]
        return C_FILE_COMMENT.format(
            name=eq.name, version=__version__,
            states=", ".join(f"y[{i}] {s}" for i, s in enumerate(eq.states)) or "none",
            constants=", ".join(f"c[{i}] {n}" for i, n in enumerate(constants)) or "none")

    def arrays(self) -> list[str]:
        prog, eq, name = self.prog, self.prog.eq, self.prog.eq.name

        def ints(values: list[int]) -> str:
            return "{" + (", ".join(map(str, values)) or "0") + "}"

        return [f"const char *const e2h_{name}_state_names[] = {c_string_list(eq.states)};",
                f"const char *const e2h_{name}_parameter_names[] = "
                f"{c_string_list(eq.parameters)};",
                f"const char *const e2h_{name}_output_names[] = "
                f"{c_string_list(prog.output_names)};",
                f"const int e2h_{name}_jac_rows[] = {ints(prog.jac_rows.tolist())};",
                f"const int e2h_{name}_jac_cols[] = {ints(prog.jac_cols.tolist())};", ""]

    def constants_body(self) -> list[str]:
        """c = parameters, then the constants inlined into the parameters as one straight
        line, as the numpy backend computes them: the same operations in the same order
        round alike."""
        n = len(self.prog.eq.p)
        inlined = inlined_constants(self.prog)
        return [f"for (int i = 0; i < {n}; ++i) c[i] = p[i];"] + self.assignments(
            list(inlined.values()), lambda k: f"c[{n + k}]", [s.name for s in inlined])

    def straight_source(self) -> str:
        """The source of a big program: its straight line in parts, in translation units."""
        prog, eq, name = self.prog, self.prog.eq, self.prog.eq.name
        ns, no, n = len(eq.x), len(prog.outputs), len(eq.p)
        sizes = [ns, len(eq.p), len(prog.c), len(prog.jac_values), no]
        at_time = "double t, const double *y, const double *c, double *{}"
        declarations, definitions, cold = [], [], []

        nz = len(prog.z)

        def add(signature, arguments, call, lines, slots, implicit=None):
            more, texts = straight.c_function(name, signature, arguments, call, lines, slots,
                                              implicit)
            declarations.extend(more)
            # the outputs are computed once per output time, not at every solver step
            (cold if signature.startswith("outputs") else definitions).extend(texts)

        add("constants(const double *p, double *c)", "const double *p, double *c", "p, c",
            [f"for (int i = 0; i < {n}; ++i) c[i] = p[i];"]
            + straight.constants_statements(prog, "c"), 0)
        for fname, out, exprs in (("initial", "y0", prog.initial), ("rhs", "dydt", prog.rhs),
                                  ("jac", "values", prog.jac_values),
                                  ("outputs", "out", prog.outputs)):
            lines, slots = straight.c_statements(prog, exprs, out)
            if fname == "initial":
                add("initial(const double *c, double *y0)", "const double *c, double *y0",
                    "c, y0", lines, slots)
            else:
                count = {"dydt": ns, "values": len(prog.jac_values), "out": no}[out]
                add(f"{fname}({at_time.format(out)})", at_time.format(out), f"t, y, c, {out}",
                    lines, slots, (nz, out, count) if nz else None)
        if nz:  # each cluster's Newton step and cold start, Newton's method and the solve
            declarations.append("int e2h_{0}_solve(double t, const double *y, const double *c, "
                                "double *z);".format(name))
            clusters = []  # declared where the solve needs them, not in every unit's head
            for k, (_, exprs) in enumerate(prog.blocks):
                for fname, values in ((f"e2h_{name}_step_{k}", exprs),
                                      (f"e2h_{name}_guess_{k}", prog.guesses[k])):
                    declaration, definition = straight.c_cluster_function(prog, fname, values)
                    clusters.append(declaration)
                    definitions.append(definition)
            newton, solve = self.implicit_functions(cluster_functions=False)
            definitions.append(("\n".join(clusters + ["", newton, solve]), 0))
        first = "\n".join(self.arrays() + [
            self.function(f"void e2h_{name}_layout(int *sizes)", ["sizes"],
                          ["; ".join(f"sizes[{i}] = {v}" for i, v in enumerate(sizes)) + ";"]),
            self.function(f"void e2h_{name}_outputs_n(long n, const double *t, const double *y, "
                          "const double *c, double *out)", ["n", "t", "y", "c", "out"],
                          [f"for (long k = 0; k < n; ++k) e2h_{name}_outputs(t[k], y + k * {ns}, "
                           f"c, out + k * {no});"])])
        prelude = C_PRELUDE.format(math_macros=_math_macros()).replace(
            "#include <math.h>\n", "#include <math.h>\n#include <stdlib.h>\n")
        head = [self.comment(), prelude, *self.tables(),
                f"void e2h_{name}_outputs(double t, const double *y, const double *c, "
                "double *out);", *declarations, ""]
        return ("\n".join(head) + straight.units([(first, 0)] + definitions)
                + straight.units(cold, cold=True))

    def source(self) -> str:
        prog, eq, name = self.prog, self.prog.eq, self.prog.eq.name
        if prog.steps is not None:
            return self.straight_source()
        ns, no = len(eq.x), len(prog.outputs)
        sizes = [ns, len(eq.p), len(prog.c), len(prog.jac_values), no]
        at_time = "(double t, const double *y, const double *c, double *{})"
        functions = [
            ("layout(int *sizes)", ["sizes"],
             ["; ".join(f"sizes[{i}] = {v}" for i, v in enumerate(sizes)) + ";"]),
            ("constants(const double *p, double *c)", ["p", "c"], self.constants_body()),
            ("initial(const double *c, double *y0)", ["c", "y0"],
             self.assignments(prog.initial, "y0[{}]".format, eq.states)),
            ("rhs" + at_time.format("dydt"), ["t", "y", "c", "dydt"],
             self.assignments(prog.rhs, "dydt[{}]".format, eq.states)),
            ("jac" + at_time.format("values"), ["t", "y", "c", "values"],
             self.assignments(prog.jac_values, "values[{}]".format, self.jacobian_comments())),
            ("outputs" + at_time.format("out"), ["t", "y", "c", "out"],
             self.assignments(prog.outputs, "out[{}]".format, prog.output_names)),
            ("outputs_n(long n, const double *t, const double *y, const double *c, "
             "double *out)", ["n", "t", "y", "c", "out"],
             [f"for (long k = 0; k < n; ++k) e2h_{name}_outputs(t[k], y + k * {ns}, c, "
              f"out + k * {no});"]),
        ]
        if prog.blocks:  # every function at (t, y) solves the implicit clusters first
            nz = len(prog.z)
            for k, (_, args, body) in enumerate(functions[3:6], start=3):
                target = args[3]
                count = {"dydt": ns, "values": len(prog.jac_values), "out": no}[target]
                functions[k][2][:0] = [
                    f"double z[{nz}];",
                    f"if (e2h_{name}_solve(t, y, c, z) >= 0) {{",
                    f"    for (int i = 0; i < {count}; ++i) {target}[i] = NAN;",
                    "    return;", "}"]
        parts = [self.comment(), C_PRELUDE.format(math_macros=_math_macros()), *self.tables(),
                 *self.arrays()]
        if prog.blocks:
            parts += self.implicit_functions()
        parts += [self.function(f"void e2h_{name}_{signature}", args, body)
                  for signature, args, body in functions]
        return "\n".join(parts)

    def implicit_functions(self, cluster_functions: bool = True) -> list[str]:
        """Newton's method, each cluster's step (residuals, then the Newton step) and the
        solve of all clusters in order; without ``cluster_functions`` (a big program prints
        them itself, :mod:`.straight`) Newton's method and the solve alone."""
        prog, name = self.prog, self.prog.eq.name
        sizes = [len(b.z) for b in prog.eq.blocks]
        parts = [C_NEWTON.format(max_n=max(sizes), max_iterations=MAX_ITERATIONS,
                                 max_halvings=MAX_HALVINGS, rtol=repr(RTOL),
                                 balance=repr(BALANCE), probe=repr(PROBE),
                                 narrowest=repr(NARROWEST))]
        for k, (first, exprs) in enumerate(prog.blocks if cluster_functions else ()):
            comments = [f"g {node}" for node in prog.eq.blocks[k].nodes] + \
                [f"dz {node}" for node in prog.eq.blocks[k].nodes] + \
                [f"scale {node}" for node in prog.eq.blocks[k].nodes]
            body = self.assignments(exprs, "out[{}]".format, comments)
            parts.append(self.function(
                f"static void e2h_{name}_step_{k}(double t, const double *y, const double *c, "
                "const double *z, double *out)", ["t", "y", "c", "z", "out"], body))
            body = self.assignments(prog.guesses[k], "out[{}]".format,
                                    [f"start {node}" for node in prog.eq.blocks[k].nodes])
            parts.append(self.function(
                f"static void e2h_{name}_guess_{k}(double t, const double *y, const double *c, "
                "const double *z, double *out)", ["t", "y", "c", "z", "out"], body))
        parts.append(C_SOLVE.format(
            name=name, nz=len(prog.z), nblocks=len(sizes),
            steps=", ".join(f"e2h_{name}_step_{k}" for k in range(len(sizes))),
            guesses=", ".join(f"e2h_{name}_guess_{k}" for k in range(len(sizes))),
            firsts=", ".join(str(first) for first, _ in prog.blocks),
            sizes=", ".join(map(str, sizes))))
        return parts

    def header(self, defaults: dict[str, float] | None = None,
               derived: dict[str, str] | None = None) -> str:
        prog, eq = self.prog, self.prog.eq
        block = ""
        if defaults is not None and eq.parameters:
            rows = []
            for i, pname in enumerate(eq.parameters):
                note = f" = {derived[pname]}, derived" if derived and pname in derived else ""
                rows.append(f"    {defaults[pname]!r},  /* p[{i}] {pname}{note} */")
            block = C_HEADER_DEFAULTS.format(name=eq.name, rows="\n".join(rows))
        if prog.blocks:
            block += C_HEADER_IMPLICIT.format(name=eq.name, NAME=eq.name.upper(),
                                              nz=len(prog.z))
        return C_HEADER.format(name=eq.name, NAME=eq.name.upper(), version=__version__,
                               n_states=len(eq.x), n_parameters=len(eq.p),
                               n_constants=len(prog.c), n_jac=len(prog.jac_values),
                               n_outputs=len(prog.outputs), defaults=block)


def c_source(prog: Program) -> str:
    """The whole C source of one circuit; deterministic (same program, same bytes)."""
    return CGenerator(prog).source()


def c_header(prog: Program, defaults: dict[str, float] | None = None,
             derived: dict[str, str] | None = None) -> str:
    """The header of :func:`c_source`, with the default parameter values when given."""
    return CGenerator(prog).header(defaults, derived)
