"""Eye2Heart built from parts, beyond the paper: both eyes and a four-chamber heart.

The paper's future work asks for both eyes and four chambers. Both are netlists composed of
the parts in ``circuits/lib/`` (docs/subcircuits.md): ``eye2heart_bilateral.yaml`` (two
ophthalmic branches, eyes ``left_eye`` and ``right_eye``) and ``eye2heart_4chamber.yaml``
(Korakianitis & Shi atria). This module reports them beside the one-eye model: the
cardiovascular metrics of the three at baseline, the two eyes' flows, the unilateral
scenario (one eye's IOP from 15 to 30 mmHg, the other at 15, as in unilateral glaucoma,
also ``unilateral_glaucoma.yaml``), the atrial metrics, and the four-chamber Wiggers diagram
with the atrial kick. ``python -m e2h_netlist.studies.eye2heart.composed`` writes
docs/composed.md.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ... import plots
from ...cli import run_guarded
from ...compiler import compile as compile_model
from ...metrics import (UL_PER_MIN, MetricSet, Quantity, compute, mean_pressure,
                        window_flow_fraction)
from ...packaged import circuit
from .model import CRA, CRV, METRICS
from .scenarios import IOP_VALUES

NETLISTS = {"one": "eye2heart.yaml", "two": "eye2heart_bilateral.yaml",
            "four": "eye2heart_4chamber.yaml"}  # shipped netlists, by role
EYES = ("left_eye", "right_eye")

CARDIO = MetricSet(ventricles=METRICS.ventricles,
                   means={"P_vc": Quantity("P", "vc"), "P_aorta": Quantity("P", "aorta")},
                   maxima={"SP": Quantity("P", "aorta")}, minima={"DP": Quantity("P", "aorta")})
CARDIO_ROWS = (("SP", "mmHg"), ("DP", "mmHg"), ("P_aorta", "mmHg"), ("P_vc", "mmHg"),
               ("EDV", "ml"), ("ESV", "ml"), ("SV", "ml"), ("CO", "l/min"), ("EF", "%"),
               ("RV_EDV", "ml"), ("RV_ESV", "ml"), ("RV_SV", "ml"), ("RV_EF", "%"))


def eye_flows(prefix: str = "") -> MetricSet:
    """CRA and CRV mean flows (µl/min) of one eye: ``prefix`` "" for the one-eye model,
    "left_eye." for an eye of the bilateral model."""
    return MetricSet(means={"CRA": Quantity("Q", prefix + CRA, UL_PER_MIN),
                            "CRV": Quantity("Q", prefix + CRV, UL_PER_MIN)})


def atrial_metrics(beat: Any, model: Any) -> dict[str, float]:
    """Atrial volumes and pressures over the beat, and each atrium's contribution to its
    ventricle's filling: the atrioventricular valve's flow during the atrial pulse over its
    flow in the beat (T_pwb, T_pww and HR are the four-chamber netlist's parameters)."""
    p = model.parameters
    period = 60.0 / p["HR"]
    start, width = p["T_pwb"] * period, p["T_pww"] * period
    out = {}
    for atrium, node, valve in (("LA", "la", "mitral_valve"), ("RA", "ra", "tricuspid_valve")):
        volume = beat.V[atrium]
        out[f"{atrium}_Vmax"] = float(volume.max())
        out[f"{atrium}_Vmin"] = float(volume.min())
        out[f"{atrium}_P"] = mean_pressure(beat, node)
        out[f"{atrium}_contribution"] = 100 * window_flow_fraction(beat, valve, start, width,
                                                                   period)
    return out


def compute_all(tol: float = 1e-6, backend: str = "c",
                netlists: dict[str, str | Path] | None = None) -> dict[str, Any]:
    """Every number of the report (and the four-chamber beat and model, for the figure);
    ``netlists`` maps "one", "two", "four" to netlist paths (default: the shipped ones)."""
    given = netlists or {}
    paths = {k: given[k] if k in given else circuit(v) for k, v in NETLISTS.items()}
    one, two, four = (compile_model(paths[k], backend=backend) for k in ("one", "two", "four"))
    beats = {"one": one.periodic_steady_state(tol=tol), "two": two.periodic_steady_state(tol=tol),
             "four": four.periodic_steady_state(tol=tol)}
    models = {"one": one, "two": two, "four": four}
    cardio = {k: compute(beats[k], models[k], CARDIO) for k in beats}
    eyes = {"one-eye model": compute(beats["one"], one, eye_flows())}
    for eye in EYES:
        eyes[f"both eyes: {eye}"] = compute(beats["two"], two, eye_flows(eye + "."))
    eyes["four chambers"] = compute(beats["four"], four, eye_flows())
    unilateral = []
    for iop in IOP_VALUES:
        b2 = two.periodic_steady_state(params={"IOP_left": iop, "IOP_right": 15.0}, tol=tol)
        b1 = one.periodic_steady_state(params={"IOP": iop}, tol=tol)
        row = {"IOP_left": iop, "P_aorta": compute(b2, two, CARDIO)["P_aorta"]}
        for eye in EYES:
            for key, value in compute(b2, two, eye_flows(eye + ".")).items():
                row[f"{eye}.{key}"] = value
        for key, value in compute(b1, one, eye_flows()).items():
            row[f"one.{key}"] = value
        unilateral.append(row)
    return {"cardio": cardio, "eyes": eyes, "unilateral": unilateral,
            "atria": atrial_metrics(beats["four"], four), "four_beat": beats["four"],
            "four_model": four, "beats": {k: b.beats for k, b in beats.items()}}


def wiggers_four_chamber(beat: Any, model: Any, path: str | Path) -> Path:
    """The four-chamber Wiggers diagram: the atrial pressures and volumes show the kick."""
    valves = {"aortic valve": "aortic_valve", "mitral valve": "mitral_valve"}
    plots.wiggers(beat, path, {"left ventricle, P(lv)": "P[lv]", "aorta, P(aorta)": "P[aorta]",
                               "left atrium, P(la)": "P[la]", "right atrium, P(ra)": "P[ra]"},
                  volumes={"LV volume, V(LV)": "V[LV]", "LA volume, V(LA)": "V[LA]"},
                  events=plots.valve_events(beat, model, valves),
                  time_label="time from the start of ventricular systole (s)",
                  title="Four-chamber Eye2Heart: Wiggers diagram, periodic steady state")
    return Path(path)


def markdown(numbers: dict[str, Any], figure: str | None = None) -> str:
    """docs/composed.md from :func:`compute_all`'s numbers."""
    c, beats = numbers["cardio"], numbers["beats"]
    out = ["# Eye2Heart from parts: both eyes and four chambers", "",
           "Generated by `python -m e2h_netlist.studies.eye2heart.composed` (do not edit by "
           "hand). The netlists are `circuits/eye2heart.yaml` (one eye), "
           "`circuits/eye2heart_bilateral.yaml` (both eyes) and `circuits/eye2heart_4chamber.yaml` "
           "(four chambers), all composed of the parts in `circuits/lib/` (docs/subcircuits.md). "
           "Every value is over one beat at the periodic steady state "
           f"(after {beats['one']}, {beats['two']} and {beats['four']} beats).", "",
           "## Cardiovascular metrics at baseline", "",
           "Two eyes draw twice the ocular flow from the aorta, about 1 % of the cardiac "
           "output, so the systemic values move by a fraction of a percent; the atria add "
           "their kick to ventricular filling (and 90 ml of blood, lib/heart4.yaml). `P_vc` is "
           "the vena cava pressure, the right atrial pressure of the two-chamber models.", "",
           "| metric | unit | one eye | both eyes | four chambers |", "|---|---|---|---|---|"]
    for key, unit in CARDIO_ROWS:
        out.append(f"| {key} | {unit} | {c['one'][key]:.2f} | {c['two'][key]:.2f} | "
                   f"{c['four'][key]:.2f} |")
    out += ["", "## Retinal flows at baseline (µl/min)", "",
            "| model | CRA mean | CRV mean |", "|---|---|---|"]
    for label, flows in numbers["eyes"].items():
        out.append(f"| {label} | {flows['CRA']:.3f} | {flows['CRV']:.3f} |")
    out += ["", "## Unilateral glaucoma: the left eye's IOP raised, the right at 15 mmHg", "",
            "Scenario A of docs/eye2heart-model.md §9 in one eye (the study file "
            "`e2h_netlist/studies/eye2heart/unilateral_glaucoma.yaml`), beside the one-eye "
            "model at the same IOP. Flows in µl/min.", "",
            "| IOP left (mmHg) | left CRA | left CRV | one-eye CRA | one-eye CRV | right CRA | "
            "right CRV | mean aortic P (mmHg) |", "|---|---|---|---|---|---|---|---|"]
    for r in numbers["unilateral"]:
        out.append(f"| {r['IOP_left']:g} | {r['left_eye.CRA']:.3f} | {r['left_eye.CRV']:.3f} | "
                   f"{r['one.CRA']:.3f} | {r['one.CRV']:.3f} | {r['right_eye.CRA']:.5f} | "
                   f"{r['right_eye.CRV']:.5f} | {r['P_aorta']:.4f} |")
    first, last = numbers["unilateral"][0], numbers["unilateral"][-1]

    def change(key):
        return 100 * (last[key] / first[key] - 1)
    out += ["", f"From {first['IOP_left']:g} to {last['IOP_left']:g} mmHg the left CRA flow "
            f"changes by {change('left_eye.CRA'):+.2f} % (one-eye model: {change('one.CRA'):+.2f} "
            f"%), the right CRA flow by {change('right_eye.CRA'):+.5f} %, the mean aortic "
            f"pressure by {change('P_aorta'):+.5f} %.", "",
            "## Four chambers: the atria", "",
            "Atrial contribution: the atrioventricular valve's flow during the atrial pulse "
            "(from T_pwb·Tc for T_pww·Tc) over its flow in the beat; typically 20-30 % for the "
            "left ventricle at rest.", "",
            "| atrium | V max (ml) | V min (ml) | mean P (mmHg) | contribution to filling (%) |",
            "|---|---|---|---|---|"]
    a = numbers["atria"]
    for atrium in ("LA", "RA"):
        out.append(f"| {atrium} | {a[atrium + '_Vmax']:.2f} | {a[atrium + '_Vmin']:.2f} | "
                   f"{a[atrium + '_P']:.2f} | {a[atrium + '_contribution']:.1f} |")
    if figure:
        out += ["", f"The Wiggers diagram (`{figure}`) shows the atrial kick: just before "
                "ventricular systole the atrial pressures rise, the LA volume falls and the LV "
                "volume rises to its end-diastolic value."]
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m e2h_netlist.studies.eye2heart.composed",
        description="Write docs/composed.md: the two-eye and four-chamber Eye2Heart beside the "
                    "one-eye model, and the four-chamber Wiggers diagram.")
    parser.add_argument("-o", "--output", default="docs/composed.md")
    parser.add_argument("--figure", default="out/composed/wiggers_4chamber.png",
                        help="the four-chamber Wiggers diagram (default %(default)s)")
    parser.add_argument("--circuits", help="a folder holding the three netlists (default: "
                        "the shipped ones)")
    parser.add_argument("--tol", type=float, default=1e-6)
    parser.add_argument("--backend", choices=("numpy", "c"), default="c")
    args = parser.parse_args(argv)

    def run():
        netlists = None if args.circuits is None else \
            {k: Path(args.circuits) / v for k, v in NETLISTS.items()}
        numbers = compute_all(args.tol, args.backend, netlists)
        figure = Path(args.figure)
        figure.parent.mkdir(parents=True, exist_ok=True)
        wiggers_four_chamber(numbers["four_beat"], numbers["four_model"], figure)
        path = Path(args.output)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(markdown(numbers, args.figure), encoding="utf-8")
        print(f"wrote {path} and {figure}")

    return run_guarded(run)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
