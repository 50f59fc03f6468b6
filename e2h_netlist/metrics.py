"""Hemodynamic metrics over one whole beat at the periodic steady state.

Works for any circuit with chambers: the caller names the chamber, its valves and the
nodes and elements to measure (MODEL.md section 6 gives the definitions). A whole set of
metrics is described as data by a :class:`MetricSet` (Eye2Heart's is
``e2h_netlist.studies.eye2heart.model.METRICS``) and computed in one call with :func:`compute`.

Conventions:

- ``beat`` is what ``model.periodic_steady_state()`` returns: one whole cycle
  [t0, t0 + period], finely sampled. Means integrate over that cycle (trapezoid rule on the
  solver's points) and divide by its length; extremes are the extreme samples.
- A valve is open while the pressure across it is positive (CONTRACT.md: the diode law).
- End of ejection is the last instant in the beat the chamber's outflow valve is open: the
  zero crossing of the pressure across the valve, interpolated between the two samples that
  straddle its last closing. E_es is the chamber's elastance there, E_a its pressure there
  divided by the stroke volume.
- CO is SV per period, in l/min: 60/period * SV/1000, i.e. HR * SV / 1000.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import trapezoid

from .elements import Role
from .errors import NetlistError

UL_PER_MIN = 60000.0  # ml/s -> µl/min
TABLE_INDEX = {"P": "node", "Q": "element", "V": "element"}  # what each result table is by


# --- one beat, one quantity ------------------------------------------------------------------

def beat_mean(beat: Any, values: np.ndarray) -> float:
    """Mean of ``values`` (sampled at ``beat.t``) over the whole beat."""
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


# --- chambers ---------------------------------------------------------------------------------

def _outputs_at(model, beat, t, y):
    """Every output (P, Q, V) of the compiled model at times t for states y (states x times)."""
    _, c = model.resolve(beat.params)
    values = model.functions.outputs(np.asarray(t, dtype=float), np.asarray(y, dtype=float),
                                     c.tolist())
    return dict(zip(model.program.output_names, values))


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


def ventricle_metrics(beat: Any, model: Any, chamber: str, outflow_valve: str,
                      inflow_valve: str | None = None) -> dict[str, float]:
    """Volumes, output and elastances of one ventricle over the beat (MODEL.md section 6).

    EDV, ESV (ml): max and min chamber volume; SV = EDV - ESV; CO = SV per period (l/min);
    EF = 100 SV/EDV (%); t_ee: end of ejection, s into the beat; E_es: chamber elastance at
    t_ee; E_a: chamber pressure at t_ee / SV (mmHg/ml); ejection_time (outflow valve open)
    and, with ``inflow_valve``, filling_time (inflow valve open), s.
    """
    volume = quantity(beat, "V", chamber)
    _chamber(model, chamber)
    period = float(beat.t[-1] - beat.t[0])
    edv, esv = float(volume.max()), float(volume.min())
    sv = edv - esv
    m = {"EDV": edv, "ESV": esv, "SV": sv, "CO": sv * 60.0 / period / 1000.0,
         "EF": 100.0 * sv / edv if edv else float("nan")}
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
