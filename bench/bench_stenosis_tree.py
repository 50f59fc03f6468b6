"""The stenosis-tree benchmark: a tree with a stenosis on every vessel, beside svZeroDSolver.

Every vessel of the tree (bench/vessel_tree.py, 1023 vessels by default) carries a stenosis
narrowing it to half its area, svZeroDSolver's BloodVessel with a stenosis coefficient, so
the pressure of every junction without compliance is implicit: here one Newton iteration
per junction inside every right-hand-side evaluation (511 clusters of one unknown), in
svZeroDSolver the global Newton iteration of its generalized-alpha step. Both simulate the
same tree from rest; the last cycle's pressures and flows at the inlet, the root junction
and some outlets are compared, and the wall times, measured here side by side, are printed
with their ratio (svZeroDSolver's: its solver alone; ours: a whole ``simulate`` call).

    python bench/bench_stenosis_tree.py                        # 1023 vessels, C, CVODE + BDF
    python bench/bench_stenosis_tree.py --vessels 255 --reference

``--reference`` adds finely resolved runs of both (ours at rtol 1e-10, svZeroDSolver at ten
times the points), so that each result's own error is known. svZeroDSolver is not a
dependency of the package: ``pip install svzerod`` to run this.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# this checkout's package, not whichever one the interpreter has installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import bench_tree as bt  # noqa: E402
import vessel_tree as vt  # noqa: E402

import e2h_netlist as e2h  # noqa: E402

AREA_RATIO = 2.0  # every vessel narrowed to half its area


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    bt.tree_arguments(ap)
    ap.add_argument("--methods", default="CVODE,BDF", help="our integrators on the C backend")
    args = ap.parse_args(argv)
    rtols = [float(r) for r in args.rtol.split(",")]

    tree = vt.make_tree(args.vessels, stenosis=AREA_RATIO)
    net = e2h.load(vt.tree_netlist(tree))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = e2h.compile(net, backend="c")
    blocks = model.equations.blocks
    print(f"tree: {tree.n} vessels with a stenosis each (area ratio {AREA_RATIO:g}), "
          f"{len(tree.outlets)} outlets, {len(net.elements)} elements, {len(model.states)} "
          f"states, {len(blocks)} implicit clusters of at most "
          f"{max((len(b.z) for b in blocks), default=0)} unknown(s); compile "
          f"{time.perf_counter() - t0:.2f} s" + "".join(f"\n  warning: {w.message}"
                                                   for w in caught))
    sv_seconds, sv_fetch, times, sv = bt.run_svzerod(tree, args.cycles, args.sv_points,
                                                     args.repeat)
    print(f"svZeroDSolver: {args.sv_points} points per cycle: solver {sv_seconds:.2f} s")
    runs = []
    for method in [m.strip() for m in args.methods.split(",") if m.strip()]:
        for rtol in rtols:
            seconds, signals, stats = bt.run_ours(model, tree, args.cycles, times, rtol, rtol,
                                                  method, args.repeat)
            runs.append((f"{model.backend}/{method}", rtol, seconds, signals, stats))
            print(f"  {model.backend}/{method} rtol {rtol:g}: {seconds:.2f} s", flush=True)
    fine = bt.reference(tree, {model.backend: model}, args, times) if args.reference else None

    bt.report(args, sv_seconds, sv, runs, fine)


if __name__ == "__main__":
    main()
