"""The study file (docs/studies.md): read, checked, and turned into plain data.

A study file is written by hand, like a netlist, so it is read the same way
(:mod:`e2h_netlist.yamlsource`: every value knows its line; duplicate keys, anchors and tags
are refused) and every problem is one :class:`NetlistError` naming the study file, the line
and the parameter, output or option at fault. What can be checked without the netlist is
checked by :func:`parse`; names of parameters, nodes, elements and chambers are checked
against the compiled model by :func:`check_against`, still pointing at the study file's lines.

The result, :class:`Study`, is plain frozen data: it is what the engine sends to the workers
and what a resumed study compares with the one that wrote the directory.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy import stats

from ..errors import Issue, IssueCollector, NetlistError
from ..packaged import circuit
from ..yamlsource import Located, read

TOP_LEVEL = ("study", "description", "netlist", "variant", "set", "parameters", "outputs",
             "method", "solver")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "lognormal", "values")
STATISTICS = ("mean", "max", "min", "amplitude")
CHAMBER_METRICS = ("stroke_volume", "ejection_fraction", "end_diastolic_volume",
                   "end_systolic_volume", "cardiac_output")
METHODS = {  # method -> {option: (type, default)}; None: required
    "grid": {},
    "monte_carlo": {"n": (int, None), "seed": (int, 0), "latin": (bool, False)},
    "latin_hypercube": {"n": (int, None), "seed": (int, 0)},
    "sobol": {"N": (int, None), "second_order": (bool, False), "seed": (int, 0),
              "resamples": (int, 100), "conf_level": (float, 0.95)},
    "morris": {"trajectories": (int, None), "levels": (int, 4), "seed": (int, 0),
               "resamples": (int, 100), "conf_level": (float, 0.95)},
}
SENSITIVITY = ("sobol", "morris")
ANALYSIS_ONLY = ("resamples", "conf_level")  # options that change no run
SOLVER = {"tol": 1e-6, "rtol": 1e-8, "atol": 1e-8, "max_beats": 500}
BACKENDS = ("c", "numpy")
QUANTITY_RE = re.compile(r"^\s*([PQV])\[\s*([A-Za-z][A-Za-z0-9_.]*)\s*\]\s*$")
NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
STATUS_COLUMNS = ("status", "reason", "beats", "seconds")  # besides inputs and outputs


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies. ``args``: [low, high] (uniform, loguniform), [mean, sd]
    (normal), [mu, sigma] of the logarithm (lognormal), the values (values). ``bounds``
    truncate a normal or lognormal."""

    kind: str
    args: tuple[float, ...]
    bounds: tuple[float, float] | None = None
    line: int | None = None

    def _frozen(self):
        if self.kind == "uniform":
            return stats.uniform(loc=self.args[0], scale=self.args[1] - self.args[0])
        if self.kind == "loguniform":
            return stats.loguniform(self.args[0], self.args[1])
        if self.kind == "normal":
            return stats.norm(loc=self.args[0], scale=self.args[1])
        return stats.lognorm(s=self.args[1], scale=math.exp(self.args[0]))

    @property
    def unbounded(self) -> bool:
        """Whether the ends of the unit interval map to infinite (or zero) values."""
        return self.kind in ("normal", "lognormal") and self.bounds is None

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values from points of the unit interval (the inverse CDF; truncated by bounds)."""
        u = np.asarray(u, dtype=float)
        if self.kind == "values":
            index = np.minimum((u * len(self.args)).astype(int), len(self.args) - 1)
            return np.asarray(self.args, dtype=float)[index]
        dist = self._frozen()
        if self.bounds is not None:
            lo, hi = dist.cdf(self.bounds[0]), dist.cdf(self.bounds[1])
            u = lo + u * (hi - lo)
        return dist.ppf(u)

    def describe(self) -> str:
        if self.kind == "values":
            return "values " + ", ".join(f"{v:g}" for v in self.args)
        words = {"uniform": "uniform on [{0:g}, {1:g}]",
                 "loguniform": "log-uniform on [{0:g}, {1:g}]",
                 "normal": "normal, mean {0:g}, sd {1:g}",
                 "lognormal": "lognormal, log-mean {0:g}, log-sd {1:g}"}
        text = words[self.kind].format(*self.args)
        if self.bounds is not None:
            text += f", truncated to [{self.bounds[0]:g}, {self.bounds[1]:g}]"
        return text


@dataclass(frozen=True)
class Output:
    """One number per run, over one beat at the run's periodic steady state: a statistic
    (mean, max, min, amplitude) of P[node], Q[element] or V[element] times ``scale``, or a
    chamber metric of ``target`` (a chamber)."""

    name: str
    what: str  # one of STATISTICS or CHAMBER_METRICS
    target: str  # node, element or chamber name
    kind: str | None = None  # "P", "Q", "V" for a statistic; None for a chamber metric
    scale: float = 1.0
    line: int | None = None

    @property
    def quantity(self) -> str | None:
        return f"{self.kind}[{self.target}]" if self.kind else None

    def describe(self) -> str:
        if self.kind:
            text = f"{self.what} of {self.quantity}"
        else:
            text = f"{self.what.replace('_', ' ')} of chamber {self.target}"
        return text + (f" x {self.scale:g}" if self.scale != 1.0 else "")


@dataclass(frozen=True)
class Method:
    kind: str
    options: dict[str, Any] = field(default_factory=dict)
    line: int | None = None

    @property
    def sensitivity(self) -> bool:
        return self.kind in SENSITIVITY


@dataclass(frozen=True)
class Study:
    name: str
    netlist: str  # absolute path
    parameters: dict[str, Distribution]
    outputs: dict[str, Output]
    method: Method
    variant: str | None = None
    fixed: dict[str, float] = field(default_factory=dict)  # the file's `set:`
    solver: dict[str, Any] = field(default_factory=lambda: dict(SOLVER, backend="c"))
    description: str = ""
    file: str | None = None
    lines: dict[str, int] = field(default_factory=dict)  # "variant", "set:NAME", ... -> line

    def fingerprint(self) -> str:
        """What makes two studies the same design with the same outputs: a resumed study
        must match the one that wrote its directory (lines and file names do not count)."""
        data = {
            "netlist_text": _file_digest(self.netlist),
            "parameters": {k: (d.kind, d.args, d.bounds) for k, d in self.parameters.items()},
            "outputs": {k: (o.what, o.target, o.kind, o.scale) for k, o in self.outputs.items()},
            "method": (self.method.kind, sorted((k, v) for k, v in self.method.options.items()
                                                if k not in ANALYSIS_ONLY)),
            "variant": self.variant, "set": sorted(self.fixed.items()),
            "solver": sorted(self.solver.items()),
        }
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()

    def summary(self) -> dict:
        """A JSON-ready description (written beside the table)."""
        return {"study": self.name, "netlist": self.netlist, "variant": self.variant,
                "set": self.fixed, "method": {self.method.kind: self.method.options},
                "solver": self.solver,
                "parameters": {k: asdict(d) for k, d in self.parameters.items()},
                "outputs": {k: asdict(o) for k, o in self.outputs.items()},
                "fingerprint": self.fingerprint()}


def _file_digest(path: str) -> str:
    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return ""


# --- reading ---------------------------------------------------------------------------------

def _located(value, line=None) -> Located:
    """A Python mapping given to run_study, as the YAML reader would give it (no lines)."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            item = _located(v, line)
            item.key_line = line
            out[str(k)] = item
        return Located(out, line)
    if isinstance(value, (list, tuple)):
        return Located([_located(v, line) for v in value], line)
    return Located(value, line)


def read_source(source: Any, what: str, code: str) -> tuple[Located, str | None, str]:
    """The located tree of a study or calibration file given as a path or a mapping, its
    path (None for a mapping) and the folder its relative paths start from; one located
    error (``code``) when it cannot be read."""
    if isinstance(source, dict):
        return _located(source), None, os.getcwd()
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        except (OSError, UnicodeDecodeError) as exc:
            raise NetlistError(Issue(f"cannot read the {what} file: {exc}", path,
                                     code=code)) from None
        issues: list[Issue] = []
        root = read(text, path, issues)
        if issues:
            raise NetlistError(issues)
        return root, path, os.path.dirname(os.path.abspath(path))
    raise NetlistError(Issue(f"a {what} is a path or a mapping, got {type(source).__name__}",
                             code=code))


def load(source) -> Study:
    """A study from a path to a study file, or from a mapping (docs/studies.md); a
    :class:`Study` is returned as it is."""
    if isinstance(source, Study):
        return source
    return parse(*read_source(source, "study", "study-cannot-read"))


def _number(item: Located):
    value = item.value
    if isinstance(value, bool):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def _shown(value) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return repr(value)


class _Parser:
    def __init__(self, root: Located, file: str | None, base: str):
        self.root, self.file, self.base = root, file, base
        self.issues = IssueCollector(file)

    def add(self, code, message, line, kind=None, name=None, field_name=None):
        self.issues.add(code, message, line, kind, name, field_name)

    def mapping(self, key, required=False) -> dict[str, Located]:
        entry = self.root.value.get(key)
        if entry is None:
            if required:
                self.add("study-missing", f"'{key}' is missing", self.root.line)
            return {}
        if not isinstance(entry.value, dict) or not entry.value and required:
            self.add("study-not-a-mapping",
                     f"'{key}' must be a non-empty mapping, got {_shown(entry.value)}",
                     entry.line)
            return {}
        return entry.value

    def numbers(self, item: Located, count, what, kind, name) -> tuple[float, ...] | None:
        values = item.value if isinstance(item.value, list) else None
        numbers = [_number(v) for v in values] if values is not None else None
        if numbers is None or None in numbers or (count is not None and len(numbers) != count):
            need = f"a list of {count} numbers" if count else "a list of numbers"
            self.add("study-bad-value",
                     f"{what} needs {need}, got {_shown(item.value)}", item.line, kind, name,
                     what)
            return None
        return tuple(numbers)

    def build(self) -> Study:
        lines = {}
        top, name, netlist, variant = self.head(
            "study", "study:, netlist:, parameters:, outputs:, method:", TOP_LEVEL, lines,
            ("study-not-a-mapping", "study-unknown-key", "study-missing", "study-bad-name",
             "study-bad-value"))
        fixed = {}
        for pname, item in self.mapping("set").items():
            number = _number(item)
            lines[f"set:{pname}"] = item.key_line or item.line
            if number is None:
                self.add("study-bad-value",
                         f"set: a parameter is set to a number, got {_shown(item.value)}",
                         item.line, "parameter", pname)
            else:
                fixed[pname] = number
        parameters = {}
        for pname, item in self.mapping("parameters", required=True).items():
            dist = self.distribution(pname, item)
            if dist is not None:
                parameters[pname] = dist
            if pname in fixed:
                self.add("study-varied-and-fixed",
                         "is both varied (parameters:) and fixed (set:)", item.key_line,
                         "parameter", pname)
        outputs = {}
        for oname, item in self.mapping("outputs", required=True).items():
            out = self.output(oname, item)
            if out is not None:
                outputs[oname] = out
        clash = sorted((set(outputs) & set(parameters)) | (set(outputs) & set(STATUS_COLUMNS))
                       | (set(parameters) & set(STATUS_COLUMNS)) | ({"run"} & (
                           set(outputs) | set(parameters))))
        for c in clash:
            self.add("study-column-clash",
                     f"{c!r} names two columns of the table (a parameter, an output or one of "
                     f"run, {', '.join(STATUS_COLUMNS)})", self.root.line)
        method = self.method(top.get("method"), parameters)
        solver = self.solver(top.get("solver"))
        description = str(top["description"].value) if "description" in top else ""
        self.issues.raise_if_any()
        return Study(name, netlist, parameters, outputs, method, variant, fixed, solver,
                     description, self.file, lines)

    def head(self, kind: str, shape: str, known: tuple[str, ...], lines: dict,
             codes: tuple[str, str, str, str, str]
             ) -> tuple[dict[str, Located], str, str, str | None]:
        """What a study file and a calibration file begin alike: a mapping of the ``known``
        keys, its name under the key ``kind``, the netlist and the variant (its line kept in
        ``lines``): (top, name, netlist, variant). ``codes``: of a file that is not a
        mapping, an unknown key, a missing name, a bad name and a bad variant."""
        not_a_mapping, unknown, missing, bad_name, bad_value = codes
        if not isinstance(self.root.value, dict):
            raise NetlistError(Issue(f"a {kind} file is a YAML mapping ({shape})", self.file,
                                     self.root.line, code=not_a_mapping))
        top = self.root.value
        for key, value in top.items():
            if key not in known:
                self.add(unknown,
                         f"unknown top-level key {key!r} (known: {', '.join(known)})",
                         value.key_line or value.line)
        name = kind
        if kind not in top:
            self.add(missing, f"the {kind} needs a name: '{kind}: NAME'",
                     self.root.line)
        elif not isinstance(top[kind].value, str) or not NAME_RE.match(top[kind].value):
            self.add(bad_name,
                     f"{kind} name {_shown(top[kind].value)} is not a valid name (letters, "
                     "digits and _, starting with a letter)", top[kind].line)
        else:
            name = top[kind].value
        netlist = self.netlist(top.get("netlist"))
        variant = None
        if "variant" in top:
            variant = top["variant"].value
            lines["variant"] = top["variant"].line
            if not isinstance(variant, str):
                self.add(bad_value, f"variant must be a name, got {_shown(variant)}",
                         top["variant"].line)
                variant = None
        return top, name, netlist, variant

    def netlist(self, item: Located | None) -> str:
        """A path relative to the study file, or ``{shipped: NAME}``: a netlist shipped with
        the package (``circuits/``), found wherever the package is installed."""
        if item is None:
            self.add("study-missing", "'netlist' is missing: the path of the netlist, "
                     "relative to this file", self.root.line)
            return ""
        value = item.value
        if isinstance(value, dict) and set(value) == {"shipped"}:
            name = value["shipped"].value
            try:
                return str(circuit(str(name)))
            except NetlistError as exc:
                self.add("study-no-netlist", str(exc), item.line)
                return ""
        if not isinstance(value, str) or not value.strip():
            self.add("study-bad-value", "netlist must be a path (relative to this file) or "
                     f"{{shipped: NAME}}, got {_shown(value)}", item.line)
            return ""
        path = os.path.normpath(os.path.join(self.base, value))
        if not os.path.isfile(path):
            self.add("study-no-netlist", f"no netlist file {value!r} (looked for {path})",
                     item.line)
        return path

    def distribution(self, pname, item: Located) -> Distribution | None:
        line = item.key_line or item.line
        spec = item.value
        if not isinstance(spec, dict):
            self.add("study-bad-distribution",
                     f"a varied parameter is a mapping such as {{uniform: [10, 30]}}, got "
                     f"{_shown(spec)}", item.line, "parameter", pname)
            return None
        kinds = [k for k in spec if k in DISTRIBUTIONS]
        unknown = [k for k in spec if k not in DISTRIBUTIONS and k != "bounds"]
        if unknown or len(kinds) != 1:
            self.add("study-bad-distribution",
                     f"give exactly one of {', '.join(DISTRIBUTIONS)} (and optionally bounds)"
                     + (f"; unknown key {unknown[0]!r}" if unknown else ""), line, "parameter",
                     pname)
            return None
        kind = kinds[0]
        args = self.numbers(spec[kind], None if kind == "values" else 2, kind, "parameter",
                            pname)
        if args is None:
            return None
        where = spec[kind].line
        if kind == "values" and not args:
            self.add("study-bad-distribution",
                     "values needs at least one value", where, "parameter", pname, kind)
            return None
        if kind in ("uniform", "loguniform") and not args[0] < args[1]:
            self.add("study-bad-distribution",
                     f"{kind}: the low end must be below the high end, got {list(args)}", where,
                     "parameter", pname, kind)
            return None
        if kind == "loguniform" and not args[0] > 0:
            self.add("study-bad-distribution",
                     f"loguniform: both ends must be positive, got {list(args)}", where,
                     "parameter", pname, kind)
            return None
        if kind in ("normal", "lognormal") and not args[1] > 0:
            self.add("study-bad-distribution",
                     f"{kind}: the standard deviation must be positive, got {args[1]:g}", where,
                     "parameter", pname, kind)
            return None
        bounds = None
        if "bounds" in spec:
            if kind not in ("normal", "lognormal"):
                self.add("study-bad-distribution",
                         f"bounds truncate a normal or lognormal distribution, not {kind}",
                         spec["bounds"].line, "parameter", pname, "bounds")
                return None
            bounds = self.numbers(spec["bounds"], 2, "bounds", "parameter", pname)
            if bounds is None:
                return None
            dist = Distribution(kind, args)._frozen()
            if not bounds[0] < bounds[1] or not dist.cdf(bounds[1]) - dist.cdf(bounds[0]) > 0:
                self.add("study-bad-distribution",
                         f"bounds {list(bounds)} leave nothing of the distribution",
                         spec["bounds"].line, "parameter", pname, "bounds")
                return None
        return Distribution(kind, args, bounds, line)

    def output(self, oname, item: Located) -> Output | None:
        line = item.key_line or item.line
        if not NAME_RE.match(oname):
            self.add("study-bad-name",
                     f"output name {oname!r} is not a valid name", line, "output", oname)
            return None
        spec = item.value
        if not isinstance(spec, dict):
            self.add("study-bad-output", 'an output is a mapping such as {mean: "Q[R1]"} or '
                     f"{{stroke_volume: heart}}, got {_shown(spec)}", item.line, "output", oname)
            return None
        whats = [k for k in spec if k in STATISTICS + CHAMBER_METRICS]
        unknown = [k for k in spec if k not in STATISTICS + CHAMBER_METRICS and k != "scale"]
        if unknown or len(whats) != 1:
            self.add("study-bad-output",
                     f"give exactly one of {', '.join(STATISTICS + CHAMBER_METRICS)} (and "
                     "optionally scale)" + (f"; unknown key {unknown[0]!r}" if unknown else ""),
                     line, "output", oname)
            return None
        what = whats[0]
        scale = 1.0
        if "scale" in spec:
            scale = _number(spec["scale"])
            if scale is None:
                self.add("study-bad-output",
                         f"scale must be a number, got {_shown(spec['scale'].value)}",
                         spec["scale"].line, "output", oname, "scale")
                return None
        target = spec[what].value
        if what in STATISTICS:
            match = QUANTITY_RE.match(target) if isinstance(target, str) else None
            if match is None:
                self.add("study-bad-output",
                         f"{what}: expected P[node], Q[element] or V[element], got "
                         f"{_shown(target)}", spec[what].line, "output", oname, what)
                return None
            return Output(oname, what, match.group(2), match.group(1), scale, spec[what].line)
        if not isinstance(target, str) or not target.strip():
            self.add("study-bad-output",
                     f"{what}: expected the name of a chamber, got {_shown(target)}",
                     spec[what].line, "output", oname, what)
            return None
        return Output(oname, what, target.strip(), None, scale, spec[what].line)

    def method(self, item: Located | None, parameters) -> Method:
        if item is None:
            self.add("study-missing",
                     f"'method' is missing (one of: {', '.join(METHODS)})", self.root.line)
            return Method("grid")
        spec = item.value
        if not isinstance(spec, dict) or len(spec) != 1:
            self.add("study-bad-method",
                     f"method is a mapping with one entry, e.g. {{sobol: {{N: 1024}}}} (one of: "
                     f"{', '.join(METHODS)})", item.line)
            return Method("grid")
        kind, options_item = next(iter(spec.items()))
        if kind not in METHODS:
            self.add("study-bad-method", f"unknown method {kind!r} (one of: {', '.join(METHODS)})",
                     options_item.key_line or item.line)
            return Method("grid")
        given = options_item.value if options_item.value is not None else {}
        if not isinstance(given, dict):
            self.add("study-bad-method",
                     f"{kind}: options are a mapping, got {_shown(given)}", options_item.line)
            return Method(kind)
        options = {}
        for key, opt in given.items():
            if key not in METHODS[kind]:
                known = ", ".join(METHODS[kind]) or "none"
                self.add("study-bad-method", f"{kind}: unknown option {key!r} (options: {known})",
                         opt.key_line or opt.line)
                continue
            typ = METHODS[kind][key][0]
            value = opt.value
            ok = (isinstance(value, bool) if typ is bool else
                  isinstance(value, int) and not isinstance(value, bool) if typ is int else
                  _number(opt) is not None)
            if not ok:
                need = {bool: "true or false", int: "an integer", float: "a number"}[typ]
                self.add("study-bad-method", f"{kind}: {key} must be {need}, got "
                         f"{_shown(value)}", opt.line)
                continue
            options[key] = typ(value)
        for key, (typ, default) in METHODS[kind].items():
            if key not in options:
                if default is None:
                    self.add("study-bad-method",
                             f"{kind}: option {key!r} is required", options_item.line)
                else:
                    options[key] = default
        where = options_item.line
        if kind == "sobol" and "N" in options:
            n = options["N"]
            if n < 2 or n & (n - 1):
                self.add("study-bad-method",
                         f"sobol: N must be a power of two (Sobol' sequences), got {n}", where)
        if kind in ("monte_carlo", "latin_hypercube") and options.get("n", 1) < 1:
            self.add("study-bad-method", f"{kind}: n must be at least 1, got {options['n']}", where)
        if kind == "morris":
            if options.get("trajectories", 2) < 2:
                self.add("study-bad-method",
                         f"morris: trajectories must be at least 2, got {options['trajectories']}",
                         where)
            if options["levels"] < 2 or options["levels"] % 2:
                self.add("study-bad-method",
                         f"morris: levels must be even and at least 2, got {options['levels']}",
                         where)
        if kind in SENSITIVITY:
            if not 0 < options["conf_level"] < 1:
                self.add("study-bad-method", f"{kind}: conf_level must lie between 0 and 1", where)
            if options["resamples"] < 1:
                self.add("study-bad-method", f"{kind}: resamples must be at least 1", where)
            if len(parameters) < 2 and kind == "sobol" or not parameters:
                self.add("study-bad-method",
                         f"{kind} needs at least {2 if kind == 'sobol' else 1} varied "
                         "parameters", where)
        if kind == "grid":
            for pname, dist in parameters.items():
                if dist.kind != "values":
                    self.add("study-grid-needs-values",
                             "a grid crosses lists of values: give this parameter 'values: "
                             "[...]'", dist.line, "parameter", pname)
        return Method(kind, options, where)

    def solver(self, item: Located | None) -> dict[str, Any]:
        solver = dict(SOLVER, backend="c")
        if item is None:
            return solver
        if not isinstance(item.value, dict):
            self.add("study-bad-solver",
                     f"solver is a mapping (tol, rtol, atol, max_beats, backend), got "
                     f"{_shown(item.value)}", item.line)
            return solver
        for key, opt in item.value.items():
            line = opt.key_line or opt.line
            if key == "backend":
                if opt.value not in BACKENDS:
                    self.add("study-bad-solver",
                             f"solver: backend must be one of {', '.join(BACKENDS)}, got "
                             f"{_shown(opt.value)}", line)
                else:
                    solver[key] = opt.value
            elif key == "max_beats":
                if isinstance(opt.value, bool) or not isinstance(opt.value, int) or opt.value < 1:
                    self.add("study-bad-solver",
                             f"solver: max_beats must be a positive integer, got "
                             f"{_shown(opt.value)}", line)
                else:
                    solver[key] = opt.value
            elif key in SOLVER:
                number = _number(opt)
                if number is None or not number > 0:
                    self.add("study-bad-solver",
                             f"solver: {key} must be a positive number, got {_shown(opt.value)}",
                             line)
                else:
                    solver[key] = number
            else:
                self.add("study-bad-solver",
                         f"solver: unknown option {key!r} (options: tol, rtol, atol, max_beats, "
                         "backend)", line)
        return solver


def parse(root: Located, file: str | None, base: str) -> Study:
    """A :class:`Study` from the YAML tree of a study file; ``base``: where its netlist
    path is relative to."""
    return _Parser(root, file, base).build()


def check_against(study: Study, net, output_names) -> None:
    """Names of the study that the netlist must know: the variant, the parameters set and
    varied, and the nodes, elements and chambers of the outputs (``output_names``: the
    compiled model's "P[node]", "Q[element]", "V[element]")."""
    issues = IssueCollector(study.file)
    if study.variant is not None and study.variant not in net.variants:
        known = ", ".join(net.variants) or "none"
        issues.add("study-unknown-variant",
                   f"the netlist has no variant {study.variant!r} (variants: {known})",
                   study.lines.get("variant"))
    for pname in study.fixed:
        if pname not in net.parameters:
            issues.add("study-unknown-parameter", f"set: the netlist has no parameter {pname!r}",
                       study.lines.get(f"set:{pname}"), "parameter", pname)
    for pname, dist in study.parameters.items():
        if pname not in net.parameters:
            issues.add("study-unknown-parameter",
                       "the netlist has no parameter of this name", dist.line, "parameter",
                       pname)
    names = set(output_names)
    words = {"P": "node", "Q": "element", "V": "capacitor or chamber"}
    for out in study.outputs.values():
        if out.kind is not None:
            if out.quantity not in names:
                issues.add("study-unknown-quantity",
                           f"{out.what}: the netlist has no {words[out.kind]} {out.target!r}",
                           out.line, "output", out.name, out.what)
            continue
        el = net.elements.get(out.target)
        if el is None or el.kind.state != "volume" or f"V[{out.target}]" not in names:
            issues.add("study-not-a-chamber",
                       f"{out.what}: the netlist has no chamber {out.target!r}", out.line,
                       "output", out.name, out.what)
    issues.raise_if_any()
