"""The design of a study: which parameter values each run gets, from SALib's samplers.

Every method samples the unit hypercube (SALib's Sobol' and Morris samplers, its Latin
hypercube, numpy's generator for plain Monte Carlo, itertools for grids) and each column is
then mapped through its parameter's inverse CDF (:meth:`Distribution.ppf`): one mapping for
every distribution and every method, truncation included, so that SALib's samplers keep
their structure (the Saltelli blocks of a Sobol' design, the one-at-a-time steps of a Morris
trajectory) in the units that the analysers expect.

A design is a pure function of the study (the seed is part of it): a resumed study
recomputes the same design and knows each row by its index.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .spec import Study


@dataclass
class Design:
    """The runs of a study: ``unit`` (runs x parameters, in [0, 1]) and ``values`` (the
    same in parameter units), columns in the order of ``names``. ``group``: how many
    consecutive rows belong together in the analysis (a Saltelli block, a Morris
    trajectory; 1 otherwise)."""

    names: list[str]
    unit: np.ndarray
    values: np.ndarray
    group: int = 1

    def __len__(self) -> int:
        return len(self.values)

    def params(self, i: int) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.values[i])}


def problem(study: Study) -> dict:
    """SALib's description of the inputs: the unit hypercube (values are mapped after)."""
    names = list(study.parameters)
    return {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}


def _unit_sample(study: Study) -> tuple[np.ndarray, int]:
    method, opts = study.method.kind, study.method.options
    prob = problem(study)
    d = prob["num_vars"]
    if method == "sobol":
        from SALib.sample import sobol

        second = opts["second_order"]
        unit = sobol.sample(prob, opts["N"], calc_second_order=second, seed=opts["seed"])
        return unit, (2 * d + 2) if second else (d + 2)
    if method == "morris":
        from SALib.sample import morris

        unit = morris.sample(prob, opts["trajectories"], num_levels=opts["levels"],
                             seed=opts["seed"])
        return unit, d + 1
    if method == "latin_hypercube" or (method == "monte_carlo" and opts["latin"]):
        from SALib.sample import latin

        return latin.sample(prob, opts["n"], seed=opts["seed"]), 1
    if method == "monte_carlo":
        return np.random.default_rng(opts["seed"]).random((opts["n"], d)), 1
    raise AssertionError(method)


def design(study: Study) -> Design:
    """Every run of the study, in a fixed order."""
    names = list(study.parameters)
    if study.method.kind == "grid":
        columns = [study.parameters[n].args for n in names]
        values = np.array(list(itertools.product(*columns)), dtype=float).reshape(-1, len(names))
        counts = [len(c) for c in columns]
        index = np.array(list(itertools.product(*[range(k) for k in counts])), dtype=float)
        unit = (index + 0.5) / np.maximum(counts, 1) if len(names) else index
        return Design(names, unit.reshape(-1, len(names)), values, 1)
    unit, group = _unit_sample(study)
    quantiles = unit.copy()
    if study.method.kind == "morris":
        # Morris levels include 0 and 1, the ends of an unbounded distribution: those
        # parameters take the levels at the middles of equally likely cells instead
        levels = study.method.options["levels"]
        for j, n in enumerate(names):
            if study.parameters[n].unbounded:
                quantiles[:, j] = (unit[:, j] * (levels - 1) + 0.5) / levels
    values = np.column_stack([study.parameters[n].ppf(quantiles[:, j])
                              for j, n in enumerate(names)])
    return Design(names, unit, values, group)
