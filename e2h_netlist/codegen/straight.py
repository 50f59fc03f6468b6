"""Big circuits: the derivation's straight line printed as it is, one statement a step.

A circuit of thousands of elements is mostly sums of a few products (junction pressures,
flows); the derivation already names every shared value, so common-subexpression
elimination finds nothing worth its cost (it grows faster than the circuit), and sympy's
printers spend most of their time ordering terms. Here each function of a big program
(:attr:`Program.steps` set) is the steps it needs, in order, then its results, printed by
:class:`FastPrinter`: a walk of the expression tree in sympy's argument order, fully
parenthesised, the same walk for C and for Python, so that both backends perform the same
operations in the same order and agree to the last bit. Numbers are printed as the
shortest text that reads back as the same double (``repr``), in both languages.

The C text of a big program is cut into parts of at most ``PART`` statements, each its own
function writing the steps into a work array: a compiler's time grows faster than the
length of one function, and the parts can be compiled as separate translation units
(:data:`UNIT_MARK`, :func:`e2h_netlist.cache.shared_library`) on several cores. Results
that are plain numbers (a linear circuit's Jacobian) are a table in C, copied in a loop:
statements cost the compiler far more than data.

With implicit clusters, each cluster's Newton step (its residuals, step and scales) and
its cold start are small functions of (t, y, c, z) of the steps they need, and the
functions at (t, y) solve the clusters first (:mod:`.newton`, the same loop in both
languages); in Python on numpy scalars, so that a trial point beyond a law's domain gives
NaN as in C. A law's own sympy function (a stenosis's flow) is printed by the walk of its
``formula()``, the guarded expression its own printers write.
"""
from __future__ import annotations

import functools
from collections import ChainMap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp
from sympy.logic.boolalg import BooleanFalse, BooleanTrue

from .. import symbolic
from ..cache import COLD_UNIT_MARK, UNIT_MARK
from ..functions import printer_functions
from .program import Program

PART = 400  # statements in one C function
UNIT_STATEMENTS = 6000  # statements in one translation unit of the C source
UNIT_CHARACTERS = 400_000  # and characters
DATA_FROM = 64  # plain numbers among a C function's results from which they are a table

_RELATIONS = {"StrictGreaterThan": ">", "GreaterThan": ">=", "StrictLessThan": "<",
              "LessThan": "<=", "Equality": "==", "Unequality": "!="}


@dataclass(frozen=True)
class Language:
    """How one target spells what the walk meets."""

    name: str  # "c", "python" or "numpy"
    functions: dict[str, str]  # sympy function class name -> printed name

    def conditional(self, cond: str, a: str, b: str) -> str:
        if self.name == "c":
            return f"(({cond}) ? ({a}) : ({b}))"
        if self.name == "python":
            return f"(({a}) if ({cond}) else ({b}))"
        return f"numpy.where({cond}, {a}, {b})"

    def logic(self, op: str, parts: list[str]) -> str:
        word = {"c": {"and": " && ", "or": " || "}, "python": {"and": " and ", "or": " or "},
                "numpy": {"and": " & ", "or": " | "}}[self.name][op]
        return "(" + word.join(f"({p})" for p in parts) + ")"

    def negation(self, a: str) -> str:
        return {"c": f"(!({a}))", "python": f"(not ({a}))", "numpy": f"(~({a}))"}[self.name]

    def power(self, base: str, exp: str) -> str:
        return f"pow({base}, {exp})" if self.name == "c" else f"(({base})**({exp}))"

    def sqrt(self, a: str) -> str:
        return {"c": f"sqrt({a})", "python": f"math.sqrt({a})",
                "numpy": f"numpy.sqrt({a})"}[self.name]

    def absolute(self, a: str) -> str:
        return {"c": f"fabs({a})", "python": f"abs({a})", "numpy": f"numpy.abs({a})"}[self.name]

    def constant(self, value: bool) -> str:
        if self.name == "c":
            return "1" if value else "0"
        return "True" if value else "False"

    def fmod(self, a: str, b: str) -> str:
        return f"e2h_fmod_floor({a}, {b})" if self.name == "c" else f"(({a}) % ({b}))"

    def table(self, k: int, x: str, what: str = "") -> str:
        return f"e2h_table_{what}{k}({x})" if self.name == "c" else f"table_{what}{k}({x})"


def language(name: str) -> Language:
    attribute = {"c": "c_name", "python": "python_name", "numpy": "numpy_name"}[name]
    return Language(name, printer_functions(attribute))


def number(value: sp.Basic, lang: Language) -> str:
    """A number as the same double in every language: ``repr`` of its float value."""
    if value.is_Integer and abs(int(value)) < 2 ** 53:
        text = str(int(value))
    elif value.is_Rational and not value.is_Integer:
        p, q = int(value.p), int(value.q)
        if abs(p) < 2 ** 53 and q < 2 ** 53:
            return f"({float(p)!r}/{float(q)!r})"  # the division rounds alike everywhere
        text = repr(float(value))
    else:
        text = repr(float(value))
    if text in ("inf", "-inf"):  # a degenerate point's slope (program._signed_infinity)
        text = text.replace("inf", {"c": "INFINITY", "python": "math.inf",
                                    "numpy": "numpy.inf"}[lang.name])
    if text == "nan":
        raise AssertionError(f"not printable as a number: {value}")
    return f"({text})" if text.startswith("-") else text


class FastPrinter:
    """Prints an expression by a walk in argument order, for one language.

    ``names`` names every symbol (inputs, steps); anything the walk does not know is an
    error, not a guess: the straight line of a circuit is made of a few kinds of nodes.
    """

    def __init__(self, names: Mapping[sp.Symbol, str], lang: Language):
        self.names = names
        self.lang = lang

    def __call__(self, e: sp.Basic) -> str:
        lang = self.lang
        if e.is_Symbol:
            return self.names[e]
        if e.is_Number or isinstance(e, sp.NumberSymbol):
            return number(e, lang)
        if e.is_Add:
            return "(" + " + ".join(self(a) for a in e.args) + ")"
        if e.is_Mul:
            return "(" + "*".join(self(a) for a in e.args) + ")"
        if e.is_Pow:
            base, exp = e.args
            if exp == sp.S.Half:
                return lang.sqrt(self(base))
            if exp == -1:
                return f"({number(sp.S.One, lang)}/{self(base)})"
            if exp == -sp.S.Half:
                return f"({number(sp.S.One, lang)}/{lang.sqrt(self(base))})"
            return lang.power(self(base), self(exp))
        if isinstance(e, sp.Piecewise):
            *branches, (last, cond) = e.args
            if cond == sp.true:
                text = self(last)
            else:  # no branch holds: not a number
                text = {"c": "NAN", "python": "math.nan", "numpy": "numpy.nan"}[lang.name]
                branches = list(e.args)
            for value, condition in reversed(branches):
                text = lang.conditional(self(condition), self(value), text)
            return text
        if isinstance(e, (BooleanTrue, BooleanFalse)):
            return lang.constant(bool(e))
        if e.is_Relational:
            return f"({self(e.lhs)} {_RELATIONS[type(e).__name__]} {self(e.rhs)})"
        if isinstance(e, sp.And):
            return lang.logic("and", [self(a) for a in e.args])
        if isinstance(e, sp.Or):
            return lang.logic("or", [self(a) for a in e.args])
        if isinstance(e, sp.Not):
            return lang.negation(self(e.args[0]))
        if isinstance(e, sp.Abs):
            return lang.absolute(self(e.args[0]))
        if isinstance(e, sp.sign):
            a = self(e.args[0])
            one, zero = number(sp.S.One, lang), number(sp.S.Zero, lang)
            return lang.conditional(f"({a} > {zero})", one, lang.conditional(
                f"({a} < {zero})", f"(-{one})", zero))
        if isinstance(e, symbolic.FlooredMod):
            return lang.fmod(self(e.args[0]), self(e.args[1]))
        if isinstance(e, symbolic.Table):
            return lang.table(int(e.args[0]), self(e.args[1]))
        if isinstance(e, symbolic.TableSlope):
            return lang.table(int(e.args[0]), self(e.args[1]), "slope_")
        if isinstance(e, sp.Function) and type(e).__name__ in lang.functions:
            return f"{lang.functions[type(e).__name__]}({', '.join(self(a) for a in e.args)})"
        if isinstance(e, sp.Function) and hasattr(e, "formula"):  # a law's own function
            return self(_formula(e))
        raise AssertionError(f"not printable by the straight-line printer: {type(e).__name__}")


@functools.lru_cache(maxsize=1 << 16)
def _formula(e: sp.Function) -> sp.Basic:
    """A function's ``formula()``, once: a cluster's steps are printed in several functions."""
    return e.formula()


def needed(prog: Program, exprs: Sequence[sp.Basic]) -> list[tuple[sp.Symbol, sp.Expr]]:
    """The steps ``exprs`` depend on, in program order."""
    steps = prog.steps or []
    at, uses = prog.step_index, prog.step_uses
    want: set[int] = set()
    stack = [at[s] for e in exprs for s in sp.sympify(e).free_symbols if s in at]
    while stack:
        k = stack.pop()
        if k in want:
            continue
        want.add(k)
        stack.extend(uses[k])
    return [steps[k] for k in sorted(want)]


def statements(prog: Program, exprs: Sequence[sp.Basic], lang: str, target,
               names: dict[sp.Symbol, str] | None = None) -> tuple[list[str], int]:
    """(statements, work slots): the steps ``exprs`` need into the work slots, then
    ``target(k) = exprs[k]``. C writes a work array ``w[j]``, Python locals ``wj``."""
    steps = needed(prog, exprs)
    spell = "w[{}]".format if lang == "c" else "w{}".format
    local = {sym: spell(j) for j, (sym, _) in enumerate(steps)}
    printer = FastPrinter(ChainMap(local, prog.input_names if names is None else names),
                          language(lang))
    end = ";" if lang == "c" else ""
    lines = [f"{spell(j)} = {printer(expr)}{end}" for j, (_, expr) in enumerate(steps)]
    lines += [f"{target(k)} = {printer(sp.sympify(e))}{end}" for k, e in enumerate(exprs)]
    return lines, len(steps)


def c_statements(prog: Program, exprs: Sequence[sp.Basic], out: str) -> tuple[list[str], int]:
    """:func:`statements` in C into ``out[k]``, the results that are plain numbers (a
    linear circuit's Jacobian) as data: one table copied in a loop rather than a statement
    each, which costs the C compiler far less. The same doubles as the Python text's."""
    exprs = [sp.sympify(e) for e in exprs]
    data = [(k, e) for k, e in enumerate(exprs) if e.is_Float or e.is_Integer]
    if len(data) < DATA_FROM:
        return statements(prog, exprs, "c", f"{out}[{{}}]".format)
    at = [k for k, e in enumerate(exprs) if not (e.is_Float or e.is_Integer)]
    lines, slots = statements(prog, [exprs[k] for k in at], "c", lambda j: f"{out}[{at[j]}]")
    n = len(data)
    table = (f"static const int at[{n}] = {{{', '.join(str(k) for k, _ in data)}}}; "
             f"static const double value[{n}] = {{{', '.join(repr(float(e)) for _, e in data)}}}; "
             f"for (int i = 0; i < {n}; ++i) {out}[at[i]] = value[i];")
    return [table] + lines, slots


def constants_statements(prog: Program, lang: str) -> list[str]:
    """c[n + k] = constant k, in terms of p and the earlier constants, as the same line in
    both languages (the parameters are copied into c[0..n) first)."""
    n = len(prog.eq.p)
    names = {s: f"c[{i}]" for i, s in enumerate(prog.c)}
    printer = FastPrinter(names, language(lang))
    end = ";" if lang == "c" else ""
    return [f"c[{n + k}] = {printer(expr)}{end}" for k, (_, expr) in enumerate(prog.constants)]


# --- C ---------------------------------------------------------------------------------
def c_function(name: str, signature: str, arguments: str, call: str, lines: list[str],
               slots: int, implicit: tuple[int, str, int] | None = None
               ) -> tuple[list[str], list[tuple[str, int]]]:
    """(declarations, [(definition, statements)]) of one C function of a big program:
    parts of at most ``PART`` statements (into a work array of ``slots`` values when there
    are steps), called in order by the function ``e2h_<name>_<signature>``.

    ``implicit`` (unknowns, target, count): the function solves the implicit clusters
    first (``e2h_<name>_solve``) into an array ``z`` that the parts read; where that fails,
    ``target[0..count)`` is NaN."""
    parts = [lines[i:i + PART] for i in range(0, len(lines), PART)]
    base = signature.split("(")[0]
    extra = (", const double *z" if implicit else "") + (", double *w" if slots else "")
    passed = (", z" if implicit else "") + (", w" if slots else "")
    declarations, definitions = [], []
    for j, body in enumerate(parts):
        head = f"void e2h_{name}_{base}_part_{j}({arguments}{extra})"
        declarations.append(head + ";")
        definitions.append(("\n".join([head, "{"] + [f"    {b}" for b in body] + ["}", ""]),
                            len(body)))
    top = [f"void e2h_{name}_{signature}", "{"]
    if implicit:
        nz, target, count = implicit
        top += [f"    double *z = malloc(sizeof(double) * {nz});",
                "    if (z == NULL) abort();  /* no memory for the unknowns */",
                f"    if (e2h_{name}_solve(t, y, c, z) >= 0) {{",
                f"        for (int i = 0; i < {count}; ++i) {target}[i] = NAN;",
                "        free(z);", "        return;", "    }"]
    if slots:
        top += [f"    double *w = malloc(sizeof(double) * {slots});",
                "    if (w == NULL) abort();  /* no memory for the work array */"]
    top += [f"    e2h_{name}_{base}_part_{j}({call}{passed});" for j in range(len(parts))]
    if slots:
        top.append("    free(w);")
    if implicit:
        top.append("    free(z);")
    definitions.append(("\n".join(top + ["}", ""]), len(parts)))
    return declarations, definitions


def c_cluster_function(prog: Program, fname: str, exprs: Sequence[sp.Basic]
                       ) -> tuple[str, tuple[str, int]]:
    """(declaration, (definition, statements)) of one implicit cluster's function
    ``fname(t, y, c, z, out)`` (its Newton step or its cold start) of a big program: the
    steps it needs in a local work array, then ``out[k] = exprs[k]``."""
    lines, slots = statements(prog, exprs, "c", "out[{}]".format)
    head = (f"void {fname}(double t, const double *y, const double *c, const double *z, "
            "double *out)")
    body = ([f"double w[{slots}];"] if slots else []) + lines
    return head + ";", ("\n".join([head, "{"] + [f"    {b}" for b in body] + ["}", ""]),
                        len(lines))


def units(definitions: list[tuple[str, int]], cold: bool = False) -> str:
    """Definitions grouped into translation units of about ``UNIT_STATEMENTS`` statements
    or ``UNIT_CHARACTERS`` characters, whichever comes first (long statements, a
    stenosis's, cost the compiler by their length), each after its mark (``cold``:
    functions not worth optimising)."""
    out, current, count, size = [], [], 0, 0
    for text, n in definitions:
        if current and (count + n > UNIT_STATEMENTS or size + len(text) > UNIT_CHARACTERS):
            out.append("\n".join(current))
            current, count, size = [], 0, 0
        current.append(text)
        count += n
        size += len(text)
    if current:
        out.append("\n".join(current))
    mark = COLD_UNIT_MARK if cold else UNIT_MARK
    return "".join(f"\n{mark}\n{u}" for u in out)


# --- Python ----------------------------------------------------------------------------
def python_function(prog: Program, fname: str, exprs: Sequence[sp.Basic], lang: str) -> str:
    """Python source of ``fname(t, y, c)`` (``fname(t, y, c, z)`` with implicit clusters,
    ``z`` their unknowns) returning the list of ``exprs``."""
    lines, _ = statements(prog, exprs, lang, "out[{}]".format)
    body = [f"out = [0.0] * {len(exprs)}"] + lines + ["return out"]
    arguments = "t, y, c, z" if prog.z else "t, y, c"
    return "\n".join([f"def {fname}({arguments}):"] + [f"    {b}" for b in body]) + "\n"


def python_constants(prog: Program) -> str:
    """Python source of ``constants(p)``: the whole vector c, parameters first."""
    body = ["c = list(p) + [0.0] * " + str(len(prog.constants))]
    body += constants_statements(prog, "python") + ["return c"]
    return "\n".join(["def constants(p):"] + [f"    {b}" for b in body]) + "\n"
