"""The Eye2Heart tables: the paper's numbers beside this model's, as plain text for the
commands and as Markdown for docs/reproduction.md, with the reason wherever they differ.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np

from ...metrics import UL_PER_MIN, beat_mean
from ...netlist import Netlist
from ...runs import Run
from . import model as study
from . import paper as published
from . import scenarios as scen
from .paper import Indicator
from .scenarios import Point

AGREE = 0.01  # the paper's number and ours "agree" within 1 % (relative)


# --- tables -------------------------------------------------------------------------------------

def text_table(headers: Sequence[str], rows: Sequence[Sequence[Any]], right: Sequence[int] = ()
               ) -> str:
    """Rows as aligned plain text; columns whose index is in ``right`` are right-aligned."""
    widths = [max(len(str(x)) for x in col) for col in zip(headers, *rows)]

    def line(cells):
        out = [(str(c).rjust(w) if j in right else str(c).ljust(w))
               for j, (c, w) in enumerate(zip(cells, widths))]
        return "  " + "  ".join(out).rstrip()
    rule = "  " + "  ".join("-" * w for w in widths)
    return "\n".join([line(headers), rule] + [line(r) for r in rows])


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Rows as a Markdown table (a "|" in a cell is escaped)."""
    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"
    return "\n".join([line(headers), "|" + "|".join("---" for _ in headers) + "|"] +
                     [line(r) for r in rows])


def _number(value, decimals=2):
    return "n/a" if value != value else f"{value:.{decimals}f}"


def _differs(paper, ours, rel=AGREE) -> bool:
    paper = paper if isinstance(paper, tuple) else (paper,)
    ours = ours if isinstance(ours, tuple) else (ours,)
    return any(abs(o - p) > rel * abs(p) for p, o in zip(paper, ours))


def validation_rows(indicators: Sequence[Indicator], metrics: Mapping[str, float]
                    ) -> list[list[str]]:
    """[label, unit, paper, this model, verdict, clinical range] for each indicator: the
    verdict is "agrees" (within 1 %) or the known reason for the difference, explained in
    docs/reproduction.md under "why-<reason>"."""
    return [[ind.label, ind.unit, _number(ind.paper), _number(metrics[ind.key]),
             "agrees" if not _differs(ind.paper, metrics[ind.key]) else
             f"differs: {ind.reason} (docs/reproduction.md#why-{ind.reason})", ind.clinical]
            for ind in indicators]


def validation_text(metrics: Mapping[str, float]) -> str:
    """The paper's validation tables beside this model's values, as plain text."""
    blocks = []
    for title, indicators in published.VALIDATION_TABLES:
        rows = validation_rows(indicators, metrics)
        blocks.append(title + "\n" + text_table(
            ["indicator", "unit", "paper", "this model", "agrees, or why not",
             "clinical range (as cited by the paper)"], rows, right=(2, 3)))
    blocks.append("  " + published.OCULAR_NOTE)
    return "\n\n".join(blocks)


# --- scenario tables ----------------------------------------------------------------------------

def _scenario_value(metrics, output):
    _, keys, _, _ = published.SCENARIO_OUTPUTS[output]
    values = tuple(metrics[k] for k in keys)
    return values if len(values) > 1 else values[0]


def _show(value, decimals):
    if isinstance(value, tuple):
        return "/".join(f"{v:.{decimals}f}" for v in value)
    return f"{value:.{decimals}f}"


def _paper_show(value):
    if isinstance(value, tuple):
        return "/".join(f"{v:g}" for v in value)
    return f"{value:g}"


def scenario_tables(name: str, runs: Mapping[Point, Run]) -> list[tuple[str, list[str], list]]:
    """[(title, headers, rows)] for one scenario; a row is (label, unit or None, cells,
    reason) and a cell (paper's value, ours, decimals)."""
    spec = scen.SCENARIOS[name]
    out = []
    if name in ("A", "B"):
        paper = published.PAPER_A if name == "A" else published.PAPER_B
        points = spec["points"]
        if name == "A":
            headers = ["output", "unit"] + [f"IOP {iop:g} mmHg" for iop, _ in points]
        else:
            headers = ["output", "unit"] + [f"LVc {scen.factor_label(f)}" for _, f in points]
        rows = []
        for output, (unit, _, decimals, reason) in published.SCENARIO_OUTPUTS.items():
            cells = [(paper[output][j], _scenario_value(runs[p].metrics, output), decimals)
                     for j, p in enumerate(points)]
            rows.append((output, unit, cells, reason))
        out.append((spec["title"], headers, rows))
        return out
    for output, (unit, _, decimals, reason) in published.SCENARIO_OUTPUTS.items():
        headers = [f"{output} [{unit}]"] + [f"IOP {iop:g} mmHg" for iop in scen.IOP_VALUES]
        rows = []
        for i, factor in enumerate(scen.E_LS_FACTORS):
            cells = [(published.PAPER_C[output][i][j],
                      _scenario_value(runs[(iop, factor)].metrics, output), decimals)
                     for j, iop in enumerate(scen.IOP_VALUES)]
            rows.append((f"LVc {scen.factor_label(factor)}", None, cells, reason))
        out.append((f"{spec['title']}: {output}", headers, rows))
    return out


def _cell_text(cell):
    paper, ours, decimals = cell
    return f"{_paper_show(paper)} | {_show(ours, decimals)}"


def scenario_text(name: str, runs: Mapping[Point, Run]) -> str:
    """One scenario's tables, the paper's value and ours in each cell, as plain text."""
    blocks = []
    for title, headers, rows in scenario_tables(name, runs):
        body = []
        for label, unit, cells, _ in rows:
            body.append([label] + ([unit] if unit is not None else []) +
                        [_cell_text(c) for c in cells])
        blocks.append(f"{title}\n  (each cell: paper | this model)\n" +
                      text_table(headers, body))
    return "\n\n".join(blocks)


# --- docs/reproduction.md ------------------------------------------------------------------

def _reason_link(reason):
    return f"[{reason}](#why-{reason})"


def _verdict(paper, ours, reason):
    return "agrees (within 1 %)" if not _differs(paper, ours) else _reason_link(reason)


def transient_evidence(compiled: Any, params: dict[str, float], beats: int = 10
                       ) -> dict[str, float]:
    """What the first beats from the paper's initial state look like (reason "transient")."""
    period = compiled.netlist.period_value(compiled.netlist.resolve_parameters(params))
    res = compiled.simulate(t_end=beats * period, params=params, max_step=period / 2000)
    first = res.t <= period
    first_beat = SimpleNamespace(t=res.t[first])
    lv, rv = res.V["LV"][first], res.V["RV"][first]
    return {
        "beats": beats,
        "V_LV0": float(res.V["LV"][0]),
        "SP": float(np.max(res.P["aorta"])), "DP": float(np.min(res.P["aorta"])),
        "SV_LV1": float(lv.max() - lv.min()), "SV_RV1": float(rv.max() - rv.min()),
        "CRA1": beat_mean(first_beat, res.Q[study.CRA][first]) * UL_PER_MIN,
        "CRA1_peak": float(res.Q[study.CRA][first].max()) * UL_PER_MIN,
        "CRA1_min": float(res.Q[study.CRA][first].min()) * UL_PER_MIN,
        "CRV1": beat_mean(first_beat, res.Q[study.CRV][first]) * UL_PER_MIN,
    }


def _validation_markdown(metrics):
    parts = []
    for title, indicators in published.VALIDATION_TABLES:
        rows = [[ind.label, ind.unit, _number(ind.paper), _number(metrics[ind.key]),
                 _verdict(ind.paper, metrics[ind.key], ind.reason), ind.clinical]
                for ind in indicators]
        parts.append(f"#### {title}\n\n" + markdown_table(
            ["indicator", "unit", "paper", "this model", "difference", "clinical range"], rows))
    parts.append(published.OCULAR_NOTE + ".")
    return "\n\n".join(parts)


def _scenario_markdown(name, runs):
    parts = []
    for title, headers, rows in scenario_tables(name, runs):
        body = []
        for label, unit, cells, reason in rows:
            why = sorted({"agrees" if not _differs(c[0], c[1]) else reason for c in cells})
            why = ", ".join(w if w == "agrees" else _reason_link(w) for w in why)
            body.append([label] + ([unit] if unit is not None else []) +
                        [f"{_paper_show(c[0])} vs {_show(c[1], c[2])}" for c in cells] + [why])
        parts.append(f"#### {title}\n\nEach cell: paper vs this model.\n\n" +
                     markdown_table(headers + ["difference"], body))
    return "\n\n".join(parts)


def _trend_lines(runs):
    lines = []
    paper = published.PAPER_C
    for output, unit in (("CRA_mean", "µl/min"), ("CRV_mean", "µl/min")):
        a, b = runs[(15.0, 1.0)].metrics[output], runs[(30.0, 1.0)].metrics[output]
        pa, pb = paper[output][0][0], paper[output][0][3]
        lines.append(f"- {output.replace('_', ' ')}, IOP 15 -> 30 mmHg (E_LS x 1): paper "
                     f"{pa:g} -> {pb:g} {unit} ({100 * (pb - pa) / pa:+.0f} %), this model "
                     f"{a:.2f} -> {b:.2f} {unit} ({100 * (b - a) / a:+.1f} %)")
    a, b = runs[(15.0, 1.0)].metrics["CO"], runs[(15.0, 0.5)].metrics["CO"]
    pa, pb = paper["CO"][0][0], paper["CO"][3][0]
    lines.append(f"- CO, E_LS x 1 -> x 0.5 (IOP 15 mmHg): paper {pa:g} -> {pb:g} l/min "
                 f"({100 * (pb - pa) / pa:+.0f} %), this model {a:.3f} -> {b:.3f} l/min "
                 f"({100 * (b - a) / a:+.1f} %)")
    sp = [runs[(iop, 1.0)].metrics["SP"] for iop in scen.IOP_VALUES]
    lines.append(f"- SP over IOP 15..30 mmHg (E_LS x 1): this model {min(sp):.3f} .. "
                 f"{max(sp):.3f} mmHg (paper 128 .. 127)")
    return "\n".join(lines)


def reproduction_markdown(net: Netlist, sets: Sequence[tuple[str, str | None]],
                          results: Mapping[str, Mapping[Point, Run]],
                          evidence: Mapping[str, float], tol: float) -> str:
    """The whole of docs/reproduction.md from the computed runs."""
    out = [
        "# Reproducing the Eye2Heart paper",
        "",
        "Generated by `e2h-reproduction` (do not edit by hand; run it again after a change "
        "to the model, the compiler or the metrics). Source: `circuits/eye2heart.yaml`, the "
        "paper of Sala et al. (cited in `docs/eye2heart-model.md`), the specification "
        "`docs/eye2heart-model.md`.",
        "",
        f"Every value of this model is taken over one whole beat at the periodic steady state "
        f"(the beat-start state changes by less than {tol:g}, relative, from one beat to the "
        "next), with the definitions of docs/eye2heart-model.md §6: CRA flow is the flow through "
        "R_cra1a, CRV flow the flow through R_crv2b; E_es and E_a are taken at the last "
        "instant the outflow valve is open. A number *agrees* with the paper when the two "
        "differ by less than 1 %; otherwise the difference column names the reason, "
        "explained under [Why the numbers differ](#why-the-numbers-differ).",
        "",
        "Parameter sets:",
        "",
    ]
    for label, variant in sets:
        desc = net.variants[variant].description if variant is not None else (
            "the netlist's defaults: paper Table 2 with the corrections of "
            "docs/eye2heart-model.md §4")
        beats = results[label][(15.0, 1.0)].beats
        out.append(f"- **{label}**: {desc} (periodic state after {beats} beats at baseline).")
    default = results[sets[0][0]]
    base = default[(15.0, 1.0)].metrics
    out += ["", "## The default set against docs/eye2heart-model.md §7", "",
            "docs/eye2heart-model.md §7 gives the baseline of an independent implementation; a "
            "correct compiler reproduces it to 0.5 % (E_es and E_a: 1 %).", ""]
    rows = []
    for key, ref in study.REFERENCE.items():
        rel = (base[key] - ref) / ref
        rows.append([key, f"{ref:g}", f"{base[key]:.4f}", f"{rel:+.2e}"])
    out.append(markdown_table(["metric", "docs/eye2heart-model.md §7", "this model",
                               "relative difference"], rows))
    for label, variant in sets:
        runs = results[label]
        metrics = runs[(15.0, 1.0)].metrics
        out += ["", f"## {label}: validation", "",
                f"The paper's validation tables (`tab:Heart_Values`, `tab:data:global`) with "
                f"this model's values for the {label} set.", "",
                _validation_markdown(metrics), "",
                f"## {label}: scenarios", "",
                "docs/eye2heart-model.md §9: A raises IOP, B multiplies E_LS by 1, 0.9, 0.7, 0.5 "
                "(the paper's 'LV compliance reduced by 0, 10, 30, 50 %'), C combines them.",
                "", "Trends:", "", _trend_lines(runs), ""]
        for name in ("A", "B", "C"):
            out += [_scenario_markdown(name, runs), ""]
    ev = evidence
    base_rv = base["RV_SV"]
    h1 = results[sets[-1][0]][(15.0, 1.0)].metrics
    out += [
        "## Why the numbers differ", "",
        '<a id="why-transient"></a>',
        "### transient", "",
        published.REASONS["transient"], "",
        f"The first beats from the paper's initial state (Table 1, default set) show it: "
        f"over the first {ev['beats']} beats the aortic pressure spans "
        f"{ev['DP']:.1f} .. {ev['SP']:.1f} mmHg (the paper's scenario tables: 69 .. 128), "
        f"the LV starts at {ev['V_LV0']:.2f} ml (the paper's EDV: 112.76), and in the first "
        f"beat the LV ejects {ev['SV_LV1']:.2f} ml while the RV ejects {ev['SV_RV1']:.2f} ml "
        f"and the mean CRA and CRV flows are {ev['CRA1']:.2f} and {ev['CRV1']:.2f} µl/min. "
        f"At the periodic state the LV and RV stroke volumes are {base['SV']:.2f} and "
        f"{base_rv:.2f} ml, and the CRA and CRV mean flows {base['CRA_mean']:.2f} and "
        f"{base['CRV_mean']:.2f} µl/min.",
        "",
        '<a id="why-retina"></a>',
        "### retina", "",
        published.REASONS["retina"], "",
        '<a id="why-pulsatility"></a>',
        "### pulsatility", "",
        published.REASONS["pulsatility"], "",
        f"In the first beat from the initial state (default set) the CRA flow runs from "
        f"{ev['CRA1_min']:.1f} to {ev['CRA1_peak']:.1f} µl/min; at the periodic state from "
        f"{base['CRA_min']:.1f} to {base['CRA_peak']:.1f} (default) and "
        f"{h1['CRA_min']:.1f} to {h1['CRA_peak']:.1f} ({sets[-1][0]}).",
        "",
        '<a id="why-elastance"></a>',
        "### elastance", "",
        published.REASONS["elastance"], "",
        "## Inconsistencies in the paper", "",
        "- Scenario A: the text says CRV blood flow *increases* with IOP; the paper's own "
        "table `tab:res:A` shows it falling from 43.5 to 23.3 µl/min.",
        "- The paper's CRA and CRV mean flows differ (46.56 and 43.47 µl/min at baseline; "
        "43.6 and 40.5 at IOP 20), and its LV and RV stroke volumes differ (70.18, 71.45 ml): "
        "both must be equal at a periodic state.",
        "- The text says R_body was changed from 6.75e-2 to 6.93e-2 mmHg s/ml; Table 2 gives "
        "R_body = 1.0 and R_aorta,2 = 6.93e-2 (docs/eye2heart-model.md §4: the value belongs "
        "to R_aorta2).",
        "- docs/eye2heart-model.md §8 calls H1's R_crvout1 = R_crvout2 = 8165.8035 'the same "
        "total as printed'; the paper prints R_crv,out,1 = R_crv,out,2 = 16331.607, so H1's sum "
        "(16331.607) is half the printed sum, equal to one printed segment.",
        "",
    ]
    return "\n".join(out)
