"""Eye2Heart Sobol' study through the engine, against a bare loop, side by side in one run.

    python bench/bench_study.py [--N 1024] [--bare 150] [--n1 N1]

The study is the shipped Eye2Heart sensitivity study
(e2h_netlist/studies/eye2heart/sensitivity.yaml) with eight of its inputs (C_art and C_crv2
left at their values), first and total order: N (8 + 2) runs, 10,240 for N = 1024. Printed, all measured in this one process:

- a bare serial loop of ``model.periodic_steady_state`` (C backend, from the netlist's
  initial state), at the contract's default tolerance and at the study's, in runs/s;
- the same loop started from the nominal periodic state (what each engine run does): the
  work of a run without the engine;
- the engine with 1 worker (the first N1 Saltelli blocks) and with 2 workers (all N):
  wall time, runs/s, runs/s per core, and the parallel efficiency rate(2) / (2 rate(1));
- the engine's per-run overhead: its 1-worker time per run against the warm bare loop's
  (dispatch, batching, the journal, the outputs), as a fraction of a bare call;
- the CPU time per run of each (immune to the load of other processes): the engine's CPU
  overhead, and the rate 2 idle cores would reach;
- how close the study's tolerance gets the outputs: the largest relative difference from
  runs at tol 1e-9, rtol 1e-10 on a few design points.

Other processes share the machine: the load average is printed before and after, and the
ratios (not the absolute rates) are what carries over.
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's e2h_netlist, not an installed one

import e2h_netlist as e2h  # noqa: E402
from e2h_netlist.study import engine, sampling  # noqa: E402
from e2h_netlist.study import spec as specs  # noqa: E402
from e2h_netlist.study.run import run_study  # noqa: E402

STUDY = ROOT / "e2h_netlist" / "studies" / "eye2heart" / "sensitivity.yaml"
LEFT_OUT = ("C_art", "C_crv2")  # the two inputs of the shipped study the benchmark fixes


def study_mapping(n: int) -> dict:
    data = yaml.safe_load(STUDY.read_text(encoding="utf-8"))
    for name in LEFT_OUT:
        del data["parameters"][name]
    data["method"]["sobol"]["N"] = n
    return data


def bare_loop(model, rows, base, **options) -> tuple[float, list]:
    start = time.perf_counter()
    beats = []
    for params in rows:
        beat = model.periodic_steady_state(params={**base, **params}, **options)
        beats.append(beat.beats)
    return (time.perf_counter() - start) / len(rows), beats


def cpu_seconds() -> float:
    """CPU time of this process and of its children that have exited (the pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def engine_run(mapping: dict, workers: int) -> tuple[float, float, int, float, float]:
    """(wall seconds, seconds inside the runs, runs, CPU seconds, mean beats) of the engine
    on this study (CPU: this process and its workers, from the start of the call to its
    end: the compile, the nominal state, the analysis and the table included)."""
    with tempfile.TemporaryDirectory() as tmp:
        cpu = cpu_seconds()
        res = run_study(mapping, workers=workers, output_dir=tmp, report_figures=False)
        cpu = cpu_seconds() - cpu
    assert res.completeness.complete, res.refused
    return (res.seconds, float(res.table["seconds"].sum()), len(res.table), cpu,
            float(res.table["beats"].mean()))


def accuracy(model, study, design, base, rows: int) -> dict[str, float]:
    """Largest relative difference of each output from a tight reference, over ``rows``."""
    solver = study.solver
    nominal = model.periodic_steady_state(params=base, tol=solver["tol"], rtol=solver["rtol"],
                                          atol=solver["atol"])
    worst = dict.fromkeys(study.outputs, 0.0)
    for i in range(rows):
        params = {**base, **design.params(i)}
        got = model.periodic_steady_state(params=params, tol=solver["tol"], rtol=solver["rtol"],
                                          atol=solver["atol"], y0=nominal.y[:, 0])
        ref = model.periodic_steady_state(params=params, tol=1e-9, rtol=1e-10, atol=1e-10)
        for out in study.outputs.values():
            a, b = engine.output_value(got, out), engine.output_value(ref, out)
            worst[out.name] = max(worst[out.name], abs(a - b) / abs(b))
    return worst


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--N", type=int, default=1024,
                        help="Sobol' base samples (a power of two; default %(default)s: "
                             "10,240 runs); e.g. --N 128 for a quick run")
    parser.add_argument("--n1", type=int, help="base samples for the 1-worker engine run "
                        "(default N / 4)")
    parser.add_argument("--bare", type=int, default=150, help="runs of each bare loop")
    parser.add_argument("--accuracy", type=int, default=20,
                        help="design points checked against a tight reference")
    args = parser.parse_args(argv)
    n1 = args.n1 or max(2, args.N // 4)
    load0 = os.getloadavg()[0]
    mapping = study_mapping(args.N)
    study = specs.load(mapping)
    design = sampling.design(study)
    model, base, wspec = engine.prepare(study)
    solver = study.solver
    rows = [design.params(i) for i in range(min(args.bare, len(design)))]
    cold = e2h.compile(e2h.load(study.netlist), backend="c")
    cpu = time.process_time()
    t_default, beats_default = bare_loop(cold, rows, base, tol=1e-6)
    cpu_default = (time.process_time() - cpu) / len(rows)
    t_cold, beats_cold = bare_loop(cold, rows, base, tol=solver["tol"], rtol=solver["rtol"],
                                   atol=solver["atol"])
    cpu = time.process_time()
    t_warm, beats_warm = bare_loop(cold, rows, base, tol=solver["tol"], rtol=solver["rtol"],
                                   atol=solver["atol"], y0=np.asarray(wspec.y0))
    cpu_warm = (time.process_time() - cpu) / len(rows)
    wall1, inside1, runs1, cpu1, beats1 = engine_run(study_mapping(n1), 1)
    wall2, inside2, runs2, cpu2, beats2 = engine_run(mapping, 2)
    rate1, rate2 = runs1 / wall1, runs2 / wall2
    worst = accuracy(cold, study, design, base, min(args.accuracy, len(design)))
    load1 = os.getloadavg()[0]

    print(f"Eye2Heart Sobol' study, {len(study.parameters)} inputs, N = {args.N}: "
          f"{len(design)} runs, first and total order; {os.cpu_count()} cores")
    print(f"study tolerance: tol {solver['tol']:g}, rtol {solver['rtol']:g}; load average "
          f"{load0:.1f} before, {load1:.1f} after (other processes share the machine)")
    print()
    print(f"{'':52s} {'runs/s':>8s} {'ms/run':>8s} {'beats':>6s}")
    line = "{:52s} {:8.1f} {:8.2f} {:6.1f}"
    print(line.format("bare loop, initial state, tol 1e-6 (defaults)", 1 / t_default,
                      1e3 * t_default, np.mean(beats_default)))
    print(line.format("bare loop, initial state, the study's tolerance", 1 / t_cold,
                      1e3 * t_cold, np.mean(beats_cold)))
    print(line.format("bare loop, nominal periodic state (warm start)", 1 / t_warm,
                      1e3 * t_warm, np.mean(beats_warm)))
    print(line.format(f"engine, 1 worker ({runs1} runs)", rate1, 1e3 / rate1, beats1))
    print(line.format(f"engine, 2 workers ({runs2} runs, {wall2:.1f} s)", rate2, 1e3 / rate2,
                      beats2))
    print()
    print(f"engine, 2 workers: {rate2:.1f} runs/s, {rate2 / 2:.1f} runs/s per core; "
          f"wall {wall2:.1f} s for {runs2} runs")
    print(f"parallel efficiency 1 -> 2 workers: rate(2) / (2 rate(1)) = "
          f"{100 * rate2 / (2 * rate1):.0f} %")
    print(f"engine overhead per run: the wall time outside the runs' own calls (dispatch, "
          f"batches, journal, outputs): {100 * (wall1 - inside1) / inside1:.1f} % (1 worker), "
          f"{100 * (2 * wall2 - inside2) / inside2:.1f} % (2 workers) of the calls; 1 worker "
          f"against the warm bare loop: {100 * (1 / rate1 - t_warm) / t_warm:+.1f} %")
    print(f"speed-up over the bare default loop: {rate2 * t_default:.2f} x (2 workers)")
    print()
    c1, c2 = cpu1 / runs1, cpu2 / runs2
    print("CPU time per run (what the load of other processes does not change): bare default "
          f"loop {1e3 * cpu_default:.2f} ms, bare warm loop {1e3 * cpu_warm:.2f} ms, engine "
          f"{1e3 * c1:.2f} ms (1 worker), {1e3 * c2:.2f} ms (2 workers, workers and main)")
    warm_beat = cpu_warm / np.mean(beats_warm)  # the design points differ: compare per beat
    print(f"  per beat: bare warm {1e3 * warm_beat:.3f} ms, engine {1e3 * c1 / beats1:.3f} ms "
          f"(1 worker), {1e3 * c2 / beats2:.3f} ms (2 workers): engine overhead in CPU "
          f"{100 * (c1 / beats1 - warm_beat) / warm_beat:+.1f} % (1 worker), "
          f"{100 * (c2 / beats2 - warm_beat) / warm_beat:+.1f} % (2 workers)")
    print(f"  CPU-bound rate on 2 idle cores: {2 / c2:.0f} runs/s; CPU efficiency 1 -> 2 "
          f"workers (CPU per beat, 1 worker / 2 workers): "
          f"{100 * (c1 / beats1) / (c2 / beats2):.0f} %")
    print()
    print(f"outputs at the study's tolerance against tol 1e-9, rtol 1e-10 ({args.accuracy} "
          "points), largest relative difference:")
    print("  " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
