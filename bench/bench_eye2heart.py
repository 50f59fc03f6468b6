"""Eye2Heart: the time from the initial state to the periodic-steady-state metrics.

    python bench/bench_eye2heart.py [--repeat N] [--quick]

The yardstick is what a user writes by hand (bench/eye2heart_handwritten.py): a numpy
right-hand side of docs/eye2heart-model.md and scipy's LSODA at rtol 1e-8 running 60 beats from the
initial state. Against it, side by side in this one run, each path of e2h-netlist goes from
the initial state to the metrics of docs/eye2heart-model.md §7: ``model.periodic_steady_state()``
then ``metrics.compute``. Compiling is not timed there (compile once, simulate many); its
cached cost is printed apart. Times are medians of repeated runs, after one warm-up run of
each path (the first call in a process loads SUNDIALS; printed apart too).

Printed per path: the time, the yardstick's time divided by it, the beats integrated (every
one, the returned beat included), the largest relative difference of the metrics from
docs/eye2heart-model.md §7, and how far the periodic state lies from the yardstick's beat-60 state.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import e2h_netlist as e2h
from e2h_netlist import metrics
from e2h_netlist.studies.eye2heart import model as eye2heart
from e2h_netlist.integrators import cvode
from e2h_netlist.steady import relative_change

HERE = Path(__file__).resolve().parent
NETLIST = eye2heart.NETLIST
BEATS = 60  # the yardstick's run


def handwritten():
    spec = importlib.util.spec_from_file_location("eye2heart_handwritten",
                                                  HERE / "eye2heart_handwritten.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def timed(run, repeat: int, budget: float):
    """Median wall-clock and CPU times of up to ``repeat`` runs (fewer once ``budget``
    seconds are spent), how many, and the last result."""
    wall, cpu, result = [], [], None
    while len(wall) < repeat and (not wall or sum(wall) < budget):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = run()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall), statistics.median(cpu), len(wall), result


def worst(values: dict, reference: dict) -> tuple[float, str]:
    errors = {k: abs(values[k] - ref) / abs(ref) for k, ref in reference.items()}
    key = max(errors, key=errors.get)
    return errors[key], key


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15,
                        help="runs of each fast path (median); the slow ones run fewer")
    parser.add_argument("--quick", action="store_true",
                        help="leave out the slow scipy paths (numpy and C with BDF)")
    args = parser.parse_args(argv)
    hw = handwritten()
    p = hw.default_params()
    tc, _ = hw.period(p)
    print(f"Eye2Heart, {len(hw.STATE_NAMES)} states; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    # --- the yardstick -------------------------------------------------------------------
    t_starts = np.arange(BEATS + 1) * tc

    def yardstick():
        return hw.run(p, beats=BEATS, rtol=1e-8, atol=1e-8, method="LSODA",
                      dense_output=False, t_eval=t_starts)

    t_hand, cpu_hand, n_hand, sol = timed(yardstick, 3, 0.0 if args.quick else 20.0)
    start = time.perf_counter()
    m_hand = hw.metrics(sol, p)
    t_hand_metrics = time.perf_counter() - start
    state60 = sol.y[:, -1]
    err_hand, key_hand = worst(m_hand, eye2heart.REFERENCE)
    print(f"\nyardstick: hand-written numpy RHS, LSODA rtol 1e-8, {BEATS} beats: "
          f"{t_hand:.3f} s (median of {n_hand}; CPU {cpu_hand:.3f} s)")
    print(f"  its metrics over beat {BEATS} (re-integrated with Radau at 1e-10, not timed: "
          f"{t_hand_metrics:.2f} s): worst relative difference from docs/eye2heart-model.md §7 "
          f"{err_hand:.1e} ({key_hand})")

    # --- the models ------------------------------------------------------------------------
    start = time.perf_counter()
    model_c = e2h.compile(NETLIST, backend="c")
    t_first_compile = time.perf_counter() - start
    start = time.perf_counter()
    model_c = e2h.compile(NETLIST, backend="c")
    t_cached = time.perf_counter() - start
    model_np = e2h.compile(NETLIST, backend="numpy")
    if model_c.backend != "c":
        print("the C backend is not available here; the C paths below are not run")
    reason = cvode.unavailable(model_c.functions)
    if reason is None:
        start = time.perf_counter()
        model_c.periodic_steady_state(method="CVODE")
        t_first_call = time.perf_counter() - start
    print(f"\ncompile, C backend: {t_first_compile:.2f} s this time, {t_cached:.3f} s cached "
          "(not in the times below)")
    if reason is None:
        rt = cvode.runtime()
        print(f"CVODE: SUNDIALS {'.'.join(map(str, rt.version))} from {rt.directory} "
              f"(sunindextype {rt.index_type}); first periodic state in this process "
              f"{t_first_call * 1e3:.0f} ms (loads SUNDIALS and the driver; not in the times "
              "below)")
    else:
        print(f"CVODE is not available: {reason}")

    paths = []
    if not args.quick:
        paths += [("numpy + scipy BDF, brute force (before)", model_np, "BDF", False, 1),
                  ("numpy + scipy BDF, Anderson", model_np, "BDF", True, 1),
                  ("C + scipy BDF, Anderson", model_c, "BDF", True, 1)]
    if reason is None:
        paths += [("C + CVODE, brute force", model_c, "CVODE", False, args.repeat),
                  ("C + CVODE, Anderson", model_c, "CVODE", True, args.repeat)]

    print(f"\n{'path':42s} {'time':>9s} {'ratio':>7s} {'CPU ratio':>9s} {'beats':>5s} "
          f"{'metrics vs docs/eye2heart-model.md §7':>22s} {'state vs yardstick':>18s}")
    print(f"{'yardstick (' + str(BEATS) + ' beats LSODA)':42s} {t_hand * 1e3:7.1f}ms {1.0:7.1f} "
          f"{1.0:9.1f} {BEATS:5d} {err_hand:13.1e} {key_hand:>8s} {0.0:18.1e}")
    rows = []
    for label, model, method, accelerate, repeat in paths:
        def run(model=model, method=method, accelerate=accelerate):
            beat = model.periodic_steady_state(method=method, accelerate=accelerate)
            return beat, metrics.compute(beat, model, eye2heart.METRICS)

        with warnings.catch_warnings():
            warnings.simplefilter("error", cvode.CvodeWarning)  # a fallback is not this path
            run()  # warm-up
            t, cpu, n, (beat, values) = timed(run, repeat, 2.0)
        err, key = worst(values, eye2heart.REFERENCE)
        start_state = beat.y[[model.states.index(name) for name in hw.STATE_NAMES], 0]
        distance = relative_change(state60, start_state)
        rows.append((label, t, beat, err))
        print(f"{label:42s} {t * 1e3:7.1f}ms {t_hand / t:7.1f} {cpu_hand / cpu:9.1f} "
              f"{beat.beats:5d} {err:13.1e} {key:>8s} {distance:18.1e}   (median of {n})")

    print()
    for label, t, beat, err in rows:
        verdict = "ok" if err < 1e-3 else "FAILS the 0.1 % bound"
        print(f"{label}: {t_hand / t:.1f} times faster than the yardstick, "
              f"{beat.beats} beats, metrics within {err:.1e} of docs/eye2heart-model.md §7: "
              f"{verdict}")
    if reason is None:
        best = rows[-1][1]
        print(f"with the cached compile counted as well: {t_hand / (best + t_cached):.1f} "
              "times faster")
    return 0


if __name__ == "__main__":
    sys.exit(main())
