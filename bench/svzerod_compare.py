"""svZeroDSolver against the import of its own configuration, side by side in one run.

    python bench/svzerod_compare.py CONFIG.json [CONFIG.json ...] [--refine 16] [--repeat 3]
        [--rtol R] [--max-order Q]

For each configuration: svZeroDSolver at its given step and at that step divided by
``--refine`` (the reference), and the import through the project's default path
(``e2h.compile(net)``, ``model.simulate()`` with its default method and tolerances) over
the same run, output at svZeroDSolver's times. Accuracy is the largest difference over
the last cycle from the reference, relative to each quantity's peak, worst quantity shown;
wall times are the fastest of ``--repeat`` runs, compile (cached after the first) apart.
``--rtol`` (atol the same) and ``--max-order`` replace ``simulate``'s defaults (rtol 1e-8,
the automatic choice of the highest BDF order): ``--rtol 1e-4`` is the default path at a
looser tolerance, ``--max-order 5`` CVODE's own choice of order as before that choice.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from e2h_netlist.importers import import_svzerod  # noqa: E402
from e2h_netlist.importers.compare import relative_error, run_ours, run_svzerod  # noqa: E402


def worst(values, ref, last, kind):
    errs = {n: relative_error(values[n][last], ref[n][last], kind) for n in ref}
    name = max(errs, key=errs.get)
    return errs[name], name


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", nargs="+")
    parser.add_argument("--refine", type=int, default=16,
                        help="step divisor of the reference run (default 16)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--backend", choices=("numpy", "c"),
                        help="instead of the default path's backend")
    parser.add_argument("--method", help="instead of the default path's method (e.g. CVODE)")
    parser.add_argument("--rtol", type=float, help="rtol and atol of our run (default: "
                                                   "simulate's, 1e-8)")
    parser.add_argument("--max-order", type=int, help="CVODE's highest BDF order (default: "
                                                      "the automatic choice)")
    args = parser.parse_args(argv)
    options = {k: v for k, v in (("backend", args.backend), ("method", args.method),
                                 ("rtol", args.rtol), ("atol", args.rtol),
                                 ("max_order", args.max_order)) if v}
    rows = []
    for path in args.configs:
        with open(path) as fh:
            cfg = json.load(fh)
        imp = import_svzerod(path)
        base = run_svzerod(cfg, imp, 1, repeat=args.repeat)
        ref = run_svzerod(cfg, imp, args.refine, repeat=1)
        ours, res, t_compile, t_ours = run_ours(imp, base.t, repeat=args.repeat, **options)
        last = base.t >= imp.t_end - imp.period - 1e-9
        row = {"case": os.path.basename(path), "states": len(res.states),
               "steps": (base.points_per_cycle - 1) * imp.simulation["cycles"],
               "svz_wall": base.wall, "ours_wall": t_ours, "compile": t_compile,
               "nfev": res.stats.get("nfev"),
               "order_2": res.stats.get("order_2_periods")}
        for kind in ("max", "rms"):
            row[f"svz_{kind}"], row[f"svz_{kind}_q"] = worst(base.values, ref.values, last, kind)
            row[f"ours_{kind}"], row[f"ours_{kind}_q"] = worst(ours, ref.values, last, kind)
        rows.append(row)
    print(f"reference: svZeroDSolver at its step / {args.refine}; errors over the last cycle, "
          "relative to each quantity's peak, worst quantity; ours: "
          f"{', '.join(f'{k}={v}' for k, v in options.items()) or 'the default path'}")
    print(f"{'case':34s} {'states':>6s} {'svZ steps':>9s} {'svZ s':>9s} {'ours s':>9s} "
          f"{'ours/svZ':>9s} {'svZ max':>9s} {'ours max':>9s} {'svZ rms':>9s} {'ours rms':>9s}"
          f" {'compile s':>9s} {'nfev':>7s} {'at q<=2':>7s}")
    for r in rows:
        print(f"{r['case']:34s} {r['states']:6d} {r['steps']:9d} {r['svz_wall']:9.4f} "
              f"{r['ours_wall']:9.4f} {r['ours_wall'] / r['svz_wall']:9.3g} "
              f"{r['svz_max']:9.2e} {r['ours_max']:9.2e} {r['svz_rms']:9.2e} "
              f"{r['ours_rms']:9.2e} {r['compile']:9.3f} {str(r['nfev']):>7s} "
              f"{str(r['order_2']):>7s}")
    print("(at q<=2: periods of our run that CVODE ran capped at order 2 by its own choice)")
    for r in rows:
        print(f"  {r['case']}: worst max: svZ {r['svz_max_q']}, ours {r['ours_max_q']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
