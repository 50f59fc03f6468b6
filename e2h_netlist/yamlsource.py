"""YAML reading that keeps the line of every value and refuses what plain PyYAML lets by.

PyYAML silently keeps the last of two equal keys, expands anchors and aliases and obeys
tags (``!!python/object``); a netlist is written by hand, so all three are errors here. Every
mapping and scalar comes back as a :class:`Located` value that knows its 1-based line.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml

from .errors import Issue, NetlistError


@dataclass
class Located:
    value: Any  # dict[str, Located], list[Located] or a plain scalar
    line: int
    key_line: int | None = None  # the line of the key this value stands under
    plain: str | None = None  # the source text of a plain (unquoted) scalar

    @property
    def text(self):
        """The value as a netlist reads names and expressions: ``no``, ``on``, ``null`` are
        names there, not the booleans and nulls YAML makes of them."""
        if self.plain is not None and (self.value is None or isinstance(self.value, bool)):
            return self.plain
        return self.value


MAX_FLOW_DEPTH = 32  # [ and { nested in one another; a netlist needs three or four


def _check_flow_depth(text: str, file: str | None):
    """Refuse deeply nested [ and { before PyYAML sees them: its scanner takes quadratic
    time in the depth (``[[[[...`` ten thousand deep: minutes), and its composer recurses.

    A quick scan, not a YAML parser: brackets in comments and in quoted scalars do not
    count; a quote opens a scalar only where one can start, and none outlives its line.
    """
    depth, line, quote, comment, last = 0, 1, None, False, "\n"
    for i, ch in enumerate(text):
        if ch == "\n":
            line, quote, comment, last = line + 1, None, False, "\n"
            continue
        if comment:
            continue
        if quote:
            if ch == quote and not (quote == '"' and text[i - 1] == "\\"):
                quote = None
        elif ch in "'\"" and last in "\n:[{,-?":
            quote = ch
        elif ch == "#" and (i == 0 or text[i - 1] in " \t"):
            comment = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_FLOW_DEPTH:
                raise NetlistError(Issue(f"YAML nested deeper than {MAX_FLOW_DEPTH} levels of "
                                         "[ and {", file, line, code="yaml-too-deep"))
        elif ch in "]}":
            depth = max(depth - 1, 0)
        if ch not in " \t":
            last = ch


def _check_events(text: str, file: str | None):
    """Refuse anchors, aliases and explicit tags before anything is constructed."""
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            line = getattr(event, "start_mark", None)
            line = line.line + 1 if line is not None else None
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                raise NetlistError(Issue("YAML anchors and aliases are not allowed in a netlist",
                                         file, line, code="yaml-anchor"))
            if getattr(event, "tag", None) is not None:
                raise NetlistError(Issue(f"YAML tags ({event.tag}) are not allowed in a netlist",
                                         file, line, code="yaml-tag"))
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, file) from None


def _yaml_error(exc, file):
    mark = getattr(exc, "problem_mark", None)
    line = mark.line + 1 if mark is not None else None
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    message = f"invalid YAML: {problem}" + (f" ({context})" if context else "")
    return NetlistError(Issue(message, file, line, code="yaml-syntax"))


_constructor = yaml.SafeLoader("")


_SECTIONS = {"elements": "element", "parameters": "parameter", "signals": "signal",
             "variants": "variant"}


def _duplicate(key, first_line, line, path, file) -> Issue:
    where = f"(first given on line {first_line})"
    if len(path) == 1 and path[0] in _SECTIONS:  # two entries of one name
        kind = _SECTIONS[path[0]]
        return Issue(f"duplicate {kind} name {key!r} {where}", file, line, f"{kind} '{key}'", key,
                     code="duplicate-name")
    if len(path) == 2 and path[0] in _SECTIONS:  # one field given twice
        kind = _SECTIONS[path[0]]
        return Issue(f"duplicate field {key!r} {where}", file, line, f"{kind} '{path[1]}'",
                     path[1], key, "duplicate-field")
    return Issue(f"duplicate key {key!r} {where}", file, line, code="duplicate-key")


def _convert(node, file, path, issues) -> Located:
    line = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        result: dict[str, Located] = {}
        for key_node, value_node in node.value:
            key_line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                issues.append(Issue("mapping keys must be plain names", file, key_line,
                                    code="bad-name"))
                continue
            key = key_node.value  # the text as written: a key is a name, never a number or bool
            if key in result:
                issues.append(_duplicate(key, result[key].key_line, key_line, path, file))
                continue
            result[key] = _convert(value_node, file, path + (key,), issues)
            result[key].key_line = key_line
        return Located(result, line)
    if isinstance(node, yaml.SequenceNode):
        return Located([_convert(item, file, path, issues) for item in node.value], line)
    try:
        value = _constructor.construct_object(node)
    except (yaml.YAMLError, ValueError, OverflowError):  # e.g. a date like 2020-13-45
        value = node.value
    return Located(value, line, plain=node.value if node.style is None else None)


def read(text: str, file: str | None, issues: list[Issue] | None = None) -> Located:
    """Parse YAML text into :class:`Located` values.

    Duplicate keys are collected into ``issues`` when given (so that they are reported
    with every other problem of the netlist), and raised at once otherwise.
    """
    _check_flow_depth(text, file)
    _check_events(text, file)
    own = issues is None
    issues = [] if own else issues
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        if root is None:
            raise NetlistError(Issue("the netlist is empty", file, 1, code="empty-netlist"))
        result = _convert(root, file, (), issues)
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, file) from None
    if own and issues:
        raise NetlistError(issues)
    return result
