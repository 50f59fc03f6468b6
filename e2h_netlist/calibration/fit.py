"""``e2h.calibrate``: weighted least squares over periodic steady states.

The residual of a target is (model - measured) / sd: an output over one beat at the
periodic steady state of its condition, a free parameter itself (a direct measurement),
or every sample of a waveform after aligning the beat. scipy's ``least_squares``
(trust-region reflective, so bounds hold at every trial point) minimises their sum of
squares over the free parameters in fitted coordinates z: the logarithm of a ``log:``
parameter, otherwise the value in units of its start, so that a step in z is a relative
change for every parameter.

Every evaluation converges to its own periodic state (the solver's ``tol``); only its
start is borrowed. A trial point starts each condition from the periodic state of the
last accepted iterate, moved along the state's sensitivity to the parameters that the
last Jacobian measured (a first-order prediction, so that few beats remain); the
Jacobian's finite-difference points start from the iterate's own periodic states, moved
likewise. A start from which the periodic state cannot be found is tried again from the
iterate's state, then from the netlist's initial state, and every failure is kept. None
of this changes a value: the states are converged, so the warm start only saves beats
(docs/calibration.md shows it does not bias the fit, which reusing one warmed-up state
without converging would).

The finite-difference step h (in z, relative) and the tolerance are chosen together: a
forward difference has a truncation error of order h times the curvature and a noise of
order 2 * (output error) / h, and a periodic state converged to ``tol`` carries an output
error of order tol; tol = h * 1e-6 keeps the noise a million times below the derivative
and the truncation (about h / 2 relative) dominates: 5e-4 at the default h = 1e-3, which
moves the covariance by about 1e-3 relative and the fitted values not at all (they are
where the residuals are smallest, found from values, not from derivatives).

At the optimum, the covariance of z is (J^T J)^-1 from the weighted Jacobian (the sds
are taken as given: no rescaling by the residuals, whose size is tested instead);
parameter intervals are z +- 1.96 sd mapped back (asymmetric for log parameters). The
singular values of the Jacobian in relative coordinates say which combinations of the
parameters the data determine: a combination whose sd exceeds ``max_sd`` (or whose
singular value is numerically zero) is named in a warning, as a weighted sum of relative
changes of named parameters.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np
import pandas as pd
from scipy import stats
from scipy.optimize import least_squares

from ..errors import Issue, NetlistError
from ..netlist import load as load_netlist
from ..study import engine
from ..study.engine import WorkerSpec
from . import evaluate, report as reports, variant, waveform
from . import spec as specs
from .evaluate import Job, Solution

Z95 = float(stats.norm.ppf(0.975))
STATE = "state.json"
RANK_RCOND = 1e-9  # singular values below this times the largest: numerically zero
CHI2_P = 0.01  # residuals larger than the sds allow at this level are warned about
# Early iterates (far from the optimum) run at a looser tolerance, LOOSE_FACTOR times the
# calibration's (at most LOOSE_MAX): their errors stay far below the distance still to go.
# The first iterate that improves the cost by less than SWITCH_FRACTION of it (or by less
# than SWITCH_COST, a chi-square of 1) switches to the calibration's tol for good, and the
# fit ends only there: the optimum, its residuals and its Jacobian are all at that tol.
LOOSE_FACTOR = 100.0
LOOSE_MAX = 1e-5
SWITCH_FRACTION = 0.1
SWITCH_COST = 0.5


class _Settled(Exception):
    """Raised from the Jacobian: the chi-square stopped improving (``chi2_tol``)."""

    def __init__(self, z: np.ndarray, J: np.ndarray):
        super().__init__("settled")
        self.z, self.J = z, J


class CalibrationFailed(NetlistError):
    """A fit that could not proceed: a start without a periodic state, a Jacobian point
    that fails in both directions. ``result`` holds what was found up to there (or None)."""

    def __init__(self, message: str, file: str | None = None, result=None):
        super().__init__(Issue(message, file, code="calibration-failed"))
        self.result = result


# --- coordinates -------------------------------------------------------------------------

class Coordinates:
    """Free parameters <-> fitted coordinates z (log, or units of the start)."""

    def __init__(self, free: dict[str, specs.Free], start: dict[str, float]):
        self.free = free
        self.names = list(free)
        self.log = np.array([free[n].log for n in self.names], dtype=bool)
        unit = []
        for n in self.names:
            lo, hi = free[n].bounds
            width = hi - lo if math.isfinite(hi - lo) else 0.0
            unit.append(1.0 if free[n].log else (abs(start[n]) or width or 1.0))
        self.unit = np.array(unit)
        # z is 1 at the start in every coordinate: scipy's first trust radius is |z0|, which
        # would be nothing for a start at 0 (a log parameter starting at 1, a bound at 0)
        self.offset = np.zeros(len(self.names))
        self.offset = 1.0 - self.z(np.array([start[n] for n in self.names]))
        self.lb = self.z(np.array([free[n].bounds[0] for n in self.names]))
        self.ub = self.z(np.array([free[n].bounds[1] for n in self.names]))

    def z(self, theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta, dtype=float)
        with np.errstate(divide="ignore"):
            raw = np.where(self.log, np.log(np.where(self.log, theta, 1.0)), theta / self.unit)
        return raw + self.offset

    def theta(self, z: np.ndarray) -> np.ndarray:
        raw = np.asarray(z, dtype=float) - self.offset
        with np.errstate(over="ignore"):  # an infinite interval end stays infinite
            return np.where(self.log, np.exp(np.where(self.log, raw, 0.0)), raw * self.unit)

    def dtheta_dz(self, z: np.ndarray) -> np.ndarray:
        return np.where(self.log, self.theta(z), self.unit)

    def values(self, z: np.ndarray) -> dict[str, float]:
        return dict(zip(self.names, (float(v) for v in self.theta(z))))

    def overrides(self, z: np.ndarray) -> dict[str, float]:
        """The netlist parameters the point sets (a free parameter's ``sets`` each)."""
        out = {}
        for name, value in self.values(z).items():
            for pname in self.free[name].sets:
                out[pname] = value
        return out


# --- the problem ---------------------------------------------------------------------------

@dataclass
class Anchor:
    """A condition's periodic state at the current iterate and its sensitivity to z."""

    state: np.ndarray | None = None
    sensitivity: np.ndarray | None = None  # (states, free)


@dataclass
class Point:
    residuals: np.ndarray
    solutions: list[Solution | None]
    fitted: dict = field(default_factory=dict)  # per target: value, or waveform arrays


class Problem:
    """The residual function and its Jacobian, with the warm starts and the bookkeeping."""

    def __init__(self, cal: specs.Calibration, coords: Coordinates, evaluator: evaluate.Evaluator,
                 anchors: list[Anchor], progress: Callable[[str], None] | None):
        self.cal, self.coords, self.evaluator = cal, coords, evaluator
        self.conditions = cal.conditions
        self.index = {c: i for i, c in enumerate(self.conditions)}
        self.outputs = [tuple(t.output for t in cal.targets
                              if t.output is not None and t.conditions == c)
                        for c in self.conditions]
        self.waves = [tuple(sorted({(t.waveform.kind, t.waveform.target, t.waveform.scale)
                                    for t in cal.targets
                                    if t.waveform is not None and t.conditions == c}))
                      for c in self.conditions]
        self.anchors = anchors
        self.anchor_z: np.ndarray | None = None
        self.cache: dict[bytes, Point] = {}  # by z and tolerance
        self.fine: WorkerSpec | None = None  # the calibration's tol, while a looser one runs
        self.failures: list[dict] = []
        self.beats_by: dict[str, list[int]] = {}  # "start", "trial", "jacobian" -> beats
        self.history: list[dict] = []
        self.trials = 0
        self.progress = progress
        self.on_iterate: Callable[[], None] | None = None
        self.started = time.perf_counter()

    # --- evaluations -------------------------------------------------------------------
    def job(self, c: int, z: np.ndarray, y0: np.ndarray | None) -> Job:
        params = dict(self.conditions[c])
        params.update(self.coords.overrides(z))
        return Job(c, tuple(params.items()), None if y0 is None else tuple(map(float, y0)),
                   self.outputs[c], self.waves[c])

    def solve(self, requests: list[tuple[int, np.ndarray, np.ndarray | None, str]]
              ) -> list[Solution]:
        """Evaluate (condition, z, start, what) requests together; a failure is tried again
        from the iterate's periodic state, then from the netlist's initial state."""
        results: list[Solution | None] = [None] * len(requests)
        todo = [(i, y0, 0 if y0 is not None else 2) for i, (_, _, y0, _) in enumerate(requests)]
        while todo:
            sols = self.evaluator.run([self.job(requests[i][0], requests[i][1], y0)
                                       for i, y0, _ in todo])
            again = []
            for (i, y0, tries), sol in zip(todo, sols):
                results[i] = sol
                kind = requests[i][3].split()[0]
                self.beats_by.setdefault(kind, []).append(sol.beats)
                if sol.ok:
                    continue
                c, z, _, what = requests[i]
                start = ("a predicted state", "the iterate's periodic state",
                         "the netlist's initial state")[tries]
                self.failures.append({
                    "what": what, "condition": specs.describe_conditions(self.conditions[c]),
                    "values": self.coords.values(z), "start": start, "reason": sol.reason})
                anchor = self.anchors[c].state
                if tries == 0 and anchor is not None and y0 is not anchor:
                    again.append((i, anchor, 1))
                elif tries < 2:
                    again.append((i, None, 2))
            todo = again
        return results  # type: ignore[return-value]

    def predicted(self, c: int, z: np.ndarray) -> np.ndarray | None:
        a = self.anchors[c]
        if a.state is None:
            return None
        if a.sensitivity is None or self.anchor_z is None:
            return a.state
        return a.state + a.sensitivity @ (z - self.anchor_z)

    def assemble(self, z: np.ndarray, sols: list[Solution | None]) -> Point:
        values = self.coords.values(z)
        res, fitted = [], {}
        for t in self.cal.targets:
            if t.parameter is not None:
                fitted[t.name] = values[t.parameter]
                res.append((values[t.parameter] - t.value) / t.sd)
                continue
            sol = sols[self.index[t.conditions]]
            if sol is None or not sol.ok:
                n = len(t.waveform.t) if t.waveform is not None else 1
                res.extend([math.inf] * n)
                continue
            if t.output is not None:
                fitted[t.name] = sol.outputs[t.output.name]
                res.append((fitted[t.name] - t.value) / t.sd)
            else:
                tm, vm = sol.waveforms[t.waveform.quantity]
                pred, shift = waveform.align(t.waveform, tm, vm)
                fitted[t.name] = {"model": pred, "shift": shift, "t": tm, "beat": vm}
                res.extend((pred - np.asarray(t.waveform.value)) / t.sd)
        return Point(np.asarray(res, dtype=float), list(sols), fitted)

    def point(self, z: np.ndarray, what: str = "trial") -> Point:
        key = np.asarray(z, dtype=float).tobytes() + repr(self.evaluator.spec.tol).encode()
        if key in self.cache:
            return self.cache[key]
        sols = self.solve([(c, z, self.predicted(c, z), what)
                           for c in range(len(self.conditions))])
        pt = self.assemble(z, sols)
        if len(self.cache) > 8:
            self.cache.pop(next(iter(self.cache)))
        self.cache[key] = pt
        return pt

    # --- what least_squares calls ------------------------------------------------------
    def fun(self, z: np.ndarray) -> np.ndarray:
        self.trials += 1
        return self.point(z).residuals

    def jac(self, z: np.ndarray, *_ignored) -> np.ndarray:
        """Forward differences at an accepted iterate, every column and condition at once."""
        z = np.array(z, dtype=float)
        if self.fine is not None and self.history:
            cost = 0.5 * float(self.point(z).residuals @ self.point(z).residuals)
            last = self.history[-1]["cost"]
            if last - cost < max(SWITCH_COST, SWITCH_FRACTION * last):
                self.tighten()
        base = self.point(z)
        nz, nc = len(z), len(self.conditions)
        old = self.anchor_z
        for c, sol in enumerate(base.solutions):
            if sol is not None and sol.ok:
                self.anchors[c].state = sol.state
        self.anchor_z = z
        h = float(self.cal.fit["step"])
        steps = np.where(z + h <= self.coords.ub, h, -h)
        J = np.empty((len(base.residuals), nz))
        columns = list(range(nz))
        for attempt in range(2):
            requests = []
            for j in columns:
                zj = z.copy()
                zj[j] += steps[j]
                for c in range(nc):
                    a = self.anchors[c]
                    y0 = a.state if a.sensitivity is None or a.state is None \
                        else a.state + a.sensitivity[:, j] * steps[j]
                    requests.append((c, zj, y0, f"jacobian column {self.coords.names[j]}"))
            sols = self.solve(requests)
            failed = []
            for k, j in enumerate(columns):
                col = sols[k * nc:(k + 1) * nc]
                if not all(s.ok for s in col):
                    failed.append(j)
                    continue
                zj = z.copy()
                zj[j] += steps[j]
                J[:, j] = (self.assemble(zj, col).residuals - base.residuals) / steps[j]
                for c, s in enumerate(col):
                    a = self.anchors[c]
                    if a.sensitivity is None:
                        a.sensitivity = np.zeros((len(s.state), nz))
                    a.sensitivity[:, j] = (s.state - a.state) / steps[j]
            if not failed:
                break
            if attempt == 1 or any(z[j] - steps[j] < self.coords.lb[j] for j in failed):
                names = ", ".join(self.coords.names[j] for j in failed)
                raise CalibrationFailed(
                    f"the Jacobian cannot be computed at {self._shown(z)}: the finite-"
                    f"difference point(s) of {names} have no periodic state on either side "
                    f"(last reason: {self.failures[-1]['reason'] if self.failures else '?'})",
                    self.cal.file)
            steps[failed] = -steps[failed]
            columns = failed
        del old
        self.history.append({"iteration": len(self.history), "values": self.coords.values(z),
                             "cost": 0.5 * float(base.residuals @ base.residuals),
                             "evaluations": self.evaluator.evaluations,
                             "tol": self.evaluator.spec.tol,
                             "seconds": time.perf_counter() - self.started})
        if self.progress is not None:
            last = self.history[-1]
            self.progress(f"iteration {last['iteration']}: cost {last['cost']:.6g}, "
                          f"{last['evaluations']} evaluations, {last['seconds']:.1f} s")
        if self.on_iterate is not None:
            self.on_iterate()
        costs = [h["cost"] for h in self.history[-3:]]
        tol = 0.5 * self.cal.fit["chi2_tol"]  # in cost units (half the chi-square)
        fine = [h["tol"] == self.evaluator.spec.tol for h in self.history[-3:]]
        if self.fine is None and len(costs) == 3 and all(fine[1:]) and \
                costs[0] - costs[1] < tol and costs[1] - costs[2] < tol:
            raise _Settled(z, J)
        return J

    def tighten(self) -> None:
        """From the early iterates' looser tolerance to the calibration's own."""
        if self.fine is not None:
            self.evaluator.spec, self.fine = self.fine, None
            if self.progress is not None:
                self.progress(f"periodic states from here on to tol {self.evaluator.spec.tol:g}")

    def _shown(self, z) -> str:
        return ", ".join(f"{k}={v:.6g}" for k, v in self.coords.values(z).items())


# --- the result ----------------------------------------------------------------------------

@dataclass
class Combination:
    """A direction in the relative changes of the free parameters (unit length), with the
    standard deviation the data leave along it (inf: none at all)."""

    weights: dict[str, float]
    sd: float
    singular_value: float

    def describe(self, cutoff: float = 0.05) -> str:
        terms = [(n, w) for n, w in self.weights.items() if abs(w) >= cutoff]
        terms.sort(key=lambda item: -abs(item[1]))
        text = " ".join(f"{'-' if w < 0 else '+'} {abs(w):.3f}·Δ{n}/{n}" for n, w in terms)
        return text.lstrip("+ ")


@dataclass
class CalibrationResult:
    """What a fit gives (docs/calibration.md)."""

    calibration: specs.Calibration
    values: dict[str, float]
    start: dict[str, float]
    residuals: pd.DataFrame
    parameters: pd.DataFrame  # name, start, value, sd, low, high (95 %), bounds, at_bound
    covariance: pd.DataFrame
    correlation: pd.DataFrame
    combinations: list[Combination]
    unidentified: list[Combination]
    warnings: list[str]
    success: bool
    message: str
    cost: float
    chi2: float
    dof: int
    evaluations: int
    beats: int
    iterations: int
    trials: int
    seconds: float
    workers: int
    failures: list[dict]
    history: list[dict]
    waveforms: dict[str, dict]
    base: dict[str, float]  # the variant's parameters the fit started from
    restarted_from: int | None = None
    directory: Path | None = None
    report: Path | None = None
    figures: list[Path] = field(default_factory=list)

    def variant(self, name: str | None = None) -> str:
        """The fitted parameters as a ``variants:`` entry, ready to paste under
        ``variants:`` of the netlist (two spaces in)."""
        return variant.entry(name or self.calibration.name, self)

    def write_variant(self, name: str, netlist: str | os.PathLike | None = None) -> Path:
        """Add (or replace) the entry ``name`` in the netlist file's ``variants:``, as
        text: the file's comments and layout stay as they are."""
        path = Path(netlist or self.calibration.netlist)
        variant.write(path, name, self)
        return path

    @property
    def parameter_values(self) -> dict[str, float]:
        """Every netlist parameter the fit sets (a free parameter's ``sets``), over the
        variant's own."""
        out = dict(self.base)
        for name, value in self.values.items():
            for pname in self.calibration.free[name].sets:
                out[pname] = value
        return out


def analyse(cal: specs.Calibration, coords: Coordinates, z: np.ndarray, pt: Point,
            J: np.ndarray, active: np.ndarray) -> dict:
    """Covariance, intervals, correlations, identifiability and warnings at the optimum."""
    names = coords.names
    n, m = len(names), len(pt.residuals)
    theta = coords.theta(z)
    warnings: list[str] = []
    # covariance of z from the SVD of the weighted Jacobian
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    s_full = np.zeros(n)
    s_full[:len(s)] = s
    top = s_full.max() if n else 0.0
    keep = s_full > RANK_RCOND * top if top > 0 else np.zeros(n, bool)
    inv = np.where(keep, 1.0 / np.where(keep, s_full, 1.0) ** 2, 0.0)
    cov_z = (Vt.T * inv) @ Vt
    infinite = np.zeros(n, bool)
    for k in np.flatnonzero(~keep):
        infinite |= np.abs(Vt[k]) > 1e-8
    var_z = np.where(infinite, np.inf, np.diag(cov_z))
    sd_z = np.sqrt(var_z)
    g = coords.dtheta_dz(z)
    cov_theta = cov_z * np.outer(g, g)
    cov_theta[infinite, :] = np.nan
    cov_theta[:, infinite] = np.nan
    np.fill_diagonal(cov_theta, np.where(infinite, np.inf, np.diag(cov_theta)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov_z / np.outer(sd_z, sd_z)
    corr[infinite, :] = np.nan
    corr[:, infinite] = np.nan
    np.fill_diagonal(corr, 1.0)
    low_z, high_z = z - Z95 * sd_z, z + Z95 * sd_z
    low, high = coords.theta(low_z), coords.theta(high_z)
    # identifiability: the Jacobian in relative changes of each parameter
    rel = np.where(coords.log, 1.0, np.where(theta != 0, theta / coords.unit, 1.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        Jr = J / np.where(rel != 0, rel, 1.0)
    _, sr, Vr = np.linalg.svd(Jr, full_matrices=True)
    sr_full = np.zeros(n)
    sr_full[:len(sr)] = sr
    top_r = sr_full.max() if n else 0.0
    combos, unidentified = [], []
    for k in range(n):
        v = Vr[k] / (np.linalg.norm(Vr[k]) or 1.0)
        if v[np.argmax(np.abs(v))] < 0:
            v = -v
        numerically_zero = not sr_full[k] > RANK_RCOND * top_r
        sd = math.inf if numerically_zero else 1.0 / sr_full[k]
        combo = Combination(dict(zip(names, map(float, v))), sd, float(sr_full[k]))
        combos.append(combo)
        if sd > cal.fit["max_sd"]:
            unidentified.append(combo)
    for combo in unidentified:
        involved = [nme for nme, w in combo.weights.items() if abs(w) >= 0.05]
        how = "not at all" if math.isinf(combo.sd) else \
            f"only to a relative sd of {combo.sd:.3g} (max_sd {cal.fit['max_sd']:g})"
        warnings.append(
            f"the data do not determine {', '.join(involved)} separately: the combination "
            f"{combo.describe()} is determined {how} (singular value "
            f"{combo.singular_value:.3g} of the weighted Jacobian, the largest "
            f"{top_r:.3g}); the intervals of {', '.join(involved)} are not to be trusted "
            "alone: add targets that tell them apart, or fix all but one")
    at_bound = []
    for j, nme in enumerate(names):
        lo, hi = coords.lb[j], coords.ub[j]
        near = cal.fit["step"]  # within one finite-difference step
        side = "lower" if (active[j] < 0 or (math.isfinite(lo) and z[j] - lo <= near)) else \
            "upper" if (active[j] > 0 or (math.isfinite(hi) and hi - z[j] <= near)) else ""
        at_bound.append(side)
        if side:
            bound = cal.free[nme].bounds[0 if side == "lower" else 1]
            warnings.append(f"{nme} is at its {side} bound {bound:g}: the data pull it "
                            f"beyond; its value and interval hold only with the bound")
    chi2 = float(pt.residuals @ pt.residuals)
    dof = m - n
    if dof > 0:
        p = float(stats.chi2.sf(chi2, dof))
        if p < CHI2_P:
            warnings.append(
                f"the residuals are larger than the sds allow: chi-square {chi2:.4g} on {dof} "
                f"degrees of freedom (p = {p:.2g}); the model cannot reproduce the targets "
                "within their sds, or the sds are too small. The intervals take the sds as "
                "given")
    frame = pd.DataFrame({
        "parameter": names, "start": np.nan, "value": theta, "sd": np.sqrt(np.diag(cov_theta)),
        "low": low, "high": high, "log": coords.log,
        "lower_bound": [cal.free[x].bounds[0] for x in names],
        "upper_bound": [cal.free[x].bounds[1] for x in names], "at_bound": at_bound})
    return {"frame": frame, "cov": pd.DataFrame(cov_theta, index=names, columns=names),
            "corr": pd.DataFrame(corr, index=names, columns=names), "combos": combos,
            "unidentified": unidentified, "warnings": warnings, "chi2": chi2, "dof": dof}


def residual_table(cal: specs.Calibration, pt: Point) -> pd.DataFrame:
    rows = []
    k = 0
    for t in cal.targets:
        cond = specs.describe_conditions(t.conditions)
        if t.waveform is None:
            r = float(pt.residuals[k])
            k += 1
            fitted = pt.fitted.get(t.name, math.nan)
            rows.append({"target": t.name, "label": t.label, "kind": t.kind, "conditions": cond,
                         "value": t.value, "sd": t.sd, "fitted": fitted,
                         "residual": fitted - t.value, "residual_sd": r, "samples": 1})
        else:
            n = len(t.waveform.t)
            r = pt.residuals[k:k + n]
            k += n
            rms = float(np.sqrt(np.mean(r ** 2)))
            rows.append({"target": t.name, "label": t.label, "kind": "waveform",
                         "conditions": cond, "value": math.nan, "sd": t.sd,
                         "fitted": math.nan, "residual": rms * t.sd, "residual_sd": rms,
                         "samples": n})
    return pd.DataFrame(rows)


# --- the driver ------------------------------------------------------------------------------

def _state_path(directory: Path | None) -> Path | None:
    return None if directory is None else directory / STATE


def _load_state(cal: specs.Calibration, directory: Path | None) -> dict | None:
    path = _state_path(directory)
    if path is None or not path.is_file():
        return None
    try:
        saved = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if saved.get("calibration") != cal.name or saved.get("free") != list(cal.free):
        return None
    return saved


def _save_state(path: Path | None, cal, coords, problem: Problem, finished: bool) -> None:
    if path is None or problem.anchor_z is None:
        return
    z = problem.anchor_z
    data = {"calibration": cal.name, "free": list(cal.free), "z": list(map(float, z)),
            "values": coords.values(z), "iteration": len(problem.history) - 1,
            "finished": finished, "evaluations": problem.evaluator.evaluations,
            "anchor_z": list(map(float, z)),
            "anchors": {json.dumps(list(map(list, c))): {
                "state": None if a.state is None else list(map(float, a.state)),
                "sensitivity": None if a.sensitivity is None else a.sensitivity.tolist()}
                for c, a in zip(problem.conditions, problem.anchors)},
            "history": problem.history}
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data), encoding="utf-8")
    os.replace(tmp, path)


def calibrate(source: Any, workers: int | None = None, client: Any = None, *,
              output_dir: str | os.PathLike | None = None, restart: bool = True,
              executor: Any = None, progress: Callable[[str], None] | None = None,
              report: bool = True) -> CalibrationResult:
    """Fit a calibration file (a path, or a mapping of the same content); see the module
    docstring and docs/calibration.md.

    ``workers``: processes on this machine (default one per core, at most one per
    evaluation of a Jacobian; 1 runs here); ``client``: a ``dask.distributed.Client``;
    ``executor``: any ``concurrent.futures.Executor``. ``output_dir``: where report.md,
    the figures and the restart state go; with ``restart`` a fit run again on the same
    directory starts from the last iterate saved there. ``progress(line)`` is told about
    every iterate.
    """
    cal = specs.load(source)
    started = time.perf_counter()
    directory = Path(output_dir) if output_dir is not None else None
    if directory is not None:
        directory.mkdir(parents=True, exist_ok=True)
    net = load_netlist(cal.netlist)
    with open(cal.netlist, encoding="utf-8") as fh:
        text = fh.read()
    base = dict(net.variants[cal.variant].parameters) if cal.variant in net.variants else {}
    fixed = dict(base)
    fixed.update(cal.fixed)
    solver = cal.solver
    spec = WorkerSpec(cal.netlist, text, solver["backend"], tuple(fixed.items()),
                      tuple(t.output for t in cal.targets if t.output is not None),
                      solver["tol"], solver["rtol"], solver["atol"], solver["max_beats"], ())
    model = engine.worker_model(spec)  # compiled here; a forked pool worker inherits it
    specs.check_against(cal, net, model.program.output_names)
    if net.period is None and cal.conditions:
        raise NetlistError(Issue(f"the netlist {cal.netlist} has no 'period': targets are "
                                 "taken at the periodic steady state", cal.file,
                                 code="calibration-no-period"))
    defaults = net.resolve_parameters(fixed)
    start = {n: (f.start if f.start is not None else float(defaults[f.sets[0]]))
             for n, f in cal.free.items()}
    for n, f in cal.free.items():
        lo, hi = f.bounds
        if not lo <= start[n] <= hi or (f.log and not start[n] > 0):
            raise NetlistError(Issue(f"the netlist's value {start[n]:g} lies outside the bounds "
                                     f"[{lo:g}, {hi:g}]: give a start", cal.file, f.line,
                                     f"parameter '{n}'", n, "start",
                                     "calibration-start-out-of-bounds"))
    coords = Coordinates(cal.free, start)
    z0 = coords.z(np.array([start[n] for n in coords.names]))
    anchors = [Anchor() for _ in cal.conditions]
    saved = _load_state(cal, directory) if restart else None
    restarted_from = None
    if saved is not None:
        z0 = np.clip(coords.z(np.array([saved["values"][n] for n in coords.names])),
                     coords.lb, coords.ub)
        restarted_from = int(saved.get("iteration", 0))
        for c, cond in enumerate(cal.conditions):
            entry = saved["anchors"].get(json.dumps(list(map(list, cond))))
            if entry and entry.get("state") is not None:
                anchors[c].state = np.asarray(entry["state"], dtype=float)
    nfree = len(coords.names)
    jobs = max(1, len(cal.conditions) * nfree)
    if executor is not None:
        pool, nworkers, restart_pool, owned = executor, workers or os.cpu_count() or 1, None, False
    else:
        pool, nworkers, restart_pool, owned = evaluate.executor_for(spec, workers, client, jobs)
    loose_tol = min(LOOSE_MAX, LOOSE_FACTOR * solver["tol"])
    loose = None
    if loose_tol > solver["tol"] and saved is None:  # a restart goes on at the final tol
        loose = dataclasses.replace(spec, tol=loose_tol)
    evaluator = evaluate.Evaluator(loose or spec, pool, nworkers, restart_pool)
    problem = Problem(cal, coords, evaluator, anchors, progress)
    problem.fine = spec if loose is not None else None
    state_path = _state_path(directory)
    problem.on_iterate = lambda: _save_state(state_path, cal, coords, problem, False)
    try:
        first = problem.point(z0, "start")
        bad = [(c, s) for c, s in enumerate(first.solutions) if s is None or not s.ok]
        if bad:
            where = "; ".join(f"[{specs.describe_conditions(cal.conditions[c]) or 'no set:'}] "
                              f"{s.reason}" for c, s in bad)
            raise CalibrationFailed(f"the starting point ({problem._shown(z0)}) has no periodic "
                                    f"steady state: {where}. Give other start values, or "
                                    "narrower bounds", cal.file)
        if saved is not None:  # the iterate's states were those of z0: predict from there
            problem.anchor_z = z0
        fit = cal.fit
        try:
            while True:
                res = least_squares(problem.fun, z0, jac=problem.jac,
                                    bounds=(coords.lb, coords.ub), method="trf", x_scale=1.0,
                                    ftol=fit["ftol"], xtol=fit["xtol"], gtol=fit["gtol"],
                                    max_nfev=int(fit["max_evaluations"]))
                if problem.fine is None or res.status <= 0:
                    break
                problem.tighten()  # it stopped at the loose tolerance: go on at the final one
                z0 = np.asarray(res.x, dtype=float)
        except _Settled as settled:
            r = problem.point(settled.z).residuals
            res = SimpleNamespace(
                x=settled.z, jac=settled.J, cost=0.5 * float(r @ r), nfev=problem.trials,
                status=5, active_mask=np.zeros(len(z0), dtype=int),
                message=f"the chi-square improved by less than chi2_tol = {fit['chi2_tol']:g} "
                        "at two iterates in a row")
        z = np.asarray(res.x, dtype=float)
        J = np.asarray(res.jac, dtype=float)
        if problem.fine is not None:  # stopped early at the loose tolerance: the final one
            problem.tighten()
            try:
                J = problem.jac(z)
            except _Settled as settled:
                J = settled.J
        pt = problem.point(z)
    finally:
        if owned:
            pool.shutdown(wait=False, cancel_futures=True)
    stats_ = analyse(cal, coords, z, pt, J, np.asarray(res.active_mask))
    frame = stats_["frame"]
    frame["start"] = [start[n] for n in coords.names]
    warnings = list(stats_["warnings"])
    success = bool(res.status > 0)
    if not success:
        warnings.insert(0, f"the fit did not converge: {res.message} (after {res.nfev} trial "
                           "points; run again on the same directory to go on from the last "
                           "iterate)")
    failed = problem.failures
    if failed:
        warnings.append(f"{len(failed)} evaluation(s) failed and were retried or rejected "
                        "(listed in the report and in .failures)")
    waves = {t.name: {"t_measured": np.asarray(t.waveform.t),
                      "measured": np.asarray(t.waveform.value), **pt.fitted[t.name]}
             for t in cal.targets if t.waveform is not None}
    result = CalibrationResult(
        cal, coords.values(z), start, residual_table(cal, pt), frame, stats_["cov"],
        stats_["corr"], stats_["combos"], stats_["unidentified"], warnings, success,
        str(res.message), float(res.cost), stats_["chi2"], stats_["dof"],
        evaluator.evaluations, evaluator.beats, len(problem.history), problem.trials,
        time.perf_counter() - started, nworkers, failed, problem.history, waves, base,
        restarted_from, directory)
    _save_state(state_path, cal, coords, problem, success)
    if directory is not None and report:
        result.report, result.figures = reports.write(directory, result)
    return result
