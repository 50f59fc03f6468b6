"""Subcircuits: parts written once, instantiated by name, flattened before anything is built.

Composition is its own stage between the YAML reader and the netlist builder. It takes the
located tree of a netlist (:mod:`yamlsource`), reads the part files named by ``include:``,
the ``subcircuits:`` definitions and the instances among the ``elements:``, and returns the
flat located tree the builder reads as if the user had written it flat: an instance's
elements, nodes, parameters and signals under the instance path and a dot (``left.Rd``,
``left.p``, ``left.R``), its ports replaced by the nodes they are bound to, ``ground``
shared. The builder, the analyser and the derivation never learn that there were parts,
which is what makes flattening exact: a hierarchical netlist and its flat text are the same
tree, hence the same equations.

Every value keeps where it came from: its line is a :class:`SourceLine`, an ``int`` that
also knows the file it was read from and the instance path that reached it, so an error
inside a part names the part's file and line and the instances that led there (the
:class:`~e2h_netlist.errors.Issue` takes its file from such a line).

Names inside expressions are renamed token by token (:func:`expressions.tokenize`), never
by evaluating anything: a name of the part's scope becomes its flat name, ``P(node)`` the
flat node, and nothing else in the text changes.

An instance with ``prefix: ""`` puts its names into the enclosing scope as they are (the
Eye2Heart parts keep the names the model's users know). Its parameters are shared by name
with the enclosing scope: one that the enclosing scope defines itself is that scope's (the
part's default is not used), the others join the enclosing scope.

The order of the flat tree is fixed, so that a flat text can be written to match it: the
enclosing scope's own parameters and signals first, then each instance's, in the order of
the elements; an instance's elements stand where the instance stands.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

from . import expressions as ex
from . import units
from .elements import ELEMENT_KINDS as KINDS
from .errors import Issue, NetlistError
from .yamlsource import Located, read

# stable issue codes (docs/issue-codes.md)
RECURSION = "subcircuit-recursion"
UNKNOWN = "subcircuit-unknown"
PORT_UNBOUND = "subcircuit-port-unbound"
PORT_TWICE = "subcircuit-port-twice"
CLASH = "subcircuit-name-clash"
INCLUDE = "subcircuit-include"
UNKNOWN_NAME = "subcircuit-unknown-name"
UNKNOWN_PARAMETER = "subcircuit-unknown-parameter"
DEFINITION = "subcircuit-definition"
INSTANCE = "subcircuit-instance"
TOO_LARGE = "subcircuit-too-large"
CODES = (RECURSION, UNKNOWN, PORT_UNBOUND, PORT_TWICE, CLASH, INCLUDE, UNKNOWN_NAME,
         UNKNOWN_PARAMETER, DEFINITION, INSTANCE, TOO_LARGE)

DEFINITION_KEYS = ("description", "ports", "parameters", "signals", "elements")
INSTANCE_KEYS = ("type", "nodes", "parameters", "prefix")
LIBRARY_KEYS = ("description", "include", "subcircuits")
MAX_ELEMENTS = 50_000  # elements made by instances (nesting multiplies them); ten times the
# largest circuit benchmarked (bench/bench_scale.py)


class SourceLine(int):
    """A 1-based line that knows its file and the instance path that reached it."""

    file: str | None
    via: str

    def __new__(cls, line: int, file: str | None = None, via: str = "") -> SourceLine:
        self = super().__new__(cls, line)
        self.file, self.via = file, via
        return self


@dataclass
class Definition:
    name: str
    file: str | None
    line: int
    ports: list[str]
    parameters: dict[str, Located]
    signals: dict[str, Located]
    elements: dict[str, Located]
    nodes: set[str] = field(default_factory=set)  # every node its elements and instances name


@dataclass
class _Scope:
    """Where names of one instance (or of the netlist itself) go in the flat tree."""

    prefix: str  # "" for the netlist and for unprefixed instances at its level
    file: str | None
    via: str  # the instance path, for messages ("" at the top)
    owner: str  # who claims this scope's own nodes ("the netlist", "instance 'left'")
    definition: Definition | None = None  # None: the netlist itself
    ports: dict[str, str] = field(default_factory=dict)  # port -> flat node
    own_parameters: set[str] = field(default_factory=set)  # flat names it defines itself
    lines: dict[int, SourceLine] = field(default_factory=dict)

    def name(self, local: str) -> str | None:
        """The flat name of a parameter or signal; None if this scope has no such name."""
        if self.definition is None:
            return local  # the netlist's own names: the builder checks them
        d = self.definition
        return self.prefix + local if local in d.parameters or local in d.signals else None

    def node(self, local: str, ground: str) -> str:
        if self.definition is None:
            return local
        if local == "ground":
            return ground
        return self.ports.get(local, self.prefix + local)


def flatten(root: Located, file: str | None, issues: list[Issue],
            files: set[str] | None = None) -> Located:
    """The flat located tree of a netlist with ``include:``, ``subcircuits:`` and instances.

    A netlist without them comes back as it is. Problems are appended to ``issues``; the
    real path of every file read (the netlist's own and those it includes) is added to
    ``files`` when given (the compile cache checks them before it reuses what they made).
    """
    if not isinstance(root.value, dict):
        return root
    top = root.value
    if "include" not in top and "subcircuits" not in top:
        return root
    library = _Library(issues)
    definitions = library.read_root(root, file)
    if files is not None:
        files.update(library.read_files)
    ground = top["ground"].text if "ground" in top else "ground"
    flat = _Flattener(definitions, ground if isinstance(ground, str) else "ground", issues)
    return flat.netlist(root, file)


# --- reading definitions ------------------------------------------------------------------

class _Library:
    """The subcircuit definitions of a netlist and of every file it includes."""

    def __init__(self, issues: list[Issue]):
        self.issues = issues
        self.definitions: dict[str, Definition] = {}
        self.read_files: set[str] = set()

    def add(self, code, message, file, line, kind=None, name=None):
        subject = f"{kind} '{name}'" if kind and name else None
        self.issues.append(Issue(message, file, line, subject, name, None, code))

    def read_root(self, root: Located, file: str | None) -> dict[str, Definition]:
        if file is not None:
            self.read_files.add(os.path.realpath(file))
        self.contents(root, file)
        return self.definitions

    def contents(self, tree: Located, file: str | None):
        top = tree.value
        base = os.path.dirname(os.path.abspath(file)) if file else os.getcwd()
        if "include" in top:
            entry = top["include"]
            items = entry.value if isinstance(entry.value, list) else [entry]
            for item in items:
                self.include(item, base, file)
        if "subcircuits" in top:
            entry = top["subcircuits"]
            if not isinstance(entry.value, dict):
                self.add(DEFINITION, "'subcircuits' must be a mapping of names to subcircuits",
                         file, entry.line)
                return
            for name, spec in entry.value.items():
                self.definition(name, spec, file)

    def include(self, item: Located, base: str, file: str | None):
        path = item.text
        if not isinstance(path, str) or not path.strip():
            self.add(INCLUDE, f"include: expected a file name, got {_shown(path)}", file,
                     item.line)
            return
        full = os.path.normpath(os.path.join(base, path))
        real = os.path.realpath(full)
        if real in self.read_files:  # read once, however often it is included
            return
        try:
            with open(full, encoding="utf-8") as fh:
                text = fh.read()
        except (OSError, UnicodeDecodeError) as exc:
            reason = "no such file" if isinstance(exc, FileNotFoundError) else str(exc)
            self.add(INCLUDE, f"include {path!r}: cannot read {full}: {reason}", file, item.line)
            return
        self.read_files.add(real)
        # named as the user would: relative to the including file as that one was named
        shown_path = path if os.path.isabs(path) else os.path.normpath(
            os.path.join(os.path.dirname(file), path) if file else path)
        tree = read(text, shown_path, self.issues)
        if not isinstance(tree.value, dict):
            self.add(INCLUDE, "an included file is a mapping with 'subcircuits:' (and "
                     "'include:')", shown_path, tree.line)
            return
        for key, value in tree.value.items():
            if key not in LIBRARY_KEYS:
                self.add(INCLUDE, f"unknown key {key!r} in an included file (known: "
                         f"{', '.join(LIBRARY_KEYS)})", shown_path, value.key_line or value.line)
        self.contents(tree, shown_path)

    def definition(self, name: str, spec: Located, file: str | None):
        line = spec.key_line or spec.line
        if not ex.NAME_RE.match(name) or name in ex.RESERVED:
            self.add(DEFINITION, f"subcircuit name {name!r} is not a valid name (letters, "
                     "digits and _, starting with a letter)", file, line)
            return
        if name in KINDS:
            self.add(CLASH, f"a subcircuit may not be named like the element kind {name!r}",
                     file, line, "subcircuit", name)
            return
        if name in self.definitions:
            first = self.definitions[name]
            self.add(CLASH, f"subcircuit {name!r} is defined twice (first in "
                     f"{first.file or '<netlist>'}:{first.line})", file, line, "subcircuit", name)
            return
        if not isinstance(spec.value, dict):
            self.add(DEFINITION, "a subcircuit is a mapping {ports: [...], parameters: {...}, "
                     "elements: {...}}", file, line, "subcircuit", name)
            return
        body = spec.value
        ok = True
        for key, value in body.items():
            if key not in DEFINITION_KEYS:
                self.add(DEFINITION, f"unknown key {key!r} in a subcircuit (known: "
                         f"{', '.join(DEFINITION_KEYS)})", file, value.key_line or value.line,
                         "subcircuit", name)
                ok = False
        ports = self.ports(name, body.get("ports"), file, line)
        sections = {}
        for key in ("parameters", "signals", "elements"):
            entry = body.get(key)
            if entry is None:
                sections[key] = {}
            elif isinstance(entry.value, dict):
                sections[key] = entry.value
            else:
                self.add(DEFINITION, f"'{key}' of a subcircuit must be a mapping", file,
                         entry.line, "subcircuit", name)
                ok = False
        if ok and not sections["elements"]:
            self.add(DEFINITION, "a subcircuit needs 'elements'", file, line, "subcircuit", name)
            ok = False
        for key, what in (("parameters", "parameter"), ("signals", "signal"),
                          ("elements", "element")):
            for local, value in sections.get(key, {}).items():
                if not ex.NAME_RE.match(local) or local in ex.RESERVED:
                    self.add(DEFINITION, f"{what} name {local!r} is not a valid name (letters, "
                             "digits and _, starting with a letter; not a reserved name)", file,
                             value.key_line or value.line, "subcircuit", name)
                    ok = False
        for pname in sections.get("signals", {}):
            if pname in sections.get("parameters", {}):
                self.add(CLASH, f"{pname!r} is both a parameter and a signal of the subcircuit",
                         file, sections["signals"][pname].key_line, "subcircuit", name)
                ok = False
        if ports is None or not ok:
            return
        d = Definition(name, file, line, ports, sections["parameters"], sections["signals"],
                       sections["elements"])
        d.nodes = {"ground", *ports}
        for spec_el in d.elements.values():
            nodes = spec_el.value.get("nodes") if isinstance(spec_el.value, dict) else None
            items = [] if nodes is None else nodes.value if isinstance(nodes.value, list) \
                else list(nodes.value.values()) if isinstance(nodes.value, dict) else []
            for item in items:
                node = item.text
                if not isinstance(node, str):
                    continue  # the builder reports it
                if not ex.NAME_RE.match(node) or node in ex.RESERVED:
                    self.add(DEFINITION, f"node name {node!r} is not a valid name (letters, "
                             "digits and _, starting with a letter; not a reserved name)", file,
                             item.line, "subcircuit", name)
                    return
                d.nodes.add(node)
        self.definitions[name] = d

    def ports(self, name, entry: Located | None, file, line) -> list[str] | None:
        if entry is None:
            return []
        if not isinstance(entry.value, list):
            self.add(DEFINITION, "ports must be a list of node names", file, entry.line,
                     "subcircuit", name)
            return None
        ports = []
        for item in entry.value:
            port = item.text
            if not isinstance(port, str) or not ex.NAME_RE.match(port):
                self.add(DEFINITION, f"port {_shown(port)} is not a valid node name", file,
                         item.line, "subcircuit", name)
                return None
            if port == "ground":
                self.add(DEFINITION, "'ground' is shared by every part: it is not a port", file,
                         item.line, "subcircuit", name)
                return None
            if port in ports:
                self.add(PORT_TWICE, f"port {port!r} is listed twice", file, item.line,
                         "subcircuit", name)
                return None
            ports.append(port)
        return ports


# --- flattening ---------------------------------------------------------------------------

class _Flattener:
    def __init__(self, definitions: dict[str, Definition], ground: str, issues: list[Issue]):
        self.definitions = definitions
        self.ground = ground
        self.issues = issues
        self.parameters: dict[str, Located] = {}
        self.signals: dict[str, Located] = {}
        self.elements: dict[str, Located] = {}
        self.origin: dict[str, str] = {}  # flat name -> where it was defined, for clashes
        self.node_owner: dict[str, str] = {}
        self.made = 0
        self.unknown: list[tuple] = []  # names a part uses but does not define
        self.file: str | None = None  # the netlist's

    def add(self, code, message, line, kind=None, name=None, field_name=None):
        subject = f"{kind} '{name}'" if kind and name else None
        self.issues.append(Issue(message, getattr(line, "file", None) or self.file, line,
                                 subject, name, field_name, code))

    def netlist(self, root: Located, file: str | None) -> Located:
        self.file = file
        top = root.value
        scope = _Scope("", file, "", "the netlist")
        for key, target, what in (("parameters", self.parameters, "parameter"),
                                  ("signals", self.signals, "signal")):
            entry = top.get(key)
            if entry is not None and isinstance(entry.value, dict):
                for name, value in entry.value.items():
                    target[name] = value
                    self.origin[f"{what}:{name}"] = _place(file, value.key_line or value.line)
        scope.own_parameters = set(self.parameters)
        entry = top.get("elements")
        if entry is not None and isinstance(entry.value, dict):
            self.scope_elements(scope, entry.value, ())
        for flat, word, text, part, line, kind, owner, field_name in self.unknown:
            if flat in self.parameters or flat in self.signals:
                self.add(UNKNOWN_NAME, f"{field_name + ': ' if field_name else ''}unknown name "
                         f"{word!r} in {text!r}: not a parameter or signal of subcircuit "
                         f"{part!r}", line, kind, owner, field_name)
        result = {}
        for key, value in top.items():
            if key in ("include", "subcircuits"):
                continue
            result[key] = value
        for key, target in (("parameters", self.parameters), ("signals", self.signals),
                            ("elements", self.elements)):
            if key in top and not isinstance(top[key].value, dict):
                continue  # the builder reports it
            if target or key in top:
                old = top.get(key)
                result[key] = Located(target, old.line if old else root.line,
                                      old.key_line if old else None)
        return Located(result, root.line, root.key_line, root.plain)

    # one scope's elements, instances expanded in place
    def scope_elements(self, scope: _Scope, elements: dict[str, Located], stack: tuple):
        for local, spec in elements.items():
            etype = spec.value.get("type") if isinstance(spec.value, dict) else None
            etype = etype.text if etype is not None else None
            if isinstance(etype, str) and etype in self.definitions:
                self.instance(scope, local, spec, stack)
            elif (isinstance(etype, str) and etype not in KINDS
                  and (scope.definition is not None or self.definitions)):
                known = ", ".join(self.definitions) or "none"
                self.add(UNKNOWN, f"unknown type {etype!r}: neither an element kind "
                         f"({', '.join(KINDS)}) nor a subcircuit ({known})",
                         self.line(spec.value["type"], scope), "element",
                         scope.prefix + local, "type")
            else:
                self.element(scope, local, spec)

    def line(self, value: Located, scope: _Scope, key=False):
        line = value.key_line if key and value.key_line is not None else value.line
        if scope.definition is None and not scope.via:
            return line
        made = scope.lines.get(line)
        if made is None:  # one per line and scope: instances of large parts make many
            made = scope.lines[line] = SourceLine(line, scope.file, scope.via)
        return made

    def relocate(self, value: Located, scope: _Scope) -> Located:
        """A copy of a located value whose lines carry the scope's file and instance path."""
        if scope.definition is None:
            return value
        inner = value.value
        if isinstance(inner, dict):
            inner = {k: self.relocate(v, scope) for k, v in inner.items()}
        elif isinstance(inner, list):
            inner = [self.relocate(v, scope) for v in inner]
        return Located(inner, self.line(value, scope),
                       None if value.key_line is None else self.line(value, scope, key=True),
                       value.plain)

    def claim(self, name: str, kind: str, scope: _Scope, value: Located) -> bool:
        key = f"{kind}:{name}"
        here = _place(scope.file, value.key_line or value.line)
        if key in self.origin:
            self.add(CLASH, f"{kind} {name!r} of {scope.owner} clashes with the {kind} of that "
                     f"name defined at {self.origin[key]}", self.line(value, scope, key=True),
                     kind, name)
            return False
        self.origin[key] = here
        return True

    def claim_node(self, flat: str, local: str, scope: _Scope, value: Located) -> bool:
        if scope.definition is not None and (local == "ground" or local in scope.ports):
            return True  # the enclosing scope's node
        if flat == self.ground:
            return True
        owner = self.node_owner.setdefault(flat, scope.owner)
        if owner != scope.owner:
            self.add(CLASH, f"node {flat!r} of {scope.owner} clashes with the node of that name "
                     f"of {owner}", self.line(value, scope), "node", flat)
            return False
        return True

    def element(self, scope: _Scope, local: str, spec: Located):
        flat = scope.prefix + local
        if not self.claim(flat, "element", scope, spec):
            return
        if scope.definition is not None:
            self.made += 1
        if not isinstance(spec.value, dict):
            self.elements[flat] = self.relocate(spec, scope)
            return
        fields = {}
        for key, value in spec.value.items():
            if key == "type":
                fields[key] = self.relocate(value, scope)
            elif key == "nodes":
                fields[key] = self.nodes(scope, value)
            else:
                fields[key] = self.expression(value, scope, "element", flat, key)
        self.elements[flat] = Located(fields, self.line(spec, scope),
                                      self.line(spec, scope, key=True), spec.plain)

    def nodes(self, scope: _Scope, value: Located) -> Located:
        if not isinstance(value.value, list):
            return self.relocate(value, scope)
        items = []
        for item in value.value:
            node = item.text
            if isinstance(node, str):
                flat = scope.node(node, self.ground)
                self.claim_node(flat, node, scope, item)
                items.append(Located(flat, self.line(item, scope)))
            else:
                items.append(self.relocate(item, scope))
        return Located(items, self.line(value, scope), None if value.key_line is None
                       else self.line(value, scope, key=True))

    def expression(self, value: Located, scope: _Scope, kind, owner, field_name=None,
                   names: _Scope | None = None) -> Located:
        """The value with the names of ``names`` (default ``scope``) renamed, located in
        ``scope``."""
        names = names or scope
        text = value.text
        if not isinstance(text, str) or names.definition is None:
            return self.relocate(value, scope)
        renamed = self.rename(text, names, value, scope, kind, owner, field_name)
        return Located(renamed, self.line(value, scope), None if value.key_line is None
                       else self.line(value, scope, key=True))

    def parameter(self, value: Located, scope: _Scope, flat: str) -> Located:
        """A parameter's entry renamed: a ``{value: ..., unit: ...}`` mapping keeps its unit
        and has the expression of its value renamed (units.parameter_entry reads it)."""
        inner, _, problem = units.parameter_entry(value)
        if problem or inner is value:
            return self.expression(value, scope, "parameter", flat)
        spec = {k: self.relocate(v, scope) for k, v in value.value.items()}
        spec["value"] = self.expression(inner, scope, "parameter", flat)
        return Located(spec, self.line(value, scope), None if value.key_line is None
                       else self.line(value, scope, key=True))

    def rename(self, text: str, names: _Scope, value, scope, kind, owner, field_name) -> str:
        try:
            tokens = ex.tokenize(text)
        except ex.ExpressionError:
            return text  # the builder reports it, at this line
        edits = []  # (start, old, new)
        i = 0
        while i < len(tokens):
            tkind, word, col = tokens[i]
            if tkind != "name":
                i += 1
                continue
            after = tokens[i + 1][1] if i + 1 < len(tokens) else ""
            if word == "P" and after == "(" and i + 3 < len(tokens) \
                    and tokens[i + 2][0] == "name" and tokens[i + 3][1] == ")":
                node = tokens[i + 2][1]
                if node not in names.definition.nodes:
                    self.add(UNKNOWN_NAME, f"{field_name + ': ' if field_name else ''}P({node}) "
                             f"names no node of subcircuit {names.definition.name!r}",
                             self.line(value, scope), kind, owner, field_name)
                edits.append((tokens[i + 2][2], node, names.node(node, self.ground)))
                i += 4
                continue
            if after == "(" or word in ex.RESERVED:
                i += 1
                continue
            flat = names.name(word)
            if flat is None:  # unknown here: the builder says so, unless the flat name is
                # someone else's (an unprefixed part), which is checked once all are known
                flat = names.prefix + word
                self.unknown.append((flat, word, text, names.definition.name,
                                     self.line(value, scope), kind, owner, field_name))
            if flat != word:
                edits.append((col, word, flat))
            i += 1
        for col, old, new in sorted(edits, reverse=True):
            start = col - 1
            text = text[:start] + new + text[start + len(old):]
        return text

    # --- instances --------------------------------------------------------------------
    def instance(self, enclosing: _Scope, local: str, spec: Located, stack: tuple):
        d = self.definitions[spec.value["type"].text]
        flat_name = enclosing.prefix + local
        at = self.line(spec, enclosing, key=True)
        if d.name in stack:
            chain = " -> ".join(stack[stack.index(d.name):] + (d.name,))
            self.add(RECURSION, f"subcircuit {d.name!r} instantiates itself: {chain}", at,
                     "element", flat_name)
            return
        if not ex.NAME_RE.match(local) or local in ex.RESERVED:
            self.add(INSTANCE, f"instance name {local!r} is not a valid name (letters, digits and "
                     "_, starting with a letter)", at, "element", flat_name)
            return
        body = spec.value
        for key, value in body.items():
            if key not in INSTANCE_KEYS:
                self.add(INSTANCE, f"unknown key {key!r} for an instance of subcircuit "
                         f"{d.name!r} (known: {', '.join(INSTANCE_KEYS)})",
                         self.line(value, enclosing, key=True), "element", flat_name, key)
                return
        prefix = flat_name + "."
        if "prefix" in body:
            given = body["prefix"].value
            if given != "":
                self.add(INSTANCE, f"prefix: only \"\" is allowed (keep the part's names), got "
                         f"{_shown(given)}", self.line(body["prefix"], enclosing), "element",
                         flat_name, "prefix")
                return
            prefix = enclosing.prefix
        ports = self.bind_ports(enclosing, d, body.get("nodes"), spec, flat_name)
        if ports is None:
            return
        bindings = body.get("parameters")
        if bindings is not None and not isinstance(bindings.value, dict):
            self.add(INSTANCE, "parameters: a mapping of the subcircuit's parameters to "
                     "expressions", self.line(bindings, enclosing), "element", flat_name,
                     "parameters")
            return
        bindings = bindings.value if bindings is not None else {}
        for pname, value in bindings.items():
            if pname not in d.parameters:
                known = ", ".join(d.parameters) or "none"
                self.add(UNKNOWN_PARAMETER, f"subcircuit {d.name!r} has no parameter {pname!r} "
                         f"(parameters: {known})", self.line(value, enclosing, key=True),
                         "element", flat_name, pname)
                return
        where = f"{_place(enclosing.file, int(at))}"
        via = f"{flat_name}, {where}" + (f" < {enclosing.via}" if enclosing.via else "")
        scope = _Scope(prefix, d.file, via, f"instance '{flat_name}'", d, ports)
        for pname, default in d.parameters.items():
            flat = prefix + pname
            if pname in bindings:
                value = bindings[pname]
                located = self.parameter(value, enclosing, flat)
                if prefix == enclosing.prefix and flat in enclosing.own_parameters:
                    self.add(CLASH, f"instance '{flat_name}' (prefix \"\") binds {pname!r}, "
                             "which the enclosing scope defines itself", self.line(
                                 value, enclosing, key=True), "parameter", flat)
                    continue
                if not self.claim(flat, "parameter", enclosing, value):
                    continue
            else:
                if prefix == enclosing.prefix and flat in enclosing.own_parameters:
                    continue  # shared: the enclosing scope's parameter of this name
                located = self.parameter(default, scope, flat)
                if not self.claim(flat, "parameter", scope, default):
                    continue
            self.parameters[flat] = located
            scope.own_parameters.add(flat)
        for sname, value in d.signals.items():
            flat = prefix + sname
            if not self.claim(flat, "signal", scope, value):
                continue
            if isinstance(value.value, dict):
                self.signals[flat] = self.relocate(value, scope)
            else:
                self.signals[flat] = self.expression(value, scope, "signal", flat)
        self.scope_elements(scope, d.elements, stack + (d.name,))
        if self.made > MAX_ELEMENTS:  # nesting multiplies: stop before building any of it
            self.add(TOO_LARGE, f"the instances make more than {MAX_ELEMENTS} elements", at,
                     "element", flat_name)
            raise NetlistError(self.issues)

    def bind_ports(self, enclosing: _Scope, d: Definition, entry: Located | None, spec,
                   flat_name) -> dict[str, str] | None:
        at = self.line(spec, enclosing, key=True)
        if entry is None:
            if d.ports:
                self.add(PORT_UNBOUND, f"nodes: subcircuit {d.name!r} has ports "
                         f"[{', '.join(d.ports)}]; bind them with nodes: [...]", at, "element",
                         flat_name, "nodes")
                return None
            return {}
        where = self.line(entry, enclosing)
        if isinstance(entry.value, list):
            given = list(zip(d.ports, entry.value))
            if len(entry.value) > len(d.ports):
                self.add(PORT_TWICE, f"nodes: {len(entry.value)} nodes for the "
                         f"{len(d.ports)} ports of subcircuit {d.name!r} "
                         f"([{', '.join(d.ports)}])", where, "element", flat_name, "nodes")
                return None
        elif isinstance(entry.value, dict):
            given = []
            for port, item in entry.value.items():
                if port not in d.ports:
                    self.add(UNKNOWN_NAME, f"nodes: subcircuit {d.name!r} has no port {port!r} "
                             f"(ports: {', '.join(d.ports) or 'none'})",
                             self.line(item, enclosing, key=True), "element", flat_name, "nodes")
                    return None
                given.append((port, item))
        else:
            self.add(INSTANCE, "nodes: a list of the nodes bound to the ports, in order",
                     where, "element", flat_name, "nodes")
            return None
        ports = {}
        for port, item in given:
            node = item.text
            if not isinstance(node, str) or not ex.QUALIFIED_RE.match(node):
                self.add(INSTANCE, f"nodes: {_shown(node)} is not a valid node name",
                         self.line(item, enclosing), "element", flat_name, "nodes")
                return None
            flat = enclosing.node(node, self.ground)
            self.claim_node(flat, node, enclosing, item)
            ports[port] = flat
        missing = [p for p in d.ports if p not in ports]
        if missing:
            self.add(PORT_UNBOUND, f"nodes: port{'s' if len(missing) > 1 else ''} "
                     f"{', '.join(map(repr, missing))} of subcircuit {d.name!r} "
                     f"{'are' if len(missing) > 1 else 'is'} not bound (ports: "
                     f"{', '.join(d.ports)})", where, "element", flat_name, "nodes")
            return None
        return ports


def _place(file, line) -> str:
    return f"{file or '<netlist>'}:{int(line) if line is not None else '?'}"


def _shown(value) -> str:
    if isinstance(value, (dict, list)):
        return "a mapping" if isinstance(value, dict) else "a list"
    return repr(value)
