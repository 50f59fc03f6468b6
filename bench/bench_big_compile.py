"""Cold compile of big vessel trees, stage by stage, this code beside an earlier revision's.

Each measurement is a fresh Python process with its own empty compile cache, timing the
stages of ``e2h.compile(net, backend="c")`` one by one: load (YAML, validation, expression
parsing), analyse (the graph), derive (sympy equations and Jacobian), build (the program
split), runtime (the runtime-only cache entry: events collected, switching functions
printed; a revision without one shows 0), c_source (code generation), cc (the C compiler,
cache.shared_library) and ctypes (loading the library); then ``cached``, the whole
``e2h.compile`` in a second fresh process once the first has filled the cache. The earlier revision (default: where this branch left
main, ``git merge-base HEAD main``) is exported with ``git archive`` into a temporary
directory and run the same way, in the same run, so the ratios compare like with like on
this machine's load at the time. Trees come from bench/vessel_tree.py.

    python bench/bench_big_compile.py                          # 255, 1023, 4095 vessels
    python bench/bench_big_compile.py --sizes 255,1023 --old-sizes 255
    python bench/bench_big_compile.py --sizes 10000 --old-sizes "" --run 0.05

Wall time per stage is printed, and ``cpu``: the process's and its compilers' CPU seconds
(on a machine shared with other work the wall time carries the others' load too).
``--run T`` also simulates the new code's compiled tree for T seconds (CVODE when present).
The old revision's big trees take minutes a stage; ``--old-sizes`` says which to run.
"""
from __future__ import annotations

import argparse
import io
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGES = ("load", "analyse", "derive", "build", "runtime", "c_source", "cc", "ctypes")

CHILD = r"""
import json, os, resource, sys, time
sys.path.insert(0, sys.argv[1])  # the code under test
sys.path.insert(1, sys.argv[2])  # bench/, for vessel_tree
import vessel_tree as vt
import e2h_netlist as e2h
from e2h_netlist import analysis, cache, c_runtime, equations
from e2h_netlist.codegen import program as programs
from e2h_netlist.codegen.c_backend import c_source
assert os.path.dirname(e2h.__file__) == os.path.join(sys.argv[1], "e2h_netlist"), e2h.__file__
size, mode, run_for = int(sys.argv[3]), sys.argv[4], float(sys.argv[5])
text = vt.tree_netlist(vt.make_tree(size))
out = {}
def stage(name, f):
    t = time.perf_counter(); value = f(); out[name] = time.perf_counter() - t
    return value
if mode == "stages":
    net = stage("load", lambda: e2h.load(text))
    verdict = stage("analyse", lambda: analysis.analyse(net))
    eq = stage("derive", lambda: equations.derive(verdict))
    prog = stage("build", lambda: programs.build(eq))
    out["runtime"] = 0.0
    if hasattr(cache, "runtime"):  # the runtime-only entry a cached compile runs on
        from e2h_netlist.freeze import runtime_of
        rt = stage("runtime", lambda: runtime_of(prog))
    source = stage("c_source", lambda: c_source(prog))
    path = stage("cc", lambda: cache.shared_library(source))
    stage("ctypes", lambda: c_runtime.load(prog, source))
    out["elements"], out["states"] = len(net.elements), len(eq.x)
    # what e2h.compile keeps beside the library: the program, its source, the runtime entry
    # and the checked netlist (not timed)
    key = cache.netlist_key(net)
    cache.derived(key, lambda: prog)
    cache.text(key, "c-source", lambda: source)
    if hasattr(cache, "runtime"):
        cache.runtime(key, lambda: rt)
    from e2h_netlist import compiler
    compiler.read(text)  # and the netlist as read and checked
    if run_for > 0:
        model = e2h.compile(net, backend="c")
        from e2h_netlist.integrators import cvode
        kwargs = {"method": "CVODE"} if cvode.unavailable(model.functions) is None else {}
        res = stage("run", lambda: model.simulate(t_end=run_for, **kwargs))
        out["run_method"] = kwargs.get("method", "default")
        out["run_points"] = len(res.t)
else:
    t = time.perf_counter()
    model = e2h.compile(text, backend="c")
    out["cached"] = time.perf_counter() - t
    out["backend"] = model.backend
self, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
out["cpu"] = self.ru_utime + self.ru_stime + kids.ru_utime + kids.ru_stime
print(json.dumps(out))
"""


def child(code: Path, size: int, mode: str, cache_dir: str, run_for: float = 0.0) -> dict:
    # Python's bytecode cache on (as for an installed package), in the compile cache's
    # temporary directory: the cached compile then compiles no Python source either
    env = dict(os.environ, E2H_CACHE_DIR=cache_dir,
               PYTHONPYCACHEPREFIX=os.path.join(cache_dir, "pycache"))
    env.pop("PYTHONPATH", None)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    proc = subprocess.run([sys.executable, "-c", CHILD, str(code), str(ROOT / "bench"),
                           str(size), mode, str(run_for)], env=env, capture_output=True,
                          text=True, cwd=tempfile.gettempdir(), check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{code} {size} {mode} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def export(revision: str, into: str) -> Path:
    """The package of ``revision`` as files in ``into`` (git archive: no worktree, no index)."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", revision,
                           "e2h_netlist"], capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    return Path(into)


def measure(code: Path, size: int, run_for: float) -> dict:
    with tempfile.TemporaryDirectory(prefix="e2h-bench-big-") as tmp:
        result = child(code, size, "stages", tmp, run_for)
        result.update({k: v for k, v in child(code, size, "cached", tmp).items()
                       if k in ("cached", "backend")})
    return result


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="255,1023,4095", help="vessels, comma-separated")
    ap.add_argument("--old-sizes", default="255,1023",
                    help="the sizes the old revision runs too (empty: none)")
    ap.add_argument("--base", default=None, help="the old revision (default: merge-base with main)")
    ap.add_argument("--run", type=float, default=0.0, help="simulate the new model this long")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",") if s]
    old_sizes = {int(s) for s in args.old_sizes.split(",") if s}
    base = args.base or subprocess.run(["git", "-C", str(ROOT), "merge-base", "HEAD", "main"],
                                       capture_output=True, text=True,
                                       check=True).stdout.strip()
    columns = STAGES + ("total", "cpu", "cached")
    print(f"seconds, each a fresh process with an empty cache; old = {base[:10]}, new = "
          f"this tree; total = the stages' sum (a cold e2h.compile), cached = e2h.compile "
          f"in a new process with the cache filled")
    head = f"{'vessels':>7} {'elements':>8} {'code':>7} " + "".join(f"{c:>9}" for c in columns)
    print(head)
    print("-" * len(head))
    with tempfile.TemporaryDirectory(prefix="e2h-bench-old-") as old_dir:
        old_code = export(base, old_dir) if old_sizes & set(sizes) else None
        for size in sizes:
            rows = [("new", measure(ROOT, size, args.run))]
            if size in old_sizes:
                rows.append(("old", measure(old_code, size, 0.0)))
            for label, r in rows:
                r["total"] = sum(r[s] for s in STAGES)
                print(f"{size:7d} {r['elements']:8d} {label:>7} "
                      + "".join(f"{r[c]:9.2f}" for c in columns), flush=True)
            if len(rows) == 2:
                new, old = rows[0][1], rows[1][1]
                print(f"{'':7} {'':8} {'old/new':>7} "
                      + "".join(f"{old[c] / new[c]:9.1f}" if new[c] > 0 else f"{'':>9}"
                                for c in columns), flush=True)
            if "run" in rows[0][1]:
                r = rows[0][1]
                print(f"{'':17}simulated {args.run} s in {r['run']:.2f} s "
                      f"({r['run_method']}, {r['run_points']} points)")


if __name__ == "__main__":
    main()
