"""One exception type for everything a user can get wrong, with the place it went wrong.

Every problem found in a netlist is an :class:`Issue` with a stable ``code`` (listed, with
what each means, in ``docs/issue-codes.md``), so that programs and tests tell problems apart
without reading the words, which are written for people and may be improved.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Issue:
    """One located problem: where it is (file, line), what it is about (subject), and why."""

    message: str
    file: str | None = None
    line: int | None = None
    subject: str | None = None  # e.g. "element 'Rp'", "parameter 'Tc'", "signal 'q_in'"
    element: str | None = None  # the element, parameter or signal name at fault
    field: str | None = None  # the field of that element, when there is one
    code: str | None = None  # stable, e.g. "pressure-loop"; None for a misused call, not a netlist

    def __post_init__(self) -> None:
        # a line read from a part file (subcircuits.SourceLine) knows its own file
        origin = getattr(self.line, "file", None)
        if origin is not None:
            object.__setattr__(self, "file", origin)

    def __str__(self) -> str:
        where = self.file or ("<netlist>" if self.line is not None else "")
        if self.line is not None:
            where += f":{int(self.line)}"
        subject = f"{self.subject}: " if self.subject else ""
        via = getattr(self.line, "via", "")  # the instance path that reached a part
        return f"{where + ': ' if where else ''}{subject}{self.message}" + \
            (f" (in {via})" if via else "")


class NetlistError(Exception):
    """A netlist that cannot be compiled or simulated as written.

    Carries every independent problem found (``issues``); the location attributes
    (``file``, ``line``, ``element``, ``field``) are those of the first one.
    """

    def __init__(self, issues: list[Issue] | tuple[Issue, ...] | Issue | str) -> None:
        if isinstance(issues, str):
            issues = [Issue(issues)]
        elif isinstance(issues, Issue):
            issues = [issues]
        self.issues = list(issues)
        first = self.issues[0]
        self.file = first.file
        self.line = first.line
        self.element = first.element
        self.field = first.field
        super().__init__("\n".join(str(i) for i in self.issues))


class SimulationError(NetlistError):
    """A run that failed or left the physical domain; the message gives time, quantity and element."""


class IssueCollector:
    """Gathers independent problems so that a user sees all of them at once."""

    def __init__(self, file: str | None) -> None:
        self.file = file
        self.issues: list[Issue] = []

    def add(self, code: str, message: str, line: int | None = None, kind: str | None = None,
            name: str | None = None, field: str | None = None) -> None:
        subject = f"{kind} '{name}'" if kind and name else None
        self.issues.append(Issue(message, self.file, line, subject, name, field, code))

    def raise_if_any(self) -> None:
        if self.issues:
            raise NetlistError(self.issues)
