"""The netlist expression language: a tokenizer and parser of our own, never ``eval``.

An expression is data. The grammar (docs/netlist-format.md) is parsed into a tree of small
frozen node classes (:class:`Number`, :class:`Name`, :class:`Time`, :class:`Pressure`,
:class:`Negate`, :class:`Chain`, :class:`Power`, :class:`Comparison`, :class:`Call`,
:class:`Where`); each node knows how to fold itself, evaluate itself to a float
(parameters), turn itself into sympy (everything that becomes generated code) and count
the cases it splits into, so every operation is one method per node rather than a walk
that tests tags. Functions come from one registry (:mod:`e2h_netlist.functions`).
Nothing here can call Python code or reach an attribute, and every construct that could
take unbounded time or memory is refused with a message (length, nesting depth, constant
overflow, huge exponents, non-smooth functions nested too deeply).

Parsing, folding and evaluating need no sympy, and a netlist read from the compile cache is
run without it: sympy (and :mod:`e2h_netlist.symbolic`) is imported by the methods that
build sympy, when they first do.
"""
from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

from .functions import REGISTRY, Function

if TYPE_CHECKING:  # annotations only
    import sympy as sp

MAX_LENGTH = 10_000  # characters in one expression
MAX_DEPTH = 100  # nesting of parentheses and operators
MAX_SYMBOLIC_EXPONENT = 64  # |n| in x**n with x not constant
MAX_COMPARED_CASES = 4  # cases of what one comparison compares (see _check_cases)

FUNCTIONS: Mapping[str, Function] = REGISTRY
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


# --- arithmetic on floats ---------------------------------------------------------------


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ExpressionError("a constant part of the expression is not a finite number")
    return value


def _floored_mod(a: float, b: float) -> float:
    return a - b * math.floor(a / b)


class Operator(NamedTuple):
    """A binary operator: its value on floats and its sympy form."""

    to_float: Callable[[float, float], float]
    to_sympy: Callable[[sp.Basic, sp.Basic], sp.Basic]


OPERATORS: dict[str, Operator] = {
    "+": Operator(operator.add, operator.add),
    "-": Operator(operator.sub, operator.sub),
    "*": Operator(operator.mul, operator.mul),
    "/": Operator(operator.truediv, operator.truediv),
    "%": Operator(_floored_mod, lambda a, b: _symbolic().floored_mod(a, b)),
    "**": Operator(operator.pow, operator.pow),
}

# each comparison's value on floats and the name of its sympy relation
COMPARISONS: dict[str, tuple[Callable[[float, float], bool], str]] = {
    "<": (operator.lt, "Lt"), "<=": (operator.le, "Le"), ">": (operator.gt, "Gt"),
    ">=": (operator.ge, "Ge"), "==": (operator.eq, "Eq"), "!=": (operator.ne, "Ne"),
}


def _symbolic():
    """:mod:`e2h_netlist.symbolic` (sympy), imported when sympy is first built."""
    from . import symbolic

    return symbolic


def _arith(op: str, a: float, b: float) -> float:
    try:
        result = OPERATORS[op].to_float(a, b)
    except ZeroDivisionError:
        raise ExpressionError("division by zero") from None
    except OverflowError:
        raise ExpressionError("a constant part of the expression overflows") from None
    if isinstance(result, complex):  # only a power of a negative number
        raise ExpressionError(f"({a:g})**{b:g} is not a real number")
    return _finite(result)


def _call_float(function: Function, args: list[float]) -> float:
    fname = function.name
    shown = ", ".join(f"{a:g}" for a in args)
    try:
        result = function.to_float(*args)
    except OverflowError:
        raise ExpressionError(f"{fname}({shown}) overflows") from None
    except (ValueError, ZeroDivisionError):
        raise ExpressionError(f"{fname}({shown}) is not defined") from None
    if isinstance(result, complex):
        raise ExpressionError(f"{fname}() of these arguments is not a real number")
    return _finite(float(result))


# --- the tree ---------------------------------------------------------------------------


class Env(NamedTuple):
    """What a float evaluation may read: parameter values and some node pressures."""

    values: Mapping[str, float]
    pressures: Mapping[str, float]


class SympyNames(NamedTuple):
    """How the names of an expression become sympy."""

    name_symbol: Callable[[str], sp.Basic]
    node_pressure: Callable[[str], sp.Basic]
    t_symbol: sp.Basic


class DimensionRules(Protocol):
    """What :meth:`Node.dimension` asks (``units.Rules`` answers); dimensions are opaque here."""

    def number(self) -> object: ...
    def name(self, name: str) -> object: ...
    def time(self) -> object: ...
    def pressure(self) -> object: ...
    def same(self, dims: Sequence[object], what: str, column: int | None = None) -> object: ...
    def chain(self, first: object, rest: Sequence[tuple[str, object]]) -> object: ...
    def power(self, base: object, exponent: Node, exponent_dim: object, column: int) -> object: ...
    def call(self, function: Function, dims: Sequence[object], column: int) -> object: ...


Worst = tuple[int, "str | None", "int | None"]  # (cases compared, what, column): Node.cases
_NONE_COMPARED: Worst = (0, None, None)


@dataclass(frozen=True)
class Node:
    """A node of the expression tree."""

    def children(self) -> tuple[Node, ...]:
        return ()

    def walk(self) -> Iterator[Node]:
        """This node and every node below it, parents first."""
        yield self
        for child in self.children():
            yield from child.walk()

    def fold(self) -> Node:
        """This subtree with its constant parts folded into numbers (overflow refused)."""
        return self

    def evaluate(self, env: Env) -> float:
        raise ExpressionError("a parameter may not depend on t or on pressures")

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        raise NotImplementedError(type(self).__name__)

    def dimension(self, rules: DimensionRules) -> object:
        """This subtree's dimension, by the rules of :class:`e2h_netlist.units.Rules`."""
        raise NotImplementedError(type(self).__name__)

    def branching(self, counts: list[int]) -> tuple[int, Worst | None]:
        """(cases, what it compares) given the cases of its children: smooth by default."""
        return math.prod(counts), None

    def cases(self) -> tuple[int, Worst]:
        """(cases, worst): how many cases this subtree splits into once its non-smooth
        functions are unfolded (an upper bound), and the worst comparison in it as
        (cases compared, function, column)."""
        parts = [child.cases() for child in self.children()]
        counts = [c for c, _ in parts]
        worst = max((w for _, w in parts), key=lambda w: w[0])
        cases, compared = self.branching(counts)
        if compared is not None and compared[0] > worst[0]:
            worst = compared
        return min(cases, 10**9), worst


@dataclass(frozen=True)
class Leaf(Node):
    def cases(self) -> tuple[int, Worst]:
        return 1, _NONE_COMPARED


@dataclass(frozen=True)
class Number(Leaf):
    value: float

    def evaluate(self, env: Env) -> float:
        return self.value

    def dimension(self, rules: DimensionRules) -> object:
        return rules.number()

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        import sympy as sp

        v = self.value
        if v.is_integer() and abs(v) < 2**31:
            return sp.Integer(int(v))
        return sp.Float(v, 17)


@dataclass(frozen=True)
class Name(Leaf):
    """A parameter or signal."""

    name: str
    column: int

    def evaluate(self, env: Env) -> float:
        return env.values[self.name]

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        return names.name_symbol(self.name)

    def dimension(self, rules: DimensionRules) -> object:
        return rules.name(self.name)


@dataclass(frozen=True)
class Time(Leaf):
    def to_sympy(self, names: SympyNames) -> sp.Basic:
        return names.t_symbol

    def dimension(self, rules: DimensionRules) -> object:
        return rules.time()


@dataclass(frozen=True)
class Pressure(Leaf):
    """``P(node)``."""

    node: str
    column: int

    def evaluate(self, env: Env) -> float:
        if self.node in env.pressures:
            return env.pressures[self.node]
        return super().evaluate(env)

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        return names.node_pressure(self.node)

    def dimension(self, rules: DimensionRules) -> object:
        return rules.pressure()


@dataclass(frozen=True)
class Negate(Node):
    operand: Node

    def children(self) -> tuple[Node, ...]:
        return (self.operand,)

    def fold(self) -> Node:
        a = self.operand.fold()
        return Number(-a.value) if isinstance(a, Number) else Negate(a)

    def evaluate(self, env: Env) -> float:
        return -self.operand.evaluate(env)

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        return -self.operand.to_sympy(names)

    def dimension(self, rules: DimensionRules) -> object:
        return self.operand.dimension(rules)

    def cases(self) -> tuple[int, Worst]:
        return self.operand.cases()


@dataclass(frozen=True)
class Chain(Node):
    """``first op1 operand1 op2 operand2 ...`` for + - or * / %, evaluated left to right.

    n-ary, so that a long flat sum makes a shallow tree.
    """

    first: Node
    rest: tuple[tuple[str, Node], ...]

    def children(self) -> tuple[Node, ...]:
        return (self.first, *(operand for _, operand in self.rest))

    def fold(self) -> Node:
        # fold the constant prefix; a constant later operand stays as it is
        acc, rest = self.first.fold(), []
        for op, operand in self.rest:
            operand = operand.fold()
            if not rest and isinstance(acc, Number) and isinstance(operand, Number):
                acc = Number(_arith(op, acc.value, operand.value))
            else:
                rest.append((op, operand))
        return Chain(acc, tuple(rest)) if rest else acc

    def evaluate(self, env: Env) -> float:
        acc = self.first.evaluate(env)
        for op, operand in self.rest:
            acc = _arith(op, acc, operand.evaluate(env))
        return acc

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        acc = self.first.to_sympy(names)
        for op, operand in self.rest:
            acc = OPERATORS[op].to_sympy(acc, operand.to_sympy(names))
        return acc

    def dimension(self, rules: DimensionRules) -> object:
        return rules.chain(self.first.dimension(rules),
                           [(op, operand.dimension(rules)) for op, operand in self.rest])


@dataclass(frozen=True)
class Power(Node):
    """``base ** exponent``, right-associative."""

    base: Node
    exponent: Node
    column: int

    def children(self) -> tuple[Node, ...]:
        return (self.base, self.exponent)

    def fold(self) -> Node:
        a, b = self.base.fold(), self.exponent.fold()
        if isinstance(a, Number) and isinstance(b, Number):
            return Number(_arith("**", a.value, b.value))
        if isinstance(b, Number) and abs(b.value) > MAX_SYMBOLIC_EXPONENT:
            raise ExpressionError(
                f"exponent {b.value:g} is too large (at most {MAX_SYMBOLIC_EXPONENT} in "
                f"magnitude)", self.column)
        return Power(a, b, self.column)

    def evaluate(self, env: Env) -> float:
        return _arith("**", self.base.evaluate(env), self.exponent.evaluate(env))

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        return self.base.to_sympy(names) ** self.exponent.to_sympy(names)

    def dimension(self, rules: DimensionRules) -> object:
        return rules.power(self.base.dimension(rules), self.exponent,
                           self.exponent.dimension(rules), self.column)


@dataclass(frozen=True)
class Comparison(Node):
    """``left op right``; only as the condition of :class:`Where`."""

    op: str
    left: Node
    right: Node
    column: int

    def children(self) -> tuple[Node, ...]:
        return (self.left, self.right)

    def fold(self) -> Node:
        return Comparison(self.op, self.left.fold(), self.right.fold(), self.column)

    def holds(self, env: Env) -> bool:
        a, b = self.left.evaluate(env), self.right.evaluate(env)
        return COMPARISONS[self.op][0](a, b)

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        a, b = self.left.to_sympy(names), self.right.to_sympy(names)
        import sympy as sp

        return getattr(sp, COMPARISONS[self.op][1])(a, b, evaluate=False)

    def dimension(self, rules: DimensionRules) -> object:
        rules.same([self.left.dimension(rules), self.right.dimension(rules)], f"'{self.op}'",
                   self.column)
        return rules.number()

    def branching(self, counts: list[int]) -> tuple[int, Worst | None]:
        cases = math.prod(counts)
        return cases, (cases, "a comparison", self.column)


@dataclass(frozen=True)
class Call(Node):
    """A call of a function of the registry with values for arguments."""

    function: Function
    args: tuple[Node, ...]
    column: int

    def children(self) -> tuple[Node, ...]:
        return self.args

    def fold(self) -> Node:
        args = tuple(a.fold() for a in self.args)
        if all(isinstance(a, Number) for a in args):
            return Number(_call_float(self.function, [a.value for a in args]))
        return type(self)(self.function, args, self.column)

    def evaluate(self, env: Env) -> float:
        return _call_float(self.function, [a.evaluate(env) for a in self.args])

    def to_sympy(self, names: SympyNames) -> sp.Basic:
        return self.function.to_sympy(*(a.to_sympy(names) for a in self.args))

    def dimension(self, rules: DimensionRules) -> object:
        return rules.call(self.function, [a.dimension(rules) for a in self.args], self.column)

    def branching(self, counts: list[int]) -> tuple[int, Worst | None]:
        cases, compared = self.function.cases(counts)
        return cases, None if compared is None else (compared, f"{self.function.name}()",
                                                     self.column)


@dataclass(frozen=True)
class Where(Call):
    """``where(condition, then, otherwise)``: only the branch selected is evaluated."""

    @property
    def condition(self) -> Node:
        return self.args[0]

    def fold(self) -> Node:  # never folded away: the branch not taken may be undefined
        return Where(self.function, tuple(a.fold() for a in self.args), self.column)

    def evaluate(self, env: Env) -> float:
        cond, then, otherwise = self.args
        return then.evaluate(env) if cond.holds(env) else otherwise.evaluate(env)

    def dimension(self, rules: DimensionRules) -> object:
        self.condition.dimension(rules)
        return rules.call(self.function, [a.dimension(rules) for a in self.args[1:]],
                          self.column)


# --- the parser ------------------------------------------------------------------------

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


Token = tuple[str, str, int]  # (kind, text, column)


def tokenize(text: str) -> list[Token]:
    """The tokens of an expression as (kind, text, 1-based column); kind is "num", "name",
    "op" or "end". For tools that rewrite names (subcircuit flattening) without parsing."""
    return _tokenize(text)


def _tokenize(text: str) -> list[Token]:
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

    def peek(self) -> Token:
        return self.tokens[self.i]

    def take(self) -> Token:
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, value: str) -> Token:
        tok = self.take()
        if tok[1] != value:
            found = "the end" if tok[0] == "end" else repr(tok[1])
            raise ExpressionError(f"expected {value!r}, found {found}", tok[2])
        return tok

    def enter(self, col: int) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"expression nested deeper than {MAX_DEPTH} levels", col)

    def parse(self) -> Node:
        tree = self.comparison()
        tok = self.peek()
        if tok[0] != "end":
            raise ExpressionError(f"unexpected {tok[1]!r}", tok[2])
        return tree

    def comparison(self) -> Node:
        left = self.sum()
        tok = self.peek()
        if tok[1] in COMPARISONS:
            self.take()
            right = self.sum()
            if self.peek()[1] in COMPARISONS:
                raise ExpressionError("chained comparisons are not allowed", self.peek()[2])
            return Comparison(tok[1], left, right, tok[2])
        return left

    def sum(self) -> Node:
        # n-ary, so that a long flat sum makes a shallow tree
        first, rest = self.product(), []
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            rest.append((op, self.product()))
        return Chain(first, tuple(rest)) if rest else first

    def product(self) -> Node:
        first, rest = self.unary(), []
        while self.peek()[1] in ("*", "/", "%"):
            op = self.take()[1]
            rest.append((op, self.unary()))
        return Chain(first, tuple(rest)) if rest else first

    def unary(self) -> Node:
        tok = self.peek()
        if tok[1] in ("-", "+"):
            self.take()
            self.enter(tok[2])
            operand = self.unary()
            self.depth -= 1
            return Negate(operand) if tok[1] == "-" else operand
        return self.power()

    def power(self) -> Node:
        base = self.atom()
        tok = self.peek()
        if tok[1] == "**":
            self.take()
            self.enter(tok[2])
            exponent = self.unary()  # right-associative, and 2**-1 is allowed
            self.depth -= 1
            return Power(base, exponent, tok[2])
        return base

    def atom(self) -> Node:
        tok = self.take()
        kind, value, col = tok
        if kind == "num":
            return Number(float(value))
        if kind == "name":
            if value.startswith("_"):
                raise ExpressionError(f"names may not start with an underscore: {value!r}", col)
            if self.peek()[1] == "(":
                return self.call(value, col)
            if value in FUNCTIONS:
                raise ExpressionError(f"{value!r} is a function: write {value}(...)", col)
            if value == "t":
                return Time()
            if value in CONSTANTS:
                return Number(CONSTANTS[value])
            return Name(value, col)
        if value == "(":
            self.enter(col)
            inner = self.comparison()
            self.expect(")")
            self.depth -= 1
            return inner
        found = "the end of the expression" if kind == "end" else repr(value)
        raise ExpressionError(f"unexpected {found}", col)

    def call(self, fname: str, col: int) -> Node:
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
        function = FUNCTIONS[fname]
        message = function.arity_error(len(args))
        if message:
            raise ExpressionError(message, col)
        if fname == "P":
            arg = args[0]
            if not isinstance(arg, Name):
                raise ExpressionError("P() takes a node name, as in P(aorta)", col)
            return Pressure(arg.name, col)
        if fname == "where":
            return Where(function, tuple(args), col)
        return Call(function, tuple(args), col)


def _check_comparisons(tree: Node, allowed: bool = False) -> None:
    """Comparisons may stand only as the first argument of where()."""
    if isinstance(tree, Comparison) and not allowed:
        raise ExpressionError("a comparison may only be the first argument of where()",
                              tree.column)
    for i, child in enumerate(tree.children()):
        _check_comparisons(child, allowed=isinstance(tree, Where) and i == 0)
    if isinstance(tree, Where) and not isinstance(tree.condition, Comparison):
        raise ExpressionError("where() needs a comparison as its first argument", tree.column)


_NON_SMOOTH = ", ".join(f.name for f in REGISTRY.values() if not f.smooth)


def _check_cases(tree: Node) -> None:
    """Refuse non-smooth functions nested so deeply inside comparisons that sympy's
    canonical form of them (every case of the compared operands spelt out, and each
    case's inequality solved) would take minutes or hours, as ``abs(abs(abs(abs(x))))``
    or ``max(max(x, 1, 2, 3, 4), 5, 6, 7, 8)`` do."""
    _, (cases, where, col) = tree.cases()
    if cases > MAX_COMPARED_CASES:
        raise ExpressionError(
            f"non-smooth functions ({_NON_SMOOTH}) nested too deeply: "
            f"{where} here compares an operand of {cases} cases (at most "
            f"{MAX_COMPARED_CASES})", col)


def _collect(tree: Node) -> tuple[set[str], set[str], bool]:
    """(names, nodes of P(...), whether t occurs) of a tree."""
    names, nodes, uses_time = set(), set(), False
    for node in tree.walk():
        if isinstance(node, Name):
            names.add(node.name)
        elif isinstance(node, Pressure):
            nodes.add(node.node)
        elif isinstance(node, Time):
            uses_time = True
    return names, nodes, uses_time


@dataclass(frozen=True)
class Expression:
    """A parsed expression with the names it refers to."""

    text: str
    tree: Node
    names: frozenset  # parameter or signal names used
    nodes: frozenset  # nodes used in P(...)
    uses_time: bool

    @property
    def is_number(self) -> bool:
        return isinstance(self.tree, Number)


def _number(text: str, value: float) -> Expression:
    return Expression(text, Number(value), frozenset(), frozenset(), False)


def parse(text: str | float) -> Expression:
    """Parse an expression string (or a number) into an :class:`Expression`."""
    if isinstance(text, bool):
        raise ExpressionError(f"expected a number or an expression, got {text!r}")
    if isinstance(text, (int, float)):
        value = float(text)
        if not math.isfinite(value):
            raise ExpressionError(f"expected a finite number, got {text!r}")
        return _number(repr(text), value)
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
        return _number(text, value)
    tree = _Parser(text).parse()
    _check_comparisons(tree)
    tree = tree.fold()
    _check_cases(tree)
    names, nodes, uses_time = _collect(tree)
    return Expression(text, tree, frozenset(names), frozenset(nodes), uses_time)


# --- evaluation -------------------------------------------------------------------------


def evaluate(expr: Expression, values: Mapping[str, float],
             pressures: Mapping[str, float] | None = None) -> float:
    """Evaluate an expression of parameters (no t; P(node) only of ``pressures``) to a float."""
    return expr.tree.evaluate(Env(values, pressures or {}))


def check_constant_parts(expr: Expression, values: Mapping[str, float],
                         pressures: Mapping[str, float] | None = None) -> None:
    """Evaluate every part of an expression that depends on parameters only (and on the
    pressures given), raising :class:`ExpressionError` for the first that is undefined or
    infinite with these values: what a run would otherwise meet as a division by zero."""
    env = Env(values, pressures or {})

    def constant(tree: Node) -> bool:
        names, nodes, uses_time = _collect(tree)
        return not uses_time and names <= env.values.keys() and nodes <= env.pressures.keys()

    def visit(tree: Node) -> None:
        if isinstance(tree, Leaf):
            return
        if constant(tree):
            if isinstance(tree, Comparison):
                tree.holds(env)
            else:
                tree.evaluate(env)
            return
        for child in tree.children():
            visit(child)

    visit(expr.tree)


# --- sympy ------------------------------------------------------------------------------


def undefined_part(expr: Expression, ground: str) -> str | None:
    """Why an expression is undefined whatever its names stand for (``1/(t - t)``), if it is.

    sympy folds such a part into ``zoo`` or ``nan``, which no code printer can print; the
    message says so here, in terms of the netlist, before anything is built.
    """
    if expr.is_number:
        return None
    import sympy as sp

    symbolic = _symbolic()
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


def to_sympy(expr: Expression, name_symbol: Callable[[str], sp.Basic],
             node_pressure: Callable[[str], sp.Basic], t_symbol: sp.Basic) -> sp.Basic:
    """Build the sympy expression; ``name_symbol(name)`` and ``node_pressure(node)`` map names."""
    return expr.tree.to_sympy(SympyNames(name_symbol, node_pressure, t_symbol))
