"""A periodic steady state's beats: CVODE's own orders, the choice carried across beats, order 2.

    python bench/bench_beat_orders.py [--repeat 3]

Side by side in one run, on the circuits whose high BDF orders are unstable on a lightly
damped mode: the L-C side branch of tests/test_max_order.py (its periodic state known
exactly: the error of the state found, relative to each pressure's peak) and svZeroDSolver's
patient model 0104_0001 (tests/svzerod_cases). Each search at its defaults, three ways:
every beat at CVODE's own orders (``own``: the search before ``cvode.BeatOrders``), the
choice carried from beat to beat (``carried``: the default) and ``max_order=2``. Wall time
(best of ``--repeat``), beats, the last change, and the time relative to ``carried``.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import e2h_netlist as e2h  # noqa: E402
from e2h_netlist.importers import import_svzerod  # noqa: E402
from e2h_netlist.integrators import cvode  # noqa: E402
import test_max_order as lc  # noqa: E402


def search(model, how):
    """(seconds, beat or the error's message) of one search."""
    carried = cvode.BeatOrders
    if how == "own":
        cvode.BeatOrders = lambda: None  # every beat at CVODE's own orders
    start = time.perf_counter()
    try:
        beat = model.periodic_steady_state(**({"max_order": 2} if how == "order 2" else {}))
    except e2h.SimulationError as exc:
        beat = str(exc).split(";")[0][-70:]
    finally:
        cvode.BeatOrders = carried
    return time.perf_counter() - start, beat


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    cases = {
        "L-C side branch": e2h.compile(e2h.load(lc.TEXT)),
        "0104_0001": e2h.compile(import_svzerod(
            os.path.join(ROOT, "tests", "svzerod_cases", "vmr_0104_0001.json")).netlist),
    }
    for name, model in cases.items():
        rows = {}
        for how in ("own", "carried", "order 2"):
            runs = [search(model, how) for _ in range(args.repeat)]
            rows[how] = min(runs, key=lambda r: r[0])
        base = rows["carried"][0]
        print(f"\n{name}: {'':9} {'time':>9} {'ratio':>6} {'beats':>6} {'change':>9}  "
              f"{'error vs exact' if name.startswith('L-C') else ''}")
        for how, (sec, beat) in rows.items():
            if isinstance(beat, str):
                print(f"  {how:18} {sec * 1e3:8.1f}ms {sec / base:6.2f}  fails: {beat}")
                continue
            err = ""
            if name.startswith("L-C"):
                ref = lc.periodic_exact(np.asarray(beat.t))
                err = f"{lc.errors(beat, ref):.1e}"
            print(f"  {how:18} {sec * 1e3:8.1f}ms {sec / base:6.2f} {beat.beats:6d} "
                  f"{beat.change:9.1e}  {err}")


if __name__ == "__main__":
    main()
