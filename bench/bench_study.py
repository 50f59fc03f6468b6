"""Eye2Heart Sobol' study through the engine, against a bare loop, side by side in one run.

    python bench/bench_study.py [--N 1024] [--bare 150] [--n1 N1] [--against /work/main]

The study is the shipped Eye2Heart sensitivity study
(e2h_netlist/studies/eye2heart/sensitivity.yaml) with eight of its inputs (C_art and C_crv2
left at their values), first and total order: N (8 + 2) runs, 10,240 for N = 1024. Printed:

- a bare serial loop of ``model.periodic_steady_state`` (C backend, from the netlist's
  initial state), at the contract's default tolerance and at the study's, in runs/s;
- the same loop started from the nominal periodic state, with Anderson's search: what each
  engine run did before the engine predicted starts and monodromies (study/predict.py);
- the engine with 1 worker (the first N1 Saltelli blocks) and with 2 workers (all N):
  wall time, runs/s, runs/s per core, and the parallel efficiency rate(2) / (2 rate(1));
- the engine's per-run overhead: the wall time outside the runs' own calls (dispatch,
  batching, the journal, the outputs, the predicted monodromy), as a fraction of the calls;
- the CPU time per run of each (immune to the load of other processes): the engine's CPU
  overhead, and the rate 2 idle cores would reach;
- how close the study's tolerance gets the outputs: the largest relative difference of the
  engine's runs (predicted starts and monodromies included, as the study runs them) from
  runs at tol 1e-9, rtol 1e-10, on a few runs across the design; the benchmark fails (exit
  status 1) unless every output is within the study's tol.

Every measurement runs in a process of its own. ``--against CHECKOUT`` measures another
checkout's e2h_netlist (e.g. /work/main) too, phase by phase in turn with this one, and
prints the ratios: other processes share the machine (the load average is printed before and
after), and the ratios measured side by side, not the absolute rates, are what carries over.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent.parent


def _root(argv) -> Path:
    """The checkout whose e2h_netlist is measured: ``--root DIR`` (a phase run for
    ``--against``), else this one."""
    if "--root" in argv:
        return Path(argv[argv.index("--root") + 1]).resolve()
    return HERE


ROOT = _root(sys.argv)
sys.path.insert(0, str(ROOT))  # that checkout's e2h_netlist, not an installed one

import e2h_netlist as e2h  # noqa: E402
from e2h_netlist.study import engine, predict, sampling  # noqa: E402
from e2h_netlist.study import spec as specs  # noqa: E402
from e2h_netlist.study.run import run_study  # noqa: E402

STUDY = HERE / "e2h_netlist" / "studies" / "eye2heart" / "sensitivity.yaml"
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


def accuracy(study, design, rows: int) -> dict[str, float]:
    """Largest relative difference of each output of the engine's runs (as the study
    computes them: predicted starts and monodromies, the study's tolerance) from a tight
    reference, over ``rows`` runs spread across the design."""
    model, base, wspec = engine.prepare(study)
    wspec = replace(wspec, beat_model=predict.beat_model(
        model, design, base, np.asarray(wspec.y0), len(design), study.solver))
    parent = predict.parents(design, model.resolve(base)[0])
    picked = sorted(set(np.linspace(0, len(design) - 1, rows).astype(int).tolist()))
    items = [(i, design.params(i), tuple((j, design.params(j)) for j in predict.chain(parent, i)))
             for i in picked]
    got = engine.run_batch(wspec, items)
    worst = dict.fromkeys(study.outputs, 0.0)
    for row in got:
        assert row["status"] == "ok", row["reason"]
        params = {**base, **design.params(row["run"])}
        ref = model.periodic_steady_state(params=params, tol=1e-9, rtol=1e-10, atol=1e-10)
        for out in study.outputs.values():
            b = engine.output_value(ref, out)
            worst[out.name] = max(worst[out.name], abs(row[out.name] - b) / abs(b))
    return worst


PHASES = ("bare", "engine1", "engine2")


def phase(name: str, args) -> dict:
    """One measurement of this checkout, as a dict (printed as JSON by ``--phase``)."""
    mapping = study_mapping(args.N)
    study = specs.load(mapping)
    design = sampling.design(study)
    solver = study.solver
    if name == "bare":
        model, base, wspec = engine.prepare(study)
        rows = [design.params(i) for i in range(min(args.bare, len(design)))]
        cold = e2h.compile(e2h.load(study.netlist), backend="c")
        out = {}
        for key, options in (("default", {"tol": 1e-6}),
                             ("cold", {"tol": solver["tol"], "rtol": solver["rtol"],
                                       "atol": solver["atol"]}),
                             ("warm", {"tol": solver["tol"], "rtol": solver["rtol"],
                                       "atol": solver["atol"], "y0": np.asarray(wspec.y0)})):
            cpu = time.process_time()
            t, beats = bare_loop(cold, rows, base, **options)
            out[key] = {"s": t, "cpu": (time.process_time() - cpu) / len(rows),
                        "beats": float(np.mean(beats))}
        return out
    if name == "accuracy":
        return accuracy(study, design, min(args.accuracy, len(design)))
    workers = 1 if name == "engine1" else 2
    n = (args.n1 or max(2, args.N // 4)) if workers == 1 else args.N
    wall, inside, runs, cpu, beats = engine_run(study_mapping(n), workers)
    return {"wall": wall, "inside": inside, "runs": runs, "cpu": cpu, "beats": beats}


def run_phase(root: Path, name: str, args) -> dict:
    """``phase`` in a process of its own, importing ``root``'s e2h_netlist."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--root", str(root), "--phase", name,
           "--N", str(args.N), "--bare", str(args.bare), "--accuracy", str(args.accuracy)]
    if args.n1:
        cmd += ["--n1", str(args.n1)]
    out = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"{root}: phase {name} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def report(label: str, m: dict, args, study, design) -> None:
    bare, e1, e2 = m["bare"], m["engine1"], m["engine2"]
    rate1, rate2 = e1["runs"] / e1["wall"], e2["runs"] / e2["wall"]
    t_default, t_warm = bare["default"]["s"], bare["warm"]["s"]
    print(f"--- {label}")
    print(f"{'':52s} {'runs/s':>8s} {'ms/run':>8s} {'beats':>6s}")
    line = "{:52s} {:8.1f} {:8.2f} {:6.1f}"
    for key, text in (("default", "bare loop, initial state, tol 1e-6 (defaults)"),
                      ("cold", "bare loop, initial state, the study's tolerance"),
                      ("warm", "bare loop, nominal periodic state (warm start)")):
        print(line.format(text, 1 / bare[key]["s"], 1e3 * bare[key]["s"], bare[key]["beats"]))
    print(line.format(f"engine, 1 worker ({e1['runs']} runs)", rate1, 1e3 / rate1, e1["beats"]))
    print(line.format(f"engine, 2 workers ({e2['runs']} runs, {e2['wall']:.1f} s)", rate2,
                      1e3 / rate2, e2["beats"]))
    print(f"engine, 2 workers: {rate2:.1f} runs/s, {rate2 / 2:.1f} runs/s per core; "
          f"parallel efficiency 1 -> 2 workers: {100 * rate2 / (2 * rate1):.0f} %")
    print(f"engine overhead: the wall time outside the runs' own calls: "
          f"{100 * (e1['wall'] - e1['inside']) / e1['inside']:.1f} % (1 worker), "
          f"{100 * (2 * e2['wall'] - e2['inside']) / e2['inside']:.1f} % (2 workers); "
          f"1 worker against the warm bare loop: {100 * (1 / rate1 - t_warm) / t_warm:+.1f} %")
    c1, c2 = e1["cpu"] / e1["runs"], e2["cpu"] / e2["runs"]
    print(f"CPU per run: bare warm {1e3 * bare['warm']['cpu']:.2f} ms, engine "
          f"{1e3 * c1:.2f} ms (1 worker), {1e3 * c2:.2f} ms (2 workers); CPU-bound rate on 2 "
          f"idle cores {2 / c2:.0f} runs/s; speed-up over the bare default loop "
          f"{rate2 * t_default:.2f} x")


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
    parser.add_argument("--against", type=Path, metavar="CHECKOUT",
                        help="another checkout (e.g. /work/main) measured in the same run, "
                             "phase by phase in turn with this one, printed side by side")
    parser.add_argument("--root", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--phase", choices=(*PHASES, "accuracy"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.phase:
        print(json.dumps(phase(args.phase, args)))
        return 0
    roots = {"this checkout": ROOT}
    if args.against is not None:
        roots[f"against {args.against}"] = args.against.resolve()
    load0 = os.getloadavg()[0]
    measured = {label: {} for label in roots}
    for name in PHASES:  # in turn, so that both see the same load
        for label, root in roots.items():
            measured[label][name] = run_phase(root, name, args)
    worst = run_phase(ROOT, "accuracy", args)
    load1 = os.getloadavg()[0]
    study = specs.load(study_mapping(args.N))
    design = sampling.design(study)
    solver = study.solver
    print(f"Eye2Heart Sobol' study, {len(study.parameters)} inputs, N = {args.N}: "
          f"{len(design)} runs, first and total order; {os.cpu_count()} cores")
    print(f"study tolerance: tol {solver['tol']:g}, rtol {solver['rtol']:g}; load average "
          f"{load0:.1f} before, {load1:.1f} after (other processes share the machine)")
    for label in roots:
        print()
        report(label, measured[label], args, study, design)
    if args.against is not None:
        a, b = measured.values()
        print()
        print("--- ratios, this checkout / the other (same run)")
        for name in ("engine1", "engine2"):
            ra, rb = a[name]["runs"] / a[name]["wall"], b[name]["runs"] / b[name]["wall"]
            ca, cb = a[name]["cpu"] / a[name]["runs"], b[name]["cpu"] / b[name]["runs"]
            print(f"{name}: runs/s x {ra / rb:.2f}, beats/run {a[name]['beats']:.1f} against "
                  f"{b[name]['beats']:.1f}, CPU per run x {ca / cb:.2f}")
        for key in ("default", "warm"):
            print(f"bare {key} loop: runs/s x {b['bare'][key]['s'] / a['bare'][key]['s']:.2f}")
    print()
    print(f"outputs of the engine's runs at the study's tolerance against tol 1e-9, rtol "
          f"1e-10 ({args.accuracy} runs across the design, this checkout), largest relative "
          "difference:")
    print("  " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    ok = max(worst.values()) < solver["tol"]
    print(f"accuracy: {'PASS' if ok else 'FAIL'} (every output within the study's tol "
          f"{solver['tol']:g} of the reference)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
