"""Figures of any circuit's results, written as PNG files; what to draw is given by name.

Every quantity is named as in the results and in a study file: ``"P[node]"`` for a node
pressure, ``"Q[element]"`` for an element flow, ``"V[element]"`` for a volume. Nothing
here knows a circuit by name: a study (e.g. :mod:`e2h_netlist.studies.eye2heart.figures`)
says which chambers, valves and flows it wants drawn, and labels them; left out, they are
found from the circuit's graph (:func:`heart_quantities`: every chamber, the valves that fill
and empty it, the nodes on either side), from the netlist given or the beat's own model.

Figures are drawn on matplotlib's Agg canvas directly (no pyplot, no global backend), so
this works without a display and leaves any interactive matplotlib session alone. Each
function takes a beat (or anything with the same ``t``, ``P``, ``Q``, ``V``: a
:class:`~e2h_netlist.runs.Trace`, a :class:`~e2h_netlist.results.Result`), writes one file
and returns the :class:`~matplotlib.figure.Figure` it drew, so that what was drawn can be
read back.
"""
from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from .errors import NetlistError
from .metrics import UNITS, beat_mean, chamber_valves, quantity, quantity_units, valve_transitions

DPI = 150
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
_NAME = re.compile(r"([PQV])\[([^\[\]]+)\]\Z")

Named = Mapping[str, str] | Sequence[str]  # label -> quantity name, or names as their labels
PathLike = str | os.PathLike
WORDS = {"P": "pressure", "Q": "flow", "V": "volume"}


def samples(beat: Any, name: str) -> np.ndarray:
    """The samples of a named quantity, ``"P[node]"``, ``"Q[element]"`` or ``"V[element]"``."""
    match = _NAME.match(name.strip())
    if match is None:
        raise NetlistError(f"{name!r} names no quantity: expected P[node], Q[element] or "
                           "V[element]")
    return quantity(beat, match.group(1), match.group(2))


def units_of(beat: Any, netlist: Any = None) -> dict[str, str]:
    """The units of t, P, Q and V of a beat: its netlist's system (``units:``), from the
    netlist given, the beat's model or a CSV's sidecar; else the convention (mmHg, ml, s)."""
    if netlist is not None:
        return quantity_units(getattr(getattr(netlist, "netlist", netlist), "units", None))
    return getattr(beat, "units", None) or dict(UNITS)


def unit(name: str, units: Mapping[str, str] | None = None) -> str:
    """The unit of a named quantity (by default in the convention: mmHg, ml/s, ml)."""
    match = _NAME.match(name.strip())
    return (units or UNITS)[match.group(1)] if match else ""


def axis_label(names: Sequence[str], units: Mapping[str, str] | None = None) -> str:
    """``"pressure (mmHg)"`` for pressures, ...; for a mix, the units side by side."""
    units = units or UNITS
    kinds = sorted({n.strip()[0] for n in names if _NAME.match(n.strip())})
    if len(kinds) == 1:
        return f"{WORDS[kinds[0]]} ({units[kinds[0]]})"
    return " / ".join(f"{WORDS[k]} ({units[k]})" for k in kinds)


def _netlist_of(beat: Any, netlist: Any) -> Any:
    """The netlist to find defaults in: the one given, else the beat's model's."""
    if netlist is not None:
        return getattr(netlist, "netlist", netlist)  # a model stands for its netlist
    model = getattr(beat, "model", None)
    if model is None:
        raise NetlistError("nothing to find the chambers and valves in: name the quantities, "
                           "or give the netlist (netlist=...)")
    return model.netlist


@dataclass(frozen=True)
class HeartQuantities:
    """What a Wiggers diagram and the PV loops of a circuit show, found from its graph."""

    pressures: dict[str, str]  # label -> P[node]: each chamber, its inflow and outflow sides
    volumes: dict[str, str]  # label -> V[chamber]
    flows: dict[str, str]  # label -> Q[valve]
    valves: dict[str, str]  # label -> valve element, for the events
    loops: dict[str, tuple[str, str]]  # chamber -> (V[chamber], P[its first node])


def heart_quantities(netlist: Any, chambers: Sequence[str] | None = None) -> HeartQuantities:
    """Every chamber of ``netlist`` (or those named), with the valves that fill and empty it
    (:func:`~e2h_netlist.metrics.chamber_valves`): the chamber's pressure, the pressure
    before its inflow valve and after its outflow valve, its volume, the valves' flows."""
    found = chamber_valves(netlist)
    names = list(found) if chambers is None else list(chambers)
    for name in names:
        if name not in found:
            raise NetlistError(f"{netlist.name}: {name!r} is not a chamber (chambers: "
                               f"{', '.join(found) or 'none'})")
    pressures, volumes, flows, valves, loops = {}, {}, {}, {}, {}
    for name in names:
        chamber = netlist.elements[name]
        node = chamber.nodes[0] if chamber.nodes[0] != netlist.ground else chamber.nodes[1]
        v = found[name]
        if v.inflow_valve:
            upstream = netlist.elements[v.inflow_valve].nodes[0]
            pressures.setdefault(f"P[{upstream}] (before {v.inflow_valve})", f"P[{upstream}]")
        pressures[f"{name}: P[{node}]"] = f"P[{node}]"
        if v.outflow_valve:
            downstream = netlist.elements[v.outflow_valve].nodes[1]
            pressures.setdefault(f"P[{downstream}] (after {v.outflow_valve})",
                                 f"P[{downstream}]")
        volumes[f"V[{name}]"] = f"V[{name}]"
        for valve in (*v.inflow[:1], *v.outflow[:1]):
            flows.setdefault(f"Q[{valve}]", f"Q[{valve}]")
            valves.setdefault(valve, valve)
        loops[name] = (f"V[{name}]", f"P[{node}]")
    return HeartQuantities(pressures, volumes, flows, valves, loops)


def _labelled(named: Named) -> list[tuple[str, str]]:
    if isinstance(named, Mapping):
        return list(named.items())
    return [(name, name) for name in named]


def _figure(width=7.5, height=4.8, rows=1, cols=1, **kwargs):
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, **kwargs)
    return fig, axes


def _save(fig: Figure, path) -> Figure:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return fig


def _times(beat):
    t = np.asarray(beat.t)
    return t - t[0]


EVENT_FONT = 7  # points
EVENT_ROW = 10  # points between rows of event labels


def _event_rows(events, span, width_pt):
    """A row for each event label, so that labels written left to right from their times
    never overlap: each goes into the lowest row where the previous label has ended."""
    ends: list[float] = []
    rows = {}
    for label, t in sorted((events or {}).items(), key=lambda item: item[1]):
        x = t / span * width_pt if span > 0 else 0.0
        width = 0.56 * EVENT_FONT * len(label) + 6
        row = next((r for r, end in enumerate(ends) if x > end), len(ends))
        if row == len(ends):
            ends.append(0.0)
        ends[row] = x + width
        rows[label] = row
    return rows


def _events(ax, events, labels=True, rows=None):
    """Events (a valve opening, ...): dotted vertical lines; with ``labels``, each line's
    label above the axes, in the margin, in the row ``rows`` gives it (:func:`_event_rows`),
    so that no curve, frame line or other label runs through the words."""
    for label, t in (events or {}).items():
        ax.axvline(t, color="0.55", lw=0.8, ls=":")
        if labels:
            row = (rows or {}).get(label, 0)
            ax.annotate(label, (t, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(1, 3 + EVENT_ROW * row), textcoords="offset points",
                        ha="left", va="bottom", fontsize=EVENT_FONT, color="0.25",
                        arrowprops=dict(arrowstyle="-", color="0.7", lw=0.6,
                                        shrinkA=0, shrinkB=0) if row else None)


def valve_events(beat: Any, model: Any, valves: Mapping[str, str]) -> dict[str, float]:
    """When each valve (label -> valve element) opens and closes, s from the beat's start:
    ``"<label> opens"`` / ``"<label> closes"`` -> time, for :func:`wiggers`. ``model`` is the
    compiled model or the netlist: a valve is open while P(a) - P(b) is positive."""
    netlist = getattr(model, "netlist", model)
    events = {}
    t0 = float(beat.t[0])
    for label, valve in valves.items():
        if valve not in netlist.elements:
            raise NetlistError(f"{netlist.name}: no element {valve!r}")
        a, b = netlist.elements[valve].nodes
        drop = quantity(beat, "P", a) - quantity(beat, "P", b)
        for time, opens, _, _ in valve_transitions(beat.t, drop):
            events[f"{label} {'opens' if opens else 'closes'}"] = time - t0
    return events


def wiggers(beat: Any, path: PathLike, pressures: Named | None = None,
            volumes: Named | None = None, flows: Named | None = None,
            events: Mapping[str, float] | None = None, title: str = "Wiggers diagram",
            flow_scale: float = 1.0, flow_unit: str | None = None,
            time_label: str = "time from the start of the beat (s)",
            netlist: Any = None, chambers: Sequence[str] | None = None) -> Figure:
    """A Wiggers diagram: the named pressures over one beat, under them the named volumes
    and flows (``flow_scale`` times, in ``flow_unit``: by default the netlist's unit of
    flow), one panel each, with ``events``
    (label -> s from the beat's start, e.g. :func:`valve_events`) marked on every panel.

    Left out (None), the pressures, volumes, flows and valve events are those of every
    chamber (or of ``chambers``) found in ``netlist`` or the beat's model
    (:func:`heart_quantities`); ``()`` leaves a panel out.
    """
    knows_graph = netlist is not None or getattr(beat, "model", None) is not None
    if pressures is None or volumes is None or flows is None or (events is None and knows_graph):
        graph = _netlist_of(beat, netlist)
        found = heart_quantities(graph, chambers)
        pressures = found.pressures if pressures is None else pressures
        volumes = found.volumes if volumes is None else volumes
        flows = found.flows if flows is None else flows
        if events is None:
            events = valve_events(beat, graph, found.valves)
    if not pressures:
        raise NetlistError("a Wiggers diagram needs pressures: the circuit has no chamber; "
                           "name the pressures to draw")
    t = _times(beat)
    units = units_of(beat, netlist)
    flow_unit = units["Q"] if flow_unit is None else flow_unit
    panels = [(f"pressure ({units['P']})", _labelled(pressures), 1.0)]
    if volumes:
        panels.append((f"volume ({units['V']})", _labelled(volumes), 1.0))
    if flows:
        panels.append((f"flow ({flow_unit})", _labelled(flows), flow_scale))
    ratios = (2,) + (1,) * (len(panels) - 1)
    fig, axes = _figure(8.0, 3.4 + 1.7 * len(panels), rows=len(panels), sharex=True,
                        height_ratios=ratios)
    rows = _event_rows(events, float(t[-1]), fig.get_figwidth() * 72 * 0.62)
    for k, (ylabel, lines, scale) in enumerate(panels):
        ax = axes[k, 0]
        for j, (label, name) in enumerate(lines):
            ax.plot(t, samples(beat, name) * scale, color=COLORS[j % len(COLORS)], lw=1.6,
                    label=label, ls=("-", "--")[(j // len(COLORS)) % 2])
        ax.set_ylabel(ylabel)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
        ax.grid(alpha=0.3)
        _events(ax, events, labels=k == 0, rows=rows)
    n_rows = max(rows.values(), default=-1) + 1
    axes[0, 0].set_title(title, pad=8 + EVENT_ROW * n_rows)
    axes[-1, 0].set_xlabel(time_label)
    axes[-1, 0].set_xlim(0, t[-1])
    return _save(fig, path)


def pv_loops(beat: Any, path: PathLike, loops: Mapping[str, tuple[str, str]] | None = None,
             title: str = "Pressure-volume loops", netlist: Any = None) -> Figure:
    """Pressure-volume loops over one beat, side by side: label -> (volume name, pressure
    name), e.g. ``{"Left heart": ("V[left]", "P[left_in]")}``; the end-diastolic (largest) and
    end-systolic (smallest) volumes are marked. Left out, every chamber of ``netlist`` or of
    the beat's model, against the pressure of its node."""
    if loops is None:
        loops = heart_quantities(_netlist_of(beat, netlist)).loops
    if not loops:
        raise NetlistError("no pressure-volume loop to draw: the circuit has no chamber")
    units = units_of(beat, netlist)
    fig, axes = _figure(4.5 * len(loops), 4.4, cols=len(loops))
    for k, (label, (volume, pressure)) in enumerate(loops.items()):
        ax, color = axes[0, k], COLORS[k % len(COLORS)]
        v, p = samples(beat, volume), samples(beat, pressure)
        ax.plot(v, p, color=color, lw=1.6, label=f"{pressure} against {volume}")
        i_ed, i_es = int(np.argmax(v)), int(np.argmin(v))
        ax.plot(v[i_ed], p[i_ed], "o", color=color, ms=5)
        ax.plot(v[i_es], p[i_es], "s", color=color, ms=5)
        ax.annotate(f"EDV {v[i_ed]:.1f} {units['V']}", (v[i_ed], p[i_ed]), xytext=(-6, 8),
                    textcoords="offset points", ha="right", fontsize=8)
        ax.annotate(f"ESV {v[i_es]:.1f} {units['V']}", (v[i_es], p[i_es]), xytext=(6, 6),
                    textcoords="offset points", ha="left", fontsize=8)
        ax.set_xlabel(f"volume, {volume} ({units['V']})")
        ax.set_ylabel(f"pressure, {pressure} ({units['P']})")
        ax.set_title(label)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path)


def waveforms(beat: Any, path: PathLike, quantities: Named, ylabel: str | None = None,
              title: str | None = None, scale: float = 1.0, unit: str | None = None,
              means: bool = False, time_label: str = "time from the start of the beat (s)"
              ) -> Figure:
    """The named quantities over one beat on one axis, ``scale`` times; with ``means``,
    each one's mean over the beat as a horizontal line (in ``unit``). Without ``ylabel``,
    the axis says what the quantities are and their unit (``"pressure (mmHg)"``); without
    ``title``, the names. Means that come out equal are drawn once, labelled for all."""
    lines = _labelled(quantities)
    names = [name for _, name in lines]
    units = units_of(beat)
    if unit is None:
        found = {globals()["unit"](n, units) for n in names}
        unit = found.pop() if len(found) == 1 and scale == 1.0 else ""
    ylabel = axis_label(names, units) if ylabel is None else ylabel
    title = ", ".join(names) if title is None else title
    t = _times(beat)
    fig, axes = _figure()
    ax = axes[0, 0]
    drawn: list[tuple[float, Any, list[str]]] = []  # mean, its line, the labels it stands for
    for k, (label, name) in enumerate(lines):
        color = COLORS[k % len(COLORS)]
        values = samples(beat, name) * scale
        ax.plot(t, values, color=color, lw=1.6, label=label,
                ls=("-", "--")[(k // len(COLORS)) % 2])
        if means:
            mean = beat_mean(beat, values)
            same = next((d for d in drawn if abs(d[0] - mean) <= 1e-3 * max(abs(mean), 1e-12)),
                        None)
            if same is not None:  # equal means: one line, one legend entry for all of them
                same[2].append(label)
                same[1].set_label(f"{' = '.join(same[2])}: mean {same[0]:.2f} {unit}".rstrip())
                continue
            line = ax.axhline(mean, color=color, lw=1.1, ls=("--", ":", "-.")[k % 3],
                              label=f"{label}: mean {mean:.2f} {unit}".rstrip())
            drawn.append((mean, line, [label]))
    ax.set_xlabel(time_label)
    ax.set_ylabel(ylabel)
    ax.set_xlim(0, t[-1])
    ax.set_title(title)
    ax.legend(loc="best" if len(lines) > 6 else "upper right", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def waveforms_by_run(runs: Mapping[str, Any], path: PathLike, name: str, ylabel: str, title: str,
                     scale: float = 1.0, unit: str = "",
                     time_label: str = "time from the start of the beat (s)") -> Figure:
    """One named quantity over a beat of each run (label -> beat), ``scale`` times, each
    run's mean over its beat in its legend entry."""
    fig, axes = _figure()
    ax = axes[0, 0]
    for k, (label, beat) in enumerate(runs.items()):
        values = samples(beat, name) * scale
        ax.plot(_times(beat), values, color=COLORS[k % len(COLORS)], lw=1.6,
                label=f"{label} (mean {beat_mean(beat, values):.2f} {unit})".replace(" )", ")"))
    ax.set_xlabel(time_label)
    ax.set_ylabel(ylabel)
    ax.set_xlim(0, max(float(_times(b)[-1]) for b in runs.values()))
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def pv_loops_by_run(runs: Mapping[str, Any], path: PathLike, volume: str, pressure: str,
                    title: str = "Pressure-volume loops") -> Figure:
    """One chamber's pressure-volume loop (``volume``, ``pressure`` by name) for each run
    (label -> beat), on one axis."""
    fig, axes = _figure(7.0, 5.0)
    ax = axes[0, 0]
    for k, (label, beat) in enumerate(runs.items()):
        ax.plot(samples(beat, volume), samples(beat, pressure), color=COLORS[k % len(COLORS)],
                lw=1.6, label=label)
    units = units_of(next(iter(runs.values()))) if runs else dict(UNITS)
    ax.set_xlabel(f"volume, {volume} ({units['V']})")
    ax.set_ylabel(f"pressure, {pressure} ({units['P']})")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def sweep(series: Mapping[str, tuple[Sequence[float], Mapping[str, Sequence[float]]]],
          path: PathLike,
          xlabel: str, panels: Mapping[str, str], title: str,
          reference: Mapping[str, tuple[Sequence[float], Mapping[str, Sequence[float]]]]
          | None = None, label_prefix: str = "", reference_prefix: str = "reference: "
          ) -> Figure:
    """Outputs against a swept input, one panel per output and one line per series.

    ``series``: label -> (x values, {output: y values}); ``panels``: output -> its axis
    label, in panel order; ``reference`` (e.g. published values): the same shape, drawn as
    open markers on dotted lines in the series' colour. Legend entries are the labels after
    ``label_prefix`` or ``reference_prefix``.
    """
    fig, axes = _figure(5.0 * len(panels), 4.4, cols=len(panels), sharey=True)
    for j, (output, ylabel) in enumerate(panels.items()):
        ax = axes[0, j]
        for k, (label, (x, ys)) in enumerate(series.items()):
            color = COLORS[k % len(COLORS)]
            ax.plot(x, ys[output], "o-", color=color, lw=1.6, ms=5,
                    label=f"{label_prefix}{label}")
            if reference and label in reference:
                rx, rys = reference[label]
                ax.plot(rx, rys[output], "o:", mfc="none", color=color, lw=1.0, ms=6,
                        label=f"{reference_prefix}{label}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(ylabel)
        ax.grid(alpha=0.3)
        ax.yaxis.set_tick_params(labelleft=True)
    axes[0, -1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)
