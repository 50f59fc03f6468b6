"""The peer models of circuits/peers/ (docs/peers.md): the time of each run on the default
path, beside a hand-written scipy run of the same equations.

    python bench/bench_peers.py [--repeat N]

Each model runs as the peer's test runs it, from t = 0 to 20 s, sampled at t = 19, 19.01,
..., 20. Timed, as medians of N runs after one warm-up: compile() (cached after the first
call) apart, then simulate() on the default path (the C backend and CVODE at rtol = atol =
1e-8); beside it, bench/peers_handwritten.py's right-hand sides with scipy's RK45 at the
peer's tolerances (rtol 1e-6, atol 1e-9; the peer uses Tsit5 and Vern7, pairs of the same
kind) and with LSODA at rtol = atol = 1e-8 (our tolerance). The ratio is the scipy time over
ours, measured in this one run.

The peer's own times cannot be measured here: there is no Julia on this machine, and its
repository records no timings (its tests print `@time` to the CI log only).
"""
from __future__ import annotations

import argparse
import importlib.util
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import e2h_netlist as e2h

HERE = Path(__file__).resolve().parent
T_EVAL = np.round(np.arange(19.0, 20.0 + 1e-9, 0.01), 10)
_spec = importlib.util.spec_from_file_location("peers_handwritten", HERE / "peers_handwritten.py")
hand = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(hand)


def median_time(run, repeat: int) -> float:
    run()                                            # warm-up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    cases = []
    for name, rhs, y0 in (("shi_four_chamber", hand.shi_rhs, hand.SHI_Y0),
                          ("bjordalsbakke_single_ventricle", None, None)):
        path = HERE.parent / "circuits" / "peers" / f"{name}.yaml"
        start = time.perf_counter()
        model = e2h.compile(str(path))
        compile_time = time.perf_counter() - start
        if rhs is None:
            form = hand.PressureForm(model.parameters)
            rhs, y0 = form.rhs, form.y0()
        cases.append((name, model, compile_time, rhs, y0))
    print(f"{'model':32s} {'compile':>8s} {'ours':>8s} {'RK45 1e-6':>10s} {'ratio':>6s} "
          f"{'LSODA 1e-8':>10s} {'ratio':>6s}")
    for name, model, compile_time, rhs, y0 in cases:
        def ours():
            res = model.simulate(t_end=20.0, t_eval=T_EVAL)
            assert res.stats["method"] == "CVODE"
        ours_t = median_time(ours, args.repeat)
        rk_t = median_time(lambda: solve_ivp(rhs, (0, 20), y0, method="RK45", rtol=1e-6,
                                             atol=1e-9, t_eval=T_EVAL), args.repeat)
        ls_t = median_time(lambda: solve_ivp(rhs, (0, 20), y0, method="LSODA", rtol=1e-8,
                                             atol=1e-8, t_eval=T_EVAL), args.repeat)
        print(f"{name:32s} {compile_time:8.3f} {ours_t:8.4f} {rk_t:10.4f} {rk_t / ours_t:6.1f} "
              f"{ls_t:10.4f} {ls_t / ours_t:6.1f}")
    print("times in s; compile: the first compile() in this process (cached on disk after it)")


if __name__ == "__main__":
    main()
