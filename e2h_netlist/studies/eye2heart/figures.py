"""The Eye2Heart figures: the generic plots of :mod:`e2h_netlist.plots`, called with this
circuit's names (its ventricles, valves, aorta, atria, and the retinal flows).
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ... import plots
from ...metrics import UL_PER_MIN
from ...runs import Run
from . import paper
from .model import CRA, CRV
from .scenarios import E_LS_FACTORS, IOP_VALUES, Point, factor_label

TIME = "time from the start of systole (s)"
VALVES = {"aortic valve": "aortic_valve", "mitral valve": "mitral_valve"}  # marked on Wiggers
WIGGERS_PRESSURES = {
    "left ventricle, P(lv)": "P[lv]",
    "aorta, P(aorta)": "P[aorta]",
    "left atrium: pulmonary veins, P(pv)": "P[pv]",
    "right atrium: vena cava, P(vc)": "P[vc]",
}
WIGGERS_VOLUMES = {"LV volume, V(LV)": "V[LV]"}
LOOPS = {"Left ventricle": ("V[LV]", "P[lv]"), "Right ventricle": ("V[RV]", "P[rv]")}
RETINAL_FLOWS = {f"CRV flow, Q({CRV})": f"Q[{CRV}]", f"CRA flow, Q({CRA})": f"Q[{CRA}]"}


def validation_figures(beat: Any, model: Any, outdir: str | Path, suffix: str = ""
                       ) -> list[Path]:
    """The Wiggers diagram, the PV loops and the CRA/CRV flows of one periodic beat."""
    outdir = Path(outdir)
    what = f" ({suffix})" if suffix else ""
    paths = [outdir / "wiggers.png", outdir / "pv_loops.png", outdir / "cra_crv_flow.png"]
    plots.wiggers(beat, paths[0], WIGGERS_PRESSURES, volumes=WIGGERS_VOLUMES,
                  events=plots.valve_events(beat, model, VALVES), time_label=TIME,
                  title=f"Eye2Heart Wiggers diagram, periodic steady state{what}")
    plots.pv_loops(beat, paths[1], LOOPS,
                   title=f"Eye2Heart pressure-volume loops, periodic steady state{what}")
    plots.waveforms(beat, paths[2], RETINAL_FLOWS, ylabel="blood flow (µl/min)",
                    title=f"Eye2Heart CRA and CRV blood flow{what}", scale=UL_PER_MIN,
                    unit="µl/min", means=True, time_label=TIME)
    return paths


def scenario_figures(runs: Mapping[Point, Run], outdir: str | Path, suffix: str = ""
                     ) -> list[Path]:
    """Mean retinal flows against IOP for each E_LS factor (the paper's beside them), the LV
    loops for each E_LS factor, and the CRV flow over a beat at each IOP."""
    outdir = Path(outdir)
    what = f" ({suffix})" if suffix else ""
    paths = [outdir / "flow_vs_iop.png", outdir / "pv_loops_by_E_LS.png",
             outdir / "crv_flow_by_iop.png"]
    factors = [f for f in E_LS_FACTORS if any(k[1] == f for k in runs)]
    iops = [v for v in IOP_VALUES if any(k[0] == v for k in runs)]
    series, published = {}, {}
    for factor in factors:
        keys = [(iop, factor) for iop in iops if (iop, factor) in runs]
        label = f"x {factor:g} (LVc {factor_label(factor)})"
        series[label] = ([k[0] for k in keys],
                         {"CRA": [runs[k].metrics["CRA_mean"] for k in keys],
                          "CRV": [runs[k].metrics["CRV_mean"] for k in keys]})
        i = E_LS_FACTORS.index(factor)
        cols = [IOP_VALUES.index(k[0]) for k in keys]
        published[label] = ([k[0] for k in keys],
                            {"CRA": [paper.PAPER_C["CRA_mean"][i][j] for j in cols],
                             "CRV": [paper.PAPER_C["CRV_mean"][i][j] for j in cols]})
    plots.sweep(series, paths[0], "intraocular pressure, IOP (mmHg)",
                {"CRA": "CRA mean blood flow (µl/min)", "CRV": "CRV mean blood flow (µl/min)"},
                title=f"Mean CRA and CRV blood flow against IOP, for each E_LS factor{what}",
                reference=published, label_prefix="this model, E_LS ",
                reference_prefix="paper, E_LS ")
    iop_pv = 15.0 if any(k[0] == 15.0 for k in runs) else iops[0]
    loops = {f"E_LS x {f:g} (LVc {factor_label(f)})": runs[(iop_pv, f)].trace
             for f in factors if (iop_pv, f) in runs}
    plots.pv_loops_by_run(
        loops, paths[1], "V[LV]", "P[lv]",
        title=f"LV pressure-volume loops for each E_LS factor, IOP {iop_pv:g} mmHg{what}")
    factor_crv = 1.0 if any(k[1] == 1.0 for k in runs) else factors[0]
    waves = {f"IOP {v:g} mmHg": runs[(v, factor_crv)].trace for v in iops
             if (v, factor_crv) in runs}
    plots.waveforms_by_run(
        waves, paths[2], f"Q[{CRV}]", ylabel=f"CRV blood flow, Q({CRV}) (µl/min)",
        title=f"CRV blood flow over a beat at each IOP, E_LS x {factor_crv:g}{what}",
        scale=UL_PER_MIN, unit="µl/min", time_label=TIME)
    return paths
