"""The runtime-only cache entry: what a model runs on without its sympy program.

Its breakpoints are the collected events' (:mod:`e2h_netlist.events`) at every parameter
set, its checks and names are the program's, it holds no sympy object, and a model compiled
from the cache runs to the same numbers as one compiled cold, without loading its program.
"""
import pickle
import subprocess
import sys

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import events, freeze, runtime
from conftest import ROOT, circuit
from test_events import rcr_netlist

CIRCUITS = {"windkessel3": circuit("windkessel3.yaml"),
            "four_chamber": circuit("eye2heart_4chamber.yaml"),
            "table": rcr_netlist()}


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))


@pytest.mark.parametrize("name", sorted(CIRCUITS))
def test_the_frozen_breakpoints_are_the_collected_ones(name, private_cache):
    model = e2h.compile(CIRCUITS[name])
    prog = model.program
    rt = freeze.runtime_of(prog)
    assert rt.breaks is not None
    collected = events.collect(prog)
    ready = runtime.ReadyEvents(rt, compiled=False, python_of=lambda: None)
    names = list(model.parameters)
    for scale in (1.0, 0.83, 1.37):  # the defaults, and every parameter scaled
        params = {n: model.parameters[n] * scale for n in names} if scale != 1.0 else None
        try:
            values, c = model.resolve(params)
        except e2h.NetlistError:  # a scaled set the netlist refuses (e.g. Ts > Tc)
            continue
        period = model.netlist.period_value(values)
        for t0, t1 in ((0.0, 3.0), (1.234, 7.5)):
            want = collected.breakpoints(dict(zip(prog.c, c)), t0, t1, period)
            got = ready.breakpoints(model, c, t0, t1, values)
            assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
            assert len(want[0]) > 0


def test_the_entry_holds_no_sympy_and_the_programs_names(private_cache):
    model = e2h.compile(circuit("closed_loop_heart.yaml"))
    prog = model.program
    rt = freeze.runtime_of(prog)
    data = pickle.dumps(rt, protocol=pickle.HIGHEST_PROTOCOL)
    code = ("import pickle, sys\n"
            "rt = pickle.loads(sys.stdin.buffer.read())\n"
            "print(rt.name, 'sympy' in sys.modules, 'networkx' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], input=data, capture_output=True,
                         check=True, cwd=ROOT).stdout.decode().split()
    assert out == ["closed_loop_heart", "False", "False"]
    assert rt.output_names == prog.output_names and rt.checks == prog.checks
    assert rt.states == prog.eq.states and rt.n_constants == len(prog.c)
    assert np.array_equal(rt.jac_rows, prog.jac_rows)
    assert len(rt.owners) == len(events.collect(prog).switches) > 0  # the valves switch
    assert rt.switch_source == events.c_switch_source(prog, events.collect(prog).switches)


def test_a_model_from_the_cache_runs_as_a_cold_one_without_its_program(private_cache):
    text = circuit("closed_loop_heart.yaml")
    cold = e2h.compile(text)
    first = cold.simulate(t_end=2.0, t_eval=np.linspace(0.0, 2.0, 41))
    warm = e2h.compile(text)
    again = warm.simulate(t_end=2.0, t_eval=np.linspace(0.0, 2.0, 41))
    assert callable(warm._program)  # the run read the runtime entry only
    assert again.stats["method"] == first.stats["method"] == "CVODE"
    for name in first.P:
        assert np.array_equal(again.P[name], first.P[name])
    assert warm.program.output_names == cold.program.output_names  # loaded when asked for
