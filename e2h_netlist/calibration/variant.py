"""The fitted parameters as a netlist ``variants:`` entry, and that entry written in place.

A netlist is a file people edit and comment (Eye2Heart's says at length where each value
comes from), so a fitted variant is added as text: the entry's lines are inserted under
``variants:`` (or replace an entry of the same name), and every other line of the file,
comments included, stays as it was. Re-dumping the YAML would lose them. The new text is
loaded as a netlist before it is written, and the entry read back must hold the fitted
values; the file is replaced in one step (a temporary file, then a rename).
"""
from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

from ..errors import Issue, NetlistError
from ..netlist import load
from ..study.spec import NAME_RE
from ..yamlsource import read

INDENT = "  "


def number(value: float) -> str:
    """A float as YAML reads it back as a float (PyYAML wants a dot before an exponent)."""
    text = f"{value:.10g}"
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


def entry(name: str, result: Any) -> str:
    """The ``variants:`` entry (indented for pasting under ``variants:``)."""
    if not NAME_RE.match(name):
        raise NetlistError(f"variant name {name!r} is not a valid name (letters, digits and "
                           "_, starting with a letter)")
    cal = result.calibration
    params = result.parameter_values
    where = os.path.basename(cal.file) if cal.file else "a mapping"
    targets = len(cal.targets)
    description = (f"Fitted by e2h-calibrate ({cal.name}, {where}) to {targets} target"
                   f"{'s' if targets != 1 else ''}: chi-square {result.chi2:.4g}, "
                   f"{'converged' if result.success else 'NOT converged'}. A fit, not a source.")
    lines = [f"{INDENT}{name}:"]
    if cal.fixed:
        lines.append(f"{INDENT * 2}# fitted with set: "
                     + ", ".join(f"{k}={v:g}" for k, v in cal.fixed.items()))
    if cal.variant:
        lines.append(f"{INDENT * 2}# starting from variant {cal.variant} (its parameters are "
                     "included)")
    lines.append(f"{INDENT * 2}description: {json.dumps(description, ensure_ascii=False)}")
    body = ", ".join(f"{k}: {number(v)}" for k, v in params.items())
    lines.append(f"{INDENT * 2}parameters: {{{body}}}")
    return "\n".join(lines) + "\n"


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def _blank_or_comment(line: str) -> bool:
    stripped = line.strip()
    return not stripped or stripped.startswith("#")


def insert(text: str, name: str, block: str, file: str | None = None) -> str:
    """``text`` with ``block`` (an entry, indented by INDENT) under ``variants:``, replacing
    an entry ``name`` if there is one; everything else kept line for line."""
    root = read(text, file)
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines[-1] += "\n"
    variants = root.value.get("variants") if isinstance(root.value, dict) else None
    if variants is None:
        return "".join(lines) + "\nvariants:\n" + block
    if not isinstance(variants.value, dict):
        raise NetlistError(Issue("variants: is not a mapping; add the entry by hand:\n" + block,
                                 file, variants.line))
    key_line = variants.key_line or variants.line
    head = lines[key_line - 1]
    if not re.match(r"^variants\s*:\s*(#.*)?$", head.rstrip("\n")):
        raise NetlistError(Issue("variants: is written in flow style ({...}); add the entry by "
                                 "hand:\n" + block, file, key_line))
    # the section: from its key to the next line at column 0 that is not blank or comment
    end = len(lines)
    for i in range(key_line, len(lines)):
        if not _blank_or_comment(lines[i]) and _indent(lines[i]) == 0:
            end = i
            break
    entries = variants.value
    indent = None
    for item in entries.values():
        line = lines[(item.key_line or item.line) - 1]
        indent = _indent(line)
        break
    if indent is not None and indent != len(INDENT):
        block = "".join(" " * indent + ln[len(INDENT):] if ln.strip() else ln
                        for ln in block.splitlines(keepends=True))
    if name in entries:
        start = (entries[name].key_line or entries[name].line) - 1
        stop = end
        own = _indent(lines[start])
        for i in range(start + 1, end):
            if not lines[i].strip():
                continue
            if _indent(lines[i]) <= own:  # the next entry (or its comments)
                stop = i
                break
        while stop > start + 1 and not lines[stop - 1].strip():
            stop -= 1  # keep the blank lines between entries
        return "".join(lines[:start]) + block + "".join(lines[stop:])
    stop = end
    while stop > key_line and _blank_or_comment(lines[stop - 1]) and (
            not lines[stop - 1].strip() or _indent(lines[stop - 1]) == 0):
        stop -= 1  # blank lines and column-0 comments belong to what follows
    return "".join(lines[:stop]) + block + "".join(lines[stop:])


def write(path: Path, name: str, result: Any) -> None:
    """Add the fitted entry ``name`` to the netlist file at ``path``, checked."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise NetlistError(Issue(f"cannot read the netlist: {exc}", str(path))) from None
    new = insert(text, name, entry(name, result), str(path))
    net = load(new, file=str(path))
    got = net.variants.get(name)
    want = result.parameter_values
    if got is None or set(got.parameters) != set(want) or any(
            abs(got.parameters[k] - v) > 1e-9 * max(abs(v), 1e-300) for k, v in want.items()):
        raise NetlistError(Issue(f"the variant {name!r} did not read back as written; the file "
                                 "is left as it was", str(path)))
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(new, encoding="utf-8")
    os.replace(tmp, path)
