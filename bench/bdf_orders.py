"""CVODE's BDF capped at order 2 against its own choice of order (up to 5), side by side.

    python bench/bdf_orders.py CONFIG.json [--rtol 1e-8 1e-6 1e-4] [--refine 16]

For an svZeroDSolver configuration: svZeroDSolver at its step (timed) and at its step /
``--refine`` (the reference), then the import on the compiled functions through CVODE with
the default path's tolerances (``cvode.tolerances``) at each ``--rtol`` (atol the same), once
with the order left to CVODE (``5``), once capped at 2 and once with the default path's
automatic choice between the two by whole periods (``auto``; the periods it ran capped at 2
in the last column); wall time of the solver run alone
(breakpoints stop it as on the default path; outputs at svZeroDSolver's times), its steps,
error test failures, and the error over the last cycle relative to each quantity's peak
(worst quantity), as ``bench/svzerod_compare.py`` measures it. The Jacobian's lightly damped
modes and the steps at which BDF orders 3-5 are unstable on them (``stability.unstable``)
are printed first: where CVODE's steps sit at those limits, the step is held by stability,
not by the tolerance (see ``e2h_netlist/integrators/stability.py``).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import e2h_netlist as e2h  # noqa: E402
from e2h_netlist import events  # noqa: E402
from e2h_netlist.importers import import_svzerod  # noqa: E402
from e2h_netlist.importers.compare import relative_error, run_svzerod  # noqa: E402
from e2h_netlist.integrators import cvode, stability  # noqa: E402


def bands(eigenvalues: np.ndarray) -> list[str]:
    """Per order 3-5: the smallest step at which it is unstable on some lightly damped mode,
    and the largest, over a grid of steps (10 per decade)."""
    lam = stability.lightly_damped(eigenvalues)
    lam = lam[lam.imag > 0]
    if not lam.size:
        return ["no lightly damped modes: every BDF order is stable at every step"]
    steps = np.logspace(-8, 0, 81)
    rows = []
    for q in (3, 4, 5):
        bad = stability.unstable(q, (steps[:, None] * lam[None, :]).ravel())
        bad = bad.reshape(len(steps), len(lam)).any(axis=1)
        rows.append(f"order {q}: unstable from h = {steps[bad].min():.2g} to {steps[bad].max():.2g}"
                    if bad.any() else f"order {q}: stable at every step")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("config")
    parser.add_argument("--rtol", type=float, nargs="+", default=[1e-8, 1e-6, 1e-4])
    parser.add_argument("--refine", type=int, default=16)
    args = parser.parse_args(argv)
    with open(args.config) as fh:
        cfg = json.load(fh)
    imp = import_svzerod(args.config)
    base = run_svzerod(cfg, imp, 1)
    ref = run_svzerod(cfg, imp, args.refine)
    last = base.t >= imp.t_end - imp.period - 1e-9
    model = e2h.compile(imp.netlist)
    values, c = model.resolve()
    y0 = model.start_vector(None, c)
    f = model.functions
    spectrum = stability.eigenvalues(f, 0.0, y0, c)
    lam = stability.lightly_damped(spectrum)
    lam = lam[lam.imag > 0]
    print(f"{os.path.basename(args.config)}: {f.n} states; {len(lam)} lightly damped modes "
          f"(rad/s): " + ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in lam[:6])
          + (" ..." if len(lam) > 6 else ""))
    for row in bands(spectrum):
        print("  " + row)

    def worst(vals):
        return max(relative_error(vals[n][last], ref.values[n][last]) for n in ref.values)

    print(f"svZeroDSolver: {base.wall:.3f} s, max error {worst(base.values):.2e}")
    print(f"{'rtol':>8s} {'order':>5s} {'CVODE s':>8s} {'steps':>8s} {'netf':>6s} {'mean h':>9s} "
          f"{'max err':>9s} {'/svZ time':>9s} {'at q<=2':>7s}")
    s = cvode.solver(f)
    s.checks(None, 0, ())
    breaks = events.of(model).breakpoints(model, c, 0.0, imp.t_end, values)
    max_step = imp.period / 100.0  # the default path's
    for rtol in args.rtol:
        for order in (5, 2, None):
            start = time.perf_counter()
            s.start(c, 0.0, y0, imp.t_end, *cvode.tolerances(rtol, rtol), max_step,
                    breaks=breaks, max_order=order,
                    period=imp.period if stability.order_two_may_pay(f, 0.0, y0, c) else None)
            out, _, _ = s.advance(imp.t_end, base.t)
            wall = time.perf_counter() - start
            st = s.stats()
            sol = cvode.Solution(base.t, out.T, st["nfev"], st["njev"], st["nlu"], "")
            res = model.result_of(sol, c, values)
            err = worst({n: imp.names.values(res, n) for n in imp.names})
            print(f"{rtol:8.0e} {order or 'auto':>5} {wall:8.3f} {st['steps']:8d} "
                  f"{st['error_test_failures']:6d} {imp.t_end / st['steps']:9.2e} {err:9.2e} "
                  f"{wall / base.wall:9.2f} {st['order_2_periods']:7d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
