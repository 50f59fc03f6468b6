"""svZeroDSolver configurations (JSON) translated into netlists.

svZeroDSolver (SimVascular's 0D solver) describes a model as blocks (vessels, junctions,
boundary conditions, chambers, valves) joined at *nodes*: every connection ``A -> B`` is one
node named ``A:B`` that carries one pressure (``pressure:A:B``) and one flow
(``flow:A:B``, positive from A to B). Each block relates the pressures and flows of its
nodes by its own law. This module writes each block's law as netlist elements
(docs/svzerod-import.md has each law as read from svZeroDSolver's source beside its
translation), joins them at netlist nodes named ``A__B``, and records how svZeroDSolver
names every result so that its output and ours can be compared name by name
(:class:`NameMap`, both ways).

What is translated exactly and nothing else: a block type, a parameter or an option that is
not supported is one error naming the block and its type. Tables keep svZeroDSolver's
semantics: linear interpolation, periodic with period ``t[-1] - t[0]``, evaluated at
``fmod(t, period)`` (for a table whose first time is not 0 this extrapolates the first
segment before ``t[0]``, as svZeroDSolver does; the netlist table then starts at 0).
The initial state is the config's ``initial_condition`` or, when ``steady_initial`` is on
(svZeroDSolver's default), the end of its steady initialisation, repeated here step for step:
31 generalised-alpha steps of a tenth of the period with every time-varying input at the
mean of its samples and the outlets' capacitances removed, elastance chambers following their
activation at each step's time. A CORONARY's intramyocardial offset is taken from whichever
initial state it is.

A stenosis coefficient gives a ``stenosis`` element, a tanh valve a resistor whose R depends
on the pressures at its ends (with Rmin = 0, where that R reaches 0, the same law as its
flow; docs/netlist-format.md; where they meet at compliance-free nodes the core solves the
implicit algebra), a ChamberSphere a ``sphere_chamber``, whose wall's radius, velocity and
active stress are states of its own. The closed-loop heart (ClosedLoopHeartPulmonary)
gives inertial valves, exponential chambers for its atria and, for the coronaries that read
its ventricles, pressure sources that follow a node; its left atrium, which svZeroDSolver
fills with the right ventricle's outflow, is a chamber whose law reads the pulmonary
compliance's pressure, so that the import reproduces svZeroDSolver's equations, volume
they do not conserve included (docs/svzerod-import.md). The netlist the import loads
carries the name map (``Netlist.result_names``), so that every result of a model compiled
from it answers ``res.svzerod("flow:A:B")``.

The run itself follows svZeroDSolver's simulation parameters: ``use_cycle_to_cycle_error``
sets the number of cycles from the slowest RCR outlet, or (without one) is a stopping rule
on the vessel caps' cycle means that :meth:`SvZeroDImport.run_cycles` applies as
svZeroDSolver does; the output options give svZeroDSolver's output table
(:meth:`SvZeroDImport.output_frame`), except its time derivatives, refused by name.
"""
from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import yaml

from .. import expressions
from .. import units as unit_systems
from ..elements import ELEMENT_KINDS, Role
from ..errors import NetlistError

GROUND = "ground"
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_RESERVED = {"t", "pi", "e", "P", "sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh",
             "min", "max", "where", "laplace_tube", "starling_tube"}

# dimensions as exponents of (pressure, volume, time)
PRESSURE, VOLUME, TIME, FLOW = (1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 1, -1)
RESISTANCE, COMPLIANCE, INERTANCE = (1, -1, 1), (-1, 1, 0), (1, -1, 2)
STENOSIS, ELASTANCE, PER_PRESSURE, NONE = (1, -2, 2), (1, -1, 0), (-1, 0, 0), (0, 0, 0)
PER_VOLUME = (0, -1, 0)
# the spherical chamber's: a length is volume^(1/3), a density pressure·time²/length²
_THIRD = Fraction(1, 3)
LENGTH, SPEED, RATE = (0, _THIRD, 0), (0, _THIRD, -1), (0, 0, -1)
DENSITY, VISCOSITY = (1, -2 * _THIRD, 2), (1, 0, 1)

UNIT_SYSTEMS = {  # --units NAME: the netlist's unit system; svZeroDSolver models are CGS
    "cgs": ("dyn/cm**2", "cm**3", "s"),
    "mmHg": ("mmHg", "ml", "s"),
}


def _fail(where: str, message: str):
    raise NetlistError(f"{where}: {message}")


# --- the result names --------------------------------------------------------------------
@dataclass
class NameEntry:
    """One svZeroDSolver result: our kind (P, Q or V), the signed sum of our names that
    equals it, and the factor from our units to svZeroDSolver's."""

    kind: str
    terms: dict[str, float]
    scale: float = 1.0
    offset: float = 0.0  # added to the sum, in our units (a volume measured from t = 0)
    # terms of another kind: (kind, name, coefficient), e.g. a compliance's volume C P[node]
    others: tuple[tuple[str, str, float], ...] = ()

    @property
    def netlist_name(self) -> str | None:
        """``P[node]``, ``Q[element]`` or ``V[element]`` when it is one of ours alone."""
        if len(self.terms) == 1 and self.offset == 0.0 and not self.others:
            (name, sign), = self.terms.items()
            if sign == 1.0:
                return f"{self.kind}[{name}]"
        return None

    @property
    def expression(self) -> str:
        parts = []
        for name, sign in sorted(self.terms.items(), key=lambda kv: kv[1] < 0):
            k = "" if abs(sign) == 1.0 else f"{abs(sign):.12g}*"
            parts.append(("- " if sign < 0 else "+ ") + f"{k}{self.kind}[{name}]")
        for kind, name, c in self.others:
            parts.append(("- " if c < 0 else "+ ") + f"{abs(c):.12g}*{kind}[{name}]")
        if self.offset:
            parts.append(("- " if self.offset < 0 else "+ ") + f"{abs(self.offset):.12g}")
        text = " ".join(parts)
        return text[2:] if text.startswith("+ ") else text


@dataclass
class NameMap:
    """svZeroDSolver's result names (``pressure:A:B``, ``flow:A:B``, ``Vc:chamber``, ...) and ours."""

    entries: dict[str, NameEntry] = field(default_factory=dict)
    missing: dict[str, str] = field(default_factory=dict)  # svZeroDSolver name -> why

    def __contains__(self, svz_name: str) -> bool:
        return svz_name in self.entries

    def __iter__(self):
        return iter(self.entries)

    def __len__(self):
        return len(self.entries)

    def entry(self, svz_name: str) -> NameEntry:
        if svz_name not in self.entries:
            why = self.missing.get(svz_name)
            raise KeyError(f"{svz_name!r}: {why}" if why else
                           f"{svz_name!r} is not a result name of this model")
        return self.entries[svz_name]

    def to_netlist(self, svz_name: str) -> str:
        """Our name for an svZeroDSolver result, or the signed sum of ours that equals it."""
        e = self.entry(svz_name)
        return e.netlist_name or e.expression

    def to_svzerod(self, netlist_name: str) -> list[str]:
        """Every svZeroDSolver result that is exactly this one of ours (``P[node]``, ...)."""
        return [n for n, e in self.entries.items() if e.netlist_name == netlist_name]

    def values(self, result, svz_name: str) -> np.ndarray:
        """The svZeroDSolver result ``svz_name`` from one of our results, in its units."""
        e = self.entry(svz_name)
        if e.kind == "X":  # a state of an element with more than one (its name element:sub)
            table = dict(zip(result.states, result.y))
        else:
            table = {"P": result.P, "Q": result.Q, "V": result.V}[e.kind]
        total = 0.0
        for name, sign in e.terms.items():
            total = total + sign * np.asarray(table[name], dtype=float)
        for kind, name, c in e.others:
            other = {"P": result.P, "Q": result.Q, "V": result.V}[kind]
            total = total + c * np.asarray(other[name], dtype=float)
        return (np.asarray(total, dtype=float) + e.offset) * e.scale

    def frame(self, result, names=None):
        """A pandas DataFrame: column ``time``, then one column per svZeroDSolver name."""
        import pandas as pd
        names = list(self.entries) if names is None else list(names)
        data = {"time": np.asarray(result.t, dtype=float)}
        for n in names:
            data[n] = self.values(result, n)
        return pd.DataFrame(data)

    def rows(self) -> list[tuple[str, str]]:
        return [(n, self.to_netlist(n)) for n in self.entries]


# --- the import result -------------------------------------------------------------------
@dataclass
class SvZeroDImport:
    """An imported svZeroDSolver model: the netlist, its result names and its run settings."""

    mapping: dict
    names: NameMap
    simulation: dict
    source: str | None = None
    _netlist: object = None

    def yaml(self) -> str:
        """The netlist as YAML text (docs/netlist-format.md)."""
        head = f"# imported from svZeroDSolver configuration {self.source or '<mapping>'}\n"
        return head + yaml.dump(self.mapping, Dumper=_Dumper, sort_keys=False, width=100)

    @property
    def netlist(self):
        """The netlist, loaded and checked (raises :class:`NetlistError` as ``load`` does)."""
        if self._netlist is None:
            from ..netlist import load
            self._netlist = load(self.yaml(), file=self.source and f"{self.source} (imported)")
            self._netlist.result_names["svzerod"] = self.names  # res.svzerod(name)
        return self._netlist

    @property
    def period(self) -> float:
        return self.simulation["period"]

    @property
    def t_end(self) -> float:
        """The end of svZeroDSolver's run: ``number_of_cardiac_cycles`` periods."""
        return self.simulation["t_end"]

    def run_cycles(self, model, **options) -> CycleRun:
        """svZeroDSolver's run on a model compiled from :attr:`netlist` (its ``simulate``
        options passed on): ``number_of_cardiac_cycles`` cycles (with an RCR outlet and
        ``use_cycle_to_cycle_error``, the number svZeroDSolver computes), sampled at its step
        times, and with ``use_cycle_to_cycle_error`` and no RCR outlet, one cycle more at a
        time until the means at the vessel caps change by at most its error from one cycle
        to the next, as svZeroDSolver decides it (on our samples)."""
        return _run_cycles(self, model, **options)

    def output_times(self, points_per_cycle: int | None = None) -> np.ndarray:
        """The times of svZeroDSolver's output (absolute: the last cycle is not shifted)."""
        s = self.simulation
        pts = points_per_cycle or s["points_per_cycle"]
        n_steps = (pts - 1) * s["cycles"] + 1
        dt = s["period"] / (pts - 1)
        t = dt * np.arange(n_steps)
        if not s["output_all_cycles"]:
            t = t[n_steps - pts:]
        return t[::s["output_interval"]]  # from the last cycle's start, as svZeroDSolver

    def output_frame(self, result):
        """svZeroDSolver's output table (its ``get_full_result``, the CSV it writes) from one of
        our results sampled at :meth:`output_times` (or any run so sampled with ``t`` and
        ``values``, a dict by svZeroDSolver's names), or from a :class:`CycleRun`, whose
        samples svZeroDSolver's options select (with the cycle-to-cycle stopping rule and
        without ``output_all_cycles``: the last of ``number_of_cardiac_cycles``, not of the
        extra cycles, as svZeroDSolver outputs it): vessel-based (``name, time, flow_in,
        flow_out, pressure_in, pressure_out``, a row per vessel and time) or, with
        ``output_variable_based``, a row per result name and time (``name, time, y``);
        ``output_mean_only``: one row per vessel or name, its mean over the output times and
        the time NaN; without ``output_all_cycles`` the times start at 0, as svZeroDSolver
        shifts its last cycle. ``output_derivative`` (its ``ydot`` and ``d_*`` columns, the
        generalised-alpha time derivatives of every variable) is not reproduced: an error
        naming it."""
        import pandas as pd
        s = self.simulation
        if s["output_derivative"]:
            raise NetlistError("output_derivative: svZeroDSolver's time-derivative columns "
                               "(ydot, d_flow_in, ...) are not reproduced; the results of a "
                               "netlist carry no time derivatives of its pressures and flows")
        t = np.asarray(result.t, dtype=float)
        want = self.output_times()
        pick = slice(None)
        if isinstance(result, CycleRun):
            steps = s["points_per_cycle"] - 1
            first = 0 if s["output_all_cycles"] else steps * (s["cycles"] - 1)
            end = len(t) if s["output_all_cycles"] else steps * s["cycles"] + 1
            pick = np.arange(first, end)[::s["output_interval"]]
            t = t[pick]
            want = t
        if t.shape != want.shape or not np.allclose(t, want, rtol=0, atol=1e-9 * self.period):
            raise NetlistError("output_frame needs a result sampled at output_times() "
                               f"({len(want)} times from {want[0]:g} to {want[-1]:g})")
        if not s["output_all_cycles"]:
            t = t - t[0]
        mean = s["output_mean_only"]
        if isinstance(getattr(result, "values", None), dict):
            def get(n):
                return np.asarray(result.values[n], dtype=float)[pick]
        else:
            def get(n):
                return self.names.values(result, n)

        def block(name, columns):
            if mean:
                row = {"name": [name], "time": [np.nan]}
                row.update({k: [float(np.mean(v))] for k, v in columns.items()})
                return pd.DataFrame(row)
            data = {"name": [name] * len(t), "time": t}
            data.update(columns)
            return pd.DataFrame(data)

        if s["output_variable_based"]:
            parts = [block(n, {"y": get(n)}) for n in self.names]
        else:
            parts = []
            for vessel, a, z in s["vessels"]:
                parts.append(block(vessel, {
                    "flow_in": get(f"flow:{a}"), "flow_out": get(f"flow:{z}"),
                    "pressure_in": get(f"pressure:{a}"), "pressure_out": get(f"pressure:{z}")}))
        return pd.concat(parts, ignore_index=True)


@dataclass
class CycleRun:
    """A run of whole cycles sampled at svZeroDSolver's step times (absolute, every cycle),
    its results by svZeroDSolver's names; ``cycles`` run in all, ``extra`` of them after
    ``number_of_cardiac_cycles`` by the cycle-to-cycle stopping rule, and the last relative
    errors of its cap means (svZeroDSolver name -> error)."""

    t: np.ndarray
    values: dict
    cycles: int
    extra: int
    errors: dict


def _mean_change(x: np.ndarray, pts: int) -> float:
    """svZeroDSolver's cycle-to-cycle error of one quantity: the relative change of its mean
    over the last cycle's ``pts`` samples from its mean over the cycle before (the two
    share the sample between them), as it computes it (a zero mean gives inf or NaN)."""
    before, last = np.mean(x[-(2 * pts - 1):-(pts - 1)]), np.mean(x[-pts:])
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(abs((last - before) / before))


def _run_cycles(imp: SvZeroDImport, model, max_extra: int = 1000, **options) -> CycleRun:
    s = imp.simulation
    T, pts, n = s["period"], s["points_per_cycle"], s["cycles"]
    dt = T / (pts - 1)
    t = dt * np.arange((pts - 1) * n + 1)
    res = model.simulate(t_end=t[-1], t_eval=t, **options)
    names = list(imp.names)
    values = {k: [imp.names.values(res, k)] for k in names}
    caps = (s.get("caps") or []) if s["cycle_rule"] == "caps" else []

    def errors():
        out = {}
        for pair in caps:
            for k in pair:
                out[k] = _mean_change(np.concatenate(values[k])[-(2 * pts - 1):], pts)
        return out

    errs, extra, times = errors(), 0, [t]
    # svZeroDSolver's test: not converged while an error exceeds it (a NaN does not)
    while any(e > s["cycle_error"] for e in errs.values()):
        if extra == max_extra:
            raise NetlistError(f"use_cycle_to_cycle_error: the cap means still change by "
                               f"more than {100 * s['cycle_error']:g} % after {max_extra} "
                               "extra cycles")
        t0 = T * (n + extra)
        tc = t0 + dt * np.arange(pts)
        res = model.simulate(t0=t0, t_end=tc[-1], t_eval=tc, y0=res.final_state, **options)
        for k in names:
            values[k].append(imp.names.values(res, k)[1:])
        times.append(tc[1:])
        extra += 1
        errs = errors()
    return CycleRun(np.concatenate(times), {k: np.concatenate(v) for k, v in values.items()},
                    n + extra, extra, errs)


def import_svzerod(config: str | os.PathLike | dict, units: str | None = None) -> SvZeroDImport:
    """Translate an svZeroDSolver configuration (a JSON path or a dict) into a netlist.

    ``units="mmHg"`` converts the model from svZeroDSolver's CGS units (dyn/cm², cm³, s) to
    mmHg, ml and s; the name map converts back, so comparisons stay in svZeroDSolver's units.
    """
    source = None
    if isinstance(config, (str, os.PathLike)):
        source = os.fspath(config)
        try:
            with open(source, encoding="utf-8") as fh:
                config = json.load(fh)
        except OSError as exc:
            raise NetlistError(f"{source}: cannot read the configuration: {exc}") from None
        except json.JSONDecodeError as exc:
            raise NetlistError(f"{source}:{exc.lineno}: not valid JSON: {exc.msg}") from None
    if not isinstance(config, dict):
        raise NetlistError(f"{source or '<config>'}: an svZeroDSolver configuration is a JSON "
                           f"object, got {type(config).__name__}")
    if units not in (None, "cgs", "mmHg"):
        raise NetlistError(f"unknown unit system {units!r} (one of: cgs, mmHg)")
    return _Translator(config, source or "<config>", units or "cgs").run()


# --- activation functions ------------------------------------------------------------------
def _two_hill_peak(T, tau1, tau2, m1, m2) -> float:
    """svZeroDSolver's normalisation of the two-hill function: its largest value sampled
    every 1e-5 s over one period."""
    ts = np.arange(0.0, T, 1e-5)
    with np.errstate(all="ignore"):
        g1 = (ts / tau1) ** m1
        g2 = (ts / tau2) ** m2
        v = g1 / (1.0 + g1) / (1.0 + g2)
    peak = float(np.nanmax(v)) if v.size else 0.0
    return peak


# --- the translator -----------------------------------------------------------------------
@dataclass
class _Block:
    name: str
    type: str
    values: dict
    where: str
    ins: list = field(default_factory=list)    # svZeroDSolver nodes, this block downstream
    outs: list = field(default_factory=list)   # svZeroDSolver nodes, this block upstream
    extra: dict = field(default_factory=dict)  # e.g. the activation function
    kind: str = ""                             # vessel, junction, bc, chamber, valve


class _Translator:
    """One configuration's translation: its blocks read, each written as elements between
    node keys (``A:B`` for svZeroDSolver's nodes, ``BLOCK#x`` for a block's own), the keys
    that a block's law makes one pressure merged, then named; the initial state and the
    result names follow from what each block recorded."""

    def __init__(self, config: dict, source: str, units: str):
        self.config = config
        self.source = source
        self.units = units
        self.blocks: dict[str, _Block] = {}
        self.connections: list[tuple[str, str]] = []
        self.parent = {}                       # union-find over node keys
        self.elements: dict[str, dict] = {}
        self.el_nodes: dict[str, tuple] = {}   # element -> (key a, key b)
        self.templates: dict[str, dict] = {}   # element -> field -> (format, keys)
        self.values: dict[str, float] = {}     # parameters (converted)
        self.signals: dict[str, dict] = {}
        self.dc: list[tuple] = []
        self.carriers: dict[str, dict] = {}
        self.balances: list[tuple] = []
        self.initial: list[tuple] = []         # (element, field, kind, data) for p0/q0/v0
        self.internal_names: dict[str, tuple] = {}
        self.steady_unsupported = None  # a block the steady iteration here does not take
        self.coronary_offset = {}  # Cc's element -> P_Cim_0 - Pim_0 (initial_state)
        self.closed_loop_coronaries = []  # (block, its intramyocardial pressure source)
        self.heart_ventricles = {}  # side -> (node key, fraction of its pressure)
        self.chamber_blocks = []
        self.alias = {}
        self._factor_cache = {}
        self.period = None
        self.rc_vessels = []
        self.sphere_initial = []               # (element, field, svZeroDSolver name, dim)
        self.tanh_rmin_zero = []               # ValveTanh blocks with Rmin = 0

    # ---- helpers ----
    def fail(self, message, block: _Block | None = None):
        where = self.source if block is None else \
            f"{self.source}: block '{block.name}' ({block.type})"
        _fail(where, message)

    def factor(self, dim) -> float:
        """From svZeroDSolver's CGS to the netlist's units, for a quantity of dimension dim."""
        if self.units == "cgs" or dim == NONE:
            return 1.0
        if dim not in self._factor_cache:
            src, dst = (unit_systems.UnitSystem.of(dict(zip(unit_systems.BASES,
                                                            UNIT_SYSTEMS[name])))
                        for name in ("cgs", self.units))
            exponents = unit_systems.Dimension(tuple(unit_systems.Fraction(k) for k in dim))
            self._factor_cache[dim] = src.factor_to(dst, exponents)
        return self._factor_cache[dim]

    def find(self, k):
        self.parent.setdefault(k, k)
        while self.parent[k] != k:
            self.parent[k] = self.parent[self.parent[k]]
            k = self.parent[k]
        return k

    def merge(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return
        if rb == GROUND:
            ra, rb = rb, ra
        self.parent[rb] = ra

    def pname(self, block: _Block, key: str) -> str:
        return _ident(f"{block.name}_{key}")

    def number(self, block: _Block, key: str, dim, default=None, required=True) -> float:
        vals = block.values
        if key not in vals:
            if default is not None or not required:
                return default
            self.fail(f"missing value {key!r}", block)
        v = vals[key]
        if isinstance(v, list):
            if len(v) == 1:
                v = v[0]
            else:
                self.fail(f"{key!r} varies in time here; only a constant is supported for it",
                          block)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(f"{key!r} must be a finite number, got {v!r}", block)
        return float(v) * self.factor(dim)

    def parameter(self, block: _Block, key: str, value: float) -> str:
        name = self.pname(block, key)
        if name in self.values or name in self.signals:
            self.fail(f"its parameter name {name!r} collides with another one", block)
        self.values[name] = value
        return name

    def quantity(self, block: _Block, key: str, dim, default=None):
        """A value that may be a table over ``t``: (expression, mean of samples, is_table)."""
        vals = block.values
        if key not in vals:
            if default is None:
                self.fail(f"missing value {key!r}", block)
            return self.parameter(block, key, default), default, False
        v = vals[key]
        if isinstance(v, list) and len(v) > 1:
            t = vals.get("t")
            if not isinstance(t, list) or len(t) != len(v):
                self.fail(f"{key!r} is a table: 't' must be a list of as many times", block)
            try:
                tt = np.array(t, dtype=float)
                vv = np.array(v, dtype=float) * self.factor(dim)
            except (TypeError, ValueError):
                self.fail(f"{key!r} and 't' must be lists of numbers", block)
            if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(vv))):
                self.fail(f"{key!r} and 't' must be finite", block)
            if np.any(np.diff(tt) <= 0):
                self.fail("'t' must be strictly increasing", block)
            period = float(tt[-1] - tt[0])
            self.set_period(period, block)
            tk, vk = _svzerod_table(tt, vv)
            name = self.pname(block, key)
            if name in self.values or name in self.signals:
                self.fail(f"its signal name {name!r} collides with another one", block)
            self.signals[name] = {"table": {"t": [float(x) for x in tk],
                                            "value": [float(x) for x in vk]},
                                  "periodic": True}
            return name, float(np.mean(vv)), True  # svZeroDSolver's steady value: sample mean
        value = self.number(block, key, dim)
        return self.parameter(block, key, value), value, False

    def set_period(self, period, block):
        if self.period is None:
            self.period = period
        elif abs(self.period - period) > 1e-12 * max(1.0, period):
            self.fail(f"its table period {period:g} differs from the model's cardiac cycle "
                      f"period {self.period:g} (svZeroDSolver refuses this too)", block)

    def element(self, name, type_, a, b, block, **fields):
        if name in self.elements:
            self.fail(f"its element name {name!r} collides with another one", block)
        self.elements[name] = {"type": type_, "nodes": None, **fields}
        self.el_nodes[name] = (a, b)
        return name

    def series(self, block, tag, a, b, R, S=0.0, rname=None, sname=None):
        """A resistance (with a stenosis coefficient) from key a to key b; merges a and b
        when both are 0. Returns the element (or None)."""
        if R < 0:
            self.fail(f"resistance must not be negative, got {R:g}", block)
        if R == 0 and S == 0:
            self.merge(a, b)
            return None
        el = _ident(f"{block.name}_{tag}")
        if S != 0:
            self.element(el, "stenosis", a, b, block,
                         R=self.parameter(block, rname, R), S=self.parameter(block, sname, S))
            self.dc.append(("ST", el, a, b, R, S))
        else:
            self.element(el, "resistor", a, b, block, R=self.parameter(block, rname, R))
            self.dc.append(("R", el, a, b, R))
        return el

    def pd_node(self, block, key, optional=False):
        """The node at a distal pressure: ground when it is constant 0, else a source."""
        if key not in block.values:
            if optional:
                return GROUND
            self.fail(f"missing value {key!r}", block)
        expr, mean, is_table = self.quantity(block, key, PRESSURE)
        if not is_table and self.values[expr] == 0.0:
            del self.values[expr]
            return GROUND
        node = f"{block.name}#{key}"
        el = _ident(f"{block.name}_{key}")
        self.element(el, "pressure_source", node, GROUND, block, P=expr)
        self.dc.append(("PS", el, node, GROUND, mean))
        return node

    def carry(self, node, el, sign=1.0):
        self.carriers.setdefault(node, {el: sign})

    # ---- reading the configuration ----
    def run(self) -> SvZeroDImport:
        cfg = self.config
        known = {"simulation_parameters", "vessels", "junctions", "boundary_conditions",
                 "chambers", "valves", "initial_condition", "description",
                 "closed_loop_blocks", "external_solver_coupling_blocks",
                 "initial_condition_d"}
        for key in cfg:
            if key.startswith("_"):
                continue
            if key not in known:
                self.fail(f"unknown top-level key {key!r}")
        if cfg.get("external_solver_coupling_blocks"):
            self.fail("external_solver_coupling_blocks (coupled 3D-0D runs) are not supported")
        if "initial_condition_d" in cfg:
            self.fail("initial_condition_d (initial time derivatives) is not supported: an ODE "
                      "takes its derivatives from the state")
        sim = self.read_simulation(cfg.get("simulation_parameters"))
        self.read_blocks(cfg)
        for a, b in self.connections:
            node = f"{a}:{b}"
            self.blocks[a].outs.append(node)
            self.blocks[b].ins.append(node)
        for blk in self.blocks.values():
            self.translate(blk)
        self.check_vessels_rc()
        if self.period is None:
            self.period = sim["cardiac_period"] or 1.0
        elif sim["cardiac_period"] and abs(sim["cardiac_period"] - self.period) > 1e-12:
            self.fail(f"cardiac_period {sim['cardiac_period']:g} differs from the period of "
                      f"the tables {self.period:g}")
        if sim["cycle_error"] is not None:
            self.cycle_error_rule(sim)
        for b in self.chamber_blocks:
            self.chamber_law(b)
        self.coronary_pressures()
        nodes = self.node_names()
        self.initial_state(sim, nodes)
        self.fuse_capacitors(nodes)
        mapping = self.mapping(nodes, sim)
        names = self.name_map(nodes)
        period = self.period
        sim["vessels"] = [(b.name, b.ins[0], b.outs[0]) for b in self.blocks.values()
                          if b.kind == "vessel"]  # svZeroDSolver's vessel-based output
        sim.update(period=period, t_end=period * sim["cycles"])
        return SvZeroDImport(mapping, names, sim, None if self.source == "<config>"
                             else self.source)

    def read_simulation(self, sp):
        if not isinstance(sp, dict):
            self.fail("simulation_parameters is missing (svZeroDSolver requires it)")
        allowed = {"number_of_cardiac_cycles", "number_of_time_pts_per_cardiac_cycle",
                   "absolute_tolerance", "maximum_nonlinear_iterations", "steady_initial",
                   "rho_infty", "output_variable_based", "output_interval", "output_mean_only",
                   "output_derivative", "output_all_cycles", "cardiac_period",
                   "use_cycle_to_cycle_error", "sim_cycle_to_cycle_percent_error",
                   "max_iter_error_to_warning"}
        for key in sp:
            if key.startswith("_"):
                continue
            if key == "coupled_simulation" and not sp[key]:
                continue
            if key in _METADATA:  # svZeroDSolver does not read them either
                continue
            if key in ("coupled_simulation", "number_of_time_pts", "external_step_size"):
                self.fail(f"simulation parameter {key!r} is not supported (the run length "
                          "must be a fixed number of cycles)")
            if key not in allowed:
                self.fail(f"unknown simulation parameter {key!r}")
        try:
            cycles = int(sp["number_of_cardiac_cycles"])
            pts = int(sp["number_of_time_pts_per_cardiac_cycle"])
        except (KeyError, TypeError, ValueError):
            self.fail("simulation_parameters needs number_of_cardiac_cycles and "
                      "number_of_time_pts_per_cardiac_cycle")
        if cycles < 1 or pts < 2:
            self.fail("number_of_cardiac_cycles must be at least 1 and "
                      "number_of_time_pts_per_cardiac_cycle at least 2")
        period = sp.get("cardiac_period", 0.0) or 0.0
        if period:
            period = float(period) * self.factor(TIME)
        return {"cycles": cycles, "points_per_cycle": pts,
                "cycle_error": self.read_cycle_error(sp, cycles), "cycle_rule": None,
                "steady_initial": self.flag(sp, "steady_initial", True),
                "output_all_cycles": self.flag(sp, "output_all_cycles"),
                "output_interval": self.read_interval(sp),
                "output_variable_based": self.flag(sp, "output_variable_based"),
                "output_mean_only": self.flag(sp, "output_mean_only"),
                "output_derivative": self.flag(sp, "output_derivative"),
                # its Newton iteration's: a warning, not an error, where it does not converge
                "max_iter_error_to_warning": self.flag(sp, "max_iter_error_to_warning"),
                "cardiac_period": float(period),
                "absolute_tolerance": float(sp.get("absolute_tolerance", 1e-8)),
                "rho_infty": float(sp.get("rho_infty", 0.5))}

    def flag(self, sp, key, default=False):
        v = sp.get(key, default)
        if not isinstance(v, bool):
            self.fail(f"simulation parameter {key!r} must be true or false, got {v!r}")
        return v

    def read_interval(self, sp):
        v = sp.get("output_interval", 1)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            self.fail(f"output_interval must be a whole number of steps, at least 1, got {v!r}")
        return v

    def read_cycle_error(self, sp, cycles):
        """svZeroDSolver's cycle-to-cycle error option: the relative error (its percent
        over 100, default 1 %) when ``use_cycle_to_cycle_error`` is on, else None."""
        use = sp.get("use_cycle_to_cycle_error", False)
        if not isinstance(use, bool):
            self.fail(f"use_cycle_to_cycle_error must be true or false, got {use!r}")
        if not use:
            return None
        pct = sp.get("sim_cycle_to_cycle_percent_error", 1.0)
        if isinstance(pct, bool) or not isinstance(pct, (int, float)) or not 0 < pct < 100:
            self.fail("sim_cycle_to_cycle_percent_error must be a number between 0 and 100 "
                      f"(a percentage), got {pct!r}")
        if cycles < 2:
            self.fail("use_cycle_to_cycle_error needs number_of_cardiac_cycles of at least 2 "
                      "(svZeroDSolver compares the last two cycles)")
        return float(pct) / 100.0

    def cycle_error_rule(self, sim):
        """What svZeroDSolver 3.2 does with ``use_cycle_to_cycle_error`` (``Solver``):

        - with an RCR outlet, the number of cycles is decided before the run, from the
          slowest windkessel: ``ceil(-max(Rd·C)/T · ln(ε))`` (its equation from Pfaller et
          al. 2021), replacing ``number_of_cardiac_cycles``; the errors are only printed;
        - without one, it runs ``number_of_cardiac_cycles`` and then one more cycle at a time
          until, at every vessel cap (the outlet node of a vessel with an outlet boundary
          condition, the inlet node of one with an inlet boundary condition only), the
          means of flow and of pressure over the last cycle differ from those over the cycle
          before by at most ε relative (:meth:`SvZeroDImport.run_cycles`)."""
        eps = sim["cycle_error"]
        rcr = [b for b in self.blocks.values() if b.type == "RCR"]
        if rcr:
            tau = max(self.number(b, "Rd", RESISTANCE) * self.number(b, "C", COMPLIANCE)
                      for b in rcr)
            cycles = int(math.ceil(-tau / self.period * math.log(eps)))
            if cycles < 1:
                self.fail(f"use_cycle_to_cycle_error: its number of cycles, ceil(-max(Rd C)/T "
                          f"ln(error)) = {cycles}, is not positive")
            sim.update(cycles=cycles, cycle_rule="windkessel")
            return
        caps = []
        for v in self.config.get("vessels") or []:
            b = self.blocks[v.get("vessel_name")]
            bcs = v.get("boundary_conditions") or {}
            # svZeroDSolver 3.2 marks a vessel with both "both" and then "outlet": its
            # outlet node is its cap then (measured: the cap it checks is the outlet's)
            node = b.outs[0] if "outlet" in bcs else b.ins[0] if "inlet" in bcs else None
            if node is not None:
                caps.append((f"flow:{node}", f"pressure:{node}"))
        if not caps:
            self.fail("use_cycle_to_cycle_error without an RCR outlet checks the vessels' "
                      "caps, and no vessel has a boundary condition")
        if not sim["output_all_cycles"] and sim["cycles"] == 2:
            self.fail("use_cycle_to_cycle_error with 2 cycles, no RCR outlet and without "
                      "output_all_cycles: svZeroDSolver 3.2 then appends one stray sample "
                      "(at time 0) per extra cycle to its output, which is not reproduced")
        sim.update(cycle_rule="caps", caps=caps)

    def add_block(self, name, type_, values, kind, where, extra=None):
        if not isinstance(name, str) or not name:
            _fail(self.source, f"{where}: a block without a name")
        if name in self.blocks:
            _fail(self.source, f"{where}: block name {name!r} is used twice")
        if not isinstance(values, dict):
            _fail(self.source, f"block '{name}' ({type_}): its values must be an object")
        self.blocks[name] = _Block(name, type_, values, where, kind=kind, extra=extra or {})

    def read_blocks(self, cfg):
        vessel_ids, links, valve_links = {}, [], []
        for i, v in enumerate(cfg.get("vessels") or []):
            name = v.get("vessel_name")
            self.add_block(name, v.get("zero_d_element_type"), v.get("zero_d_element_values",
                                                                     {}), "vessel",
                           f"vessels[{i}]")
            vessel_ids[v.get("vessel_id")] = name
        for i, bc in enumerate(cfg.get("boundary_conditions") or []):
            self.add_block(bc.get("bc_name"), bc.get("bc_type"), bc.get("bc_values", {}), "bc",
                           f"boundary_conditions[{i}]")
        for i, v in enumerate(cfg.get("vessels") or []):
            bcs = v.get("boundary_conditions") or {}
            name = v.get("vessel_name")
            for side in bcs:
                if side not in ("inlet", "outlet"):
                    _fail(self.source, f"vessel '{name}': unknown boundary condition side "
                                       f"{side!r}")
            if "inlet" in bcs:
                self.connect(bcs["inlet"], name, f"vessel '{name}'")
            if "outlet" in bcs:
                self.connect(name, bcs["outlet"], f"vessel '{name}'")
        for i, j in enumerate(cfg.get("junctions") or []):
            name = j.get("junction_name")
            self.add_block(name, j.get("junction_type"), j.get("junction_values", {}),
                           "junction", f"junctions[{i}]")
            if "inlet_vessels" in j and "outlet_vessels" in j:
                ins = [vessel_ids.get(k) for k in j["inlet_vessels"]]
                outs = [vessel_ids.get(k) for k in j["outlet_vessels"]]
                if None in ins or None in outs:
                    _fail(self.source, f"junction '{name}': it names a vessel id that no "
                                       "vessel has")
            elif "inlet_blocks" in j and "outlet_blocks" in j:
                ins, outs = j["inlet_blocks"], j["outlet_blocks"]
            else:
                _fail(self.source, f"junction '{name}': needs inlet_vessels and "
                                   "outlet_vessels, or inlet_blocks and outlet_blocks")
            links += [(u, name) for u in ins] + [(name, d) for d in outs]
        for i, c in enumerate(cfg.get("chambers") or []):
            extra = {"activation_function": c.get("activation_function"),
                     "material": c.get("material")}
            self.add_block(c.get("name"), c.get("type"), c.get("values", {}), "chamber",
                           f"chambers[{i}]", extra)
        for i, v in enumerate(cfg.get("valves") or []):
            params = dict(v.get("params") or {})
            up, down = params.pop("upstream_block", None), params.pop("downstream_block", None)
            self.add_block(v.get("name"), v.get("type"), params, "valve", f"valves[{i}]")
            valve_links += [(up, v.get("name")), (v.get("name"), down)]
        for a, b in links + valve_links:  # in svZeroDSolver's order: junctions, valves
            self.connect(a, b, f"block '{a if b in self.blocks else b}'")
        self.read_closed_loop(cfg)

    def read_closed_loop(self, cfg):
        """svZeroDSolver's ClosedLoopHeartAndPulmonary (``create_closed_loop``): one block
        named CLH, a junction J_heart_inlet into it from every closed-loop outlet (a
        ClosedLoopRCR with closed_loop_outlet, a ClosedLoopCoronaryLeft/Right) and a junction
        J_heart_outlet from it into each of its outlet_blocks."""
        blocks = cfg.get("closed_loop_blocks") or []
        if not isinstance(blocks, list):
            _fail(self.source, "closed_loop_blocks must be a list")
        for i, c in enumerate(blocks):
            where = f"closed_loop_blocks[{i}]"
            if not isinstance(c, dict):
                _fail(self.source, f"{where}: must be an object")
            kind = c.get("closed_loop_type")
            if kind != "ClosedLoopHeartAndPulmonary":
                _fail(self.source, f"{where}: closed_loop_type {kind!r} is not supported "
                                   "(svZeroDSolver knows only ClosedLoopHeartAndPulmonary)")
            if "CLH" in self.blocks:
                _fail(self.source, f"{where}: only one ClosedLoopHeartAndPulmonary can be "
                                   "included (svZeroDSolver refuses a second too)")
            for key in c:
                if not key.startswith("_") and key not in ("closed_loop_type", "outlet_blocks",
                                                           "cardiac_cycle_period",
                                                           "parameters", "name"):
                    _fail(self.source, f"{where}: unknown key {key!r}")
            outs = c.get("outlet_blocks")
            if not isinstance(outs, list) or not outs:
                _fail(self.source, f"{where}: needs outlet_blocks, a list of block names")
            period = c.get("cardiac_cycle_period")
            if isinstance(period, bool) or not isinstance(period, (int, float)) or \
                    not period > 0:
                _fail(self.source, f"{where}: needs cardiac_cycle_period, a positive number")
            self.add_block("CLH", kind, c.get("parameters") or {}, "closed_loop", where,
                           {"period": float(period) * self.factor(TIME)})
            self.add_block("J_heart_inlet", "NORMAL_JUNCTION", {}, "junction", where)
            self.add_block("J_heart_outlet", "NORMAL_JUNCTION", {}, "junction", where)
            self.connect("J_heart_inlet", "CLH", where)
            for name, blk in self.blocks.items():
                if blk.kind == "bc" and (blk.type in _CLOSED_LOOP_CORONARY or (
                        blk.type == "ClosedLoopRCR" and blk.values.get("closed_loop_outlet"))):
                    self.connect(name, "J_heart_inlet", where)
            self.connect("CLH", "J_heart_outlet", where)
            for name in outs:
                self.connect("J_heart_outlet", name, where)

    def connect(self, a, b, where):
        for n in (a, b):
            if n not in self.blocks:
                _fail(self.source, f"{where}: it is connected to {n!r}, which no block is "
                                   "named")
        self.connections.append((a, b))

    # ---- the block laws ----
    def translate(self, b: _Block):
        handler = _HANDLERS.get((b.kind, b.type))
        if b.type in _REFUSED:
            self.fail(f"block type {b.type!r} is not supported: {_REFUSED[b.type]}", b)
        if handler is None:
            supported = sorted(t for k, t in _HANDLERS if k == b.kind)
            self.fail(f"block type {b.type!r} is not supported as a {b.kind} "
                      f"(supported: {', '.join(supported)})", b)
        allowed = _ALLOWED.get(b.type)
        if allowed is not None:
            for key in b.values:
                if key.startswith("_") or key in allowed:
                    continue
                self.fail(f"unknown or unsupported value {key!r}", b)
        if not b.ins and not b.outs:
            self.fail("it is connected to nothing", b)
        handler(self, b)

    def ports(self, b, n_in, n_out):
        if (n_in is not None and len(b.ins) != n_in) or (n_out is not None and
                                                        len(b.outs) != n_out):
            self.fail(f"expected {n_in if n_in is not None else 'any number of'} inlet(s) and "
                      f"{n_out if n_out is not None else 'any number of'} outlet(s), found "
                      f"{len(b.ins)} and {len(b.outs)}", b)

    def vessel_values(self, b: _Block):
        R = self.number(b, "R_poiseuille", RESISTANCE)
        C = self.number(b, "C", COMPLIANCE, 0.0)
        L = self.number(b, "L", INERTANCE, 0.0)
        S = self.number(b, "stenosis_coefficient", STENOSIS, 0.0)
        if C < 0 or L < 0:
            self.fail("C and L must not be negative", b)
        return R, C, L, S

    def capacitor(self, b: _Block, node, C, initial):
        """A capacitor from ``node`` to ground; ``initial`` says how its p0 is found."""
        el = self.element(_ident(f"{b.name}_C"), "capacitor", node, GROUND, b,
                          C=self.parameter(b, "C", C))
        self.initial.append((el, "p0") + initial)
        self.dc.append(("C", el, node, GROUND, C))  # kept by the steady initialisation
        return {el: 1.0}

    def inductor(self, b: _Block, tag, a, z, L, pname):
        """An inductor from key a to the svZeroDSolver node z, which carries its flow;
        none (a and z one node) when L is 0."""
        if L <= 0:
            self.merge(a, z)
            return
        el = self.element(_ident(f"{b.name}_{tag}"), "inductor", a, z, b,
                          L=self.parameter(b, pname, L))
        self.carry(z, el)
        self.initial.append((el, "q0", "flow", z))
        self.dc.append(("L", el, a, z, L))

    def vessel(self, b: _Block):
        self.ports(b, 1, 1)
        a, z = b.ins[0], b.outs[0]
        R, C, L, S = self.vessel_values(b)
        mid = f"{b.name}#c"
        el_r = self.series(b, "R", a, mid, R, S, "R_poiseuille", "stenosis_coefficient")
        if el_r:
            self.carry(a, el_r)
        extra = self.capacitor(b, mid, C, ("vessel_c", (a, R, S))) if C > 0 else {}
        self.inductor(b, "L", mid, z, L, "L")
        self.balances.append(([a], [z], extra))

    def vessel_crl(self, b: _Block):
        self.ports(b, 1, 1)
        a, z = b.ins[0], b.outs[0]
        R, C, L, S = self.vessel_values(b)
        extra = self.capacitor(b, a, C, ("pressure", a)) if C > 0 else {}
        mid = f"{b.name}#c"
        el_r = self.series(b, "R", a, mid, R, S, "R_poiseuille", "stenosis_coefficient")
        if el_r:
            self.carry(z, el_r)
        self.inductor(b, "L", mid, z, L, "L")
        self.balances.append(([a], [z], extra))

    def vessel_rc(self, b: _Block):
        """BloodVesselRC: ``Cp·dP_in/dt + (P_in − P_out)/Rpd − Q_in = 0`` and ``Q_in = Q_out``
        (svZeroDSolver's flow-through windkessel: its capacitance holds pressure, not
        volume). No two-terminal circuit is that law: the flow ``Cp·dP_in/dt`` leaves through
        the capacitance and comes back at the outlet. Written exactly with flow-law resistors
        (a flow given by node pressures): the inflow passes ``Rs`` (resistance Rpd) a → s and
        the flow law ``(P(m) − P(s))/Rpd`` s → z, so that s's balance makes ``P(a) = P(m)``
        and the outflow the inflow; the capacitor ``Cp`` at m is charged by the flow law
        ``(P(z) − P(s))/Rpd`` (= Q_in − (P(m) − P(z))/Rpd) from ground. docs/svzerod-import.md
        has the derivation."""
        self.ports(b, 1, 1)
        a, z = b.ins[0], b.outs[0]
        Rpd = self.number(b, "Rpd", RESISTANCE)
        Cp = self.number(b, "Cp", COMPLIANCE)
        if not Rpd > 0 or Cp < 0:
            self.fail(f"needs Rpd > 0 and Cp >= 0, got Rpd = {Rpd:g}, Cp = {Cp:g}", b)
        if Cp == 0:  # the law is a resistance
            el = self.series(b, "R", a, z, Rpd, rname="Rpd")
            self.carry(a, el)
            self.carry(z, el)
            return
        upstream = self.blocks[a.split(":", 1)[0]]
        if upstream.type == "PRESSURE":
            self.fail("its inlet is a PRESSURE boundary condition: its capacitance would hold "
                      "a given pressure, which the translation (a capacitance that follows "
                      "the inlet's pressure through a compliance-free node) cannot take",
                      b)
        s, m = f"{b.name}#s", f"{b.name}#m"
        rpd = self.parameter(b, "Rpd", Rpd)
        el_s = self.element(_ident(f"{b.name}_Rs"), "resistor", a, s, b, R=rpd)
        el_q = self.element(_ident(f"{b.name}_Q"), "resistor", s, z, b)
        self.templates[el_q] = {"Q": (f"(P({{0}}) - P({{1}}))/{rpd}", (m, s))}
        el_c = self.element(_ident(f"{b.name}_C"), "capacitor", m, GROUND, b,
                            C=self.parameter(b, "Cp", Cp))
        el_f = self.element(_ident(f"{b.name}_Cq"), "resistor", GROUND, m, b)
        self.templates[el_f] = {"Q": (f"(P({{0}}) - P({{1}}))/{rpd}", (z, s))}
        self.initial.append((el_c, "p0", "rc", a))
        self.dc.append(("RC", el_s, a, z, Rpd, Cp))  # svZeroDSolver's own two equations
        self.carry(a, el_s)
        self.carry(z, el_q)
        self.rc_vessels.append((b, a))

    def check_vessels_rc(self):
        """A BloodVesselRC's inlet node must be compliance-free for its translation: its
        pressure is made equal to the capacitor's through the balance of a node without
        compliance, which a capacitor or a chamber at the inlet would contradict."""
        for b, a in self.rc_vessels:
            root = self.find(a)
            for name, el in self.elements.items():
                if ELEMENT_KINDS[el["type"]].role is Role.PRESSURE and \
                        root in (self.find(k) for k in self.el_nodes[name]):
                    self.fail(f"its inlet node also has {el['type'].replace('_', ' ')} "
                              f"'{name}': the translation needs a compliance-free inlet "
                              "(docs/svzerod-import.md, BloodVesselRC)", b)

    def normal_junction(self, b: _Block):
        if not b.ins or not b.outs:
            self.fail("a junction needs at least one inlet and one outlet", b)
        first = b.ins[0]
        for n in b.ins[1:] + b.outs:
            self.merge(first, n)
        self.balances.append((list(b.ins), list(b.outs), {}))

    def lists(self, b, key, n, dim, required=True):
        v = b.values.get(key)
        if v is None:
            if required:
                self.fail(f"missing value {key!r} (a list, one per outlet)", b)
            return [0.0] * n
        if not isinstance(v, list) or len(v) != n:
            self.fail(f"{key!r} must be a list of {n} numbers, one per "
                      f"{'inlet and outlet' if b.type == 'resistive_junction' else 'outlet'}",
                      b)
        out = []
        for x in v:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                self.fail(f"{key!r} must hold finite numbers, got {x!r}", b)
            out.append(float(x) * self.factor(dim))
        return out

    def vessel_junction(self, b: _Block):
        self.ports(b, 1, None)
        if not b.outs:
            self.fail("a junction needs at least one outlet", b)
        a, n = b.ins[0], len(b.outs)
        Rs = self.lists(b, "R_poiseuille", n, RESISTANCE)
        Ls = self.lists(b, "L", n, INERTANCE, required=False)
        Ss = self.lists(b, "stenosis_coefficient", n, STENOSIS, required=False)
        for i, z in enumerate(b.outs):
            R, L, S = Rs[i], Ls[i], Ss[i]
            if L < 0:
                self.fail("L must not be negative", b)
            mid = f"{b.name}#{i}"
            tag = f"{i}"
            el_r = self.series(b, f"R{tag}", a, mid, R, S, f"R_poiseuille_{i}",
                               f"stenosis_coefficient_{i}")
            if el_r:
                self.carry(z, el_r)
            self.inductor(b, f"L{tag}", mid, z, L, f"L_{i}")
        self.balances.append(([a], list(b.outs), {}))

    def resistive_junction(self, b: _Block):
        if not b.ins or not b.outs:
            self.fail("a junction needs at least one inlet and one outlet", b)
        ports = b.ins + b.outs
        Rs = self.lists(b, "R", len(ports), RESISTANCE)
        c = f"{b.name}#c"
        for i, (node, R) in enumerate(zip(ports, Rs)):
            if i < len(b.ins):
                el = self.series(b, f"R{i}", node, c, R, rname=f"R_{i}")
            else:
                el = self.series(b, f"R{i}", c, node, R, rname=f"R_{i}")
            if el:
                self.carry(node, el)
        self.balances.append((list(b.ins), list(b.outs), {}))

    def bc_side(self, b: _Block, allowed=("inlet", "outlet")):
        if len(b.ins) + len(b.outs) != 1:
            self.fail(f"a boundary condition connects to exactly one block, found "
                      f"{len(b.ins) + len(b.outs)}", b)
        side = "outlet" if b.ins else "inlet"
        if side not in allowed:
            self.fail(f"it is only supported at an outlet (its law with the inflow sign of "
                      f"an inlet is not a physical {b.type.lower()})", b)
        return side, (b.ins or b.outs)[0]

    def flow_bc(self, b: _Block):
        side, node = self.bc_side(b)
        expr, mean, _ = self.quantity(b, "Q", FLOW)
        el = _ident(f"{b.name}")
        if side == "inlet":
            self.element(el, "flow_source", GROUND, node, b, Q=expr)
            self.dc.append(("QS", el, GROUND, node, mean))
        else:
            self.element(el, "flow_source", node, GROUND, b, Q=expr)
            self.dc.append(("QS", el, node, GROUND, mean))
        self.carry(node, el)

    def pressure_bc(self, b: _Block):
        side, node = self.bc_side(b)
        expr, mean, _ = self.quantity(b, "P", PRESSURE)
        el = _ident(f"{b.name}")
        if side == "inlet":  # oriented into the model: its flow is the svZeroDSolver flow
            self.element(el, "pressure_source", GROUND, node, b, P=f"-{expr}")
            self.dc.append(("PS", el, GROUND, node, -mean))
        else:
            self.element(el, "pressure_source", node, GROUND, b, P=expr)
            self.dc.append(("PS", el, node, GROUND, mean))
        self.carry(node, el)

    def resistance_bc(self, b: _Block):
        _, node = self.bc_side(b, ("outlet",))
        expr, mean, is_table = self.quantity(b, "R", RESISTANCE)
        pd = self.pd_node(b, "Pd")
        el = _ident(f"{b.name}_R")
        if not is_table and self.values[expr] <= 0:
            self.fail(f"R must be positive, got {self.values[expr]:g}", b)
        self.element(el, "resistor", node, pd, b, R=expr)
        self.dc.append(("R", el, node, pd, mean))
        self.carry(node, el)

    def rcr_bc(self, b: _Block):
        _, node = self.bc_side(b, ("outlet",))
        Rp = self.number(b, "Rp", RESISTANCE)
        C = self.number(b, "C", COMPLIANCE)
        Rd = self.number(b, "Rd", RESISTANCE)
        pd = self.pd_node(b, "Pd", optional=True)
        c = f"{b.name}#c"
        el_p = self.series(b, "Rp", node, c, Rp, rname="Rp")
        if el_p:
            self.carry(node, el_p)
        if C <= 0:
            self.fail(f"C must be positive, got {C:g}", b)
        el_c = self.element(_ident(f"{b.name}_C"), "capacitor", c, GROUND, b,
                            C=self.parameter(b, "C", C))
        self.initial.append((el_c, "p0", "internal", f"pressure_c:{b.name}"))
        self.internal_names[f"pressure_c:{b.name}"] = ("P", c)
        if Rd <= 0:
            self.fail(f"Rd must be positive, got {Rd:g}", b)
        self.series(b, "Rd", c, pd, Rd, rname="Rd")

    def kim_bed(self, b: _Block, node, keys, values, pim):
        """Kim's coronary bed from ``node``: ``Ra`` to a node ``a`` with ``Ca`` to ground,
        ``Ram`` on to a node ``m`` with ``Cim`` to the intramyocardial node that ``pim()``
        makes. ``keys`` name Ra, Ram and Cim as the block does; returns (a, m, Cim's
        element)."""
        (k_ra, k_ram, k_cim), (Ra, Ram, Ca, Cim) = keys, values
        a, m = f"{b.name}#a", f"{b.name}#m"
        el = self.series(b, k_ra, node, a, Ra, rname=k_ra)
        if el:
            self.carry(node, el)
        el_ca = self.element(_ident(f"{b.name}_Ca"), "capacitor", a, GROUND, b,
                             C=self.parameter(b, "Ca", Ca))
        self.initial.append((el_ca, "p0", "vessel_c", (node, Ra, 0.0)))
        self.series(b, k_ram, a, m, Ram, rname=k_ram)
        el_cim = self.element(_ident(f"{b.name}_{k_cim}"), "capacitor", m, pim(), b,
                              C=self.parameter(b, k_cim, Cim))
        return a, m, el_cim

    def coronary_bc(self, b: _Block):
        _, node = self.bc_side(b, ("outlet",))
        Ra = self.number(b, "Ra1", RESISTANCE)
        Ram = self.number(b, "Ra2", RESISTANCE)
        Rv = self.number(b, "Rv1", RESISTANCE)
        Ca = self.number(b, "Ca", COMPLIANCE)
        Cim = self.number(b, "Cc", COMPLIANCE)
        if Ca <= 0 or Cim <= 0 or Rv <= 0:
            self.fail("Ca, Cc and Rv1 must be positive", b)
        a, m, el_cim = self.kim_bed(b, node, ("Ra1", "Ra2", "Cc"), (Ra, Ram, Ca, Cim),
                                    lambda: self.pd_node(b, "Pim"))
        # svZeroDSolver's volume_im is Cim (P_m - Pim - (P_Cim_0 - Pim_0)): it offsets the
        # intramyocardial pressure by the initial state's (P_Cim_0 = P_a - Ram (Q_in -
        # Ca dP_a/dt) there, Pim_0 its Pim then), so that Cc's charge is volume_im / Cim plus
        # that offset (steady_initialisation, given_state); the name map subtracts it
        self.initial.append((el_cim, "p0", "coronary",
                             (a, Ram * Ca, node, Ra, Ram, b.name, self.value_at_zero(b, "Pim"))))
        self.internal_names[f"volume_im:{b.name}"] = ("dV", el_cim)
        venous = self.pd_node(b, "P_v")
        self.series(b, "Rv1", m, venous, Rv, rname="Rv1")

    def closed_loop_rcr(self, b: _Block):
        if b.values.get("closed_loop_outlet") and "CLH" not in self.blocks:
            self.fail("closed_loop_outlet leads into a ClosedLoopHeartAndPulmonary block, and "
                      "the configuration has none", b)
        self.ports(b, 1, 1)
        a, z = b.ins[0], b.outs[0]
        Rp = self.number(b, "Rp", RESISTANCE)
        C = self.number(b, "C", COMPLIANCE)
        Rd = self.number(b, "Rd", RESISTANCE)
        if C <= 0:
            self.fail(f"C must be positive, got {C:g}", b)
        c = f"{b.name}#c"
        el = self.series(b, "Rp", a, c, Rp, rname="Rp")
        if el:
            self.carry(a, el)
        el_c = self.element(_ident(f"{b.name}_C"), "capacitor", c, GROUND, b,
                            C=self.parameter(b, "C", C))
        self.initial.append((el_c, "p0", "internal", f"P_c:{b.name}"))
        self.internal_names[f"P_c:{b.name}"] = ("P", c)
        el = self.series(b, "Rd", c, z, Rd, rname="Rd")
        if el:
            self.carry(z, el)
        self.balances.append(([a], [z], {el_c: 1.0}))

    def heart(self, b: _Block):
        """ClosedLoopHeartAndPulmonary (docs/svzerod-import.md has its law beside this)."""
        self.ports(b, 1, 1)
        self.steady_unsupported = self.steady_unsupported or b  # refused with steady_initial
        self.set_period(b.extra["period"], b)
        inlet, outlet = b.ins[0], b.outs[0]
        v = {key: self.parameter(b, key, self.number(b, key, dim))
             for key, dim in _HEART_VALUES.items()}
        T = self.parameter(b, "T", b.extra["period"])
        # the atria's activation A(t) and the ventricles' elastance e(t), a Fourier series
        tc = f"(t % {T})"
        tsa, tp = f"({v['Tsa']}*{T})", f"({T}/{v['tpwave']})"
        act = self.pname(b, "A")
        self.signals[act] = {"expr": (
            f"where({tc} <= {tp}, 0.5*(1 - cos(2*pi*({tc} - {tp} + {tsa})/{tsa})), "
            f"where({tc} >= {T} - {tsa} + {tp}, 0.5*(1 - cos(2*pi*({tc} - {tp} - ({T} - {tsa}))"
            f"/{tsa})), 0))")}
        terms = [_num(_HEART_ELASTANCE[0][0])]
        for i, (a_i, b_i) in enumerate(_HEART_ELASTANCE[1:], start=1):
            terms.append(f"{_num(a_i)}*cos(2*pi*{i}*t/{T})")
            terms.append(f"{_num(-b_i)}*sin(2*pi*{i}*t/{T})")
        elast = self.pname(b, "e")
        self.signals[elast] = {"expr": " + ".join(terms).replace("+ -", "- ")}
        # nodes and chambers named after svZeroDSolver's variables: P_RV, V_RV, ...
        n_rv, n_pul, n_la, n_lv = (f"{b.name}#{k}" for k in ("P_RV", "P_pul", "P_LA", "P_LV"))
        name = _ident(b.name)

        def atrium(volume, side, node, volume_offset=None):
            el = self.element(f"{name}_{volume}", "exponential_chamber", node, GROUND, b,
                              **_atrial_law(act, v["Emax_" + side], v["Kxp_" + side],
                                            v["Kxv_" + side], v["Vaso_" + side]))
            if volume_offset is not None:
                self.templates[el] = {"V0": volume_offset}
            return el

        def ventricle(volume, elastance, rest, node):
            return self.element(f"{name}_{volume}", "chamber", node, GROUND, b,
                                E=f"{v[elastance]}*{elast}", V0=v[rest])

        def valve(flow, a, z, L, R):
            return self.element(f"{name}_{flow}", "inertial_valve", a, z, b, L=v[L], R=v[R])

        ra_el = atrium("V_RA", "ra", inlet)
        tricuspid = valve("Q_RA", inlet, n_rv, "Lra_v", "Rra_v")
        rv_el = ventricle("V_RV", "Erv_s", "Vrv_u", n_rv)
        pulmonary = valve("Q_RV", n_rv, n_pul, "Lrv_a", "Rrv_a")
        cp = self.element(f"{name}_Cp", "capacitor", n_pul, GROUND, b, C=v["Cp"])
        self.element(f"{name}_Rpd", "resistor", n_pul, n_la, b, R=v["Rpd"])
        # svZeroDSolver fills its left atrium with the right ventricle's outflow: its V_LA is
        # this chamber's volume plus the pulmonary compliance's, which its pressure law reads
        la_el = atrium("V_LA", "la", n_la, (f"{v['Vaso_la']} - {v['Cp']}*P({{0}})", (n_pul,)))
        mitral = valve("Q_LA", n_la, n_lv, "Lla_v", "Rla_v")
        lv_el = ventricle("V_LV", "Elv_s", "Vlv_u", n_lv)
        aortic = valve("Q_LV", n_lv, outlet, "Llv_a", "Rlv_ao")
        cpa = self.element(f"{name}_Cpa", "capacitor", outlet, GROUND, b, C=v["Cpa"])
        self.heart_ventricles = {"left": (n_lv, v["iml"]), "right": (n_rv, v["imr"])}
        cp_value = self.values[v["Cp"]]
        for el, key, dim in ((ra_el, "V_RA", VOLUME), (rv_el, "V_RV", VOLUME),
                             (lv_el, "V_LV", VOLUME), (tricuspid, "Q_RA", FLOW),
                             (pulmonary, "Q_RV", FLOW), (mitral, "Q_LA", FLOW),
                             (aortic, "Q_LV", FLOW), (cp, "P_pul", PRESSURE)):
            field_name = {VOLUME: "v0", FLOW: "q0", PRESSURE: "p0"}[dim]
            self.initial.append((el, field_name, "linear", ((f"{key}:{b.name}", dim, 1.0),)))
        self.initial.append((la_el, "v0", "linear", ((f"V_LA:{b.name}", VOLUME, 1.0),
                                                      (f"P_pul:{b.name}", PRESSURE, -cp_value))))
        self.initial.append((cpa, "p0", "pressure", outlet))
        for svz, el in (("V_RA", ra_el), ("V_RV", rv_el), ("V_LV", lv_el)):
            self.internal_names[f"{svz}:{b.name}"] = ("V", el)
        self.internal_names[f"V_LA:{b.name}"] = ("V+P", (la_el, n_pul, cp_value))
        for svz, el in (("Q_RA", tricuspid), ("Q_RV", pulmonary), ("Q_LA", mitral),
                        ("Q_LV", aortic)):
            self.internal_names[f"{svz}:{b.name}"] = ("Q", el)
        for svz, node in (("P_RV", n_rv), ("P_pul", n_pul), ("P_LA", n_la), ("P_LV", n_lv)):
            self.internal_names[f"{svz}:{b.name}"] = ("P", node)
        # its inflow fills the right atrium and passes its valve; its outflow is the aortic
        # valve's less what the aortic compliance takes
        self.balances.append(([inlet], [], {ra_el: 1.0, tricuspid: 1.0}))
        self.balances.append(([], [outlet], {cpa: 1.0, aortic: -1.0}))

    def closed_loop_coronary(self, b: _Block):
        """ClosedLoopCoronaryLeft/Right: Kim's coronary bed between a vessel and the heart's
        inlet, its intramyocardial pressure iml P_LV (imr P_RV) of the heart block."""
        if "CLH" not in self.blocks:
            self.fail("it reads a ventricle of a ClosedLoopHeartAndPulmonary block, and the "
                      "configuration has none", b)
        self.ports(b, 1, 1)
        a_node, z = b.ins[0], b.outs[0]
        Ra = self.number(b, "Ra", RESISTANCE)
        Ram = self.number(b, "Ram", RESISTANCE)
        Rv = self.number(b, "Rv", RESISTANCE)
        Ca = self.number(b, "Ca", COMPLIANCE)
        Cim = self.number(b, "Cim", COMPLIANCE)
        if Ca <= 0 or Cim <= 0:
            self.fail("Ca and Cim must be positive", b)
        pim = f"{b.name}#pim"

        def pim_node():  # held at its ventricle's pressure times iml (imr), once known
            el_pim = self.element(_ident(f"{b.name}_Pim"), "pressure_source", pim, GROUND, b)
            self.closed_loop_coronaries.append((b, el_pim))
            return pim

        a, m, el_cim = self.kim_bed(b, a_node, ("Ra", "Ram", "Cim"), (Ra, Ram, Ca, Cim),
                                    pim_node)
        self.initial.append((el_cim, "p0", "linear", ((f"volume_im:{b.name}", VOLUME,
                                                       1.0 / Cim),)))
        self.internal_names[f"volume_im:{b.name}"] = ("V", el_cim)
        el = self.series(b, "Rv", m, z, Rv, rname="Rv")
        if el:
            self.carry(z, el)
        if Rv <= 0:
            self.fail("Rv must be positive", b)

    def coronary_pressures(self):
        """Each closed-loop coronary's intramyocardial pressure, a fraction of its
        ventricle's, once the heart block has made its ventricles' nodes."""
        for b, el in self.closed_loop_coronaries:
            node, fraction = self.heart_ventricles[
                "left" if b.type == "ClosedLoopCoronaryLeft" else "right"]
            self.templates[el] = {"P": (f"{fraction}*P({{0}})", (node,))}

    def chamber(self, b: _Block):
        if not b.ins or not b.outs:
            self.fail("a chamber needs at least one inlet and one outlet", b)
        node = b.ins[0]
        for n in b.ins[1:]:
            self.merge(node, n)
        if b.type == "LinearElastanceChamber":
            for n in b.outs:
                self.merge(node, n)
            extra_out = {}
        else:  # ChamberElastanceInductor(Exponential): an inductor from the chamber out
            self.ports(b, None, 1)
            L = self.number(b, "Impedance", INERTANCE)
            if L < 0:
                self.fail("Impedance (its inductance) must not be negative", b)
            self.inductor(b, "L", node, b.outs[0], L, "Impedance")
        el = _ident(f"{b.name}")
        kind = "exponential_chamber" if b.type in _EXPONENTIAL_CHAMBERS else "chamber"
        self.element(el, kind, node, GROUND, b)  # its law's fields once the period is known
        if kind == "chamber":  # its activation runs in the steady phase
            self.dc.append(("CH", el, node, GROUND))
        else:  # its exponential law is not in the steady iteration here
            self.steady_unsupported = self.steady_unsupported or b
        self.initial.append((el, "v0", "internal", f"Vc:{b.name}"))
        self.internal_names[f"Vc:{b.name}"] = ("V", el)
        self.balances.append((list(b.ins), list(b.outs), {el: 1.0}))
        self.chamber_blocks.append(b)

    def sphere_chamber(self, b: _Block):
        """ChamberSphere (svZeroDSolver 3.2, ``ChamberSphere.cpp`` with its ``SphereMaterial``):
        a spherical wall of density rho, thickness thick0 and reference radius radius0 moved
        by the pressure, ``P_in = P_out``, ``Q_in − Q_out = dV/dt = 4π(radius0 + r)² v``: a
        ``sphere_chamber`` element from the node to ground, its activation rate
        ``alpha_max·f + alpha_min·(1 − f)`` a signal (once the period is known), its
        material's constants its W1, W2 (mooney_rivlin) or C0..C3 (exponential)."""
        self.ports(b, 1, 1)
        self.steady_unsupported = self.steady_unsupported or b  # refused with steady_initial
        node = b.ins[0]
        self.merge(node, b.outs[0])
        el = _ident(b.name)
        fields = {k: self.parameter(b, k, self.number(b, k, dim)) for k, dim in (
            ("rho", DENSITY), ("thick0", LENGTH), ("radius0", LENGTH), ("eta", VISCOSITY),
            ("sigma_max", PRESSURE))}
        for k in ("rho", "thick0", "radius0"):
            if not self.values[fields[k]] > 0:
                self.fail(f"{k} must be positive, got {self.values[fields[k]]:g}", b)
        if self.values[fields["eta"]] < 0:
            self.fail(f"eta must not be negative, got {self.values[fields['eta']]:g}", b)
        material = b.extra.get("material")
        laws = {"mooney_rivlin": {"W1": PRESSURE, "W2": PRESSURE},
                "exponential": {"C0": PRESSURE, "C1": NONE, "C2": PRESSURE, "C3": NONE}}
        if not isinstance(material, dict) or material.get("type") not in laws:
            self.fail("its material must be an object with a 'type', mooney_rivlin (W1, W2) or "
                      "exponential (C0, C1, C2, C3)", b)
        wanted = laws[material["type"]]
        for key in material:
            if key != "type" and not key.startswith("_") and key not in wanted:
                self.fail(f"material {material['type']!r}: unknown value {key!r}", b)
        mat = _Block(b.name, b.type, material, b.where)
        for key, dim in wanted.items():
            fields[key] = self.parameter(b, key, self.number(mat, key, dim))
        self.element(el, "sphere_chamber", node, GROUND, b, **fields)  # A: chamber_law
        for fname, svz, dim in (("v0", "volume", VOLUME), ("radius_init", "radius", LENGTH),
                                ("velo_init", "velo", SPEED), ("tau_init", "tau", PRESSURE)):
            self.sphere_initial.append((el, fname, f"{svz}:{b.name}", dim))
        self.internal_names[f"volume:{b.name}"] = ("V", el)
        for sub, dim in (("radius", LENGTH), ("velo", SPEED), ("tau", PRESSURE)):
            self.internal_names[f"{sub}:{b.name}"] = ("X", (f"{el}:{sub}", dim))
        self.internal_names[f"stress:{b.name}"] = (
            "-", "the wall stress S is no netlist result (it is tau + S_el(lambda) + the "
                 "viscous stress, of the element's states: docs/svzerod-import.md)")
        self.balances.append((list(b.ins), list(b.outs), {el: 1.0}))
        self.chamber_blocks.append(b)

    def chamber_law(self, b: _Block):
        """E(t) and the rest volume of a chamber, from its activation function."""
        act = self.activation(b)
        el = _ident(b.name)
        if b.type == "ChamberSphere":
            alpha_max = self.parameter(b, "alpha_max", self.number(b, "alpha_max", RATE))
            alpha_min = self.parameter(b, "alpha_min", self.number(b, "alpha_min", RATE))
            self.signals[self.pname(b, "A")] = {
                "expr": f"{alpha_max}*{act} + {alpha_min}*(1 - {act})"}
            self.elements[el]["A"] = self.pname(b, "A")
        elif b.type == "LinearElastanceChamber":
            emax = self.parameter(b, "Emax", self.number(b, "Emax", ELASTANCE))
            epass = self.parameter(b, "Epass", self.number(b, "Epass", ELASTANCE))
            vrest = self.parameter(b, "Vrest", self.number(b, "Vrest", VOLUME))
            self.signals[self.pname(b, "E")] = {"expr": f"{epass} + {emax}*{act}"}
            self.elements[el].update(E=self.pname(b, "E"), V0=vrest)
        elif b.type in _EXPONENTIAL_CHAMBERS:  # A(t) Emax (V - Vaso) + (1 - A) Kxp (e^.. - 1)
            emax = self.parameter(b, "Emax", self.number(b, "Emax", ELASTANCE))
            kxp = self.parameter(b, "Kxp", self.number(b, "Kxp", PRESSURE))
            kxv = self.parameter(b, "Kxv", self.number(b, "Kxv", PER_VOLUME))
            vaso = self.parameter(b, "Vaso", self.number(b, "Vaso", VOLUME))
            self.elements[el].update(_atrial_law(act, emax, kxp, kxv, vaso))
        else:
            emax = self.parameter(b, "Emax", self.number(b, "Emax", ELASTANCE))
            emin = self.parameter(b, "Emin", self.number(b, "Emin", ELASTANCE))
            vrd = self.parameter(b, "Vrd", self.number(b, "Vrd", VOLUME))
            vrs = self.parameter(b, "Vrs", self.number(b, "Vrs", VOLUME))
            self.signals[self.pname(b, "E")] = {"expr": f"({emax} - {emin})*{act} + {emin}"}
            self.signals[self.pname(b, "Vrest")] = {
                "expr": f"(1 - {act})*({vrd} - {vrs}) + {vrs}"}
            self.elements[el].update(E=self.pname(b, "E"), V0=self.pname(b, "Vrest"))

    def activation(self, b: _Block) -> str:
        af = b.extra.get("activation_function")
        if not isinstance(af, dict) or "type" not in af:
            self.fail("its activation_function (an object with a 'type') is missing", b)
        kind = af["type"]
        T = self.period
        period = self.parameter(b, "T", T)

        def num(key, dim=TIME):
            if key not in af:
                self.fail(f"activation_function {kind!r} needs {key!r}", b)
            v = af[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(f"activation_function {key!r} must be a finite number", b)
            return float(v) * self.factor(dim)

        allowed = {"half_cosine": {"t_active", "t_twitch"},
                   "piecewise_cosine": {"contract_start", "relax_start", "contract_duration",
                                        "relax_duration"},
                   "two_hill": {"t_shift", "tau_1", "tau_2", "m1", "m2"},
                   "double_tanh": {"tsys", "tdias", "steepness"}}
        if kind not in allowed:
            self.fail(f"activation_function type {kind!r} is not supported (supported: "
                      f"{', '.join(allowed)})", b)
        for key in af:
            if key != "type" and not key.startswith("_") and key not in allowed[kind]:
                self.fail(f"activation_function {kind!r}: unknown value {key!r}", b)
        name = self.pname(b, "act")
        if kind == "half_cosine":  # t in cycle; contraction time; half cosine up and down
            ta = self.parameter(b, "t_active", num("t_active"))
            tw = self.parameter(b, "t_twitch", num("t_twitch"))
            tc = f"where(t % {period} >= {ta}, t % {period} - {ta}, 0)"
            expr = f"where({tc} <= {tw}, 0.5 - 0.5*cos(2*pi*({tc})/{tw}), 0)"
        elif kind == "double_tanh":  # rising at tsys, falling at tdias, in t mod T
            tsys = self.parameter(b, "tsys", num("tsys"))
            tdias = self.parameter(b, "tdias", num("tdias"))
            k = self.parameter(b, "steepness", num("steepness"))
            tc = f"(t % {period})"
            expr = (f"0.5*(1 + tanh(({tc} - {tsys})/{k}))*0.5*(1 - tanh(({tc} - {tdias})/{k}))")
        elif kind == "piecewise_cosine":  # C's fmod: negative before the first start
            cs = self.parameter(b, "contract_start", num("contract_start"))
            rs = self.parameter(b, "relax_start", num("relax_start"))
            cd = self.parameter(b, "contract_duration", num("contract_duration"))
            rd = self.parameter(b, "relax_duration", num("relax_duration"))
            relax = self.pname(b, "relax")
            self.signals[relax] = {"expr": f"where(t >= {rs}, where((t - {rs}) % {period} < "
                                           f"{rd}, 0.5*(1 + cos(pi*((t - {rs}) % {period})/{rd}))"
                                           f", 0), 0)"}
            expr = (f"where(t >= {cs}, where((t - {cs}) % {period} < {cd}, "
                    f"0.5*(1 - cos(pi*((t - {cs}) % {period})/{cd})), {relax}), {relax})")
        else:  # two_hill, normalised by its sampled peak as svZeroDSolver does
            vals = {k: num(k, NONE if k in ("m1", "m2") else TIME)
                    for k in ("t_shift", "tau_1", "tau_2", "m1", "m2")}
            if not (vals["tau_1"] > 0 and vals["tau_2"] > 0):
                self.fail("two_hill needs tau_1 > 0 and tau_2 > 0", b)
            if abs(vals["m1"]) > 64 or abs(vals["m2"]) > 64:
                self.fail("two_hill exponents m1, m2 above 64 are not supported", b)
            peak = _two_hill_peak(T, vals["tau_1"], vals["tau_2"], vals["m1"], vals["m2"])
            if not (peak > 0 and math.isfinite(peak)):
                self.fail("two_hill: its peak value over a period is not positive", b)
            ts = self.parameter(b, "t_shift", vals["t_shift"])
            t1 = self.parameter(b, "tau_1", vals["tau_1"])
            t2 = self.parameter(b, "tau_2", vals["tau_2"])
            norm = self.parameter(b, "two_hill_scale", 1.0 / peak)
            self.signals[self.pname(b, "ts")] = {"expr": f"(t - {ts}) % {period}"}
            s = self.pname(b, "ts")
            g1 = f"({s}/{t1})**{_num(vals['m1'])}"
            g2 = f"({s}/{t2})**{_num(vals['m2'])}"
            expr = f"{norm}*({g1})/(1 + {g1})/(1 + {g2})"
        self.signals[name] = {"expr": expr}
        return name

    def piecewise_valve(self, b: _Block):
        self.ports(b, 1, 1)
        a, z = b.ins[0], b.outs[0]
        rmin = self.number(b, "Rmin", RESISTANCE)
        rmax = self.number(b, "Rmax", RESISTANCE)
        if not 0 < rmin < rmax:
            self.fail(f"needs 0 < Rmin < Rmax, got Rmin = {rmin:g}, Rmax = {rmax:g}", b)
        el = _ident(b.name)
        self.element(el, "valve", a, z, b, R=self.parameter(b, "Rmin", rmin),
                     R_closed=self.parameter(b, "Rmax", rmax))
        self.dc.append(("VA", el, a, z, rmin, rmax))
        self.carry(a, el)
        self.carry(z, el)

    def tanh_valve(self, b: _Block):
        self.ports(b, 1, 1)
        a, z = b.ins[0], b.outs[0]
        rmin = self.number(b, "Rmin", RESISTANCE)
        rmax = self.number(b, "Rmax", RESISTANCE)
        k = self.number(b, "Steepness", PER_PRESSURE)
        if not (0 <= rmin <= rmax and rmax > 0):
            self.fail(f"needs 0 <= Rmin <= Rmax and Rmax > 0, got Rmin = {rmin:g}, "
                      f"Rmax = {rmax:g}", b)
        el = _ident(b.name)
        p2, pk = self.parameter(b, "Rmax", rmax), self.parameter(b, "Steepness", k)
        self.element(el, "resistor", a, z, b)
        if rmin == 0:  # R = Rmax/(1 + exp(2 k dp)), which reaches 0: its flow law, exact
            self.templates[el] = {"Q": (f"(P({{0}}) - P({{1}}))*(1 + exp(2*{pk}*(P({{0}}) - "
                                        f"P({{1}}))))/{p2}", (a, z))}
        else:
            p1 = self.parameter(b, "Rmin", rmin)
            self.templates[el] = {"R": (f"0.5*({p2} + {p1}) + 0.5*({p2} - {p1})*"
                                        f"tanh({pk}*(P({{1}}) - P({{0}})))", (a, z))}
        if rmin == 0:  # its R reaches 0: not in the steady iteration's nodal form
            self.tanh_rmin_zero.append(b)
        else:
            self.dc.append(("TV", el, a, z, rmin, rmax, k))
        self.carry(a, el)
        self.carry(z, el)

    # ---- nodes, initial state, output ----
    def node_names(self) -> dict:
        """A netlist name for every node class: ``ground``, a junction's or chamber's name,
        ``A__B`` for the svZeroDSolver node ``A:B``, ``block__x`` for a block's own."""
        keys = set(self.parent)
        for a, b in self.el_nodes.values():
            keys.update((a, b))
        self.find(GROUND)
        classes = {}
        for k in keys:
            classes.setdefault(self.find(k), []).append(k)
        names, used = {}, set()
        for root, members in sorted(classes.items(), key=lambda kv: sorted(kv[1])[0]):
            if self.find(GROUND) == root:
                name = GROUND
            else:
                name = self.class_name(members)
                base, i = name, 1
                while name in used or name == GROUND:
                    i += 1
                    name = f"{base}_{i}"
            used.add(name)
            names[root] = name
        return {k: names[self.find(k)] for k in keys}

    def class_name(self, members) -> str:
        for m in sorted(members):  # a junction or a chamber names the node it makes
            if ":" in m:
                a, b = m.split(":", 1)
                if self.blocks[b].type in _NAMES_INLET_NODE:
                    return _ident(b)
                if self.blocks[a].type in _NAMES_OUTLET_NODE:
                    return _ident(a)
        svz = sorted(m for m in members if ":" in m)
        if svz:
            a, b = svz[0].split(":", 1)
            return _ident(f"{a}__{b}")
        blk, _, tag = sorted(members)[0].partition("#")
        return _ident(f"{blk}__{tag}")

    def initial_state(self, sim, nodes):
        ic = self.config.get("initial_condition") or {}
        if not isinstance(ic, dict):
            self.fail("initial_condition must be an object")
        if sim["steady_initial"] and self.steady_unsupported:
            self.fail("steady_initial (svZeroDSolver's default) is not supported with this "
                      "block: the import repeats svZeroDSolver's steady iteration with elastance "
                      "chambers, not with a ChamberSphere's wall, an exponential chamber's law "
                      "or the closed-loop heart's own equations; set \"steady_initial\": "
                      "false and give an initial_condition",
                      self.steady_unsupported)
        state = self.given_state(ic)
        if sim["steady_initial"] and self.tanh_rmin_zero:
            self.fail("with steady_initial (svZeroDSolver's default) Rmin = 0 is not supported: "
                      "its resistance reaches 0, which the import's repetition of the steady "
                      "iteration (on node pressures) does not take; set \"steady_initial\": "
                      "false and give an initial_condition", self.tanh_rmin_zero[0])
        if sim["steady_initial"]:
            state = self.steady_initialisation(nodes, state, sim)
        for el, fname, _, _ in self.initial:
            self.elements[el][fname] = float(state[el])
        for el, fname, svz, dim in self.sphere_initial:  # missing values are 0, as there
            v = ic.get(svz, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(f"initial_condition {svz!r} must be a number")
            self.elements[el][fname] = float(v) * self.factor(dim)

    def value_at_zero(self, b: _Block, key: str) -> float:
        """A value of the block at t = 0, in our units: a table's (svZeroDSolver's periodic
        interpolation, first segment extrapolated before its first time) or a constant."""
        v = b.values.get(key)
        if isinstance(v, list) and len(v) > 1:
            tk, vk = _svzerod_table(np.array(b.values["t"], dtype=float),
                                    np.array(v, dtype=float) * self.factor(PRESSURE))
            return float(vk[0])
        return self.number(b, key, PRESSURE)

    def value_at(self, name, t: float) -> float:
        """A parameter's or an expression signal's value at time ``t`` (a number as it is),
        read with the netlist's own expression parser: this module's expressions, their
        time ``t`` given to it as a name."""
        if isinstance(name, (int, float)):
            return float(name)
        translator = self

        class Values(Mapping):  # every name the expression reads, resolved when read
            def __getitem__(self, key):
                return t if key == _TIME_NAME else translator.value_at(key, t)

            def __iter__(self):
                return iter(())

            def __len__(self):
                return 0

        if name in self.values:
            return float(self.values[name])
        sig = self.signals.get(name)
        if sig is None or "expr" not in sig:  # a table: none of the chambers' laws has one
            self.fail(f"{name!r} is not an expression of time to evaluate in the steady phase")
        text = _TIME_TOKEN.sub(_TIME_NAME, sig["expr"])
        return float(expressions.evaluate(expressions.parse(text), Values()))

    def given_state(self, ic) -> dict:
        """Every state's value in ``initial_condition`` (0 where it gives none)."""
        p_all, q_all = ic.get("pressure_all"), ic.get("flow_all")

        def get(name):
            if name in ic:
                v = ic[name]
            elif p_all is not None and (name.startswith("pressure:") or name.startswith("P_c:")):
                v = p_all
            elif q_all is not None and name.startswith("flow:"):
                v = q_all
            else:
                return 0.0
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail(f"initial_condition {name!r} must be a number")
            return float(v)

        fp, fq = self.factor(PRESSURE), self.factor(FLOW)
        state = {}
        for el, fname, kind, data in self.initial:
            if kind == "pressure":
                value = get(f"pressure:{data}") * fp
            elif kind == "flow":
                value = get(f"flow:{data}") * fq
            elif kind == "vessel_c":  # the pressure after the resistance and stenosis
                node, R, S = data
                q = get(f"flow:{node}") * fq
                value = get(f"pressure:{node}") * fp - (R + S * abs(q)) * q
            elif kind == "linear":  # sum of coefficient * variable, in our units
                value = sum(c * get(svz) * self.factor(dim) for svz, dim, c in data)
            elif kind == "rc":  # BloodVesselRC: its capacitor holds the inlet's pressure
                value = get(f"pressure:{data}") * fp
            elif kind == "coronary":  # Cc's charge: volume_im / Cim plus the offset
                _, _, node, Ra, Ram, name, pim0 = data
                q = get(f"flow:{node}") * fq
                offset = get(f"pressure:{node}") * fp - (Ra + Ram) * q - pim0
                self.coronary_offset[el] = offset
                value = get(f"volume_im:{name}") * self.factor(VOLUME) \
                    / self.values[self.elements[el]["C"]] + offset
            else:  # an internal variable: pressure or volume
                dim = VOLUME if data.startswith("Vc:") else PRESSURE
                value = get(data) * self.factor(dim)
            state[el] = value
        return state

    def steady_initialisation(self, nodes, start: dict, sim) -> dict:
        """svZeroDSolver's steady initialisation (``Solver::setup_initial``), repeated: every
        time-varying input at the mean of its samples, the RCR, ClosedLoopRCR and CORONARY
        capacitances removed (``Model::to_steady``; the coronary's steady assembly is its
        three resistances in series), then 31 generalised-alpha steps of a tenth of the period
        from the given state with zero time derivatives, an elastance chamber's E and V0 at
        each step's alpha_f point (its activation reads the model's time, which to_steady
        does not hold). Written on the circuit's own nodal equations: node pressures, the
        flows of sources, inductors and stenoses, and the chambers' volumes."""
        import scipy.sparse as sps
        from scipy.sparse.linalg import splu, spsolve

        names = sorted({nodes[k] for e in self.dc for k in e[2:4]} - {GROUND})
        idx = {n: i for i, n in enumerate(names)}
        flow_vars = [e[1] for e in self.dc if e[0] in ("PS", "L", "ST", "RC", "CH")]
        xi = {el: len(names) + i for i, el in enumerate(flow_vars)}
        n = len(names) + len(flow_vars)

        def node(key):
            name = nodes[key]
            return None if name == GROUND else idx[name]

        def assemble(yd, y, elements):
            """Residual (KCL at every node, then each flow variable's own law) of these
            elements, and its derivatives with respect to y and to y'."""
            r = np.zeros(n)
            jy, jd = [], []  # (row, col, value)

            def pressure(i):
                return 0.0 if i is None else y[i]

            def kcl(i_a, i_b, q, dq):  # q leaves a, enters b; dq: [(col, dq/dcol)]
                for row, sign in ((i_a, 1.0), (i_b, -1.0)):
                    if row is not None:
                        r[row] += sign * q
                        jy.extend((row, c, sign * v) for c, v in dq)

            for e in elements:
                kind, el, a, b = e[:4]
                ia, ib = node(a), node(b)
                dp = pressure(ia) - pressure(ib)
                ddp = [(c, v) for c, v in ((ia, 1.0), (ib, -1.0)) if c is not None]
                if kind in ("R", "VA", "TV"):
                    if kind == "R":
                        R, dR = e[4], 0.0
                    elif kind == "VA":  # Rmin when the outlet pressure is below the inlet's
                        R, dR = (e[4] if dp > 0 else e[5]), 0.0
                    else:
                        th = math.tanh(e[6] * -dp)
                        R = 0.5 * (e[5] + e[4]) + 0.5 * (e[5] - e[4]) * th
                        dR = 0.5 * (e[5] - e[4]) * (1 - th * th) * -e[6]
                    g = 1.0 / R - dp * dR / (R * R)
                    kcl(ia, ib, dp / R, [(c, v * g) for c, v in ddp])
                elif kind == "QS":
                    kcl(ia, ib, e[4], [])
                elif kind == "C":
                    q = e[4] * ((0.0 if ia is None else yd[ia]) - (0.0 if ib is None else yd[ib]))
                    for row, sign in ((ia, 1.0), (ib, -1.0)):
                        if row is not None:
                            r[row] += sign * q
                            jd.extend((row, c, sign * e[4] * v) for c, v in ddp)
                elif kind == "CH":  # its volume: P = E(t) (Vc - V0(t)), dVc/dt its inflow
                    i = xi[el]
                    E, V0 = elastance[el]
                    for row, sign in ((ia, 1.0), (ib, -1.0)):
                        if row is not None:
                            r[row] += sign * yd[i]
                            jd.append((row, i, sign))
                    r[i] = dp - E * (y[i] - V0)
                    jy.extend((i, c, v) for c, v in ddp)
                    jy.append((i, i, -E))
                else:
                    i = xi[el]
                    kcl(ia, ib, y[i], [(i, 1.0)])
                    if kind == "RC":  # BloodVesselRC: Cp dP_in/dt + (P_in - P_out)/Rpd = Q
                        r[i] = e[5] * (0.0 if ia is None else yd[ia]) + dp / e[4] - y[i]
                        jy.extend((i, c, v / e[4]) for c, v in ddp)
                        jy.append((i, i, -1.0))
                        if ia is not None:
                            jd.append((i, ia, e[5]))
                        continue
                    jy.extend((i, c, v) for c, v in ddp)
                    if kind == "PS":
                        r[i] = dp - e[4]
                    elif kind == "L":
                        r[i] = dp - e[4] * yd[i]
                        jd.append((i, i, -e[4]))
                    else:  # stenosis
                        q = y[i]
                        r[i] = dp - (e[4] + e[5] * abs(q)) * q
                        jy.append((i, i, -(e[4] + 2 * e[5] * abs(q))))

            def matrix(entries):
                if not entries:
                    return sps.csc_matrix((n, n))
                rows, cols, vals = zip(*entries)
                return sps.csc_matrix((vals, (rows, cols)), shape=(n, n))
            return r, matrix(jy), matrix(jd)

        y, yd = np.zeros(n), np.zeros(n)
        for e in self.dc:  # the given state of what stays differential
            if e[0] == "C":
                i = node(e[2])
                if i is not None:
                    y[i] = start[e[1]] + (0.0 if node(e[3]) is None else y[node(e[3])])
            elif e[0] in ("L", "CH"):  # an inductor's flow, a chamber's volume
                y[xi[e[1]]] = start[e[1]]
        rho = sim["rho_infty"]
        am = 0.5 * (3.0 - rho) / (1.0 + rho)
        af = 1.0 / (1.0 + rho)
        gamma = 0.5 + am - af
        dt = self.period / 10.0
        scale = max([1.0] + [abs(e[4]) for e in self.dc if e[0] in ("PS", "QS")])
        # the linear laws once: their residual is r_lin + jy_lin y + jd_lin y'
        # the chambers' E(t), V0(t), time-varying: assembled at every step with the rest
        varying = ("VA", "TV", "ST", "CH")
        nonlinear = [e for e in self.dc if e[0] in varying]
        chambers = [e[1] for e in self.dc if e[0] == "CH"]
        elastance: dict = {}
        r_lin, jy_lin, jd_lin = assemble(np.zeros(n), np.zeros(n),
                                         [e for e in self.dc if e[0] not in varying])
        lu = None  # the iteration matrix, factorised once when every law is linear
        for step_index in range(31):
            # svZeroDSolver evaluates every time-dependent law at the step's alpha_f point,
            # its steady phase's steps starting at 0 (Integrator::step); the chambers'
            # activation there too (to_steady holds only tabulated parameters at their mean)
            t_af = (step_index + af) * dt
            for el in chambers:
                elastance[el] = (self.value_at(self.elements[el]["E"], t_af),
                                 self.value_at(self.elements[el]["V0"], t_af))
            yd1 = yd * (1.0 - 1.0 / gamma)  # svZeroDSolver's predictor: y kept, y' consistent
            y1 = y.copy()
            for it in range(50):
                y_af, yd_am = y + af * (y1 - y), yd + am * (yd1 - yd)
                r, jy, jd = assemble(yd_am, y_af, nonlinear)
                r += jy_lin @ y_af + jd_lin @ yd_am + r_lin
                if n == 0 or np.max(np.abs(r)) <= 1e-13 * scale or (it and not nonlinear):
                    break  # linear laws: one Newton step is exact
                with np.errstate(all="ignore"):
                    if nonlinear:
                        step = spsolve((am * (jd + jd_lin) + af * gamma * dt * (jy + jy_lin))
                                       .tocsc(), -r)
                    else:
                        if lu is None:
                            lu = splu((am * jd_lin + af * gamma * dt * jy_lin).tocsc())
                        step = lu.solve(-r)
                step = np.atleast_1d(step)
                if not np.all(np.isfinite(step)):
                    break
                yd1 = yd1 + step
                y1 = y1 + gamma * dt * step
                if np.max(np.abs(gamma * dt * step)) <= 1e-15 * max(1.0, np.max(np.abs(y1))):
                    break
            if n and not np.max(np.abs(r)) <= 1e-9 * scale:
                self.fail("svZeroDSolver's steady initialisation does not converge here (a part "
                          "of the model without a path for steady flow?): set "
                          "\"steady_initial\": false and give an initial_condition")
            y, yd = y1, yd1
        state = {}
        for el, fname, kind, data in self.initial:
            if fname in ("q0", "v0") and el in xi:  # an inductor's flow, a chamber's volume
                state[el] = float(y[xi[el]])
            elif kind == "rc":  # the inlet's pressure (vessel_rc)
                state[el] = float(y[node(data)])
            elif kind == "coronary":  # svZeroDSolver's P_Cim_0 - Pim_0 (coronary_bc)
                a, b = self.el_nodes[el]
                state[el] = float(y[node(a)] - (0.0 if node(b) is None else y[node(b)])
                                  + data[1] * yd[node(data[0])])
                self.coronary_offset[el] = state[el]  # its volume_im is 0 there
            else:
                a, b = self.el_nodes[el]
                ia, ib = node(a), node(b)
                state[el] = (0.0 if ia is None else float(y[ia])) - \
                    (0.0 if ib is None else float(y[ib]))
        return state

    def fuse_capacitors(self, nodes):
        """Capacitors between the same two nodes become one (their C summed, their charge
        kept): svZeroDSolver joins vessels whose capacitors then share a node, which is one
        compliance; the netlist takes it once. Each one's flow is its share of the sum."""
        groups: dict[tuple, list] = {}
        for name, el in self.elements.items():
            if el["type"] == "capacitor":
                a, b = self.el_nodes[name]
                groups.setdefault((nodes[a], nodes[b]), []).append(name)
        self.alias = {}
        for (na, nb), members in groups.items():
            if len(members) < 2:
                continue
            caps = [self.values[self.elements[m]["C"]] for m in members]
            total = sum(caps)
            fused = _ident(f"{na}_C")
            base, i = fused, 1
            while fused in self.elements and fused not in members:
                i += 1
                fused = f"{base}_{i}"
            p0 = sum(c * self.elements[m]["p0"] for c, m in zip(caps, members)) / total
            keys = self.el_nodes[members[0]]
            fields = {"type": "capacitor", "nodes": None,
                      "C": " + ".join(self.elements[m]["C"] for m in members), "p0": p0}
            for m, c in zip(members, caps):
                del self.elements[m]
                self.alias[m] = (fused, c / total)
            self.elements[fused] = fields
            self.el_nodes[fused] = keys

    def mapping(self, nodes, sim) -> dict:
        elements = {}
        for name, el in self.elements.items():
            a, b = self.el_nodes[name]
            out = {"type": el["type"], "nodes": [nodes[a], nodes[b]]}
            for k, v in el.items():
                if k not in ("type", "nodes"):
                    out[k] = v
            for fname, (fmt, keys) in self.templates.get(name, {}).items():
                out[fname] = fmt.format(*(nodes[k] for k in keys))
            elements[name] = out
        signals = {}
        for name, s in self.signals.items():
            signals[name] = s["expr"] if "expr" in s else {"table": s["table"],
                                                          "periodic": True}
        params = {"svzerod_period": self.period}
        params.update(self.values)
        units = "mmHg, ml, s" if self.units == "mmHg" else "dyn/cm^2, cm^3, s as in the " \
            "configuration"
        out = {"name": _ident(os.path.splitext(os.path.basename(self.source))[0]
                              if self.source != "<config>" else "svzerod_model"),
               "description": f"imported from svZeroDSolver; units {units}; "
                              f"{'at least ' if sim['cycle_rule'] == 'caps' else ''}"
                              f"{sim['cycles']} cycles of {sim['points_per_cycle']} points",
               "period": "svzerod_period",
               "parameters": params}
        if signals:
            out["signals"] = signals
        out["elements"] = elements
        return out

    def name_map(self, nodes) -> NameMap:
        names = NameMap()
        fp, fq, fv = self.factor(PRESSURE), self.factor(FLOW), self.factor(VOLUME)
        flows = self.resolve_flows()
        for a, b in self.connections:
            node = f"{a}:{b}"
            names.entries[f"pressure:{node}"] = NameEntry("P", {nodes[node]: 1.0}, 1.0 / fp)
            if node in flows:
                names.entries[f"flow:{node}"] = NameEntry("Q", flows[node], 1.0 / fq)
            else:
                names.missing[f"flow:{node}"] = "no element of the netlist carries this flow " \
                                                "alone and no balance gives it"
        for svz, (kind, key) in self.internal_names.items():
            if kind == "P":
                names.entries[svz] = NameEntry("P", {nodes[key]: 1.0}, 1.0 / fp)
            elif kind == "Q":
                names.entries[svz] = NameEntry("Q", {key: 1.0}, 1.0 / fq)
            elif kind == "V+P":  # a chamber's volume plus C times a node's pressure
                el, node, c = key
                names.entries[svz] = NameEntry("V", {el: 1.0}, 1.0 / fv,
                                               others=(("P", nodes[node], c),))
            elif kind == "-":  # none of ours: why
                names.missing[svz] = key
            elif kind == "X":  # a state of the element's own, by its name
                state, dim = key
                names.entries[svz] = NameEntry("X", {state: 1.0}, 1.0 / self.factor(dim))
            elif kind == "dV":  # Cim times the pressure across less its initial offset
                el = self.elements[key]
                names.entries[svz] = NameEntry("V", {key: 1.0}, 1.0 / fv,
                                               -self.values[el["C"]] * self.coronary_offset[key])
            else:
                names.entries[svz] = NameEntry("V", {key: 1.0}, 1.0 / fv)
        return names

    def resolve_flows(self) -> dict:
        """Each svZeroDSolver node's flow as a signed sum of element flows."""
        flows = {n: dict(t) for n, t in self.carriers.items()}
        alias = self.alias
        balances = []
        for ins, outs, extra in self.balances:
            fixed: dict[str, float] = {}
            for el, s in extra.items():
                name, share = alias.get(el, (el, 1.0))
                fixed[name] = fixed.get(name, 0.0) + s * share
            balances.append((ins, outs, fixed))
        changed = True
        while changed:
            changed = False
            for ins, outs, extra in balances:
                unknown = [n for n in ins + outs if n not in flows]
                if len(unknown) != 1:
                    continue
                u = unknown[0]
                sign_u = 1.0 if u in ins else -1.0
                total: dict[str, float] = {}
                # sign_u*Q(u) = sum(extra) - sum(ins others) + sum(outs others)
                for el, s in extra.items():
                    total[el] = total.get(el, 0.0) + s
                for n in ins:
                    if n != u:
                        for el, s in flows[n].items():
                            total[el] = total.get(el, 0.0) - s
                for n in outs:
                    if n != u:
                        for el, s in flows[n].items():
                            total[el] = total.get(el, 0.0) + s
                flows[u] = {el: s * sign_u for el, s in total.items() if s != 0}
                changed = True
        return flows


_REFUSED = {  # known to svZeroDSolver, refused with the reason
    "SimplifiedRCR": "svZeroDSolver 3.2 names it among the blocks an external coupling may "
                     "connect to but has no such block (it stops with \"Invalid block type "
                     "SimplifiedRCR\"): there is no law of its to translate",
}

# the time in this module's own expressions, renamed for their evaluation (value_at)
_TIME_TOKEN = re.compile(r"(?<![A-Za-z0-9_.])t(?![A-Za-z0-9_(])")
_TIME_NAME = "svzTimeOfSteadyPhase"
_CLOSED_LOOP_CORONARY = {"ClosedLoopCoronaryLeft", "ClosedLoopCoronaryRight"}

# ClosedLoopHeartAndPulmonary's values and their dimensions
def _atrial_law(act: str, emax: str, kxp: str, kxv: str, vaso: str) -> dict:
    """An exponential chamber's fields for svZeroDSolver's atrial law,
    P = A(t) Emax (V - Vaso) + (1 - A(t)) Kxp (exp(Kxv (V - Vaso)) - 1): the heart block's
    atria and ChamberElastanceInductorExponential."""
    return {"E": f"{act}*{emax}", "Kp": f"(1 - {act})*{kxp}", "Kv": kxv, "V0": vaso}


_HEART_VALUES = {
    "Tsa": NONE, "tpwave": NONE, "Erv_s": ELASTANCE, "Elv_s": ELASTANCE, "iml": NONE,
    "imr": NONE, "Lra_v": INERTANCE, "Rra_v": RESISTANCE, "Lrv_a": INERTANCE,
    "Rrv_a": RESISTANCE, "Lla_v": INERTANCE, "Rla_v": RESISTANCE, "Llv_a": INERTANCE,
    "Rlv_ao": RESISTANCE, "Vrv_u": VOLUME, "Vlv_u": VOLUME, "Rpd": RESISTANCE,
    "Cp": COMPLIANCE, "Cpa": COMPLIANCE, "Kxp_ra": PRESSURE, "Kxv_ra": PER_VOLUME,
    "Kxp_la": PRESSURE, "Kxv_la": PER_VOLUME, "Emax_ra": ELASTANCE, "Emax_la": ELASTANCE,
    "Vaso_ra": VOLUME, "Vaso_la": VOLUME}

# its ventricles' normalised elastance e(t) = sum_i a_i cos(2 pi i t/T) - b_i sin(2 pi i t/T):
# the 25 (a_i, b_i) of svZeroDSolver 3.2's ClosedLoopHeartPulmonary.cpp (which has them from
# J. Tran's tuning framework), data of its model
_HEART_ELASTANCE = (
    (0.283748803, 0.0), (0.031830626, -0.374299825), (-0.2094724, -0.01812777),
    (0.020520047, 0.073971113), (0.008316883, -0.047249597), (-0.04167766, 0.003212163),
    (0.000867323, 0.019441411), (-0.001675379, -0.005565534), (-0.011252277, 0.003401432),
    (-0.000414677, 0.008376795), (0.000253749, -7.188e-05), (-0.002584966, 0.001566861),
    (0.000584752, 0.003143555), (2.8502e-05, -2.4787e-05), (2.2961e-05, -7.476e-06),
    (1.8735e-05, -1.281e-06), (1.5573e-05, 1.781e-06), (1.3133e-05, 3.494e-06),
    (1.1199e-05, 4.507e-06), (9.634e-06, 5.117e-06), (8.343e-06, 5.481e-06),
    (7.265e-06, 5.687e-06), (6.354e-06, 5.789e-06), (5.575e-06, 5.821e-06),
    (4.903e-06, 5.805e-06))

# simulation parameters that svZeroDSolver's own exports carry (the Vascular Model
# Repository's models: the fluid's properties its 0D values were computed from, the model's
# name) and svZeroDSolver itself never reads: they change nothing
_METADATA = {"density", "viscosity", "model_name"}

# ChamberElastanceInductor with an exponential passive law (an atrium): its translation is
# ChamberElastanceInductor's but for the chamber's kind and law (Translator.chamber_law)
_EXPONENTIAL_CHAMBERS = {"ChamberElastanceInductorExponential"}

_NAMES_INLET_NODE = {"NORMAL_JUNCTION", "BloodVesselJunction", "LinearElastanceChamber",
                     "ChamberElastanceInductor", "ChamberSphere", *_EXPONENTIAL_CHAMBERS}
_NAMES_OUTLET_NODE = {"NORMAL_JUNCTION", "LinearElastanceChamber", "ChamberSphere"}

_HANDLERS = {
    ("vessel", "BloodVessel"): _Translator.vessel,
    ("vessel", "BloodVesselCRL"): _Translator.vessel_crl,
    ("vessel", "BloodVesselRC"): _Translator.vessel_rc,
    ("junction", "NORMAL_JUNCTION"): _Translator.normal_junction,
    ("junction", "BloodVesselJunction"): _Translator.vessel_junction,
    ("junction", "resistive_junction"): _Translator.resistive_junction,
    ("bc", "FLOW"): _Translator.flow_bc,
    ("bc", "PRESSURE"): _Translator.pressure_bc,
    ("bc", "RESISTANCE"): _Translator.resistance_bc,
    ("bc", "RCR"): _Translator.rcr_bc,
    ("bc", "CORONARY"): _Translator.coronary_bc,
    ("bc", "ClosedLoopRCR"): _Translator.closed_loop_rcr,
    ("bc", "ClosedLoopCoronaryLeft"): _Translator.closed_loop_coronary,
    ("bc", "ClosedLoopCoronaryRight"): _Translator.closed_loop_coronary,
    ("closed_loop", "ClosedLoopHeartAndPulmonary"): _Translator.heart,
    ("chamber", "LinearElastanceChamber"): _Translator.chamber,
    ("chamber", "ChamberElastanceInductor"): _Translator.chamber,
    ("chamber", "ChamberElastanceInductorExponential"): _Translator.chamber,
    ("chamber", "ChamberSphere"): _Translator.sphere_chamber,
    ("valve", "PiecewiseValve"): _Translator.piecewise_valve,
    ("valve", "ValveTanh"): _Translator.tanh_valve,
}

_ALLOWED = {
    "ClosedLoopHeartAndPulmonary": set(_HEART_VALUES),
    "BloodVessel": {"R_poiseuille", "C", "L", "stenosis_coefficient"},
    "BloodVesselCRL": {"R_poiseuille", "C", "L", "stenosis_coefficient"},
    "BloodVesselRC": {"Rpd", "Cp"},
    "NORMAL_JUNCTION": set(),
    "BloodVesselJunction": {"R_poiseuille", "L", "stenosis_coefficient"},
    "resistive_junction": {"R"},
    "FLOW": {"Q", "t"},
    "PRESSURE": {"P", "t"},
    "RESISTANCE": {"R", "Pd", "t"},
    "RCR": {"Rp", "C", "Rd", "Pd"},
    "CORONARY": {"Ra1", "Ra2", "Rv1", "Ca", "Cc", "Pim", "P_v", "t"},
    "ClosedLoopRCR": {"Rp", "C", "Rd", "closed_loop_outlet"},
    "ClosedLoopCoronaryLeft": {"Ra", "Ram", "Rv", "Ca", "Cim"},
    "ClosedLoopCoronaryRight": {"Ra", "Ram", "Rv", "Ca", "Cim"},
    "LinearElastanceChamber": {"Emax", "Epass", "Vrest"},
    "ChamberElastanceInductor": {"Emax", "Emin", "Vrd", "Vrs", "Impedance"},
    "ChamberElastanceInductorExponential": {"Emax", "Impedance", "Kxp", "Kxv", "Vaso"},
    "ChamberSphere": {"rho", "thick0", "radius0", "eta", "sigma_max", "alpha_max", "alpha_min"},
    "PiecewiseValve": {"Rmin", "Rmax"},
    "ValveTanh": {"Rmin", "Rmax", "Steepness"},
}


def _svzerod_table(t: np.ndarray, v: np.ndarray):
    """Knots of svZeroDSolver's periodic table on [0, period]: it evaluates at fmod(t, T)
    with T = t[-1] - t[0] and extrapolates the first segment below t[0]."""
    T = t[-1] - t[0]
    if t[0] == 0.0:
        return t, v

    def f(x):
        k = int(np.searchsorted(t, x, side="left"))
        if k < len(t) and t[k] == x:
            return v[k]
        if k >= len(t):
            k = len(t) - 1
        m = k - 1 if k else 1
        return v[m] + (v[k] - v[m]) / (t[k] - t[m]) * (x - t[m])

    inside = [x for x in t if 0.0 < x < T]
    knots = [0.0] + inside + [T]
    return np.array(knots), np.array([f(x) for x in knots[:-1]] + [f(np.nextafter(T, 0))])


def _ident(text: str) -> str:
    """A netlist name for an svZeroDSolver name: [A-Za-z][A-Za-z0-9_]*, not reserved."""
    s = re.sub(r"[^A-Za-z0-9_]", "_", str(text))
    if not s or not s[0].isalpha():
        s = "b" + s
    if s in _RESERVED:
        s += "_"
    return s


def _num(x: float) -> str:
    return repr(float(x))


class _Dumper(yaml.SafeDumper):
    """Mappings as blocks, lists (nodes, table columns) on one line."""


_Dumper.add_representer(list, lambda dumper, data: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", data, flow_style=True))
