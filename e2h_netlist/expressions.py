"""The netlist expression language: a tokenizer and parser of our own, never ``eval``.

An expression is data. The grammar (CONTRACT.md section 1) is parsed into a small tree
of tuples; the tree is then checked, evaluated to a float (parameters) or turned into
sympy (everything that becomes generated code). Nothing here can call Python code or
reach an attribute, and every construct that could take unbounded time or memory is
refused with a message (length, nesting depth, constant overflow, huge exponents).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import sympy as sp

from . import symbolic

MAX_LENGTH = 10_000  # characters in one expression
MAX_DEPTH = 100  # nesting of parentheses and operators
MAX_SYMBOLIC_EXPONENT = 64  # |n| in x**n with x not constant
MAX_COMPARED_CASES = 4  # cases of what one comparison compares (see _check_cases)

FUNCTIONS = {  # name: (min args, max args)
    "sin": (1, 1), "cos": (1, 1), "tan": (1, 1), "exp": (1, 1), "log": (1, 1),
    "sqrt": (1, 1), "abs": (1, 1), "tanh": (1, 1), "min": (2, None), "max": (2, None),
    "where": (3, 3), "laplace_tube": (4, 4), "starling_tube": (4, 4), "P": (1, 1),
}
CONSTANTS = {"pi": math.pi, "e": math.e}
RESERVED = {"t", *CONSTANTS, *FUNCTIONS}
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
# a name inside a subcircuit instance: the instance path and the local name, joined by dots
QUALIFIED_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*(?:\.[A-Za-z][A-Za-z0-9_]*)*\Z")


class ExpressionError(ValueError):
    """A problem in one expression; ``column`` is 1-based within the expression text."""

    def __init__(self, message: str, column: int | None = None):
        super().__init__(message)
        self.column = column


# --- the tree -------------------------------------------------------------------------
# ("num", value) ("name", name, col) ("t",) ("P", node, col) ("neg", a)
# ("chain", first, [(op, operand), ...]) for + - and * / %, evaluated left to right
# ("bin", "**", base, exponent, col) ("cmp", op, a, b, col) ("call", fname, [args], col)


@dataclass(frozen=True)
class Expression:
    """A parsed expression with the names it refers to."""

    text: str
    tree: tuple
    names: frozenset  # parameter or signal names used
    nodes: frozenset  # nodes used in P(...)
    uses_time: bool

    @property
    def is_number(self) -> bool:
        return self.tree[0] == "num"


_TOKEN_RE = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z][A-Za-z0-9_]*)*)"
    r"|(?P<op>\*\*|<=|>=|==|!=|[-+*/%()<>,]))"
)


_NOT_IN_LANGUAGE = {  # characters that mean a construct the language does not have
    ".": "attribute access", "[": "subscripts or lists", "]": "subscripts or lists",
    "'": "strings", '"': "strings", ":": "lambdas or slices", "{": "sets or mappings",
    "}": "sets or mappings", "=": "assignment (compare with ==)", ";": "statements",
}


def tokenize(text: str) -> list[tuple[str, str, int]]:
    """The tokens of an expression as (kind, text, 1-based column); kind is "num", "name",
    "op" or "end". For tools that rewrite names (subcircuit flattening) without parsing."""
    return _tokenize(text)


def _tokenize(text: str):
    tokens, pos = [], 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _TOKEN_RE.match(text, pos)
        if not m or m.end() == pos:
            ch = text[pos:].lstrip()[:1]
            col = len(text) - len(text[pos:].lstrip()) + 1
            if ch in _NOT_IN_LANGUAGE:
                raise ExpressionError(f"unexpected {ch!r}: the expression language has no "
                                      f"{_NOT_IN_LANGUAGE[ch]}", col)
            raise ExpressionError(f"unexpected character {ch!r}", col)
        kind = m.lastgroup
        value = m.group(kind)
        tokens.append((kind, value, m.start(kind) + 1))
        pos = m.end()
    tokens.append(("end", "", len(text) + 1))
    return tokens


class _Parser:
    def __init__(self, text: str):
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0

    def peek(self):
        return self.tokens[self.i]

    def take(self):
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, value):
        tok = self.take()
        if tok[1] != value:
            found = "the end" if tok[0] == "end" else repr(tok[1])
            raise ExpressionError(f"expected {value!r}, found {found}", tok[2])
        return tok

    def enter(self, col):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"expression nested deeper than {MAX_DEPTH} levels", col)

    def parse(self):
        tree = self.comparison()
        tok = self.peek()
        if tok[0] != "end":
            raise ExpressionError(f"unexpected {tok[1]!r}", tok[2])
        return tree

    def comparison(self):
        left = self.sum()
        tok = self.peek()
        if tok[1] in ("<", "<=", ">", ">=", "==", "!="):
            self.take()
            right = self.sum()
            if self.peek()[1] in ("<", "<=", ">", ">=", "==", "!="):
                raise ExpressionError("chained comparisons are not allowed", self.peek()[2])
            return ("cmp", tok[1], left, right, tok[2])
        return left

    def sum(self):
        # n-ary, so that a long flat sum makes a shallow tree
        first, rest = self.product(), []
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            rest.append((op, self.product()))
        return ("chain", first, rest) if rest else first

    def product(self):
        first, rest = self.unary(), []
        while self.peek()[1] in ("*", "/", "%"):
            op = self.take()[1]
            rest.append((op, self.unary()))
        return ("chain", first, rest) if rest else first

    def unary(self):
        tok = self.peek()
        if tok[1] in ("-", "+"):
            self.take()
            self.enter(tok[2])
            operand = self.unary()
            self.depth -= 1
            return ("neg", operand) if tok[1] == "-" else operand
        return self.power()

    def power(self):
        base = self.atom()
        tok = self.peek()
        if tok[1] == "**":
            self.take()
            self.enter(tok[2])
            exponent = self.unary()  # right-associative, and 2**-1 is allowed
            self.depth -= 1
            return ("bin", "**", base, exponent, tok[2])
        return base

    def atom(self):
        tok = self.take()
        kind, value, col = tok
        if kind == "num":
            return ("num", float(value))
        if kind == "name":
            if value.startswith("_"):
                raise ExpressionError(f"names may not start with an underscore: {value!r}", col)
            if self.peek()[1] == "(":
                return self.call(value, col)
            if value in FUNCTIONS:
                raise ExpressionError(f"{value!r} is a function: write {value}(...)", col)
            if value == "t":
                return ("t",)
            if value in CONSTANTS:
                return ("num", CONSTANTS[value])
            return ("name", value, col)
        if value == "(":
            self.enter(col)
            inner = self.comparison()
            self.expect(")")
            self.depth -= 1
            return inner
        found = "the end of the expression" if kind == "end" else repr(value)
        raise ExpressionError(f"unexpected {found}", col)

    def call(self, fname, col):
        if fname not in FUNCTIONS:
            known = ", ".join(sorted(FUNCTIONS))
            raise ExpressionError(f"unknown function {fname!r} (known: {known})", col)
        self.expect("(")
        self.enter(col)
        args = []
        if self.peek()[1] != ")":
            while True:
                args.append(self.comparison())
                if self.peek()[1] == ",":
                    self.take()
                    continue
                break
        self.expect(")")
        self.depth -= 1
        lo, hi = FUNCTIONS[fname]
        if len(args) < lo or (hi is not None and len(args) > hi):
            want = str(lo) if lo == hi else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
            noun = "argument" if want == "1" else "arguments"
            raise ExpressionError(f"{fname}() takes {want} {noun}, got {len(args)}", col)
        if fname == "P":
            arg = args[0]
            if arg[0] != "name":
                raise ExpressionError("P() takes a node name, as in P(aorta)", col)
            return ("P", arg[1], col)
        return ("call", fname, args, col)


def _check_comparisons(tree, allowed=False):
    """Comparisons may stand only as the first argument of where()."""
    kind = tree[0]
    if kind == "cmp":
        if not allowed:
            raise ExpressionError("a comparison may only be the first argument of where()", tree[4])
        _check_comparisons(tree[2]), _check_comparisons(tree[3])
    elif kind == "bin":
        _check_comparisons(tree[2]), _check_comparisons(tree[3])
    elif kind == "chain":
        _check_comparisons(tree[1])
        for _, operand in tree[2]:
            _check_comparisons(operand)
    elif kind == "neg":
        _check_comparisons(tree[1])
    elif kind == "call":
        for i, arg in enumerate(tree[2]):
            _check_comparisons(arg, allowed=(tree[1] == "where" and i == 0))
        if tree[1] == "where" and tree[2][0][0] != "cmp":
            raise ExpressionError("where() needs a comparison as its first argument", tree[3])


def _fold(tree):
    """Fold constant subtrees into numbers, refusing overflow and non-finite results.

    This is what makes ``9**9**9`` fail at once instead of asking sympy for a number
    with 370 million digits.
    """
    kind = tree[0]
    if kind == "chain":
        # fold the constant prefix; a constant later operand stays as it is
        acc, rest = _fold(tree[1]), []
        for op, operand in tree[2]:
            operand = _fold(operand)
            if not rest and acc[0] == "num" and operand[0] == "num":
                acc = ("num", _arith(op, acc[1], operand[1]))
            else:
                rest.append((op, operand))
        return ("chain", acc, rest) if rest else acc
    if kind == "bin":
        a, b = _fold(tree[2]), _fold(tree[3])
        op = tree[1]
        if a[0] == "num" and b[0] == "num":
            return ("num", _arith(op, a[1], b[1]))
        if op == "**" and b[0] == "num" and abs(b[1]) > MAX_SYMBOLIC_EXPONENT:
            raise ExpressionError(
                f"exponent {b[1]:g} is too large (at most {MAX_SYMBOLIC_EXPONENT} in magnitude)",
                tree[4])
        return ("bin", op, a, b) + tuple(tree[4:])
    if kind == "neg":
        a = _fold(tree[1])
        return ("num", -a[1]) if a[0] == "num" else ("neg", a)
    if kind == "cmp":
        return ("cmp", tree[1], _fold(tree[2]), _fold(tree[3]), tree[4])
    if kind == "call":
        args = [_fold(a) for a in tree[2]]
        if tree[1] not in ("where",) and all(a[0] == "num" for a in args):
            return ("num", _call_float(tree[1], [a[1] for a in args]))
        return ("call", tree[1], args, tree[3])
    return tree


def _cases(tree):
    """(cases, worst): how many cases ``tree`` splits into once its non-smooth functions
    are unfolded (an upper bound), and the worst comparison in it as (cases compared,
    function, column)."""
    kind = tree[0]
    if kind in ("num", "name", "t", "P"):
        return 1, (0, None, None)
    if kind == "neg":
        return _cases(tree[1])
    if kind == "chain":
        parts = [_cases(tree[1])] + [_cases(operand) for _, operand in tree[2]]
    elif kind in ("bin", "cmp"):
        parts = [_cases(tree[2]), _cases(tree[3])]
    else:
        parts = [_cases(arg) for arg in tree[2]]
    counts = [c for c, _ in parts]
    worst = max((w for _, w in parts), key=lambda w: w[0])
    cases = math.prod(counts)
    compared = None
    if kind == "cmp":
        compared = (cases, "a comparison", tree[4])
    elif kind == "call":
        fname = tree[1]
        if fname == "abs":
            compared, cases = (counts[0], "abs()", tree[3]), 2 * cases
        elif fname in ("min", "max"):
            compared, cases = (cases, f"{fname}()", tree[3]), len(counts) * cases
        elif fname == "starling_tube":  # its branches carry powers: weigh them double
            compared, cases = (counts[0], "starling_tube()", tree[3]), 4 * cases
        elif fname == "where":
            cases = counts[0] * (counts[1] + counts[2])
    if compared is not None and compared[0] > worst[0]:
        worst = compared
    return min(cases, 10**9), worst


def _check_cases(tree):
    """Refuse non-smooth functions nested so deeply inside comparisons that sympy's
    canonical form of them (every case of the compared operands spelt out, and each
    case's inequality solved) would take minutes or hours, as ``abs(abs(abs(abs(x))))``
    or ``max(max(x, 1, 2, 3, 4), 5, 6, 7, 8)`` do."""
    _, (cases, where, col) = _cases(tree)
    if cases > MAX_COMPARED_CASES:
        raise ExpressionError(
            f"non-smooth functions (abs, min, max, where, starling_tube) nested too deeply: "
            f"{where} here compares an operand of {cases} cases (at most "
            f"{MAX_COMPARED_CASES})", col)


def _finite(value):
    if not math.isfinite(value):
        raise ExpressionError("a constant part of the expression is not a finite number")
    return value


def _arith(op, a, b):
    try:
        if op == "+":
            return _finite(a + b)
        if op == "-":
            return _finite(a - b)
        if op == "*":
            return _finite(a * b)
        if op == "/":
            return _finite(a / b)
        if op == "%":
            return _finite(a - b * math.floor(a / b))
        if op == "**":
            result = a ** b
            if isinstance(result, complex):
                raise ExpressionError(f"({a:g})**{b:g} is not a real number")
            return _finite(result)
    except ZeroDivisionError:
        raise ExpressionError("division by zero") from None
    except OverflowError:
        raise ExpressionError("a constant part of the expression overflows") from None
    raise AssertionError(op)


def laplace_tube(dp, k0, kp, kl):
    return (1.0 / k0) * (1.0 + dp / (kp * kl)) ** (-4)


def starling_tube(dp, k0, kp, kl):
    if dp >= 0:
        return laplace_tube(dp, k0, kp, kl)
    return (1.0 / k0) * (1.0 - dp / kp) ** (4.0 / 3.0)


_FLOAT_FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "log": math.log,
    "sqrt": math.sqrt, "abs": abs, "tanh": math.tanh, "min": min, "max": max,
    "laplace_tube": laplace_tube, "starling_tube": starling_tube,
}


def _call_float(fname, args):
    shown = ", ".join(f"{a:g}" for a in args)
    try:
        result = _FLOAT_FUNCTIONS[fname](*args)
    except OverflowError:
        raise ExpressionError(f"{fname}({shown}) overflows") from None
    except (ValueError, ZeroDivisionError):
        raise ExpressionError(f"{fname}({shown}) is not defined") from None
    if isinstance(result, complex):
        raise ExpressionError(f"{fname}() of these arguments is not a real number")
    return _finite(float(result))


def _collect(tree, names, nodes, flags):
    kind = tree[0]
    if kind == "name":
        names.add(tree[1])
    elif kind == "P":
        nodes.add(tree[1])
    elif kind == "t":
        flags.add("t")
    elif kind in ("bin", "cmp"):
        _collect(tree[2], names, nodes, flags), _collect(tree[3], names, nodes, flags)
    elif kind == "chain":
        _collect(tree[1], names, nodes, flags)
        for _, operand in tree[2]:
            _collect(operand, names, nodes, flags)
    elif kind == "neg":
        _collect(tree[1], names, nodes, flags)
    elif kind == "call":
        for a in tree[2]:
            _collect(a, names, nodes, flags)


def parse(text) -> Expression:
    """Parse an expression string (or a number) into an :class:`Expression`."""
    if isinstance(text, bool):
        raise ExpressionError(f"expected a number or an expression, got {text!r}")
    if isinstance(text, (int, float)):
        value = float(text)
        if not math.isfinite(value):
            raise ExpressionError(f"expected a finite number, got {text!r}")
        return Expression(repr(text), ("num", value), frozenset(), frozenset(), False)
    if not isinstance(text, str):
        raise ExpressionError(f"expected a number or an expression, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    stripped = text.strip()
    if not stripped:
        raise ExpressionError("empty expression")
    try:  # numbers in any form float() reads ("2.68e4", "1E-3"); a bare name such as
        # "nan" or "Infinity" stays a name, since every unreserved name may be a parameter
        value = None if NAME_RE.match(stripped) else float(stripped)
    except ValueError:
        value = None
    if value is not None:
        if not math.isfinite(value):
            raise ExpressionError(f"expected a finite number, got {stripped!r}")
        return Expression(text, ("num", value), frozenset(), frozenset(), False)
    tree = _Parser(text).parse()
    _check_comparisons(tree)
    tree = _fold(tree)
    _check_cases(tree)
    names, nodes, flags = set(), set(), set()
    _collect(tree, names, nodes, flags)
    return Expression(text, tree, frozenset(names), frozenset(nodes), "t" in flags)


# --- evaluation -------------------------------------------------------------------------


def evaluate(expr: Expression, values: dict, pressures: dict | None = None) -> float:
    """Evaluate an expression of parameters (no t; P(node) only of ``pressures``) to a float."""
    return _eval(expr.tree, values, pressures or {})


def _eval(tree, values, pressures):
    kind = tree[0]
    if kind == "num":
        return tree[1]
    if kind == "name":
        return values[tree[1]]
    if kind == "P" and tree[1] in pressures:
        return pressures[tree[1]]
    if kind == "neg":
        return -_eval(tree[1], values, pressures)
    if kind == "bin":
        return _arith(tree[1], _eval(tree[2], values, pressures),
                      _eval(tree[3], values, pressures))
    if kind == "chain":
        acc = _eval(tree[1], values, pressures)
        for op, operand in tree[2]:
            acc = _arith(op, acc, _eval(operand, values, pressures))
        return acc
    if kind == "call":
        if tree[1] == "where":
            cond, a, b = tree[2]
            if _compare(cond, values, pressures):
                return _eval(a, values, pressures)
            return _eval(b, values, pressures)
        return _call_float(tree[1], [_eval(a, values, pressures) for a in tree[2]])
    raise ExpressionError("a parameter may not depend on t or on pressures")


def check_constant_parts(expr: Expression, values: dict, pressures: dict | None = None):
    """Evaluate every part of an expression that depends on parameters only (and on the
    pressures given), raising :class:`ExpressionError` for the first that is undefined or
    infinite with these values: what a run would otherwise meet as a division by zero."""
    pressures = pressures or {}

    def constant(tree):
        names, nodes, flags = set(), set(), set()
        _collect(tree, names, nodes, flags)
        return not flags and names <= values.keys() and nodes <= pressures.keys()

    def visit(tree):
        if tree[0] in ("num", "name", "t", "P"):
            return
        if constant(tree):
            if tree[0] == "cmp":
                _compare(tree, values, pressures)
            else:
                _eval(tree, values, pressures)
            return
        children = {"neg": lambda: [tree[1]], "bin": lambda: [tree[2], tree[3]],
                    "cmp": lambda: [tree[2], tree[3]], "call": lambda: tree[2],
                    "chain": lambda: [tree[1]] + [operand for _, operand in tree[2]]}[tree[0]]()
        for child in children:
            visit(child)

    visit(expr.tree)


def _compare(tree, values, pressures):
    op, a, b = tree[1], _eval(tree[2], values, pressures), _eval(tree[3], values, pressures)
    return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b, "==": a == b, "!=": a != b}[op]


# --- sympy ------------------------------------------------------------------------------


def undefined_part(expr: Expression, ground: str) -> str | None:
    """Why an expression is undefined whatever its names stand for (``1/(t - t)``), if it is.

    sympy folds such a part into ``zoo`` or ``nan``, which no code printer can print; the
    message says so here, in terms of the netlist, before anything is built.
    """
    if expr.is_number:
        return None
    try:
        built = to_sympy(expr, symbolic.symbol, lambda node: sp.Integer(0) if node == ground
                         else symbolic.symbol(f"P_{node}"), symbolic.T)
    except (TypeError, ValueError, ArithmeticError) as exc:  # sympy's own limits
        return f"cannot be handled symbolically ({type(exc).__name__}: {exc})"
    if built.has(sp.zoo, sp.nan):
        return "is undefined: it divides by zero"
    if built.has(sp.oo, -sp.oo):
        return "is infinite"
    return None


def to_sympy(expr: Expression, name_symbol, node_pressure, t_symbol):
    """Build the sympy expression; ``name_symbol(name)`` and ``node_pressure(node)`` map names."""

    def build(tree):
        kind = tree[0]
        if kind == "num":
            value = tree[1]
            if value.is_integer() and abs(value) < 2**31:
                return sp.Integer(int(value))
            return sp.Float(value, 17)
        if kind == "name":
            return name_symbol(tree[1])
        if kind == "t":
            return t_symbol
        if kind == "P":
            return node_pressure(tree[1])
        if kind == "neg":
            return -build(tree[1])
        if kind == "bin":  # the power
            return build(tree[2]) ** build(tree[3])
        if kind == "chain":
            acc = build(tree[1])
            for op, operand in tree[2]:
                b = build(operand)
                if op == "+":
                    acc = acc + b
                elif op == "-":
                    acc = acc - b
                elif op == "*":
                    acc = acc * b
                elif op == "/":
                    acc = acc / b
                else:
                    acc = symbolic.floored_mod(acc, b)
            return acc
        if kind == "cmp":
            a, b = build(tree[2]), build(tree[3])
            return {"<": sp.Lt, "<=": sp.Le, ">": sp.Gt, ">=": sp.Ge,
                    "==": sp.Eq, "!=": sp.Ne}[tree[1]](a, b, evaluate=False)
        if kind == "call":
            fname, args = tree[1], [build(a) for a in tree[2]]
            return symbolic.FUNCTIONS[fname](*args)
        raise AssertionError(kind)

    return build(expr.tree)
