"""Hemodynamic metrics over one whole beat at the periodic steady state.

Works for any circuit with chambers: the caller names the chamber, its valves and the
nodes and elements to measure (``docs/eye2heart-model.md`` gives the definitions), or
:func:`chamber_valves` finds every chamber's valves from the circuit's graph and
:func:`summary` measures everything at once. A whole set of
metrics is described as data by a :class:`MetricSet` (Eye2Heart's is
``e2h_netlist.studies.eye2heart.model.METRICS``) and computed in one call with :func:`compute`.

Conventions:

- ``beat`` is what ``model.periodic_steady_state()`` returns: one whole cycle
  [t0, t0 + period], finely sampled. Means integrate over that cycle (trapezoid rule on the
  solver's points) and divide by its length; extremes are the extreme samples.
- A valve is open while the pressure across it is positive (the diode law,
  ``docs/netlist-format.md``).
- Metrics of a run whose end state is not its start state (a start-up transient, not a
  periodic beat) are not the metrics of the steady beat: :func:`beat_mean` and
  :func:`ventricle_metrics` warn with :class:`NotPeriodicWarning` then.
- End of ejection is the last instant in the beat the chamber's outflow valve is open: the
  zero crossing of the pressure across the valve, interpolated between the two samples that
  straddle its last closing. E_es is the chamber's elastance there, E_a its pressure there
  divided by the stroke volume.
- CO is SV per period, in l/min: 60/period * SV/1000, i.e. HR * SV / 1000.
"""
from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .elements import Role
from .errors import NetlistError

UL_PER_MIN = 60000.0  # ml/s -> µl/min
TABLE_INDEX = {"P": "node", "Q": "element", "V": "element"}  # what each result table is by
PERIODIC_TOL = 1e-3  # a run whose end state differs from its start by more is not a beat
_SCALE_FLOOR = 1e-3  # a state's scale is at least this times the largest state


class NotPeriodicWarning(UserWarning):
    """Metrics taken over a run that is not one periodic beat (its end state is not its
    start state): a start-up transient is averaged in."""


def periodic_change(run: Any) -> float | None:
    """How far the run's end state is from its start state: the largest change of a state
    relative to its size (floored at a thousandth of the largest state); None for a run that
    carries no states (a :class:`~e2h_netlist.runs.Trace`, a table read back from CSV)."""
    y = getattr(run, "y", None)
    if y is None:
        return None
    y = np.asarray(y, dtype=float)
    if y.ndim != 2 or y.shape[0] == 0 or y.shape[1] < 2:
        return None
    start, end = y[:, 0], y[:, -1]
    scale = np.maximum(np.abs(start), _SCALE_FLOOR * np.max(np.abs(start)) + 1e-300)
    return float(np.max(np.abs(end - start) / scale))


def check_periodic(run: Any, stacklevel: int = 3) -> None:
    """Warn (:class:`NotPeriodicWarning`) if ``run`` is not one periodic beat."""
    change = periodic_change(run)
    if change is not None and change > PERIODIC_TOL:
        t = np.asarray(run.t)
        warnings.warn(f"metrics over t = {t[0]:.4g} to {t[-1]:.4g} s, a run whose end state "
                      f"differs from its start by {change:.2g} (relative): not a periodic beat, "
                      "so a start-up transient is averaged in; take them over "
                      "model.periodic_steady_state() (e2h-simulate --periodic)",
                      NotPeriodicWarning, stacklevel=stacklevel)


# --- one beat, one quantity ------------------------------------------------------------------

def beat_mean(beat: Any, values: np.ndarray) -> float:
    """Mean of ``values`` (sampled at ``beat.t``) over the whole beat; warns if the beat is
    not periodic (:func:`check_periodic`)."""
    check_periodic(beat)
    t = np.asarray(beat.t)
    span = t[-1] - t[0]
    if not span > 0:
        raise NetlistError("a beat needs at least two distinct times")
    return float(trapezoid(values, t) / span)


def quantity(beat: Any, kind: str, name: str) -> np.ndarray:
    """``beat.P[name]``, ``beat.Q[name]`` or ``beat.V[name]``, with a clear error if absent."""
    table = getattr(beat, kind)
    if name not in table:
        known = ", ".join(sorted(table))
        raise NetlistError(f"no {TABLE_INDEX[kind]} {name!r} in the results ({kind}: {known})")
    return np.asarray(table[name])


def mean_pressure(beat: Any, node: str) -> float:
    """Mean pressure of a node over the beat, mmHg."""
    return beat_mean(beat, quantity(beat, "P", node))


def mean_flow(beat: Any, element: str, scale: float = 1.0) -> float:
    """Mean flow through an element over the beat (ml/s; ``scale=UL_PER_MIN`` for µl/min)."""
    return beat_mean(beat, quantity(beat, "Q", element)) * scale


def window_flow_fraction(beat: Any, element: str, start: float, width: float,
                         period: float) -> float:
    """The share of an element's net flow over the beat that passes in a window of each cycle,
    the times with (t - start) mod period < width: the atrial contribution to ventricular
    filling is the atrioventricular valve's flow during atrial contraction over its whole
    flow in the beat."""
    t = np.asarray(beat.t)
    q = quantity(beat, "Q", element)
    total = trapezoid(q, t)
    if total == 0:
        raise NetlistError(f"no net flow through {element!r} in the beat")
    inside = np.mod(t - start, period) < width
    return float(trapezoid(np.where(inside, q, 0.0), t) / total)


def pressure_extremes(beat: Any, node: str) -> tuple[float, float]:
    """(max, min) pressure of a node over the beat: SP and DP for the aorta."""
    p = quantity(beat, "P", node)
    return float(p.max()), float(p.min())


def flow_statistics(beat: Any, element: str, scale: float = 1.0) -> dict[str, float]:
    """Mean, peak (max) and minimum flow through an element over the beat."""
    q = quantity(beat, "Q", element) * scale
    return {"mean": beat_mean(beat, q), "peak": float(q.max()), "min": float(q.min())}


def total_volume(result: Any) -> np.ndarray:
    """Sum of the volumes of every capacitor and chamber at every time (ml).

    In a closed loop this is the stressed blood volume, which the circuit conserves.
    """
    return np.sum([np.asarray(v) for v in result.V.values()], axis=0)


# --- valves -----------------------------------------------------------------------------------

def _element(model, name, wanted, fits):
    """The element ``name``, which must be what ``fits`` (a question to its kind) asks for."""
    el = model.netlist.elements.get(name)
    if el is None:
        raise NetlistError(f"{model.name}: no element {name!r}")
    if not fits(el.kind):
        raise NetlistError(f"{model.name}: element {name!r} is a {el.type}, not a {wanted}")
    return el


def _valve(model, name):
    return _element(model, name, "valve", lambda kind: kind.role is Role.SWITCHING)


def _chamber(model, name):  # a volume that is a state: the chamber's law is P = E (V - V0) + U
    return _element(model, name, "chamber", lambda kind: kind.state == "volume")


def valve_drop(beat: Any, model: Any, valve: str) -> np.ndarray:
    """Pressure across a valve, P(a) - P(b): positive while it is open."""
    a, b = _valve(model, valve).nodes
    return quantity(beat, "P", a) - quantity(beat, "P", b)


def valve_transitions(t: np.ndarray, drop: np.ndarray) -> list[tuple[float, bool, int, float]]:
    """Every opening and closing of a valve whose pressure drop ``drop`` is sampled at ``t``.

    Each is ``(time, opens, i, w)``: the zero crossing of the drop, linearly interpolated
    between samples i and i + 1 at weight w; ``opens`` is False for a closing.
    """
    d = np.asarray(drop, dtype=float)
    is_open = d > 0.0
    out = []
    for i in np.flatnonzero(is_open[:-1] != is_open[1:]):
        w = float(d[i] / (d[i] - d[i + 1]))
        out.append((float(t[i] + w * (t[i + 1] - t[i])), bool(is_open[i + 1]), int(i), w))
    return out


def last_closing(t: np.ndarray, drop: np.ndarray) -> tuple[float, int, float] | None:
    """The last instant in the beat a valve is open: ``(time, i, w)`` of its last closing
    (see :func:`valve_transitions`), or None if it never closes within the beat."""
    closings = [(time, i, w) for time, opens, i, w in valve_transitions(t, drop) if not opens]
    return closings[-1] if closings else None


def open_duration(t: np.ndarray, drop: np.ndarray) -> float:
    """How long the valve is open within the sampled span (crossings interpolated)."""
    t, d = np.asarray(t, dtype=float), np.asarray(drop, dtype=float)
    dt = np.diff(t)
    a, b = d[:-1], d[1:]
    both = (a > 0) & (b > 0)
    change = (a > 0) != (b > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac_open = np.where(a > 0, a / (a - b), b / (b - a))  # the open part of a crossing
    return float(np.sum(dt[both]) + np.sum((dt * frac_open)[change]))


def trapezoid(y: Any, x: Any) -> Any:
    """scipy's trapezoid rule, imported when a metric is first taken (scipy.integrate costs
    a third of a second to import; a run that writes its CSV takes no metric)."""
    from scipy.integrate import trapezoid as rule

    return rule(y, x)


# --- chambers ---------------------------------------------------------------------------------

def _outputs_at(model, beat, t, y):
    """Every output (P, Q, V) of the compiled model at times t for states y (states x times)."""
    _, c = model.resolve(beat.params)
    values = model.functions.outputs(np.asarray(t, dtype=float), np.asarray(y, dtype=float),
                                     c.tolist())
    return dict(zip(model.runtime.output_names, values))


def chamber_state(model: Any, beat: Any, chamber: str, t: float, i: int, w: float
                  ) -> tuple[float, float, float]:
    """Elastance (mmHg/ml), pressure across (mmHg) and volume (ml) of a chamber at time t,
    the state interpolated between samples i and i + 1 of the beat at weight w.

    The chamber law P(a) - P(b) = E (V - V0) + U is linear in V, so the elastance is exactly
    the change of the pressure across per unit change of V, evaluated by the compiled model
    itself (whatever E is made of: signals, tables, parameters).
    """
    el = _chamber(model, chamber)
    k = model.states.index(chamber)
    y = beat.y[:, i] + w * (beat.y[:, i + 1] - beat.y[:, i])
    dv = max(1.0, abs(y[k]))
    y2 = np.stack([y, y], axis=1)
    y2[k, 1] += dv
    out = _outputs_at(model, beat, [t, t], y2)
    a, b = el.nodes
    across = out[f"P[{a}]"] - out[f"P[{b}]"]
    return float((across[1] - across[0]) / dv), float(across[0]), float(y[k])


def ventricle_metrics(beat: Any, model: Any, chamber: str, outflow_valve: str | None,
                      inflow_valve: str | None = None) -> dict[str, float]:
    """Volumes, output and elastances of one chamber over the beat
    (``docs/eye2heart-model.md``, the metrics).

    EDV, ESV (ml): max and min chamber volume; SV = EDV - ESV; CO = SV per period (l/min);
    EF = 100 SV/EDV (%); with ``outflow_valve``: t_ee, the end of ejection, s into the beat;
    E_es: chamber elastance at t_ee; E_a: chamber pressure at t_ee / SV (mmHg/ml); and
    ejection_time (outflow valve open); with ``inflow_valve``, filling_time (inflow valve
    open), s. Warns if the beat is not periodic (:func:`check_periodic`).
    """
    check_periodic(beat)
    volume = quantity(beat, "V", chamber)
    _chamber(model, chamber)
    period = float(beat.t[-1] - beat.t[0])
    edv, esv = float(volume.max()), float(volume.min())
    sv = edv - esv
    m = {"EDV": edv, "ESV": esv, "SV": sv, "CO": sv * 60.0 / period / 1000.0,
         "EF": 100.0 * sv / edv if edv else float("nan")}
    if outflow_valve is not None:
        drop = valve_drop(beat, model, outflow_valve)
        m["ejection_time"] = open_duration(beat.t, drop)
        closing = last_closing(beat.t, drop)
        if closing is None:
            m["t_ee"] = m["E_es"] = m["E_a"] = float("nan")
        else:
            t_ee, i, w = closing
            elastance, pressure, _ = chamber_state(model, beat, chamber, t_ee, i, w)
            m["t_ee"] = t_ee - float(beat.t[0])
            m["E_es"] = elastance
            m["E_a"] = pressure / sv if sv else float("nan")
    if inflow_valve is not None:
        m["filling_time"] = open_duration(beat.t, valve_drop(beat, model, inflow_valve))
    return m


# --- what the graph says: chambers and their valves ---------------------------------------

@dataclass(frozen=True)
class ChamberValves:
    """A chamber's valves, found from the graph: one-way elements that fill it (inflow:
    their flow a -> b points towards the chamber) and that it ejects through (outflow)."""

    chamber: str
    inflow: tuple[str, ...]
    outflow: tuple[str, ...]

    @property
    def inflow_valve(self) -> str | None:
        return self.inflow[0] if self.inflow else None

    @property
    def outflow_valve(self) -> str | None:
        return self.outflow[0] if self.outflow else None


def is_chamber(kind: Any) -> bool:
    """A pressure-fixing element whose state is its volume: P = E (V - V0) + U."""
    return kind.role is Role.PRESSURE and kind.state == "volume"


def is_one_way_valve(element: Any) -> bool:
    """A switching element that blocks backward flow altogether (an ideal valve)."""
    return element.kind.role is Role.SWITCHING and element.kind.is_one_way(element.fields)


def chamber_valves(netlist: Any) -> dict[str, ChamberValves]:
    """Every chamber of the netlist with its valves: the one-way elements adjacent to one of
    its nodes (ground aside) directly or through chains of resistive elements. A valve
    whose second node is on the chamber's side fills it; one whose first node is, empties it.
    Chambers in netlist order, valves in the order they are reached."""
    touching: dict[str, list[Any]] = {}
    for el in netlist.elements.values():
        for n in el.nodes:
            touching.setdefault(n, []).append(el)
    found = {}
    for name, el in netlist.elements.items():
        if not is_chamber(el.kind):
            continue
        inflow, outflow = [], []
        seen = set()
        todo = [n for n in el.nodes if n != netlist.ground]
        while todo:
            node = todo.pop(0)
            if node in seen:
                continue
            seen.add(node)
            for other in touching[node]:
                if other.name == name:
                    continue
                if is_one_way_valve(other):
                    into = inflow if other.nodes[1] == node else outflow
                    if other.name not in into:
                        into.append(other.name)
                elif other.kind.role is Role.RESISTIVE:
                    far = other.nodes[1] if other.nodes[0] == node else other.nodes[0]
                    if far != netlist.ground:
                        todo.append(far)
        found[name] = ChamberValves(name, tuple(inflow), tuple(outflow))
    return found


def outflow_node(netlist: Any, valve: str) -> str:
    """The node a valve ejects into (its second node)."""
    return netlist.elements[valve].nodes[1]


# --- everything at once -------------------------------------------------------------------

CONVENTION = {"pressure": "mmHg", "volume": "ml", "time": "s"}  # docs/netlist-format.md


def unit_text(system: Mapping[str, str] | None, pressure: float = 0, volume: float = 0,
              time: float = 0) -> str:
    """The unit of pressure**p * volume**v * time**t in a netlist's system (``net.units``;
    None: the convention, mmHg, ml, s): ``unit_text(None, volume=1, time=-1) == "ml/s"``."""
    chosen = {**CONVENTION, **(system or {})}

    def name(base: str, n: int) -> str:
        text = chosen[base]
        text = f"({text})" if any(c in text for c in "*/^ ") else text
        if n == 1:
            return text
        return f"{text}**{n}" if getattr(n, "denominator", 1) == 1 else f"{text}**({n})"

    powers = (("pressure", pressure), ("volume", volume), ("time", time))
    alone = [(b, n) for b, n in powers if n]
    if len(alone) == 1 and alone[0][1] == 1:  # one unit as the system writes it
        return chosen[alone[0][0]]
    up = [name(b, n) for b, n in powers if n > 0]
    down = [name(b, -n) for b, n in powers if n < 0]
    text = "*".join(up) or ("1" if down else "-")
    if down:
        text += "/" + (down[0] if len(down) == 1 else "(" + "*".join(down) + ")")
    return text


def quantity_units(system: Mapping[str, str] | None = None) -> dict[str, str]:
    """The unit of times (t), node pressures (P), flows (Q) and volumes (V) in a netlist's
    unit system (``net.units``; None: the convention)."""
    return {"t": unit_text(system, time=1), "P": unit_text(system, pressure=1),
            "Q": unit_text(system, volume=1, time=-1), "V": unit_text(system, volume=1)}


def chamber_units(system: Mapping[str, str] | None = None) -> dict[str, str]:
    """The unit of each chamber metric (:func:`ventricle_metrics`) in a netlist's system.
    CO is SV * 60 / period / 1000: l/min in the convention."""
    chosen = {**CONVENTION, **(system or {})}
    volume, time = unit_text(system, volume=1), unit_text(system, time=1)
    co = "l/min" if (chosen["volume"], chosen["time"]) == ("ml", "s") \
        else f"1000 {volume} per 60 {time}"
    elastance = unit_text(system, pressure=1, volume=-1)
    return {"EDV": volume, "ESV": volume, "SV": volume, "CO": co, "EF": "%", "t_ee": time,
            "E_es": elastance, "E_a": elastance, "ejection_time": time, "filling_time": time}


UNITS = quantity_units()  # t: s, P: mmHg, Q: ml/s, V: ml
CHAMBER_UNITS = chamber_units()


def summary_table(run: Any, ground: str | None = None,
                  units: Mapping[str, str] | None = None
                  ) -> list[tuple[str, str, float, float, float]]:
    """(name, unit, mean, max, min) of every node pressure (the ``ground`` node's aside),
    element flow and volume of the run, as named in the results (``P[node]``,
    ``Q[element]``, ``V[element]``); ``units`` by letter (:func:`quantity_units`)."""
    units = units or UNITS
    rows = []
    for kind in ("P", "Q", "V"):
        for name, values in getattr(run, kind).items():
            if kind == "P" and name == ground:
                continue
            values = np.asarray(values, dtype=float)
            rows.append((f"{kind}[{name}]", units[kind], beat_mean(run, values),
                         float(values.max()), float(values.min())))
    return rows


def chamber_summary(run: Any, model: Any) -> dict[str, dict[str, Any]]:
    """The metrics of every chamber over the run (:func:`ventricle_metrics`), its valves
    found by :func:`chamber_valves`: chamber -> {"inflow_valve", "outflow_valve", metrics}."""
    out = {}
    for name, valves in chamber_valves(model.netlist).items():
        metrics = ventricle_metrics(run, model, name, valves.outflow_valve, valves.inflow_valve)
        out[name] = {"inflow_valve": valves.inflow_valve, "outflow_valve": valves.outflow_valve,
                     **metrics}
    return out


# --- a set of metrics as data -----------------------------------------------------------------

@dataclass(frozen=True)
class Quantity:
    """A named result of a beat: a node pressure ("P"), element flow ("Q") or volume ("V")."""

    kind: str
    name: str
    scale: float = 1.0

    def of(self, beat: Any) -> np.ndarray:
        """This quantity's samples over ``beat``, scaled."""
        return quantity(beat, self.kind, self.name) * self.scale


@dataclass(frozen=True)
class Ventricle:
    """A chamber and its valves; its metrics are reported as ``prefix + "EDV"`` etc."""

    prefix: str
    chamber: str
    inflow_valve: str | None
    outflow_valve: str


@dataclass(frozen=True)
class MetricSet:
    """Which metrics to compute: the ventricles, and named means, maxima and minima."""

    ventricles: tuple[Ventricle, ...] = ()
    means: dict[str, Quantity] = field(default_factory=dict)
    maxima: dict[str, Quantity] = field(default_factory=dict)
    minima: dict[str, Quantity] = field(default_factory=dict)


def compute(beat: Any, model: Any, metric_set: MetricSet) -> dict[str, float]:
    """Every metric of ``metric_set`` over the beat, by name."""
    out: dict[str, float] = {}
    for v in metric_set.ventricles:
        for key, value in ventricle_metrics(beat, model, v.chamber, v.outflow_valve,
                                            v.inflow_valve).items():
            out[v.prefix + key] = value
    for name, q in metric_set.means.items():
        out[name] = beat_mean(beat, q.of(beat))
    for name, q in metric_set.maxima.items():
        out[name] = float(q.of(beat).max())
    for name, q in metric_set.minima.items():
        out[name] = float(q.of(beat).min())
    return out
