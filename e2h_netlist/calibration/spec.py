"""The calibration file (docs/calibration.md): read, checked, and turned into plain data.

A calibration file is a study file's sibling: the same netlist, ``variant:`` and ``set:``
keys, the same outputs over one beat at the periodic steady state, the same solver options,
read by the same parser (:mod:`e2h_netlist.study.spec`: every value knows its line, every
problem is one located :class:`NetlistError` with a stable code). What is its own:

- ``free:``, the fitted parameters: ``start`` (default: the netlist's value under the
  variant), ``bounds``, ``log`` (fit the logarithm: for quantities over decades, and a
  step that is relative), and ``sets`` (one fitted value given to several netlist
  parameters, e.g. two halves of one resistance);
- ``targets:``, a list of measurements, each with its own ``set:`` conditions (one fit
  over several experiments): an ``output`` (a study output, inline or the name of an entry
  of ``outputs:``) with ``value`` and ``sd``; a ``parameter`` measured directly (a heart
  rate); or a ``waveform``, a time series over one beat (inline ``table:`` or a ``csv:``
  file) compared sample by sample after aligning the beat;
- ``fit:``, the least-squares options: the finite-difference ``step`` (in the fitted
  coordinates: relative for every parameter), ``max_evaluations`` (trial points), the
  tolerances of scipy's least_squares, ``chi2_tol`` (two iterates in a row that improve
  the chi-square by less than this end the fit: the parameters then move by less than a
  tenth of their sd) and ``max_sd``, above which a parameter combination counts as not
  determined by the data.

Unless the file says otherwise the periodic states are converged to ``tol = step * 1e-4``
(docs/calibration.md says why); a ``tol`` above ``step * 1e-2`` is refused, since finite
differences of periodic states converged no better than the step measure the solver.
"""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from typing import Any

from ..errors import Issue, IssueCollector, NetlistError
from ..study import spec as study_spec
from ..study.spec import Output, Study
from ..yamlsource import Located

TOP_LEVEL = ("calibration", "description", "netlist", "variant", "set", "outputs", "free",
             "targets", "solver", "fit")
FREE_KEYS = ("start", "bounds", "log", "sets")
TARGET_KINDS = ("output", "parameter", "waveform")
TARGET_KEYS = ("name", "value", "sd", "set", "table", "csv", "align", "scale")
ALIGNMENTS = ("best", "none")
FIT = {"step": 1e-3, "max_evaluations": 100, "ftol": 1e-8, "xtol": 1e-8, "gtol": 1e-8,
       "chi2_tol": 0.01, "max_sd": 1.0}
TOL_PER_STEP = 1e-4  # the default tol: this times the step
MAX_TOL_PER_STEP = 1e-2  # a tol above this times the step is refused


@dataclass(frozen=True)
class Free:
    """One fitted parameter. ``sets``: the netlist parameters it gives its value to
    (itself alone unless the file lists several)."""

    name: str
    start: float | None  # None: the netlist's value under the variant
    bounds: tuple[float, float]
    log: bool
    sets: tuple[str, ...]
    line: int | None = None


@dataclass(frozen=True)
class Waveform:
    """A measured time series over one beat: ``t`` (s) and ``value`` of ``kind[target]``
    times ``scale``. ``align``: "best" (the shift that fits best), "none" (``t`` is the
    time since the start of the period)."""

    kind: str
    target: str
    t: tuple[float, ...]
    value: tuple[float, ...]
    align: str = "best"
    scale: float = 1.0

    @property
    def quantity(self) -> str:
        return f"{self.kind}[{self.target}]"


@dataclass(frozen=True)
class Target:
    """One measurement: an output (``output``), a parameter (``parameter``) or a waveform
    (``waveform``), with its value and standard deviation, under ``conditions``."""

    name: str
    label: str
    sd: float
    conditions: tuple[tuple[str, float], ...] = ()
    value: float = math.nan  # output and parameter targets
    output: Output | None = None
    parameter: str | None = None
    waveform: Waveform | None = None
    line: int | None = None

    @property
    def kind(self) -> str:
        return "output" if self.output else "parameter" if self.parameter else "waveform"


@dataclass(frozen=True)
class Calibration:
    name: str
    netlist: str  # absolute path
    free: dict[str, Free]
    targets: tuple[Target, ...]
    variant: str | None = None
    fixed: dict[str, float] = field(default_factory=dict)
    solver: dict[str, Any] = field(default_factory=dict)
    fit: dict[str, float] = field(default_factory=lambda: dict(FIT))
    description: str = ""
    file: str | None = None
    lines: dict[str, int] = field(default_factory=dict)

    @property
    def conditions(self) -> list[tuple[tuple[str, float], ...]]:
        """The distinct ``set:`` conditions of the targets that need a periodic state, in
        the order they first appear."""
        seen: dict = {}
        for t in self.targets:
            if t.parameter is None:
                seen.setdefault(t.conditions, None)
        return list(seen)

    def as_study(self) -> Study:
        """The study spec this calibration's names are checked with (every output)."""
        outputs = {t.output.name: t.output for t in self.targets if t.output is not None}
        return Study(self.name, self.netlist, {}, outputs, study_spec.Method("grid"),
                     self.variant, self.fixed, self.solver, self.description, self.file,
                     self.lines)


def describe_conditions(conditions: tuple[tuple[str, float], ...]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in conditions)


def load(source: Any) -> Calibration:
    """A calibration from a path to a calibration file, or from a mapping."""
    root, path, base = study_spec.read_source(source, "calibration", "calibration-cannot-read")
    return _Parser(root, path, base).build_calibration()


_shown, _number = study_spec._shown, study_spec._number


class _Parser(study_spec._Parser):
    """The study parser's netlist, set:, output and solver readers, with the calibration's
    own sections on top."""

    def build_calibration(self) -> Calibration:
        lines: dict[str, int] = {}
        self.lines = lines
        top, name, netlist, variant = self.head(
            "calibration", "calibration:, netlist:, free:, targets:", TOP_LEVEL, lines,
            ("calibration-not-a-mapping", "calibration-unknown-key", "calibration-missing",
             "calibration-bad-name", "calibration-bad-value"))
        fixed = self.conditions(top.get("set"), lines, "set")
        outputs = {}
        for oname, item in self.mapping("outputs").items():
            out = self.output(oname, item)
            if out is not None:
                outputs[oname] = out
        free = {}
        for pname, item in self.mapping("free", required=True).items():
            par = self.free(pname, item)
            if par is not None:
                free[pname] = par
        fit = self.fit_options(top.get("fit"))
        solver = self.solver(top.get("solver"))
        tol_item = (top["solver"].value.get("tol") if "solver" in top
                    and isinstance(top["solver"].value, dict) else None)
        if tol_item is None:
            solver["tol"] = fit["step"] * TOL_PER_STEP
        elif solver["tol"] > fit["step"] * MAX_TOL_PER_STEP:
            self.add("calibration-tol-too-loose", f"solver: tol {solver['tol']:g} is not well "
                     f"below the finite-difference step {fit['step']:g}: the derivatives would "
                     f"measure the solver; give tol <= {fit['step'] * MAX_TOL_PER_STEP:g} "
                     f"(default: step x {TOL_PER_STEP:g})", tol_item.key_line or tol_item.line)
        targets = self.targets(top.get("targets"), outputs, free, fixed)
        self.check_free(free, fixed, targets)
        description = str(top["description"].value) if "description" in top else ""
        self.issues.raise_if_any()
        return Calibration(name, netlist, free, tuple(targets), variant, fixed, solver, fit,
                           description, self.file, lines)

    # --- sections ------------------------------------------------------------------------

    def conditions(self, item: Located | None, lines: dict, where: str) -> dict[str, float]:
        out: dict[str, float] = {}
        if item is None:
            return out
        if not isinstance(item.value, dict):
            self.add("calibration-bad-value", f"{where}: a mapping of parameter names to "
                     f"numbers, got {_shown(item.value)}", item.line)
            return out
        for pname, value in item.value.items():
            number = _number(value)
            lines[f"{where}:{pname}"] = value.key_line or value.line
            if number is None:
                self.add("calibration-bad-value", f"{where}: a parameter is set to a number, "
                         f"got {_shown(value.value)}", value.line, "parameter", pname)
            else:
                out[pname] = number
        return out

    def free(self, pname: str, item: Located) -> Free | None:
        line = item.key_line or item.line
        spec = item.value
        if not isinstance(spec, dict):
            self.add("calibration-bad-free", "a free parameter is a mapping such as {start: "
                     f"1.0, bounds: [0.1, 10], log: true}}, got {_shown(spec)}", item.line,
                     "parameter", pname)
            return None
        for key, value in spec.items():
            if key not in FREE_KEYS:
                self.add("calibration-bad-free", f"unknown key {key!r} (keys: "
                         f"{', '.join(FREE_KEYS)})", value.key_line or value.line,
                         "parameter", pname)
                return None
        log = False
        if "log" in spec:
            log = spec["log"].value
            if not isinstance(log, bool):
                self.add("calibration-bad-free", f"log must be true or false, got {_shown(log)}",
                         spec["log"].line, "parameter", pname, "log")
                return None
        bounds = (0.0 if log else -math.inf, math.inf)
        if "bounds" in spec:
            given = self.numbers_inf(spec["bounds"], pname)
            if given is None:
                return None
            bounds = given
            if not bounds[0] < bounds[1]:
                self.add("calibration-bad-free", f"bounds: the low end must be below the high "
                         f"end, got {list(bounds)}", spec["bounds"].line, "parameter", pname,
                         "bounds")
                return None
            if log and not bounds[0] > 0:
                self.add("calibration-bad-free", f"log: true fits the logarithm, so the bounds "
                         f"must be positive, got {list(bounds)}", spec["bounds"].line,
                         "parameter", pname, "bounds")
                return None
        start = None
        if "start" in spec:
            start = _number(spec["start"])
            if start is None:
                self.add("calibration-bad-free", f"start must be a number, got "
                         f"{_shown(spec['start'].value)}", spec["start"].line, "parameter",
                         pname, "start")
                return None
            if not bounds[0] <= start <= bounds[1] or (log and not start > 0):
                self.add("calibration-start-out-of-bounds", f"start {start:g} lies outside "
                         f"the bounds [{bounds[0]:g}, {bounds[1]:g}]"
                         + (" (log: true needs a positive start)" if log else ""),
                         spec["start"].line, "parameter", pname, "start")
                return None
        sets: tuple[str, ...] = (pname,)
        if "sets" in spec:
            names = spec["sets"].value
            if not isinstance(names, list) or not names or not all(
                    isinstance(n.value, str) for n in names):
                self.add("calibration-bad-free", f"sets: a list of the netlist parameters "
                         f"this value is given to, got {_shown(names)}", spec["sets"].line,
                         "parameter", pname, "sets")
                return None
            sets = tuple(n.value for n in names)
        return Free(pname, start, bounds, log, sets, line)

    def numbers_inf(self, item: Located, pname: str) -> tuple[float, float] | None:
        """Two bounds; ``.inf`` or ``-.inf`` (YAML) leave a side open."""
        values = item.value if isinstance(item.value, list) else None
        out = []
        for v in values or ():
            number = v.value if isinstance(v.value, float) and math.isinf(v.value) else _number(v)
            out.append(number)
        if values is None or len(out) != 2 or None in out:
            self.add("calibration-bad-free", f"bounds needs a list of 2 numbers, got "
                     f"{_shown(item.value)}", item.line, "parameter", pname, "bounds")
            return None
        return float(out[0]), float(out[1])

    def fit_options(self, item: Located | None) -> dict[str, float]:
        fit = dict(FIT)
        if item is None:
            return fit
        if not isinstance(item.value, dict):
            self.add("calibration-bad-fit", f"fit is a mapping ({', '.join(FIT)}), got "
                     f"{_shown(item.value)}", item.line)
            return fit
        for key, opt in item.value.items():
            line = opt.key_line or opt.line
            if key not in FIT:
                self.add("calibration-bad-fit", f"fit: unknown option {key!r} (options: "
                         f"{', '.join(FIT)})", line)
                continue
            number = _number(opt)
            if key == "max_evaluations":
                ok = isinstance(opt.value, int) and not isinstance(opt.value, bool) \
                    and opt.value >= 1
            else:
                ok = number is not None and number > 0 and (key != "step" or number < 0.5)
            if not ok:
                need = "a positive integer" if key == "max_evaluations" else \
                    "a positive number below 0.5" if key == "step" else "a positive number"
                self.add("calibration-bad-fit", f"fit: {key} must be {need}, got "
                         f"{_shown(opt.value)}", line)
                continue
            fit[key] = opt.value if key == "max_evaluations" else number
        return fit

    def targets(self, item: Located | None, outputs: dict[str, Output], free: dict,
                fixed: dict) -> list[Target]:
        if item is None:
            self.add("calibration-missing", "'targets' is missing: a list of measurements "
                     "({output: ..., value: ..., sd: ...})", self.root.line)
            return []
        if not isinstance(item.value, list) or not item.value:
            self.add("calibration-bad-target", f"targets must be a non-empty list, got "
                     f"{_shown(item.value)}", item.line)
            return []
        targets, names = [], set()
        for i, entry in enumerate(item.value):
            target = self.target(i, entry, outputs, free, fixed)
            if target is None:
                continue
            if target.name in names:
                self.add("calibration-bad-target", f"two targets are named {target.name!r}",
                         entry.line, "target", target.name)
                continue
            names.add(target.name)
            targets.append(target)
        return targets

    def target(self, i: int, entry: Located, outputs: dict, free: dict, fixed: dict
               ) -> Target | None:
        where = f"target {i + 1}"
        spec = entry.value
        if not isinstance(spec, dict):
            self.add("calibration-bad-target", f"{where}: a mapping such as {{output: {{mean: "
                     f"'P[p]'}}, value: 90, sd: 2}}, got {_shown(spec)}", entry.line)
            return None
        kinds = [k for k in spec if k in TARGET_KINDS]
        unknown = [k for k in spec if k not in TARGET_KINDS + TARGET_KEYS]
        if unknown or len(kinds) != 1:
            self.add("calibration-bad-target", f"{where}: give exactly one of "
                     f"{', '.join(TARGET_KINDS)}" + (f"; unknown key {unknown[0]!r} (keys: "
                                                    f"{', '.join(TARGET_KEYS)})"
                                                    if unknown else ""),
                     (spec[unknown[0]].key_line if unknown else None) or entry.line)
            return None
        kind = kinds[0]
        name = f"target{i + 1}"
        if "name" in spec:
            if not isinstance(spec["name"].value, str) or \
                    not study_spec.NAME_RE.match(spec["name"].value):
                self.add("calibration-bad-target", f"{where}: name {_shown(spec['name'].value)}"
                         " is not a valid name", spec["name"].line)
                return None
            name = spec["name"].value
        lines: dict[str, int] = {}
        conditions = self.conditions(spec.get("set"), lines, f"{where} set")
        for pname, line in lines.items():
            pname = pname.split(":", 1)[1]
            self.lines[f"target:{name}:{pname}"] = line
        merged = dict(fixed)
        merged.update(conditions)
        cond = tuple(sorted(conditions.items()))
        sd = self.positive(spec.get("sd"), where, "sd", entry.line)
        allowed = {"output": ("value", "sd", "set", "name"),
                   "parameter": ("value", "sd", "name"),
                   "waveform": ("table", "csv", "align", "scale", "sd", "set", "name")}[kind]
        extra = [k for k in spec if k not in allowed and k != kind]
        if extra:
            self.add("calibration-bad-target", f"{where}: {extra[0]!r} does not belong to "
                     f"a{'n' if kind == 'output' else ''} {kind} target (keys: "
                     f"{', '.join(allowed)})", spec[extra[0]].key_line or entry.line)
            return None
        line = spec[kind].key_line or entry.line
        if kind == "waveform":
            wave = self.waveform(spec, where)
            if wave is None or sd is None:
                return None
            return Target(name, f"{name}: {wave.quantity} waveform" + (
                f" [{describe_conditions(cond)}]" if cond else ""), sd, cond,
                waveform=wave, line=line)
        value = self.value(spec.get("value"), where, entry.line)
        if kind == "parameter":
            pname = spec["parameter"].value
            if not isinstance(pname, str) or pname not in free:
                self.add("calibration-bad-target", f"{where}: parameter {_shown(pname)} is not a "
                         "free parameter (a measured parameter is a target on a fitted one)",
                         spec["parameter"].line)
                return None
            if value is None or sd is None:
                return None
            return Target(name, f"{name}: parameter {pname}", sd, (), value, parameter=pname,
                          line=line)
        out_item = spec["output"]
        if isinstance(out_item.value, str):
            if out_item.value not in outputs:
                known = ", ".join(outputs) or "none"
                self.add("calibration-unknown-output", f"{where}: no output {out_item.value!r} "
                         f"in outputs: (outputs: {known})", out_item.line)
                return None
            label_out = out_item.value
            shared = outputs[out_item.value]
            out = Output(name, shared.what, shared.target, shared.kind, shared.scale,
                         shared.line)
        else:
            out = self.output(name, out_item)
            if out is None:
                return None
            label_out = out.describe()
        if value is None or sd is None:
            return None
        label = f"{name}: {label_out}" + (f" [{describe_conditions(cond)}]" if cond else "")
        return Target(name, label, sd, cond, value, output=out, line=line)

    def value(self, item: Located | None, where: str, line: int) -> float | None:
        if item is None:
            self.add("calibration-bad-target", f"{where}: 'value' is missing (the measured "
                     "value)", line)
            return None
        number = _number(item)
        if number is None:
            self.add("calibration-bad-target", f"{where}: value must be a number, got "
                     f"{_shown(item.value)}", item.line)
        return number

    def positive(self, item: Located | None, where: str, key: str, line: int) -> float | None:
        if item is None:
            self.add("calibration-bad-target", f"{where}: '{key}' is missing (the measurement's "
                     "standard deviation, in its units)", line)
            return None
        number = _number(item)
        if number is None or not number > 0:
            self.add("calibration-bad-target", f"{where}: {key} must be a positive number, got "
                     f"{_shown(item.value)}", item.line)
            return None
        return number

    def waveform(self, spec: dict[str, Located], where: str) -> Waveform | None:
        item = spec["waveform"]
        match = study_spec.QUANTITY_RE.match(item.value) if isinstance(item.value, str) \
            else None
        if match is None:
            self.add("calibration-bad-waveform", f"{where}: waveform is P[node], Q[element] or "
                     f"V[element], got {_shown(item.value)}", item.line)
            return None
        align = "best"
        if "align" in spec:
            align = spec["align"].value
            if align not in ALIGNMENTS:
                self.add("calibration-bad-waveform", f"{where}: align is one of "
                         f"{', '.join(ALIGNMENTS)}, got {_shown(align)}", spec["align"].line)
                return None
        scale = 1.0
        if "scale" in spec:
            scale = _number(spec["scale"])
            if scale is None:
                self.add("calibration-bad-waveform", f"{where}: scale must be a number",
                         spec["scale"].line)
                return None
        sources = [k for k in ("table", "csv") if k in spec]
        if len(sources) != 1:
            self.add("calibration-bad-waveform", f"{where}: a waveform needs exactly one of "
                     "table: {t: [...], value: [...]} or csv: FILE (columns t, value)",
                     item.key_line or item.line)
            return None
        if sources[0] == "table":
            series = self.table(spec["table"], where)
        else:
            series = self.csv_table(spec["csv"], where)
        if series is None:
            return None
        t, value = series
        line = spec[sources[0]].line
        if len(t) < 3 or len(t) != len(value):
            self.add("calibration-bad-waveform", f"{where}: t and value need the same number of "
                     f"samples, at least 3 (got {len(t)} and {len(value)})", line)
            return None
        if any(b <= a for a, b in zip(t, t[1:])):
            self.add("calibration-bad-waveform", f"{where}: the times must increase strictly",
                     line)
            return None
        return Waveform(match.group(1), match.group(2), tuple(t), tuple(value), align, scale)

    def table(self, item: Located, where: str) -> tuple | None:
        spec = item.value
        if not isinstance(spec, dict) or set(spec) != {"t", "value"}:
            self.add("calibration-bad-waveform", f"{where}: table is {{t: [...], value: [...]}}",
                     item.line)
            return None
        t = self.numbers(spec["t"], None, "t", "target", where)
        value = self.numbers(spec["value"], None, "value", "target", where)
        return None if t is None or value is None else (t, value)

    def csv_table(self, item: Located, where: str) -> tuple | None:
        if not isinstance(item.value, str):
            self.add("calibration-bad-waveform", f"{where}: csv is a file name, got "
                     f"{_shown(item.value)}", item.line)
            return None
        path = os.path.normpath(os.path.join(self.base, item.value))
        try:
            with open(path, newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
            self.add("calibration-bad-waveform", f"{where}: cannot read {path}: {exc}", item.line)
            return None
        if not rows or not {"t", "value"} <= set(rows[0]):
            self.add("calibration-bad-waveform", f"{where}: {item.value} needs the columns t "
                     "and value", item.line)
            return None
        try:
            t = tuple(float(r["t"]) for r in rows)
            value = tuple(float(r["value"]) for r in rows)
        except (TypeError, ValueError):
            self.add("calibration-bad-waveform", f"{where}: {item.value}: every t and value must "
                     "be a number", item.line)
            return None
        if not all(math.isfinite(x) for x in t + value):
            self.add("calibration-bad-waveform", f"{where}: {item.value}: values must be finite",
                     item.line)
            return None
        return t, value

    def check_free(self, free: dict[str, Free], fixed: dict, targets: list[Target]) -> None:
        given: dict[str, str] = {}
        for par in free.values():
            for pname in par.sets:
                if pname in given:
                    self.add("calibration-bad-free", f"{pname!r} is given by two free "
                             f"parameters ({given[pname]} and {par.name})", par.line,
                             "parameter", par.name)
                given[pname] = par.name
                if pname in fixed:
                    self.add("calibration-fitted-and-fixed", f"{pname!r} is both fitted (free:) "
                             "and fixed (set:)", par.line, "parameter", par.name)
        for t in targets:
            for pname, _ in t.conditions:
                if pname in given:
                    self.add("calibration-fitted-and-fixed", f"{pname!r} is fitted (free:) and "
                             f"set by target {t.name!r}", t.line, "target", t.name)


def check_against(cal: Calibration, net: Any, output_names: Any) -> None:
    """Names the netlist must know: the study's checks (variant, set:, outputs), then the
    free parameters, the parameters they set and the targets' conditions and waveforms."""
    study_spec.check_against(cal.as_study(), net, output_names)
    issues = IssueCollector(cal.file)
    for par in cal.free.values():
        for pname in par.sets:
            if pname not in net.parameters:
                issues.add("calibration-unknown-parameter", f"the netlist has no parameter "
                           f"{pname!r}", par.line, "parameter", par.name)
    names = set(output_names)
    for t in cal.targets:
        for pname, _ in t.conditions:
            if pname not in net.parameters:
                issues.add("calibration-unknown-parameter", f"set: the netlist has no parameter "
                           f"{pname!r}", cal.lines.get(f"target:{t.name}:{pname}", t.line),
                           "target", t.name)
        if t.waveform is not None and t.waveform.quantity not in names:
            issues.add("calibration-unknown-quantity", f"waveform: the netlist has no "
                       f"{t.waveform.quantity}", t.line, "target", t.name)
    issues.raise_if_any()
