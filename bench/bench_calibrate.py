"""Eye2Heart calibrations through e2h.calibrate against a plain least-squares loop, side by
side in one run.

    python bench/bench_calibrate.py [--workers 2] [--skip-plain]

The two fits are the shipped calibration files of the Eye2Heart study package:
``venous_outflow.yaml`` (R_crv2b and R_crvout from the paper's CRA flows at IOP 15, 20,
25, 30 mmHg: 2 parameters, 4 conditions) and ``personalise.yaml`` (HR, E_LS, R_body,
C_body, R_cra1a from a synthetic patient's SP, DP, HR, CO and CRA mean flow: 5 parameters,
1 condition). Printed for each, all measured in this one process:

- ``e2h.calibrate`` with N workers and with 1 (parallel Jacobians; warm starts from the
  previous iterate's periodic states, moved along their sensitivities): wall time of the
  whole call, periodic states evaluated, beats, iterations;
- a plain serial loop: scipy's ``least_squares`` (trf, the same bounds and coordinates, its
  own 2-point Jacobian with the same step, its default tolerances) over periodic states
  each cold-started from the netlist's initial state, at the calibration's tolerance;
- the ratio of the two wall times, and the accuracy: how far the plain loop's optimum and
  this one's lie apart in units of the fitted sds, and (personalisation) each one's largest
  relative error from the synthetic patient's true parameters.

Then the step/tolerance pairing: the finite-difference derivative of the CRA flow at IOP
25 with respect to ln R_crv2b at the default step and tolerance, against a central
difference at tol 1e-10.

Other processes share the machine: the load average is printed before and after, and the
ratios (not the absolute times) are what carries over.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's e2h_netlist, not an installed one

import e2h_netlist as e2h  # noqa: E402
from e2h_netlist.calibration import fit as fits  # noqa: E402
from e2h_netlist.calibration import spec as specs  # noqa: E402
from e2h_netlist.study.engine import output_value  # noqa: E402

HERE = ROOT / "e2h_netlist" / "studies" / "eye2heart"
FILES = ("venous_outflow.yaml", "personalise.yaml")
VERBOSE = 0
OFFSET = 10.0  # the plain loop's coordinates: z - z0 + OFFSET (scipy's steps are relative)
TRUE = {"personalise.yaml": {"HR": 68.0, "E_LS": 1.6, "R_body": 1.15, "C_body": 1.2,
                             "R_cra1a": 3.0e4}}


def plain_fit(cal: specs.Calibration) -> dict:
    """scipy's least_squares over cold-started periodic states, serially."""
    net = e2h.load(cal.netlist)
    model = e2h.compile(net, backend="c")
    base = dict(net.variants[cal.variant].parameters) if cal.variant else {}
    base.update(cal.fixed)
    defaults = net.resolve_parameters(base)
    start = {n: f.start if f.start is not None else float(defaults[f.sets[0]])
             for n, f in cal.free.items()}
    coords = fits.Coordinates(cal.free, start)
    z0 = coords.z(np.array([start[n] for n in coords.names]))
    conditions = cal.conditions
    count = {"evaluations": 0, "beats": 0}
    tol = cal.solver["tol"]

    def fun(x):  # x = OFFSET + z - z0: scipy's step diff_step * x is then about ours
        z = z0 + x - OFFSET
        values = coords.values(z)
        over = coords.overrides(z)
        beats = {}
        for cond in conditions:
            params = {**base, **dict(cond), **over}
            beats[cond] = model.periodic_steady_state(params=params, tol=tol)
            count["evaluations"] += 1
            count["beats"] += beats[cond].beats
        res = []
        for t in cal.targets:
            if t.parameter is not None:
                res.append((values[t.parameter] - t.value) / t.sd)
            else:
                res.append((output_value(beats[t.conditions], t.output) - t.value) / t.sd)
        return np.array(res)

    started = time.perf_counter()
    res = least_squares(fun, np.full_like(z0, OFFSET), jac="2-point", method="trf",
                        diff_step=cal.fit["step"] / OFFSET,
                        bounds=(coords.lb - z0 + OFFSET, coords.ub - z0 + OFFSET), max_nfev=200,
                        verbose=VERBOSE)
    seconds = time.perf_counter() - started
    return {"values": coords.values(z0 + res.x - OFFSET), "seconds": seconds, "nfev": res.nfev,
            "message": res.message, **count}


def h1_comparison(cal: specs.Calibration, res) -> None:
    """The fitted variant against the netlist's hand-made H1 on the same targets."""
    net = e2h.load(cal.netlist)
    model = e2h.compile(net, backend="c")
    sets = {"H1": dict(net.variants["H1"].parameters), "fit": res.parameter_values}
    print("  CRA mean flow, µl/min: IOP | paper | " + " | ".join(sets))
    chi2 = {k: 0.0 for k in sets}
    for t in cal.targets:
        row = []
        for key, params in sets.items():
            beat = model.periodic_steady_state(params={**params, **dict(t.conditions)},
                                               tol=cal.solver["tol"])
            value = output_value(beat, t.output)
            chi2[key] += ((value - t.value) / t.sd) ** 2
            row.append(f"{value:.2f}")
        print(f"    {dict(t.conditions)['IOP']:g} | {t.value:g} | " + " | ".join(row))
    print("  chi-square: " + ", ".join(f"{k} {v:.3g}" for k, v in chi2.items())
          + "; H1: " + ", ".join(f"{k}={v:.6g}" for k, v in sets["H1"].items()))


def derivative_check() -> None:
    net = e2h.load(str(specs.load(HERE / "venous_outflow.yaml").netlist))
    model = e2h.compile(net, backend="c")
    base = {"R_crv2b": 1.35e3, "R_crvout1": 8165.8, "R_crvout2": 8165.8, "IOP": 25.0}
    step = specs.FIT["step"]
    tol = step * specs.TOL_PER_STEP

    def flow(factor, tol, y0=None):
        b = model.periodic_steady_state(params={**base, "R_crv2b": 1.35e3 * factor}, tol=tol,
                                        y0=y0)
        q = b.Q["R_cra1a"]
        return float(np.trapezoid(q, b.t) / (b.t[-1] - b.t[0]) * 6e4), b

    f0, b0 = flow(1.0, tol)
    f1, _ = flow(np.exp(step), tol, b0.y[:, 0])
    r0, rb = flow(1.0, 1e-10)
    hp, _ = flow(np.exp(1e-4), 1e-10, rb.y[:, 0])
    hm, _ = flow(np.exp(-1e-4), 1e-10, rb.y[:, 0])
    fd, ref = (f1 - f0) / step, (hp - hm) / 2e-4
    print(f"\nstep/tol: dCRA/dlnR_crv2b at IOP 25, forward, step {step:g}, tol {tol:g}: "
          f"{fd:.6f}; central, step 1e-4, tol 1e-10: {ref:.6f}; relative difference "
          f"{abs(fd / ref - 1):.1e} (the truncation, ~step/2 x curvature); the flow itself at "
          f"tol {tol:g} differs from tol 1e-10 by {abs(f0 / r0 - 1):.1e} relative")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip-plain", action="store_true")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()}")
    for name in FILES:
        path = HERE / name
        cal = specs.load(path)
        e2h.calibrate(path, workers=1, report=False)  # compile caches warm for both sides
        runs = {}
        for workers in (args.workers, 1):
            started = time.perf_counter()
            res = e2h.calibrate(path, workers=workers, report=False, restart=False)
            runs[workers] = (time.perf_counter() - started, res)
        wall, res = runs[args.workers]
        print(f"\n{name}: {len(cal.free)} parameters, {len(cal.targets)} targets, "
              f"{len(cal.conditions)} condition(s); tol {cal.solver['tol']:g}, step "
              f"{cal.fit['step']:g}")
        for workers, (seconds, r) in runs.items():
            print(f"  e2h.calibrate, {workers} worker(s): {seconds:6.2f} s, {r.evaluations} "
                  f"periodic states, {r.beats} beats ({r.beats / max(r.evaluations, 1):.1f} a "
                  f"state), {r.iterations} iterations; {'converged' if r.success else 'NOT'}")
        print("  fitted: " + ", ".join(f"{k}={v:.6g}" for k, v in res.values.items())
              + f"; chi-square {res.chi2:.4g}")
        for w in res.warnings:
            print(f"  warning: {w}")
        if name == "venous_outflow.yaml":
            h1_comparison(cal, res)
        truth = TRUE.get(name)
        if truth:
            err = max(abs(res.values[k] / v - 1) for k, v in truth.items())
            print(f"  largest relative error from the true parameters: {err:.1e}")
        if args.skip_plain:
            continue
        plain = plain_fit(cal)
        sd = res.parameters.set_index("parameter")["sd"]
        apart = max(abs(plain["values"][k] - res.values[k]) / sd[k] for k in res.values)
        print(f"  plain serial least_squares, cold starts: {plain['seconds']:6.2f} s, "
              f"{plain['evaluations']} periodic states, {plain['beats']} beats "
              f"({plain['beats'] / max(plain['evaluations'], 1):.1f} a state), {plain['nfev']} "
              f"residual calls; {plain['message']}")
        print("  plain fitted: " + ", ".join(f"{k}={v:.6g}" for k, v in plain["values"].items()))
        print(f"  ratio plain / e2h.calibrate ({args.workers} workers): "
              f"{plain['seconds'] / wall:.2f}x; (1 worker): "
              f"{plain['seconds'] / runs[1][0]:.2f}x; optima apart by {apart:.2g} sd at most")
        if truth:
            err = max(abs(plain["values"][k] / v - 1) for k, v in truth.items())
            print(f"  plain loop's largest relative error from the true parameters: {err:.1e}")
    derivative_check()
    print(f"\nload average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
