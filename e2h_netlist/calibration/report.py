"""The calibration's report: ``report.md`` in the fit's directory, with its figures.

What a modeller must see before trusting a fitted number: whether the fit converged and
what it cost; the fitted values with their intervals and the bounds they hit; each
target's residual in its units and in sds; the warnings (combinations the data do not
determine, bounds, residuals too large for the sds, failed evaluations) in front, not in
a footnote; the correlations; the singular values and their directions; the ``variants:``
entry ready to paste. Figures are drawn on matplotlib's Agg canvas directly (no pyplot).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

DPI = 120


def _g(value, digits: int = 6) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float) and math.isinf(value):
        return "∞" if value > 0 else "−∞"
    return f"{value:.{digits}g}"


def _values(entry: dict) -> str:
    return ", ".join(f"{k}={v:.6g}" for k, v in entry["values"].items())


def targets_figure(result: Any, path: Path) -> Path:
    """Measured (with 95 % bars) against fitted, per target; residuals in sds below."""
    table = result.residuals
    scalar = table[table["kind"] != "waveform"]
    fig = Figure(figsize=(max(6.0, 0.55 * len(table) + 3), 6.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, height_ratios=[2, 1])
    x = np.arange(len(scalar))
    if len(scalar):
        rel = scalar["value"].abs().replace(0, 1.0)
        top.errorbar(x, scalar["value"] / rel, yerr=1.96 * scalar["sd"] / rel, fmt="o",
                     color="black", capsize=3, label="target ± 1.96 sd")
        top.plot(x, scalar["fitted"] / rel, "x", color="#d62728", ms=9, mew=2,
                 label="fitted model")
        top.set_xticks(x, scalar["target"], rotation=30, ha="right")
        top.set_ylabel("value / |target|")
        top.legend(frameon=False)
    top.set_title(f"{result.calibration.name}: targets and the fitted model")
    xr = np.arange(len(table))
    colors = ["#d62728" if abs(r) > 2 else "#1f77b4" for r in table["residual_sd"]]
    bottom.bar(xr, table["residual_sd"], color=colors)
    bottom.axhspan(-2, 2, color="grey", alpha=0.15, lw=0)
    bottom.axhline(0, color="black", lw=0.6)
    bottom.set_xticks(xr, table["target"], rotation=30, ha="right")
    bottom.set_ylabel("residual / sd\n(waveforms: rms)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def waveform_figure(result: Any, name: str, path: Path) -> Path:
    wave = result.waveforms[name]
    target = next(t for t in result.calibration.targets if t.name == name)
    fig = Figure(figsize=(6.5, 3.8), layout="constrained")
    ax = fig.subplots()
    period = float(wave["t"][-1] - wave["t"][0])
    tm = np.mod(np.asarray(wave["t_measured"]) + wave["shift"], period)  # on the model's clock
    order = np.argsort(tm)
    ax.plot(wave["t"], wave["beat"], color="#d62728", label="fitted model, one beat")
    ax.errorbar(tm[order], np.asarray(wave["measured"])[order], yerr=1.96 * target.sd,
                fmt="o", ms=3, color="black", capsize=2, label="measured ± 1.96 sd (aligned)")
    ax.set_xlabel("time since the start of the period (s)")
    ax.set_ylabel(target.waveform.quantity + (f" × {target.waveform.scale:g}"
                                              if target.waveform.scale != 1 else ""))
    ax.set_title(f"{name}: waveform, shift {wave['shift']:.4g} s ({target.waveform.align})")
    ax.legend(frameon=False, fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def write(directory: Path, result: Any) -> tuple[Path, list[Path]]:
    directory = Path(directory)
    figures = [targets_figure(result, directory / "targets.png")]
    for name in result.waveforms:
        figures.append(waveform_figure(result, name, directory / f"waveform_{name}.png"))
    cal = result.calibration
    out = [f"# Calibration `{cal.name}`", ""]
    if cal.description:
        out += [cal.description, ""]
    out += [f"Netlist `{cal.netlist}`" + (f", variant `{cal.variant}`" if cal.variant else "")
            + (", set: " + ", ".join(f"{k}={v:g}" for k, v in cal.fixed.items())
               if cal.fixed else "") + ".", ""]
    status = "converged" if result.success else "**did not converge**"
    out += [f"**{status}**: {result.message}", "",
            f"- {result.evaluations} periodic steady states ({result.beats} beats), "
            f"{result.trials} trial points, {result.iterations} Jacobians, "
            f"{result.seconds:.2f} s wall time on {result.workers} worker(s)",
            f"- cost {_g(result.cost)} (half the sum of squared residuals in sds); "
            f"chi-square {_g(result.chi2)} on {result.dof} degrees of freedom",
            f"- finite-difference step {cal.fit['step']:g} (relative), periodic states to "
            f"tol {cal.solver['tol']:g}"]
    if result.restarted_from is not None:
        out.append(f"- restarted from iterate {result.restarted_from} saved in this directory")
    out.append("")
    if result.warnings:
        out += ["## Warnings", ""] + [f"- {w}" for w in result.warnings] + [""]
    out += ["## Parameters", "",
            "| parameter | start | fitted | sd | 95 % interval | bounds | at bound |",
            "|---|---|---|---|---|---|---|"]
    for _, r in result.parameters.iterrows():
        out.append(f"| {r['parameter']}{' (log)' if r['log'] else ''} | {_g(r['start'])} | "
                   f"{_g(r['value'])} | {_g(r['sd'], 3)} | [{_g(r['low'])}, {_g(r['high'])}] | "
                   f"[{_g(r['lower_bound'])}, {_g(r['upper_bound'])}] | {r['at_bound'] or ''} |")
    out += ["", "## Targets", "",
            "| target | conditions | measured | sd | fitted | residual | residual / sd |",
            "|---|---|---|---|---|---|---|"]
    for _, r in result.residuals.iterrows():
        if r["kind"] == "waveform":
            out.append(f"| {r['label']} ({r['samples']} samples) | {r['conditions']} | – | "
                       f"{_g(r['sd'])} | – | rms {_g(r['residual'], 4)} | rms "
                       f"{_g(r['residual_sd'], 3)} |")
        else:
            out.append(f"| {r['label']} | {r['conditions']} | {_g(r['value'])} | {_g(r['sd'])} "
                       f"| {_g(r['fitted'])} | {_g(r['residual'], 4)} | "
                       f"{_g(r['residual_sd'], 3)} |")
    names = list(result.correlation.columns)
    out += ["", "## Correlations", "", "| | " + " | ".join(names) + " |",
            "|---|" + "---|" * len(names)]
    for n in names:
        out.append(f"| {n} | " + " | ".join(_g(float(result.correlation.loc[n, m]), 3)
                                            for m in names) + " |")
    out += ["", "## What the data determine", "",
            "Singular directions of the weighted Jacobian in relative changes of the "
            "parameters, and the standard deviation the data leave along each:", "",
            "| combination | singular value | sd (relative) |", "|---|---|---|"]
    for combo in result.combinations:
        out.append(f"| {combo.describe()} | {_g(combo.singular_value, 4)} | "
                   f"{_g(combo.sd, 3)} |")
    if result.failures:
        out += ["", "## Failed evaluations", "", "| what | conditions | start | values | reason |",
                "|---|---|---|---|---|"]
        for f in result.failures:
            out.append(f"| {f['what']} | {f['condition']} | {f['start']} | {_values(f)} | "
                       f"{f['reason'].replace('|', '/')} |")
    out += ["", "## Iterates", "", "| iterate | cost | evaluations | s | values |",
            "|---|---|---|---|---|"]
    for h in result.history:
        out.append(f"| {h['iteration']} | {_g(h['cost'])} | {h['evaluations']} | "
                   f"{h['seconds']:.2f} | {_values(h)} |")
    out += ["", "## The variant", "", "Paste under `variants:` of the netlist (or run again "
            "with `--write-variant NAME`):", "", "```yaml", result.variant().rstrip(), "```", "",
            "## Figures", ""]
    out += [f"![{p.stem}]({p.name})" for p in figures]
    path = directory / "report.md"
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return path, figures
