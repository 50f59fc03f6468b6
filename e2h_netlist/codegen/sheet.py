"""``equations.md``: the derived equations of a circuit, by element and node name.

The sheet a reader holds against a paper: the state equations, then the algebraic
equations in the order they are evaluated (node pressures, flows, conductances of series
chains, solutions of compliance-free nodes), then every element's law and fields as the
netlist wrote them, the signals and the parameters. Symbols are named as results are
(``docs/netlist-format.md``): ``P[node]``, ``Q[element]``, ``V[element]``; ``Δp[element]`` is
the pressure across an element; parameters and signals keep their own names.

Numbers are printed as a reader wrote them: the shortest text that reads back as the same
double (``0.36``), ``pi`` and ``e`` by name, exact multiples of pi as such (``(2*pi)``), and
a long number whose reciprocal is short as that division (``(1/0.36)``). A table signal is
summarised (points, ranges, periodic), not listed. The unit a netlist writes in a comment
beside a parameter or signal (``Rd: 1.0  # mmHg s/ml``, ``HR: 75  # heart rate, beats/min``)
is kept in their tables; a parameter that declares its ``unit:`` shows the unit of its value
in the netlist's system (``units:``, ``docs/netlist-format.md``), to which it was converted.
"""
from __future__ import annotations

import inspect
import math
import re
from fractions import Fraction

import sympy as sp
from sympy.printing.str import StrPrinter

from .. import units as unit_systems
from ..metrics import unit_text
from ..netlist import Netlist, Parameter
from ..version import __version__
from ..symbolic import FlooredMod, Table, TableSlope
from .program import Program

STATE_NOTATION = {"pressure": "Δp[{}]", "flow": "Q[{}]", "volume": "V[{}]"}
STATE_MEANING = {"pressure": "pressure across (P(a) − P(b))", "flow": "flow a → b",
                 "volume": "volume"}
# prefixes the derivation gives its intermediate symbols (equations.py), made readable
INTERMEDIATE = {"dP_": "Δp[{}]", "G_": "G[{}]", "Gr_": "Gr[{}]"}


def number_text(value: float) -> str:
    """The shortest exact text of a double, ``pi`` and ``e`` by name, an exact multiple
    n/d of pi (d up to 12) as ``(n*pi/d)``, and a long number whose reciprocal is short as
    ``(1/x)``; each reads back as exactly ``value``."""
    if value == math.pi:
        return "pi"
    if value == math.e:
        return "e"
    if value and math.isfinite(value):
        ratio = Fraction(value / math.pi).limit_denominator(12)
        n, d = ratio.numerator, ratio.denominator
        if 0 < abs(n) <= 1000 and (n * math.pi / d == value or n / d * math.pi == value):
            times = {1: "pi", -1: "-pi"}.get(n, f"{n}*pi")
            return f"({times})" if d == 1 else f"({times}/{d})"
    text = repr(value)
    if len(text) > 12 and value and math.isfinite(value):
        inverse = repr(1.0 / value)
        if len(inverse) <= 8 and 1.0 / float(inverse) == value:
            return f"(1/{inverse})"
    return text


# a unit as a comment writes it: atoms like mmHg, ml, s joined by spaces, *, / and powers
UNIT_ATOMS = frozenset({"mmHg", "ml", "mL", "l", "L", "s", "min", "bpm", "beats", "ul", "uL",
                        "µl", "µL", "Pa", "kPa", "cm", "mm", "g", "dyn", "%"})
_UNIT_TEXT = re.compile(r"[A-Za-zµ%0-9\s*/^()·.\-]+")
_DIMENSIONLESS = ("[-]", "-", "1", "dimensionless")


def unit_in_comment(comment: str) -> str:
    """The unit a comment gives, if one of its parts (split at ``;`` and ``,``) is one:
    ``"mmHg s/ml"`` of ``"proximal resistance, mmHg s/ml"``; ``"-"`` for ``[-]``; else ""."""
    for piece in re.split(r"[;,]", comment):
        text = piece.strip()
        if text in _DIMENSIONLESS:
            return "-"
        if not text or not _UNIT_TEXT.fullmatch(text):
            continue
        atoms = re.findall(r"[A-Za-zµ%]+", text)
        if atoms and all(a in UNIT_ATOMS for a in atoms):
            return text
    return ""


def _file_units(path: str) -> dict[int, str]:
    """Line -> the unit its comment gives, in one file (none if it cannot be read)."""
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError):
        return {}
    units = {}
    for number, line in enumerate(lines, start=1):
        _, hash_, comment = line.partition(" #")
        if hash_:
            unit = unit_in_comment(comment)
            if unit:
                units[number] = unit
    return units


class CommentUnits:
    """The unit the comment on a netlist line gives: ``units.of(line)``. A line that knows
    its file (a subcircuit's, ``subcircuits.SourceLine``) is read in that file; any other in
    the netlist's own (none for a netlist loaded from text)."""

    def __init__(self, net: Netlist) -> None:
        self.default = net.file
        self.files: dict[str, dict[int, str]] = {}

    def of(self, line: int | None) -> str:
        path = getattr(line, "file", None) or self.default
        if line is None or not path:
            return ""
        if path not in self.files:
            self.files[path] = _file_units(path)
        return self.files[path].get(int(line), "")


def parameter_unit(net: Netlist, par: Parameter, comments: CommentUnits) -> str:
    """The unit of a parameter's value: the declared one, in the netlist's system (its value
    was converted to it), else what the comment beside it says."""
    if par.unit:
        try:
            dim = unit_systems.unit_dimension(par.unit)
        except unit_systems.UnitError:  # refused at load already; nothing to show
            return ""
        if dim.dimensionless:
            return "-"
        p, v, t = dim.exponents
        return unit_text(net.units, p, v, t)
    return comments.of(par.line)


def _table_summary(sig) -> str:
    t, v = sig.table_t, sig.table_v
    kind = (f"periodic, period {number_text(t[-1] - t[0])}" if sig.periodic
            else "end values held")
    return (f"{len(t)} points, t from {number_text(t[0])} to {number_text(t[-1])}, value "
            f"from {number_text(min(v))} to {number_text(max(v))}, linear, {kind}")


def readable_names(net: Netlist, prog: Program) -> dict[sp.Symbol, str]:
    """A unique readable name for every symbol of the equations."""
    eq = prog.eq
    names: dict[sp.Symbol, str] = {}
    taken: set[str] = set()

    def give(sym, name):
        if sym in names or not isinstance(sym, sp.Symbol):
            return
        while name in taken:
            name += "'"
        names[sym] = name
        taken.add(name)

    give(eq.t, "t")
    for pname, sym in zip(eq.parameters, eq.p):
        give(sym, pname)
    signals = {f"sig_{s}": s for s in net.signals}
    for sym, _ in eq.assignments:
        if sym.name in signals:
            give(sym, signals[sym.name])
    for node, expr in eq.pressures.items():
        give(expr, f"P[{node}]")
    for state, kind, x in zip(eq.states, eq.state_kinds, eq.x):
        give(x, STATE_NOTATION.get(kind, "{}").format(state))  # an element's further state
    for element, expr in eq.flows.items():
        give(expr, f"Q[{element}]")
    for sym, _ in eq.assignments:
        for prefix, notation in INTERMEDIATE.items():
            rest = sym.name[len(prefix):]
            if sym.name.startswith(prefix) and rest in net.elements:
                give(sym, notation.format(rest))
        give(sym, sym.name)
    return names


class ReadablePrinter(StrPrinter):
    """sympy's str printer with the readable names of :func:`readable_names`."""

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__()
        self.names = names

    def _print_Symbol(self, expr):
        return self.names.get(expr, expr.name)

    def _print_Float(self, expr):
        return number_text(float(expr))  # as written: 0.36, pi, not 17 digits

    def _print_Piecewise(self, expr):
        *branches, (last, cond) = expr.args
        text = self._print(last) if cond == sp.true else "nan"
        if cond != sp.true:
            branches.append((last, cond))
        for value, condition in reversed(branches):
            text = f"where({self._print(condition)}, {self._print(value)}, {text})"
        return text

    def _print_ITE(self, expr):
        return "where({}, {}, {})".format(*(self._print(a) for a in expr.args))

    def _print_Function(self, expr):
        if isinstance(expr, FlooredMod):
            a, b = (self.parenthesize(x, 50) for x in expr.args)
            return f"({a} % {b})"
        if isinstance(expr, Table):
            return f"table_{int(expr.args[0])}({self._print(expr.args[1])})"
        if isinstance(expr, TableSlope):  # at a knot, the slope of the segment entered
            return f"table_slope_{int(expr.args[0])}({self._print(expr.args[1])})"
        return super()._print_Function(expr)


def _law(kind) -> str:
    return " ".join(inspect.getdoc(type(kind)).split("\n\n")[0].split())


def _cell(text) -> str:
    """Text for one table cell: one line, no bare column separator."""
    return " ".join(str(text).split()).replace("|", "\\|")


def equations_sheet(net: Netlist, prog: Program) -> str:
    eq = prog.eq
    names = readable_names(net, prog)
    pr = ReadablePrinter(names)
    defaults = net.resolve_parameters()
    constant_syms = {s for s, _ in prog.constants}
    out = [f"# {eq.name}: the derived equations", "",
           f"Generated by e2h-netlist {__version__} from the netlist `{eq.name}`; do not edit "
           "(regenerate with `e2h-compile`).", ""]
    if net.description:
        out += [" ".join(net.description.split()), ""]
    out += ["Notation: `P[n]` is the pressure of node n (ground: 0), `Q[e]` the flow through "
            "element e from its first node a to its second node b, `V[e]` the volume of e, "
            "`Δp[e]` the pressure across e (P(a) − P(b)), `G[e]` the conductance of the series "
            "chain that starts with e (`Gr[e]`: backwards, where a valve leaks). Parameters "
            "and signals go by their own names. `where(c, x, y)` is x where c holds, else y; "
            "`%` is the floored modulo (`t % Tc` lies in [0, Tc)).", ""]

    out += [f"## States ({len(eq.states)})", "",
            "| # | state | element | type | nodes a → b | the state is | initial value |",
            "|---|---|---|---|---|---|---|"]
    for i, (state, kind, x0) in enumerate(zip(eq.states, eq.state_kinds, eq.initial)):
        element = state.partition(":")[0]
        el = net.elements[element]
        out.append(f"| {i} | `{names[eq.x[i]]}` | {element} | {el.type} | "
                   f"{el.nodes[0]} → {el.nodes[1]} | {STATE_MEANING.get(kind, kind)} | "
                   f"`{_cell(pr.doprint(x0))}` |")
    if eq.driven:
        out += ["", "Driven by sources, these hold no state: the sources fix a capacitor's "
                "pressure across (an inductor's flow), the time derivative of their signals its "
                "flow (its pressure across).", "", "| element | type | fixed by |", "|---|---|---|"]
        for name, sources in eq.driven.items():
            by = " ".join(f"{'+' if sign > 0 else '−'} {src}" for src, sign in sources)
            out.append(f"| {name} | {net.elements[name].type} | {by.lstrip('+ ')} |")
    out += ["", "## State equations", "", "```text"]
    for x, rhs in zip(eq.x, eq.rhs):
        out.append(f"d {names[x]}/dt = {pr.doprint(rhs)}")
    out += ["```", ""]

    constants = [(s, e) for s, e in eq.assignments if s in constant_syms]
    varying = [(s, e) for s, e in eq.assignments if s not in constant_syms]
    if constants:
        out += ["## Constants (parameters only: computed once per run)", "", "```text"]
        out += [f"{names[s]} = {pr.doprint(e)}" for s, e in constants]
        out += ["```", ""]
    out += ["## Algebraic equations, in the order they are evaluated", "", "```text"]
    out += [f"{names[s]} = {pr.doprint(e)}" for s, e in varying] or ["(none)"]
    out += ["```", ""]

    aliases = []
    for what, table in (("P", eq.pressures), ("Q", eq.flows), ("V", eq.volumes)):
        for key, expr in table.items():
            label = f"{what}[{key}]"
            if names.get(expr) != label:
                aliases.append(f"{label} = {pr.doprint(expr)}")
    if aliases:
        out += ["## Every other pressure, flow and volume", "", "```text", *aliases, "```", ""]

    out += ["## Elements, as the netlist writes them", "",
            "| element | type | nodes a → b | law | fields |", "|---|---|---|---|---|"]
    for name, el in net.elements.items():
        fields = "; ".join(f"{f} = {x.text.strip()}" for f, x in el.fields.items())
        fields = f"`{_cell(fields)}`" if fields else ""
        out.append(f"| {name} | {el.type} | {el.nodes[0]} → {el.nodes[1]} | "
                   f"{_cell(_law(el.kind))} | {fields} |")
    out += ["", "Tube laws: `laplace_tube(dp, k0, Kp, Kl) = (1/k0)*(1 + dp/(Kp*Kl))**(-4)`; "
            "`starling_tube(dp, k0, Kp, Kl)` is `laplace_tube` for dp ≥ 0 and "
            "`(1/k0)*(1 - dp/Kp)**(4/3)` for dp < 0.", ""]

    units = CommentUnits(net)
    if net.signals:
        out += ["## Signals", "", "| signal | unit | definition |", "|---|---|---|"]
        table_of = {names[s]: int(e.args[0]) for s, e in eq.assignments if isinstance(e, Table)}
        for name, sig in net.signals.items():
            unit = _cell(units.of(sig.line))
            if sig.is_table:
                out.append(f"| {name} | {unit} | `table_{table_of[name]}(t)`: "
                           f"{_table_summary(sig)} |")
            else:
                out.append(f"| {name} | {unit} | `{_cell(sig.expr.text.strip())}` |")
        out.append("")

    out += ["## Parameters", "", "| parameter | default value | unit | definition |",
            "|---|---|---|---|"]
    for name, par in net.parameters.items():
        definition = "" if par.expr.is_number else f"`{_cell(par.expr.text.strip())}`"
        out.append(f"| {name} | {defaults[name]!r} | {_cell(parameter_unit(net, par, units))} | "
                   f"{definition} |")
    if net.period is not None:
        out += ["", f"Period: `{_cell(net.period.text)}`."]
    return "\n".join(out) + "\n"
