"""Sensitivity indices from a study's table, by SALib's analysers; and what was left out.

Sobol' indices (first, total and optionally second order, with bootstrap confidence
intervals) come from ``SALib.analyze.sobol`` and Morris elementary effects (mu*, its
confidence interval, sigma) from ``SALib.analyze.morris``. Both need the whole design:
a Saltelli block (the rows of one base sample: A, the D mixed rows, B) or a Morris
trajectory is useful only complete. A failed run is never imputed (a mean or a neighbour
put in its place biases the indices): by default an incomplete design is refused, with the
count of failed and missing runs; with ``allow_incomplete`` the incomplete blocks are
dropped whole and the indices computed from the complete ones, which the report says.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..errors import Issue, NetlistError
from .sampling import Design, problem
from .spec import Study


@dataclass
class Completeness:
    """How much of the design the table holds."""

    total: int
    ok: int
    failed: int
    missing: int
    blocks: int = 0  # analysis blocks in the design (Saltelli blocks, trajectories)
    complete_blocks: int = 0
    failures: dict[str, int] = field(default_factory=dict)  # reason -> count

    @property
    def complete(self) -> bool:
        return self.ok == self.total


def completeness(design: Design, table: pd.DataFrame) -> Completeness:
    ok_runs = set(table.loc[table["status"] == "ok", "run"])
    failed = table[table["status"] != "ok"]
    total = len(design)
    group = design.group
    blocks = total // group
    complete = sum(all(r in ok_runs for r in range(b * group, (b + 1) * group))
                   for b in range(blocks))
    reasons = failed["reason"].value_counts().to_dict() if len(failed) else {}
    return Completeness(total, len(ok_runs), len(failed), total - len(table), blocks, complete,
                        reasons)


def _outputs_matrix(study: Study, design: Design, table: pd.DataFrame, keep_blocks):
    rows = np.concatenate([np.arange(b * design.group, (b + 1) * design.group)
                           for b in keep_blocks]) if len(keep_blocks) else np.array([], int)
    indexed = table.set_index("run")
    return rows, {name: indexed.loc[rows, name].to_numpy(dtype=float)
                  for name in study.outputs}


def indices(study: Study, design: Design, table: pd.DataFrame,
            allow_incomplete: bool = False) -> tuple[pd.DataFrame, Completeness]:
    """The sensitivity indices of every output to every parameter (docs/studies.md):
    columns output, parameter, S1, S1_conf, ST, ST_conf (Sobol'; S2 and S2_conf with
    second_order, the interaction with the other parameter in column ``with``) or mu_star,
    mu_star_conf, sigma (and mu) for Morris. Raises NetlistError for an incomplete design
    unless ``allow_incomplete``."""
    done = completeness(design, table)
    if not done.complete and not allow_incomplete:
        raise NetlistError(Issue(refusal(done), study.file, code="study-incomplete"))
    ok_runs = set(table.loc[table["status"] == "ok", "run"])
    keep = [b for b in range(done.blocks)
            if all(r in ok_runs for r in range(b * design.group, (b + 1) * design.group))]
    if not keep:
        raise NetlistError(Issue("no complete block of the design to analyse: "
                                 + refusal(done), study.file, code="study-incomplete"))
    rows, outputs = _outputs_matrix(study, design, table, keep)
    prob = problem(study)
    opts = study.method.options
    frames = []
    for name, y in outputs.items():
        if study.method.kind == "sobol":
            frames.append(_sobol(prob, name, y, opts))
        else:
            frames.append(_morris(prob, name, design.unit[rows], y, opts))
    return pd.concat(frames, ignore_index=True), done


def _sobol(prob, name, y, opts) -> pd.DataFrame:
    from SALib.analyze import sobol

    second = opts["second_order"]
    res = sobol.analyze(prob, y, calc_second_order=second, num_resamples=opts["resamples"],
                        conf_level=opts["conf_level"], seed=opts["seed"])
    frame = pd.DataFrame({"output": name, "parameter": prob["names"],
                          "S1": res["S1"], "S1_conf": res["S1_conf"],
                          "ST": res["ST"], "ST_conf": res["ST_conf"]})
    if second:
        names = prob["names"]
        pairs = [(names[i], names[j], res["S2"][i, j], res["S2_conf"][i, j])
                 for i in range(len(names)) for j in range(i + 1, len(names))]
        s2 = pd.DataFrame(pairs, columns=["parameter", "with", "S2", "S2_conf"])
        s2.insert(0, "output", name)
        frame = pd.concat([frame, s2], ignore_index=True)
    return frame


def _morris(prob, name, x, y, opts) -> pd.DataFrame:
    from SALib.analyze import morris

    res = morris.analyze(prob, x, y, num_resamples=opts["resamples"],
                         conf_level=opts["conf_level"], num_levels=opts["levels"],
                         seed=opts["seed"])
    return pd.DataFrame({"output": name, "parameter": prob["names"],
                         "mu_star": np.asarray(res["mu_star"], dtype=float),
                         "mu_star_conf": np.asarray(res["mu_star_conf"], dtype=float),
                         "sigma": np.asarray(res["sigma"], dtype=float),
                         "mu": np.asarray(res["mu"], dtype=float)})


def refusal(done: Completeness) -> str:
    parts = []
    if done.failed:
        parts.append(f"{done.failed} run(s) failed")
    if done.missing:
        parts.append(f"{done.missing} run(s) not run yet")
    return (f"the design is incomplete ({', '.join(parts)} of {done.total}; "
            f"{done.complete_blocks} of {done.blocks} blocks complete): sensitivity indices "
            "are not computed from it (nothing is imputed). Resume the study to finish it, or "
            "allow an incomplete design (--allow-incomplete) to analyse the complete blocks "
            "only")


def summary(study: Study, table: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard deviation, standard error and quantiles of each output over the runs
    that succeeded (Monte Carlo, Latin hypercube, any design)."""
    ok = table[table["status"] == "ok"]
    rows = []
    for name in study.outputs:
        y = ok[name].to_numpy(dtype=float)
        n = len(y)
        rows.append({"output": name, "runs": n,
                     "mean": float(np.mean(y)) if n else np.nan,
                     "sd": float(np.std(y, ddof=1)) if n > 1 else np.nan,
                     "sem": float(np.std(y, ddof=1) / np.sqrt(n)) if n > 1 else np.nan,
                     "p5": float(np.quantile(y, 0.05)) if n else np.nan,
                     "median": float(np.median(y)) if n else np.nan,
                     "p95": float(np.quantile(y, 0.95)) if n else np.nan})
    return pd.DataFrame(rows)
