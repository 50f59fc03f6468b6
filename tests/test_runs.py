"""The parallel runner: one compile per worker, the runs in the caller's order, and the
worker count taken from the machine."""
import os

from e2h_netlist import equations, metrics, runs
from conftest import circuit


def test_runs_share_one_compiled_model(monkeypatch, tmp_path):
    """runs.run_all compiles once per worker and never between runs."""
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path))  # empty: the one compile derives
    calls = []
    derive = equations.derive

    def counting(structure):
        calls.append(1)
        return derive(structure)

    monkeypatch.setattr(equations, "derive", counting)
    preset = metrics.MetricSet(means={"MAP": metrics.Quantity("P", "art")})
    sets = {hr: {"HR": hr} for hr in (60.0, 75.0, 90.0)}
    out = runs.run_all(circuit("closed_loop_heart.yaml"), sets, preset,
                       keep={"P": ("art",)}, workers=1)
    assert len(calls) == 1
    assert list(out) == [60.0, 75.0, 90.0]
    assert [round(r.trace.period, 9) for r in out.values()] == [1.0, 0.8, round(60 / 90, 9)]
    assert all(r.metrics["MAP"] > 0 and r.beats >= 1 for r in out.values())


def test_the_default_worker_count_is_the_machines(monkeypatch):
    assert runs.default_workers() == (os.cpu_count() or 1)
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # a machine that cannot tell
    assert runs.default_workers() == 1
