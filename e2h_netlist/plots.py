"""Figures of any circuit's results, written as PNG files; what to draw is given by name.

Every quantity is named as in the results and in a study file: ``"P[node]"`` for a node
pressure, ``"Q[element]"`` for an element flow, ``"V[element]"`` for a volume. Nothing
here knows a circuit: a study (e.g. :mod:`e2h_netlist.studies.eye2heart.figures`) says
which chambers, valves and flows it wants drawn, and labels them.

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

import numpy as np
from matplotlib.figure import Figure

from .errors import NetlistError
from .metrics import beat_mean, quantity, valve_drop, valve_transitions

DPI = 150
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
_NAME = re.compile(r"([PQV])\[([^\[\]]+)\]\Z")

Named = Mapping[str, str] | Sequence[str]  # label -> quantity name, or names as their labels
PathLike = str | os.PathLike


def samples(beat: Any, name: str) -> np.ndarray:
    """The samples of a named quantity, ``"P[node]"``, ``"Q[element]"`` or ``"V[element]"``."""
    match = _NAME.match(name.strip())
    if match is None:
        raise NetlistError(f"{name!r} names no quantity: expected P[node], Q[element] or "
                           "V[element]")
    return quantity(beat, match.group(1), match.group(2))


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


def _events(ax, events, labels=True):
    """Events (a valve opening, ...): dotted vertical lines, labelled at the top of the axes."""
    for label, t in (events or {}).items():
        ax.axvline(t, color="0.55", lw=0.8, ls=":")
        if labels:
            ax.annotate(label, (t, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -3),
                        textcoords="offset points", ha="left", va="top", fontsize=7,
                        color="0.35", rotation=90)


def valve_events(beat: Any, model: Any, valves: Mapping[str, str]) -> dict[str, float]:
    """When each valve (label -> valve element) opens and closes, s from the beat's start:
    ``"<label> opens"`` / ``"<label> closes"`` -> time, for :func:`wiggers`."""
    events = {}
    t0 = float(beat.t[0])
    for label, valve in valves.items():
        for time, opens, _, _ in valve_transitions(beat.t, valve_drop(beat, model, valve)):
            events[f"{label} {'opens' if opens else 'closes'}"] = time - t0
    return events


def wiggers(beat: Any, path: PathLike, pressures: Named, volumes: Named = (), flows: Named = (),
            events: Mapping[str, float] | None = None, title: str = "Wiggers diagram",
            flow_scale: float = 1.0, flow_unit: str = "ml/s",
            time_label: str = "time from the start of the beat (s)") -> Figure:
    """A Wiggers diagram: the named pressures over one beat, under them the named volumes
    and flows (``flow_scale`` times, in ``flow_unit``), one panel each, with ``events``
    (label -> s from the beat's start, e.g. :func:`valve_events`) marked on every panel."""
    t = _times(beat)
    panels = [("pressure (mmHg)", _labelled(pressures), 1.0)]
    if volumes:
        panels.append(("volume (ml)", _labelled(volumes), 1.0))
    if flows:
        panels.append((f"flow ({flow_unit})", _labelled(flows), flow_scale))
    ratios = (2,) + (1,) * (len(panels) - 1)
    fig, axes = _figure(7.5, 3.2 + 1.6 * len(panels), rows=len(panels), sharex=True,
                        height_ratios=ratios)
    for k, (ylabel, lines, scale) in enumerate(panels):
        ax = axes[k, 0]
        for j, (label, name) in enumerate(lines):
            ax.plot(t, samples(beat, name) * scale, color=COLORS[j % len(COLORS)], lw=1.6,
                    label=label)
        ax.set_ylabel(ylabel)
        ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
        ax.grid(alpha=0.3)
        _events(ax, events, labels=k == 0)
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel(time_label)
    axes[-1, 0].set_xlim(0, t[-1])
    return _save(fig, path)


def pv_loops(beat: Any, path: PathLike, loops: Mapping[str, tuple[str, str]],
             title: str = "Pressure-volume loops") -> Figure:
    """Pressure-volume loops over one beat, side by side: label -> (volume name, pressure
    name), e.g. ``{"Left heart": ("V[left]", "P[left_in]")}``; the end-diastolic (largest) and
    end-systolic (smallest) volumes are marked."""
    fig, axes = _figure(4.5 * len(loops), 4.4, cols=len(loops))
    for k, (label, (volume, pressure)) in enumerate(loops.items()):
        ax, color = axes[0, k], COLORS[k % len(COLORS)]
        v, p = samples(beat, volume), samples(beat, pressure)
        ax.plot(v, p, color=color, lw=1.6, label=f"{pressure} against {volume}")
        i_ed, i_es = int(np.argmax(v)), int(np.argmin(v))
        ax.plot(v[i_ed], p[i_ed], "o", color=color, ms=5)
        ax.plot(v[i_es], p[i_es], "s", color=color, ms=5)
        ax.annotate(f"EDV {v[i_ed]:.1f} ml", (v[i_ed], p[i_ed]), xytext=(-6, 8),
                    textcoords="offset points", ha="right", fontsize=8)
        ax.annotate(f"ESV {v[i_es]:.1f} ml", (v[i_es], p[i_es]), xytext=(6, 6),
                    textcoords="offset points", ha="left", fontsize=8)
        ax.set_xlabel(f"volume, {volume} (ml)")
        ax.set_ylabel(f"pressure, {pressure} (mmHg)")
        ax.set_title(label)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path)


def waveforms(beat: Any, path: PathLike, quantities: Named, ylabel: str, title: str,
              scale: float = 1.0, unit: str = "", means: bool = False,
              time_label: str = "time from the start of the beat (s)") -> Figure:
    """The named quantities over one beat on one axis, ``scale`` times; with ``means``,
    each one's mean over the beat as a horizontal line (in ``unit``)."""
    t = _times(beat)
    fig, axes = _figure()
    ax = axes[0, 0]
    for k, (label, name) in enumerate(_labelled(quantities)):
        color = COLORS[k % len(COLORS)]
        values = samples(beat, name) * scale
        ax.plot(t, values, color=color, lw=1.6, label=label)
        if means:
            mean = beat_mean(beat, values)
            ax.axhline(mean, color=color, lw=1.1, ls=("--", ":", "-.")[k % 3],
                       label=f"{label}: mean {mean:.2f} {unit}".rstrip())
    ax.set_xlabel(time_label)
    ax.set_ylabel(ylabel)
    ax.set_xlim(0, t[-1])
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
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
    ax.set_xlabel(f"volume, {volume} (ml)")
    ax.set_ylabel(f"pressure, {pressure} (mmHg)")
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
