"""The study's report: ``report.md`` in the study's directory, with its figures.

What a modeller looks at first: how many runs succeeded (and why the others failed), the
sensitivity indices as a table and as figures (Sobol' indices as bars with their
confidence intervals, one figure per output; Morris mu* against sigma), the spread of each
output (mean, sd, quantiles), a scatter of each output against each input (what a Sobol'
index summarises, seen), and for grids the response curves. Figures are drawn on
matplotlib's Agg canvas directly (no pyplot), so this runs without a display.
"""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .analysis import Completeness
from .spec import Study

DPI = 120
MAX_POINTS = 4000  # scatter plots show at most this many runs (an even subsample)
MAX_CURVES = 12  # response curves per panel


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def sobol_bars(indices: pd.DataFrame, output: str, path: Path, conf_level: float) -> Path:
    """First-order and total Sobol' indices of one output, with confidence intervals."""
    rows = indices[(indices["output"] == output) & indices["S1"].notna()]
    names = list(rows["parameter"])
    x = np.arange(len(names))
    fig = Figure(figsize=(max(5.0, 0.8 * len(names) + 2), 3.8), layout="constrained")
    ax = fig.subplots()
    w = 0.38
    ax.bar(x - w / 2, rows["S1"], w, yerr=rows["S1_conf"], capsize=3, label="first order S1",
           color="#1f77b4")
    ax.bar(x + w / 2, rows["ST"], w, yerr=rows["ST_conf"], capsize=3, label="total ST",
           color="#ff7f0e")
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.axhline(0, color="black", lw=0.6)
    ax.set_ylabel("Sobol' index")
    ax.set_title(f"{output}: Sobol' indices ({100 * conf_level:g} % confidence intervals)")
    ax.legend(frameon=False)
    return _save(fig, path)


def morris_plot(indices: pd.DataFrame, output: str, path: Path) -> Path:
    """Morris mu* (with its confidence interval) against sigma, one point per parameter."""
    rows = indices[indices["output"] == output]
    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.errorbar(rows["mu_star"], rows["sigma"], xerr=rows["mu_star_conf"], fmt="o", capsize=3)
    for _, r in rows.iterrows():
        ax.annotate(r["parameter"], (r["mu_star"], r["sigma"]), textcoords="offset points",
                    xytext=(4, 4), fontsize=8)
    top = float(np.nanmax(np.r_[rows["mu_star"], rows["sigma"], 0])) * 1.1 or 1.0
    ax.plot([0, top], [0, top], ls=":", color="grey", lw=0.8)  # sigma = mu*: strong interaction
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("mu* (mean absolute elementary effect)")
    ax.set_ylabel("sigma (spread of the effects)")
    ax.set_title(f"{output}: Morris screening")
    return _save(fig, path)


def scatter(study: Study, table: pd.DataFrame, output: str, path: Path) -> Path:
    """The output against each input, one panel per input (successful runs). The panels
    are placed by hand: a constrained layout of dozens of axes costs seconds a figure."""
    ok = table[table["status"] == "ok"]
    if len(ok) > MAX_POINTS:
        ok = ok.iloc[np.linspace(0, len(ok) - 1, MAX_POINTS).astype(int)]
    names = list(study.parameters)
    cols = min(5, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig = Figure(figsize=(2.6 * cols + 0.6, 2.2 * rows + 0.6))
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.12, top=0.9, wspace=0.12, hspace=0.45)
    for ax, name in zip(axes.flat, names):
        ax.scatter(ok[name], ok[output], s=3, alpha=0.4, rasterized=True, lw=0)
        ax.set_xlabel(name, fontsize=8)
        ax.tick_params(labelsize=7)
        if study.parameters[name].kind == "loguniform":
            ax.set_xscale("log")
            ax.minorticks_off()
    for ax in axes[:, 0]:
        ax.set_ylabel(output, fontsize=8)
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{output} against each input ({len(ok)} runs)", fontsize=10)
    return _save(fig, path)


def response_curves(study: Study, table: pd.DataFrame, output: str, path: Path) -> Path:
    """A grid's output against its longest axis, one curve per value of the others."""
    ok = table[table["status"] == "ok"]
    names = list(study.parameters)
    x_name = max(names, key=lambda n: len(study.parameters[n].args))
    others = [n for n in names if n != x_name]
    fig = Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.subplots()
    combos = list(itertools.product(*[study.parameters[n].args for n in others]))
    for combo in combos[:MAX_CURVES]:
        sel = ok
        for n, v in zip(others, combo):
            sel = sel[sel[n] == v]
        sel = sel.sort_values(x_name)
        label = ", ".join(f"{n} = {v:g}" for n, v in zip(others, combo)) or None
        ax.plot(sel[x_name], sel[output], "o-", ms=4, label=label)
    if others:
        ax.legend(fontsize=7, frameon=False)
    ax.set_xlabel(x_name)
    ax.set_ylabel(output)
    shown = "" if len(combos) <= MAX_CURVES else f" (first {MAX_CURVES} of {len(combos)} curves)"
    ax.set_title(f"{output} against {x_name}{shown}")
    return _save(fig, path)


def _markdown(frame: pd.DataFrame, digits: int = 4) -> str:
    def cell(v):
        if isinstance(v, float):
            return "" if np.isnan(v) else f"{v:.{digits}g}"
        return str(v).replace("|", "\\|")
    head = "| " + " | ".join(frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(False)]
    return "\n".join([head, rule, *body])


def write(directory: Path, study: Study, table: pd.DataFrame, done: Completeness,
          indices: pd.DataFrame | None, refused: str | None, summary: pd.DataFrame,
          seconds: float, figures_too: bool = True) -> Path:
    """Write ``report.md`` and its figures (``figures/``; none with ``figures_too=False``)
    into ``directory``."""
    directory = Path(directory)
    figures = directory / "figures"
    lines = [f"# Study {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    method = study.method
    opts = ", ".join(f"{k} = {v}" for k, v in method.options.items())
    solver = study.solver
    lines += [
        f"- netlist: `{study.netlist}`" + (f", variant {study.variant}" if study.variant else ""),
        "- fixed: " + (", ".join(f"{k} = {v:g}" for k, v in study.fixed.items()) or "nothing"),
        f"- method: {method.kind}" + (f" ({opts})" if opts else ""),
        f"- every run: one beat at its own periodic steady state (relative change below "
        f"{solver['tol']:g}, rtol {solver['rtol']:g}, at most {solver['max_beats']} beats), "
        f"started from the nominal periodic state; {solver['backend']} backend",
        f"- runs: {done.total} in the design, {done.ok} succeeded, {done.failed} failed, "
        f"{done.missing} not run yet"
        + (f"; mean {table.loc[table['status'] == 'ok', 'beats'].mean():.1f} beats a run"
           if done.ok else ""),
        f"- this invocation: {seconds:.1f} s",
        "", "## Inputs", "",
        _markdown(pd.DataFrame({"parameter": list(study.parameters),
                                "distribution": [d.describe() for d in
                                                 study.parameters.values()]})),
        "", "## Outputs", "",
        _markdown(pd.DataFrame({"output": list(study.outputs),
                                "definition": [o.describe() for o in study.outputs.values()]})),
    ]
    if done.failures:
        lines += ["", "## Failed runs", "", "Kept in the table with their reason; nothing is "
                  "imputed.", ""]
        reasons = sorted(done.failures.items(), key=lambda kv: -kv[1])[:10]
        lines.append(_markdown(pd.DataFrame(reasons, columns=["reason", "runs"])))
    if method.sensitivity:
        lines += ["", "## Sensitivity indices", ""]
        if indices is None:
            lines.append(f"Not computed: {refused}.")
        else:
            if not done.complete:
                lines += [f"Computed from the {done.complete_blocks} complete blocks of "
                          f"{done.blocks} (incomplete blocks dropped whole, nothing imputed).",
                          ""]
            lines.append(_markdown(indices))
            for output in study.outputs if figures_too else ():
                if method.kind == "sobol":
                    p = sobol_bars(indices, output, figures / f"sobol_{output}.png",
                                   method.options["conf_level"])
                else:
                    p = morris_plot(indices, output, figures / f"morris_{output}.png")
                lines += ["", f"![{output}]({p.relative_to(directory).as_posix()})"]
    lines += ["", "## Outputs over the runs", "", _markdown(summary)]
    if done.ok and figures_too:
        lines += ["", "## Each output against each input", ""]
        for output in study.outputs:
            p = scatter(study, table, output, figures / f"scatter_{output}.png")
            lines.append(f"![{output}]({p.relative_to(directory).as_posix()})")
        if method.kind == "grid":
            lines += ["", "## Response curves", ""]
            for output in study.outputs:
                p = response_curves(study, table, output, figures / f"response_{output}.png")
                lines.append(f"![{output}]({p.relative_to(directory).as_posix()})")
    path = directory / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
