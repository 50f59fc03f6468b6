"""The vessel-tree benchmark: e2h-netlist beside svZeroDSolver on the same tree, in one run.

svZeroDSolver (``pip install svzerod``, C++, generalized-alpha with a fixed step) is what
users pick for vessel trees. Both simulate the same tree (bench/vessel_tree.py) from rest
for a few cycles; the last cycle's pressures and flows at the inlet, the root's junction
and some outlets are compared, and the simulation times, measured here side by side,
are printed with their ratio. svZeroDSolver's time is its solver alone (``Solver`` and
``run``); ours is a whole ``simulate`` call, outputs of every node and element included.

    python bench/bench_tree.py                      # 1023 vessels, 4 cycles, rtol 1e-6
    python bench/bench_tree.py --rtol 1e-6,1e-5 --reference
    python bench/bench_tree.py --vessels 127 --backends numpy

Every backend runs with scipy's BDF (sparse Jacobian, sparse LU), the C backend with
CVODE too. ``--reference`` adds a finely resolved run of each program (ours at rtol 1e-10,
svZeroDSolver at ten times the points), so that each result's own error is known and the
times are compared at a known accuracy, not only against each other. svZeroDSolver is not
a dependency of the package: ``pip install svzerod`` to run this.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vessel_tree as vt  # noqa: E402

import e2h_netlist as e2h  # noqa: E402


def probes(tree):
    """(label, our result key, svZeroD vessel, svZeroD column) for the compared signals."""
    leaves = [o.k for o in tree.outlets]
    picked = sorted({leaves[0], leaves[len(leaves) // 2], leaves[-1]})
    out = [("P inlet", ("P", "inlet"), 1, "pressure_in"),
           ("Q root out", ("Q", "L1"), 1, "flow_out")]
    if tree.children(1):
        out.append(("P root junction", ("P", vt.vessel_out(1)), 1, "pressure_out"))
    for k in picked:
        out += [(f"P outlet {k}", ("P", vt.vessel_out(k)), k, "pressure_out"),
                (f"Q outlet {k}", ("Q", f"L{k}"), k, "flow_out")]
    return out


def best_time(run, repeat):
    best, value = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = run()
        best = min(best, time.perf_counter() - t0)
    return best, value


def solved_svzerod(svzerod, config, repeat):
    """svZeroDSolver's solver built and run on ``config``: the best time and the solver."""
    def solve():
        solver = svzerod.Solver(config)
        solver.run()
        return solver

    return best_time(solve, repeat)


def run_svzerod(tree, cycles, points, repeat):
    try:
        import svzerod
    except ImportError:
        sys.exit("bench_tree.py compares with svZeroDSolver: pip install svzerod")

    config = vt.tree_svzerod(tree, cycles, points)
    seconds, solver = solved_svzerod(svzerod, config, repeat)
    t0 = time.perf_counter()
    frame = solver.get_full_result()
    fetch = time.perf_counter() - t0
    by_vessel = {name: part.sort_values("time") for name, part in frame.groupby("name")}
    times = by_vessel["V1"]["time"].to_numpy()
    signals = {}
    for label, _, k, column in probes(tree):
        signals[label] = by_vessel[f"V{k}"][column].to_numpy()
    return seconds, fetch, times, signals


def run_ours(model, tree, cycles, times, rtol, atol, method, repeat):
    t_start = (cycles - 1) * tree.period
    t_eval = t_start + times

    def solve():
        return model.simulate(t_end=cycles * tree.period, t_eval=t_eval, rtol=rtol, atol=atol,
                              method=method)

    seconds, res = best_time(solve, repeat)
    signals = {label: getattr(res, kind)[name] for label, (kind, name), _, _ in probes(tree)}
    return seconds, signals, res.stats


def difference(ours, theirs):
    """Largest difference of each signal, relative to its largest magnitude."""
    return {label: float(np.max(np.abs(ours[label] - theirs[label])) /
                         np.max(np.abs(theirs[label]))) for label in theirs}


def tree_arguments(ap: argparse.ArgumentParser) -> None:
    """The options both tree benchmarks take: the tree, the run and svZeroDSolver's step."""
    ap.add_argument("--vessels", type=int, default=1023)
    ap.add_argument("--cycles", type=int, default=4)
    ap.add_argument("--sv-points", type=int, default=1001,
                    help="svZeroDSolver time points per cycle (its step is period/(points-1))")
    ap.add_argument("--rtol", default="1e-6",
                    help="our tolerances, comma-separated (atol is the same number: the "
                         "pressures and flows are tens to hundreds of mmHg and ml/s)")
    ap.add_argument("--repeat", type=int, default=2, help="best of this many runs")
    ap.add_argument("--reference", action="store_true",
                    help="also measure everything against finely resolved runs")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    tree_arguments(ap)
    ap.add_argument("--backends", default="numpy,c",
                    help="comma-separated: numpy (scipy BDF), c (scipy BDF and CVODE)")
    args = ap.parse_args(argv)
    rtols = [float(r) for r in args.rtol.split(",")]

    tree = vt.make_tree(args.vessels)
    net = e2h.load(vt.tree_netlist(tree))
    n_states = sum(1 for el in net.elements.values() if el.kind.state)
    print(f"tree: {tree.n} vessels, {len(tree.outlets)} outlets, {len(net.elements)} elements, "
          f"{n_states} states; {args.cycles} cycles of {tree.period:g} s")

    models = {}
    for backend in [b.strip() for b in args.backends.split(",") if b.strip()]:
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            model = e2h.compile(net, backend=backend)
        print(f"compile ({backend}): {time.perf_counter() - t0:.2f} s"
              + "".join(f"\n  warning: {w.message}" for w in caught))
        models.setdefault(model.backend, model)

    sv_seconds, sv_fetch, times, sv = run_svzerod(tree, args.cycles, args.sv_points, args.repeat)
    print(f"svZeroDSolver: {args.sv_points} points per cycle: solver {sv_seconds:.2f} s "
          f"(+ {sv_fetch:.2f} s to fetch its full result)")
    runs = []  # (label, rtol, seconds, signals, stats)
    for backend, model in models.items():
        for method in ["BDF"] + (["CVODE"] if backend == "c" else []):
            for rtol in rtols:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    seconds, signals, stats = run_ours(model, tree, args.cycles, times, rtol,
                                                       rtol, method, args.repeat)
                for w in caught:
                    print(f"  warning ({backend}/{method}): {w.message}")
                runs.append((f"{backend}/{method}", rtol, seconds, signals, stats))
                print(f"  {backend}/{method} rtol {rtol:g}: {seconds:.2f} s", flush=True)

    fine = reference(tree, models, args, times) if args.reference else None
    report(args, sv_seconds, sv, runs, fine)


def report(args, sv_seconds, sv, runs, fine):
    """The side-by-side table: times, ratios and differences of every run, then details."""
    print(f"\nsimulation of {args.cycles} cycles from rest; ratio = ours / svZeroDSolver "
          "(below 1: we are faster);\ndifferences: the largest over the last cycle's probes, "
          "each relative to its largest value")
    head = f"{'solver':14s} {'rtol':>7s} {'seconds':>8s} {'ratio':>6s} {'rhs calls':>9s} " \
           f"{'vs svZeroD':>10s}"
    print(head + (f" {'vs fine run':>11s}" if fine else ""))
    line = f"{'svZeroDSolver':14s} {'':>7s} {sv_seconds:8.2f} {1.0:6.2f} {'':>9s} {'':>10s}"
    if fine:
        line += f" {worst(sv, fine['ours']):11.2e}"
    print(line + f"  ({args.cycles * (args.sv_points - 1)} fixed steps)")
    for label, rtol, seconds, signals, stats in runs:
        line = (f"{label:14s} {rtol:7.0e} {seconds:8.2f} {seconds / sv_seconds:6.2f} "
                f"{stats.get('nfev', 0):9d} {worst(signals, sv):10.2e}")
        if fine:
            line += f" {worst(signals, fine['ours']):11.2e}"
        print(line)
    if runs:  # the details of the fastest run
        label, rtol, _, signals, _ = min(runs, key=lambda r: r[2])
        print(f"\nlast cycle, {label} at rtol {rtol:g} against svZeroDSolver:")
        for probe, d in difference(signals, sv).items():
            print(f"  {probe:22s} {d:.2e}")
    if fine:
        print(f"\nfine runs: ours ({fine['label']}) and svZeroDSolver at {fine['points']} "
              f"points per cycle differ by {worst(fine['sv'], fine['ours']):.2e}; "
              f"svZeroDSolver at {args.sv_points} points differs from its fine run by "
              f"{worst(sv, fine['sv']):.2e}")


def worst(ours, theirs):
    return max(difference(ours, theirs).values())


def reference(tree, models, args, times):
    """Finely resolved runs of both: ours at rtol 1e-10, svZeroDSolver at 10 times the points."""
    points = 10 * (args.sv_points - 1) + 1
    _, _, fine_times, sv_fine = run_svzerod(tree, args.cycles, points, 1)
    stride = (points - 1) // (args.sv_points - 1)
    assert np.allclose(fine_times[::stride], times)
    backend, method = ("c", "CVODE") if "c" in models else (next(iter(models)), "BDF")
    _, ours_fine, _ = run_ours(models[backend], tree, args.cycles, times, 1e-10, 1e-10, method, 1)
    return {"sv": {k: v[::stride] for k, v in sv_fine.items()}, "ours": ours_fine,
            "label": f"{backend}/{method}, rtol 1e-10", "points": points}


if __name__ == "__main__":
    main()
