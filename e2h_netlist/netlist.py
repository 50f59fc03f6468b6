"""Parse and validate a netlist: YAML in, a checked :class:`Netlist` out.

Every problem of ``docs/netlist-format.md`` that can be seen without building the circuit
is reported here, by file, line and name, all at once, in line order; the structural ones
(loops, cut sets, floating parts) are the analyser's (``analysis.py``). :func:`parse` returns
what loaded together with the problems, so that the pipeline (``compiler.load``) can run the
analyser on it too and report every problem of a file in one message.
"""
from __future__ import annotations

import math
import os
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any

from . import draw as drawing
from . import expressions as ex
from . import units
from .elements import DEPENDS_WORDS, ELEMENT_KINDS, PARAMETERS, STATE, TIME, ElementKind
from .errors import Issue, IssueCollector, NetlistError
from .subcircuits import flatten
from .yamlsource import Located, read

TOP_LEVEL = ("name", "description", "ground", "period", "units", "parameters", "signals",
             "elements", "variants")


@dataclass
class Parameter:
    name: str
    expr: ex.Expression  # in the netlist's units (a value with a unit is converted on load)
    line: int
    unit: str | None = None  # the unit the netlist declared for it
    unit_line: int | None = None


@dataclass
class Signal:
    name: str
    line: int
    expr: ex.Expression | None = None
    table_t: tuple = ()
    table_v: tuple = ()
    periodic: bool = False

    @property
    def is_table(self) -> bool:
        return self.expr is None

    @property
    def names(self) -> frozenset[str]:
        return self.expr.names if self.expr is not None else frozenset()


@dataclass
class Element:
    name: str
    type: str
    nodes: tuple[str, str]
    fields: dict[str, ex.Expression]
    line: int
    field_lines: dict[str, int]

    @property
    def kind(self) -> ElementKind:
        """The kind holding this element's law (for the fields given: ``specialised``)."""
        return ELEMENT_KINDS[self.type].specialised(self.fields.keys())


@dataclass
class Variant:
    name: str
    description: str
    parameters: dict[str, float]
    line: int


@dataclass
class Netlist:
    name: str
    description: str
    ground: str
    period: ex.Expression | None
    parameters: dict[str, Parameter]
    signals: dict[str, Signal]
    elements: dict[str, Element]
    variants: dict[str, Variant] = field(default_factory=dict)
    file: str | None = None
    period_line: int | None = None
    units: dict[str, str] | None = None  # the unit system, where the netlist uses units
    # how another tool names this netlist's results, by tool ("svzerod"), set by an importer
    # (e2h_netlist/importers/): each value has ``values(result, name)`` (Result.foreign)
    result_names: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def nodes(self) -> list[str]:
        seen = {}
        for el in self.elements.values():
            for n in el.nodes:
                seen.setdefault(n, None)
        return list(seen)

    def resolve_parameters(self, overrides: dict | None = None) -> dict[str, float]:
        """All parameter values, derived ones recomputed from the overrides."""
        overrides = dict(overrides or {})
        unknown = sorted(set(overrides) - set(self.parameters))
        if unknown:
            known = ", ".join(self.parameters)
            raise NetlistError([Issue(f"unknown parameter {u!r} (parameters: {known})",
                                      self.file, None, f"parameter '{u}'", u,
                                      code="unknown-parameter") for u in unknown])
        values: dict[str, float] = {}
        for name in parameter_order(self.parameters, overrides):
            if name in overrides:
                try:
                    values[name] = float(overrides[name])
                except (TypeError, ValueError):
                    raise NetlistError(Issue(f"override must be a number, got {overrides[name]!r}",
                                             self.file, None, f"parameter '{name}'", name,
                                             code="not-a-number")) from None
                if not math.isfinite(values[name]):
                    raise NetlistError(Issue(f"override must be finite, got {overrides[name]!r}",
                                             self.file, None, f"parameter '{name}'", name,
                                             code="not-a-number"))
                continue
            p = self.parameters[name]
            try:
                values[name] = ex.evaluate(p.expr, values)
            except ex.ExpressionError as exc:
                raise NetlistError(Issue(f"cannot be evaluated: {exc}", self.file, p.line,
                                         f"parameter '{name}'", name,
                                         code="cannot-evaluate")) from None
        return values

    def check_values(self, values: dict[str, float], overrides: Collection[str] = ()) -> None:
        """Raise if these parameter values (defaults or ``overrides``) give an element an
        impossible value: what each kind checks of the fields the parameters fix. The
        message names the overrides (or else the parameters) the bad value comes from."""
        issues = element_value_issues(self.file, self.ground, self.elements, values,
                                      overrides, self.parameters)
        if issues:
            raise NetlistError(issues)

    def parameters_behind(self, names: Collection[str], overrides: Collection[str] = ()
                          ) -> list[str]:
        """Every parameter that the given names depend on, themselves included, through the
        parameters' expressions (an override stops the walk: its value is its own)."""
        return parameters_behind(self.parameters, names, overrides)

    def draw(self, path: str | os.PathLike, style: str = "auto") -> str:
        """A picture of the circuit in ``path`` (.svg or .png): a schematic for a small
        circuit, a laid-out graph for a big one (:func:`e2h_netlist.draw.draw`)."""
        return drawing.draw(self, path, style)

    def period_value(self, values: dict[str, float]) -> float | None:
        if self.period is None:
            return None
        try:
            period = ex.evaluate(self.period, values)
        except ex.ExpressionError as exc:
            raise NetlistError(Issue(f"period cannot be evaluated: {exc}", self.file,
                                     self.period_line, code="cannot-evaluate")) from None
        if not period > 0:
            raise NetlistError(Issue(f"period must be positive, got {period:g}", self.file,
                                     self.period_line, code="not-positive"))
        return period


def shown(value: object, limit: int = 60) -> str:
    """A value as a message quotes it: short, and without the YAML reader's internals."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing"
    if isinstance(value, str) and len(value) > limit:
        return f"{value[:limit]!r}... ({len(value)} characters)"
    return repr(value)


def parameter_order(parameters: dict[str, Parameter],
                    overrides: Collection[str] = ()) -> list[str]:
    """Parameters in an order where each comes after those its expression uses."""
    order, state = [], {}

    def visit(name):
        if state.get(name) == "done":
            return
        state[name] = "busy"
        if name not in overrides:
            for dep in sorted(parameters[name].expr.names):
                if dep in parameters and dep not in state:
                    visit(dep)
        state[name] = "done"
        order.append(name)

    for name in parameters:
        visit(name)
    return order


def _find_cycle(graph: dict[str, set]) -> list[str] | None:
    """A dependency cycle in ``graph`` (name -> names it uses), if there is one."""
    color, stack = {}, []

    def visit(n):
        color[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if m not in graph:
                continue
            if color.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in color:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        color[n] = 2
        return None

    for n in graph:
        if n not in color:
            found = visit(n)
            if found:
                return found
    return None


def parameters_behind(parameters: dict[str, Parameter], names: Collection[str],
                      overrides: Collection[str] = ()) -> list[str]:
    """The parameters ``names`` depend on, themselves included, in the order found."""
    found: list[str] = []
    todo = [n for n in sorted(names) if n in parameters]
    while todo:
        name = todo.pop(0)
        if name in found:
            continue
        found.append(name)
        if name not in overrides:
            todo += [n for n in sorted(parameters[name].expr.names) if n in parameters]
    return found


def value_cause(expr: ex.Expression, values: dict[str, float], overrides: Collection[str] = (),
                parameters: dict[str, Parameter] | None = None) -> str:
    """Where a field's value comes from, for a message: the overrides it depends on
    (``" (from the override R = -2)"``), or else the parameters it names
    (``" (from the parameter R_d = -3)"``); empty for a plain number."""
    behind = parameters_behind(parameters, expr.names, overrides) if parameters else \
        sorted(expr.names & values.keys())
    chosen = [n for n in behind if n in overrides]
    if chosen:
        word = "override" if len(chosen) == 1 else "overrides"
    else:
        chosen = [n for n in sorted(expr.names) if n in values]
        word = "parameter" if len(chosen) == 1 else "parameters"
    if not chosen:
        return ""
    return f" (from the {word} {', '.join(f'{n} = {values[n]:g}' for n in chosen)})"


def element_value_issues(file: str | None, ground: str, elements: dict[str, Element],
                         values: dict[str, float], overrides: Collection[str] = (),
                         parameters: dict[str, Parameter] | None = None) -> list[Issue]:
    """What the parameters alone decide about the elements, for these parameter values.

    Every field its kind declares positive must be, and then each kind checks what it needs
    more than one field for (``ElementKind.value_problems``: a valve's R below its R_closed,
    a chamber's v0 not negative). Fields that depend on t, signals or pressures (other than
    P(ground) = 0) are checked along the run instead.
    """
    issues = []
    pressures = {ground: 0.0}

    def issue(code, message, el, fname):
        issues.append(Issue(message, file, el.field_lines.get(fname, el.line),
                            f"element '{el.name}'", el.name, fname, code))

    for el in elements.values():
        kind = el.kind
        got = {}
        for fname, expr in el.fields.items():
            if expr.uses_time or not expr.names <= values.keys() or not expr.nodes <= {ground}:
                continue
            try:
                v = ex.evaluate(expr, values, pressures)
            except ex.ExpressionError as exc:  # e.g. an override that divides by zero
                issue("cannot-evaluate", f"{fname} cannot be evaluated: {exc}", el, fname)
                continue
            got[fname] = v
            if kind.fields[fname].positive and not v > 0:
                cause = value_cause(expr, values, overrides, parameters)
                issue("not-positive", f"{fname} must be positive, got {v:g}{cause}", el, fname)
        for problem in kind.value_problems(got):
            expr = el.fields.get(problem.field)
            cause = value_cause(expr, values, overrides, parameters) if expr is not None else ""
            issue(problem.code, problem.message + cause, el, problem.field)
    return issues


def load(source: str | os.PathLike, *, file: str | None = None) -> Netlist:
    """Load a netlist from a path or from YAML text; raises :class:`NetlistError` with every
    problem found, in line order. (``e2h.load`` adds the analyser's structural problems to
    these when there are any: ``compiler.load``.)"""
    net, issues, _ = parse(source, file=file)
    if issues:
        raise NetlistError(in_line_order(issues))
    return net


def in_line_order(issues: list[Issue]) -> list[Issue]:
    """The issues sorted by line (those of the file as a whole first), stably."""
    return sorted(issues, key=lambda i: -1 if i.line is None else i.line)


def source_text(source: str | os.PathLike, file: str | None = None
                ) -> tuple[str, str | None]:
    """(YAML text, file name) of a path or of YAML text; raises :class:`NetlistError` for a
    source that is neither."""
    if isinstance(source, os.PathLike) or (isinstance(source, str) and "\n" not in source
                                             and os.path.isfile(source)):
        path = os.fspath(source)
        try:
            with open(path, encoding="utf-8") as fh:
                return fh.read(), file or path
        except (OSError, UnicodeDecodeError) as exc:
            raise NetlistError(Issue(f"cannot read the netlist: {exc}", path,
                                     code="cannot-read")) from None
    if isinstance(source, str):
        # one line without a colon cannot be a netlist mapping: it was meant as a path
        if "\n" not in source and (source.strip().endswith((".yaml", ".yml"))
                                   or ":" not in source):
            raise NetlistError(Issue("no such netlist file", source, code="cannot-read"))
        return source, file
    raise NetlistError(Issue(f"expected a path or YAML text, got {type(source).__name__}",
                             code="cannot-read"))


def parse(source: str | os.PathLike, *, file: str | None = None, files: set[str] | None = None
          ) -> tuple[Netlist | None, list[Issue], bool]:
    """What of a netlist loaded, the problems found, and whether its elements all loaded
    whole (every element built, every field parsed, every node known), so that its
    structure can be analysed even though it has other problems. Raises
    :class:`NetlistError` only for a source that is no netlist at all. ``files``, when
    given, gets the real path of every file the netlist includes (:func:`flatten`)."""
    text, file = source_text(source, file)
    issues = IssueCollector(file)
    root = flatten(read(text, file, issues.issues), file, issues.issues, files)
    builder = _Builder(root, file, issues)
    net = builder.build()
    return net, issues.issues, builder.sound and net is not None


class _Builder:
    def __init__(self, root: Located, file, issues: IssueCollector):
        self.root = root
        self.file = file
        self.issues = issues
        self.broken: set[str] = set()  # parameters and signals given, but invalid
        self.sound = True  # every element loaded whole: its structure can be analysed

    def add(self, *args, **kwargs):
        self.issues.add(*args, **kwargs)

    # --- small helpers ---------------------------------------------------------------
    def check_name(self, name, line, what, kind=None, owner=None):
        # names inside subcircuit instances are dotted paths (left.Rd); a netlist's is not
        pattern = ex.NAME_RE if what in ("netlist name", "variant name") else ex.QUALIFIED_RE
        if not isinstance(name, str) or not pattern.match(name):
            self.add("bad-name",
                     f"{what} {shown(name)} is not a valid name (letters, digits and _, "
                     "starting with a letter)", line, kind, owner)
            return False
        if name in ex.RESERVED:
            self.add("reserved-name", f"{what} {name!r} is a reserved name", line, kind, owner)
            return False
        return True

    def expression(self, value: Located, kind, owner, field_name=None):
        label = f"{field_name}: " if field_name else ""
        if isinstance(value.text, (dict, list)) or value.text is None:
            self.add("not-an-expression",
                     f"{label}expected a number or an expression, got {shown(value.text)}",
                     value.line, kind, owner, field_name)
            return None
        try:
            expr = ex.parse(value.text)
        except ex.ExpressionError as exc:
            self.add("invalid-expression",
                     f"{label}invalid expression {shown(value.text)}: {exc}", value.line, kind,
                     owner, field_name)
            return None
        problem = ex.undefined_part(expr, self.ground)
        if problem:
            self.add("undefined-expression",
                     f"{label}{shown(expr.text)} {problem}", value.line, kind, owner, field_name)
            return None
        return expr

    def mapping(self, key, required=False):
        entry = self.root.value.get(key)
        if entry is None:
            if required:
                self.add("missing-section",
                         f"'{key}' is missing: the netlist needs a mapping of its {key}",
                         self.root.line)
            return {}
        if not isinstance(entry.value, dict):
            self.add("not-a-mapping", f"'{key}' must be a mapping of names to entries", entry.line)
            return {}
        return entry.value

    # --- the sections ------------------------------------------------------------------
    def build(self) -> Netlist:
        if not isinstance(self.root.value, dict):
            raise NetlistError(Issue("a netlist is a YAML mapping (name:, parameters:, "
                                     "elements:, ...)", self.file, self.root.line,
                                     code="not-a-mapping"))
        top = self.root.value
        for key, value in top.items():
            if key not in TOP_LEVEL:
                self.add("unknown-key",
                         f"unknown top-level key {key!r} (known: {', '.join(TOP_LEVEL)})",
                         value.key_line or value.line)
        name_entry = top.get("name")
        if name_entry is None:
            self.add("missing-name", "the netlist needs a 'name'", self.root.line)
            name = "netlist"
        else:
            name = name_entry.text
            if not self.check_name(name, name_entry.line, "netlist name"):
                name = "netlist"
        description = str(top["description"].value) if "description" in top else ""
        ground_entry = top.get("ground")
        ground = ground_entry.text if ground_entry is not None else "ground"
        if ground_entry is not None and not self.check_name(ground, ground_entry.line,
                                                            "ground node"):
            ground = "ground"
        self.ground = ground

        parameters = self.parameters()
        signals = self.signals(parameters)
        period, period_line = None, None
        if "period" in top:
            period_line = top["period"].line
            period = self.expression(top["period"], None, None, "period")
            if period is not None:
                self.check_uses(period, period_line, parameters, signals, PARAMETERS, None, None,
                                "period")
        elements = self.elements(parameters, signals)
        variants = self.variants(parameters)
        system = self.apply_units(top, parameters, signals, elements, period, period_line)
        self.check_default_values(parameters, elements, period, period_line)
        nodes = {n for el in elements.values() for n in el.nodes}
        if elements and ground not in nodes:
            # every element floats: name them, the first one as the culprit
            first = next(iter(elements.values()))
            shown = ", ".join(list(elements)[:8]) + (", ..." if len(elements) > 8 else "")
            self.add("no-ground",
                     f"no element touches the ground node {ground!r}: no path to ground from "
                     f"{shown}", first.line, "element", first.name)
            self.sound = False  # the analyser would tell the same floating part again
        return Netlist(name, description, ground, period, parameters, signals, elements, variants,
                       self.file, period_line, system.as_dict() if system else None)

    def parameters(self) -> dict[str, Parameter]:
        result = {}
        for pname, value in self.mapping("parameters").items():
            line = value.key_line or value.line
            if not self.check_name(pname, line, "parameter name", "parameter", pname):
                continue
            value, unit, problem = units.parameter_entry(value)
            if problem:
                self.add("bad-parameter", problem, line, "parameter", pname)
                self.broken.add(pname)
                continue
            expr = self.expression(value, "parameter", pname)
            if expr is None:
                self.broken.add(pname)
                continue
            if expr.uses_time or expr.nodes:
                self.add("dependency-not-allowed",
                         "a parameter may depend on other parameters only (not on t or P(...))",
                         value.line, "parameter", pname)
                self.broken.add(pname)
                continue
            result[pname] = Parameter(pname, expr, value.line,
                                      None if unit is None else unit.value,
                                      None if unit is None else unit.line)
        for p in result.values():
            for used in sorted(p.expr.names - set(result) - self.broken):
                self.add("unknown-name",
                         f"unknown parameter {used!r} in {p.expr.text!r}", p.line, "parameter",
                         p.name)
        cycle = _find_cycle({n: set(p.expr.names) for n, p in result.items()})
        if cycle:
            self.add("dependency-cycle",
                     f"parameters depend on each other in a cycle: {' -> '.join(cycle)}",
                     result[cycle[0]].line, "parameter", cycle[0])
        return result

    def signals(self, parameters) -> dict[str, Signal]:
        result = {}
        for sname, value in self.mapping("signals").items():
            line = value.key_line or value.line
            if not self.check_name(sname, line, "signal name", "signal", sname):
                continue
            if sname in parameters:
                self.add("name-clash",
                         f"{sname!r} is both a parameter and a signal", line, "signal", sname)
                continue
            if isinstance(value.value, dict):
                signal = self.table(sname, value)
            else:
                signal = None
                expr = self.expression(value, "signal", sname)
                if expr is not None and expr.nodes:
                    self.add("dependency-not-allowed",
                             "a signal may not depend on pressures P(...)", value.line, "signal",
                             sname)
                elif expr is not None:
                    signal = Signal(sname, value.line, expr=expr)
            if signal is not None:
                result[sname] = signal
            else:
                self.broken.add(sname)
        for s in result.values():
            for used in sorted(s.names - set(result) - set(parameters) - self.broken):
                self.add("unknown-name",
                         f"unknown name {used!r} in {s.expr.text!r}", s.line, "signal", s.name)
        cycle = _find_cycle({n: set(s.names) & set(result) for n, s in result.items()})
        if cycle:
            self.add("dependency-cycle",
                     f"signals depend on each other in a cycle: {' -> '.join(cycle)}",
                     result[cycle[0]].line, "signal", cycle[0])
        return result

    def table(self, sname, value: Located) -> Signal | None:
        spec = value.value
        for key in spec:
            if key not in ("table", "periodic"):
                self.add("unknown-key",
                         f"unknown key {key!r} in a table signal (known: table, periodic)",
                         spec[key].key_line, "signal", sname)
                return None
        if "table" not in spec or not isinstance(spec["table"].value, dict):
            self.add("bad-table",
                     "a table signal needs 'table: {t: [...], value: [...]}'", value.line,
                     "signal", sname)
            return None
        table = spec["table"].value
        columns = {}
        for key in ("t", "value"):
            column = table.get(key)
            if column is None or not isinstance(column.value, list):
                self.add("bad-table",
                         f"the table needs a list '{key}'", spec["table"].line, "signal", sname)
                return None
            numbers = []
            for item in column.value:
                try:
                    number = float(item.value)
                    if isinstance(item.value, bool) or not math.isfinite(number):
                        raise ValueError
                except (TypeError, ValueError):
                    self.add("bad-table",
                             f"table {key} entries must be finite numbers, got {item.value!r}",
                             item.line, "signal", sname)
                    return None
                numbers.append(number)
            columns[key] = numbers
        for key in table:
            if key not in ("t", "value"):
                self.add("unknown-key",
                         f"unknown key {key!r} in a table (known: t, value)", table[key].key_line,
                         "signal", sname)
                return None
        ts, vs = columns["t"], columns["value"]
        line = spec["table"].line
        if len(ts) != len(vs):
            self.add("bad-table",
                     f"table t has {len(ts)} entries but value has {len(vs)}", line, "signal",
                     sname)
            return None
        if len(ts) < 2:
            self.add("bad-table", "a table needs at least two points", line, "signal", sname)
            return None
        if any(b <= a for a, b in zip(ts, ts[1:])):
            self.add("bad-table", "table times must be strictly increasing", line, "signal", sname)
            return None
        periodic = False
        if "periodic" in spec:
            periodic = spec["periodic"].value
            if not isinstance(periodic, bool):
                self.add("bad-table",
                         f"periodic must be true or false, got {periodic!r}", spec["periodic"].line,
                         "signal", sname)
                return None
        return Signal(sname, value.line, table_t=tuple(ts), table_v=tuple(vs), periodic=periodic)

    def check_uses(self, expr, line, parameters, signals, depends, kind, owner, field_name,
                   nodes=None):
        """Names in an expression must exist and be allowed at this field's level."""
        label = f"{field_name}: " if field_name else ""
        ok = True
        for used in sorted(expr.names):
            if used in parameters or used in self.broken:  # the broken ones are reported
                continue
            if used in signals:
                if depends == PARAMETERS:
                    self.add("dependency-not-allowed",
                             f"{label}may depend on {DEPENDS_WORDS[depends]}, but uses the signal "
                             f"{used!r}", line, kind, owner, field_name)
                    ok = False
                continue
            self.add("unknown-name",
                     f"{label}unknown name {used!r} in {expr.text!r}", line, kind, owner,
                     field_name)
            ok = False
        if expr.uses_time and depends == PARAMETERS:
            self.add("dependency-not-allowed",
                     f"{label}may depend on {DEPENDS_WORDS[depends]}, but uses t", line, kind,
                     owner, field_name)
            ok = False
        if expr.nodes and depends != STATE:
            self.add("dependency-not-allowed",
                     f"{label}may depend on {DEPENDS_WORDS[depends]}, but uses "
                     f"P({sorted(expr.nodes)[0]})", line, kind, owner, field_name)
            ok = False
        if nodes is not None:
            for node in sorted(expr.nodes - nodes):
                self.add("unknown-node",
                         f"{label}P({node}) names no node of the circuit", line, kind, owner,
                         field_name)
                ok = False
        return ok

    # --- units ------------------------------------------------------------------------
    def unit_system(self, entry: Located | None) -> units.UnitSystem | None:
        if entry is None:
            return units.UnitSystem.of({})
        if not isinstance(entry.value, dict):
            self.add("bad-unit", "'units' must be a mapping {pressure: ..., volume: ..., time: "
                     "...}", entry.line)
            return None
        spec = {}
        for key, value in entry.value.items():
            if key not in units.BASES:
                self.add("unknown-key", f"unknown key {key!r} in 'units' (known: "
                         f"{', '.join(units.BASES)})", value.key_line or value.line)
                return None
            spec[key] = value.value
        try:
            return units.UnitSystem.of(spec)
        except units.UnitError as exc:
            self.add("bad-unit", f"units: {exc}", entry.line)
            return None

    def apply_units(self, top, parameters, signals, elements, period, period_line):
        """Convert every parameter that declares a unit to the netlist's system and check
        the dimension of every parameter, signal, field and the period.

        Only for a netlist that uses units (``units:``, or a parameter's ``unit:``, taken in
        the convention's mmHg, ml and s); without, nothing here runs and pint is not
        imported. A number (or a constant expression) with a unit is converted; an
        expression of other parameters with a unit is checked against it (its operands are
        in the netlist's system already). A parameter without a unit, and a table, have no
        known dimension: they are taken as they are, and a field whose dimension cannot be
        decided is not checked.
        """
        entry = top.get("units")
        if entry is None and all(p.unit is None for p in parameters.values()):
            return None
        system = self.unit_system(entry)
        if system is None:
            return None
        dims: dict[str, units.Dim] = {}

        def dimension(expr, kind, owner, line, field_name=None):
            try:
                return units.dimension_of(expr, lambda n: dims.get(n))
            except units.DimensionError as exc:
                label = f"{field_name}: " if field_name else ""
                self.add("inconsistent-dimensions", f"{label}{shown(expr.text)}: {exc}", line,
                         kind, owner, field_name)
                return None

        for name in parameter_order(parameters):
            p = parameters[name]
            if not p.expr.names <= parameters.keys():
                continue  # uses a broken parameter: reported
            if p.unit is None:  # a number: taken as it is, of no known dimension
                got = dimension(p.expr, "parameter", name, p.line)
                dims[name] = None if got is units.NUMBER else got
                continue
            try:
                declared = units.unit_dimension(p.unit)
            except units.UnitError as exc:
                self.add("bad-unit", str(exc), p.unit_line, "parameter", name)
                self.broken.add(name)
                continue
            dims[name] = declared
            if p.expr.names:  # an expression of parameters already in the netlist's system
                got = dimension(p.expr, "parameter", name, p.line)
                if isinstance(got, units.Dimension) and got != declared:
                    self.add("wrong-dimension",
                             f"its unit {p.unit!r} is a {declared}, but {shown(p.expr.text)} "
                             f"is a {got}{self.unit_names(p.expr, parameters)}", p.line,
                             "parameter", name)
                    dims[name] = None  # reported once, not again wherever it is used
                continue
            try:
                value = ex.evaluate(p.expr, {})
            except ex.ExpressionError:
                continue  # reported with the default values
            converted, _ = system.convert(value, p.unit)
            try:
                p.expr = ex.parse(converted)
            except ex.ExpressionError:
                self.add("bad-unit", f"{value!r} {p.unit} is {converted!r} in the netlist's "
                         "units: not a finite number", p.unit_line, "parameter", name)

        for name in signals:  # in dependency order: a signal's dimension is that of its value
            self.signal_dimension(name, signals, dims, dimension)
        if period is not None:
            got = dimension(period, None, None, period_line, "period")
            if isinstance(got, units.Dimension) and got != units.TIME:
                self.add("wrong-dimension", f"period: must be a time, but {shown(period.text)} is "
                         f"a {got}{self.unit_names(period, parameters)}", period_line)
        for el in elements.values():
            for fname, expr in el.fields.items():
                want = el.kind.fields[fname].dimension
                line = el.field_lines[fname]
                got = dimension(expr, "element", el.name, line, fname)
                if want is None or not isinstance(got, units.Dimension):
                    continue
                need = units.parse_dimension(want)
                if got != need:
                    self.add("wrong-dimension",
                             f"{fname} of a {el.type} needs a {need}, but {shown(expr.text)} is a "
                             f"{got}{self.unit_names(expr, parameters)}", line, "element",
                             el.name, fname)
        return system

    def signal_dimension(self, name, signals, dims, dimension):
        if name in dims or name not in signals:
            return
        dims[name] = None  # a table, or a cycle (reported): unknown
        sig = signals[name]
        if sig.is_table:
            return
        for dep in sorted(sig.names & signals.keys()):
            self.signal_dimension(dep, signals, dims, dimension)
        dims[name] = dimension(sig.expr, "signal", name, sig.line)

    @staticmethod
    def unit_names(expr, parameters) -> str:
        """Which parameters of an expression gave it its dimension, for a message."""
        named = [f"parameter {n!r} is in {parameters[n].unit}" for n in sorted(expr.names)
                 if n in parameters and parameters[n].unit is not None]
        return f" ({'; '.join(named)})" if named else ""

    def check_default_values(self, parameters, elements, period, period_line):
        """What the parameters alone decide must hold for their default values: R, C, L and
        R_closed positive, a valve's R below its R_closed, a chamber's v0 not negative, a
        positive period. (Values that change during a run are checked during the run.)"""
        values: dict[str, float] = {}
        for name in parameter_order(parameters):
            p = parameters[name]
            if not p.expr.names <= values.keys():
                continue  # uses a broken parameter or is part of a cycle: both are reported
            try:
                values[name] = ex.evaluate(p.expr, values)
            except ex.ExpressionError as exc:
                self.add("cannot-evaluate",
                         f"cannot be evaluated: {exc}", p.line, "parameter", name)
        self.issues.issues.extend(element_value_issues(self.file, self.ground, elements, values))
        if period is not None and period.names <= values.keys() and not period.uses_time:
            try:
                v = ex.evaluate(period, values)
            except ex.ExpressionError as exc:
                self.add("cannot-evaluate", f"period cannot be evaluated: {exc}", period_line)
            else:
                if not v > 0:
                    self.add("not-positive", f"period must be positive, got {v:g}", period_line)

    def elements(self, parameters, signals) -> dict[str, Element]:
        entries = self.mapping("elements", required=True)
        result, pending = {}, []
        whole_ones = 0  # elements built with every field parsed
        for ename, value in entries.items():
            line = value.key_line or value.line
            if not self.check_name(ename, line, "element name", "element", ename):
                continue
            if not isinstance(value.value, dict):
                self.add("not-a-mapping",
                         "an element is a mapping {type: ..., nodes: [a, b], ...}", value.line,
                         "element", ename)
                continue
            spec = value.value
            type_entry = spec.get("type")
            if type_entry is None:
                self.add("missing-type",
                         f"missing 'type' (one of: {', '.join(ELEMENT_KINDS)})", line, "element",
                         ename)
                continue
            etype = type_entry.text
            if not isinstance(etype, str) or etype not in ELEMENT_KINDS:
                self.add("unknown-type",
                         f"unknown type {shown(etype)} (one of: {', '.join(ELEMENT_KINDS)})",
                         type_entry.line, "element", ename, "type")
                continue
            kind = ELEMENT_KINDS[etype]
            nodes = self.element_nodes(ename, spec, line)
            fields, field_lines = {}, {}
            whole = True
            for fname, fvalue in spec.items():
                if fname in ("type", "nodes"):
                    continue
                if fname not in kind.fields:
                    known = ", ".join(kind.fields)
                    self.add("unknown-field",
                             f"unknown field {fname!r} for a {etype} (fields: {known})",
                             fvalue.key_line or fvalue.line, "element", ename, fname)
                    continue
                expr = self.expression(fvalue, "element", ename, fname)
                if expr is not None:
                    fields[fname] = expr
                    field_lines[fname] = fvalue.line
                else:
                    whole = False
            for fname, fspec in kind.fields.items():
                if fspec.required and fname not in spec:
                    self.add("missing-field",
                             f"missing field {fname!r} for a {etype}", line, "element", ename,
                             fname)
            for problem in kind.field_problems([f for f in spec if f not in ("type", "nodes")]):
                self.add(problem.code, problem.message, line, "element", ename,
                         problem.field or None)
            if nodes is None:
                continue
            element = Element(ename, etype, nodes, fields, line, field_lines)
            result[ename] = element
            pending.append(element)
            whole_ones += whole
        all_nodes = {n for el in result.values() for n in el.nodes}
        # the structure can be analysed only if it is all there and every P(node) names a node
        self.sound = bool(entries) and whole_ones == len(entries) and all(
            expr.nodes <= all_nodes for el in pending for expr in el.fields.values())
        for el in pending:
            for fname, expr in el.fields.items():
                self.check_uses(expr, el.field_lines[fname], parameters, signals,
                                el.kind.fields[fname].depends, "element", el.name, fname, all_nodes)
        return result

    def element_nodes(self, ename, spec, line):
        entry = spec.get("nodes")
        if entry is None:
            self.add("missing-nodes", "missing 'nodes: [a, b]'", line, "element", ename, "nodes")
            return None
        if not isinstance(entry.value, list) or len(entry.value) != 2:
            self.add("bad-nodes",
                     "nodes must be a list of two node names [a, b]", entry.line, "element", ename,
                     "nodes")
            return None
        a, b = (item.text for item in entry.value)
        ok = all(self.check_name(n, entry.line, "node name", "element", ename) for n in (a, b))
        if not ok:
            return None
        if a == b:
            self.add("same-nodes",
                     f"both nodes are {a!r}: an element must join two different nodes",
                     entry.line, "element", ename, "nodes")
            return None
        return (a, b)

    def variants(self, parameters) -> dict[str, Variant]:
        result = {}
        for vname, value in self.mapping("variants").items():
            line = value.key_line or value.line
            if not self.check_name(vname, line, "variant name", "variant", vname):
                continue
            spec = value.value if isinstance(value.value, dict) else None
            if spec is None or "parameters" not in spec or not isinstance(
                    spec["parameters"].value, dict):
                self.add("bad-variant",
                         "a variant is {description: ..., parameters: {NAME: number, ...}}", line,
                         "variant", vname)
                continue
            for key in spec:
                if key not in ("description", "parameters"):
                    self.add("unknown-key",
                             f"unknown key {key!r} in a variant", spec[key].key_line, "variant",
                             vname)
            overrides = {}
            for pname, pvalue in spec["parameters"].value.items():
                if pname not in parameters:
                    self.add("unknown-parameter",
                             f"unknown parameter {pname!r}", pvalue.key_line or pvalue.line,
                             "variant", vname)
                    continue
                try:
                    number = float(pvalue.value)
                    if isinstance(pvalue.value, bool) or not math.isfinite(number):
                        raise ValueError
                except (TypeError, ValueError):
                    self.add("not-a-number",
                             f"{pname}: a variant sets numbers, got {pvalue.value!r}", pvalue.line,
                             "variant", vname)
                    continue
                overrides[pname] = number
            description = spec["description"].value if "description" in spec else ""
            result[vname] = Variant(vname, str(description), overrides, line)
        return result
