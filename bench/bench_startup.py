"""Start-up of the command line, against a bare interpreter, side by side in one run.

Each measurement is a fresh process (as a user's shell starts one), repeated in interleaved
rounds, the median kept; the cache directory is shared and filled first, so a run measures
start-up and a cached compile, not code generation (and Python's bytecode cache is on, kept in
a temporary directory, as for an installed package):

- ``python -c pass``: the interpreter alone, the floor;
- ``--help``: ``python -m e2h_netlist.cli --help``, what a mistyped option or a first look
  costs;
- ``small run``: ``e2h-simulate circuits/windkessel3.yaml --t-end 0.8`` through
  ``python -m e2h_netlist.cli``: everything a single small run pays (imports, cached
  compile, the run, the CSV).

Each is printed with its overhead over the bare interpreter. With ``--against DIR`` the same
commands run with another checkout's package too (e.g. the main branch before this change),
in the same run, and the ratios are printed.

    python bench/bench_startup.py [--repeat N] [--against /path/to/checkout]
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def commands(checkout: Path) -> dict[str, list[str]]:
    netlist = str(ROOT / "circuits" / "windkessel3.yaml")
    cli = [sys.executable, "-m", "e2h_netlist.cli"]
    return {"python -c pass": [sys.executable, "-c", "pass"],
            "--help": cli + ["--help"],
            "small run": cli + [netlist, "--t-end", "0.8"]}


def bytecode_cached(env: dict, tmp: str) -> dict:
    """``env`` with Python's bytecode cache on, as an installed package runs (an environment
    may turn it off: every import then compiles its source again), kept under ``tmp`` rather
    than in the checkouts (PYTHONPYCACHEPREFIX)."""
    env = dict(env, PYTHONPYCACHEPREFIX=os.path.join(tmp, "pycache"))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def once(argv: list[str], cwd: Path, env: dict) -> tuple[float, float]:
    """Wall seconds of one fresh process, and its CPU seconds (user + system: what a busy
    machine's other work does not add to)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure(checkouts: dict[str, Path], env: dict, repeat: int
            ) -> dict[str, dict[str, tuple[float, float]]]:
    """Median (wall, CPU) seconds of each command for each checkout; the runs are
    interleaved (every command of every checkout once per round), so that a busy machine
    slows all alike."""
    envs = {label: dict(env, PYTHONPATH=str(path)) for label, path in checkouts.items()}
    for label, path in checkouts.items():  # fill the cache
        subprocess.run(commands(path)["small run"], cwd=path, env=envs[label], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    times: dict[str, dict[str, list[tuple[float, float]]]] = {label: {} for label in checkouts}
    for _ in range(repeat):
        for label, path in checkouts.items():
            for name, argv in commands(path).items():
                times[label].setdefault(name, []).append(once(argv, path, envs[label]))
    return {label: {name: (statistics.median(t[0] for t in ts),
                           statistics.median(t[1] for t in ts)) for name, ts in by.items()}
            for label, by in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--against", type=Path, help="another checkout to measure alongside")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = bytecode_cached(dict(os.environ, E2H_CACHE_DIR=cache), cache)
        checkouts = {"this checkout": ROOT}
        if args.against:
            checkouts["against"] = args.against.resolve()
        results = measure(checkouts, env, args.repeat)
    for which, title in ((0, "wall"), (1, "CPU (user + system)")):
        print(f"{title}: median of {args.repeat} fresh processes each, seconds (overhead = "
              "minus 'python -c pass')")
        header = f"{'':16s}" + "".join(f"{label:>28s}" for label in results)
        if len(results) == 2:
            header += f"{'ratio':>10s}"
        print(header)
        for name in commands(ROOT):
            line = f"{name:16s}"
            for r in results.values():
                overhead = r[name][which] - r["python -c pass"][which]
                line += f"{r[name][which]:12.3f} (overhead {overhead:6.3f})"
            if len(results) == 2:
                a, b = results.values()
                line += f"{b[name][which] / a[name][which]:10.2f}"
            print(line)


if __name__ == "__main__":
    main()
