"""The C runtime: loading a circuit's library, calling it, and falling back to numpy.

The generator (tests/test_c_backend.py compares what it prints against the numpy backend)
never loads anything; this is the part that does.
"""
import ctypes
import threading

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import c_runtime, cache, compiler
from e2h_netlist.codegen import c_backend
from conftest import circuit, netlist

TWO = """
name: chain
parameters: {R: 2.0, C1: 1.5, C2: 0.5}
elements:
  C1: {type: capacitor, nodes: [a, ground], C: C1, p0: 10}
  R1: {type: resistor, nodes: [a, b], R: R}
  C2: {type: capacitor, nodes: [b, ground], C: C2, p0: 0}
"""
ONE = """
name: chain
parameters: {R: 2.0, C1: 1.5}
elements:
  C1: {type: capacitor, nodes: [a, ground], C: C1, p0: 10}
  R1: {type: resistor, nodes: [a, ground], R: R}
"""


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))


def test_the_library_computes_what_the_analytic_circuit_gives(private_cache):
    """Two capacitors through a resistor: C1 dp1/dt = -(p1 - p2)/R, C2 dp2/dt = (p1 - p2)/R."""
    prog = compiler.program(netlist(TWO))
    functions = c_runtime.load(prog, c_backend.c_source(prog))
    assert isinstance(functions, c_runtime.CFunctions)
    c = functions.constants([2.0, 1.5, 0.5])
    states = list(prog.eq.states)
    first = np.array(["C1" in s for s in states])
    np.testing.assert_array_equal(functions.initial(c), np.where(first, 10.0, 0.0))
    y = np.where(first, 3.0, 1.0)
    q = (3.0 - 1.0) / 2.0
    np.testing.assert_allclose(functions.rhs(0.0, y, c), np.where(first, -q / 1.5, q / 0.5),
                               rtol=1e-15)


def test_a_library_of_another_layout_is_refused(private_cache):
    one, two = compiler.program(netlist(ONE)), compiler.program(netlist(TWO))
    path = cache.shared_library(c_backend.c_source(one))
    with pytest.raises(OSError, match="layout"):
        c_runtime.CFunctions(two, ctypes.CDLL(str(path)), path)


def test_inputs_of_the_wrong_length_are_refused(private_cache):
    prog = compiler.program(netlist(TWO))
    functions = c_runtime.load(prog, c_backend.c_source(prog))
    with pytest.raises(ValueError, match="p must have 3 values"):
        functions.constants([1.0, 2.0])
    with pytest.raises(ValueError, match=f"c must have {len(prog.c)} values, got \\(1,\\)"):
        functions.rhs(0.0, np.zeros(2), [1.0])
    with pytest.raises(ValueError, match="y must hold 2 states at 4 times"):
        functions.outputs(np.zeros(4), np.zeros((2, 3)), functions.constants([2.0, 1.5, 0.5]))


def test_threads_each_have_their_own_buffers(private_cache):
    """The right-hand side writes into per-thread buffers: threads do not see each other's."""
    model = e2h.compile(circuit("rc_ladder.yaml"), backend="numpy")
    prog, (_, c) = model.program, model.resolve()
    functions = c_runtime.load(prog, c_backend.c_source(prog))
    reference = model.functions
    rng = np.random.default_rng(3)
    states = [rng.uniform(0.0, 100.0, len(prog.eq.x)) for _ in range(8)]
    failures = []

    def work(y):
        for _ in range(200):
            if not np.allclose(functions.rhs(0.0, y, c), reference.rhs(0.0, y, c),
                               rtol=1e-12, atol=0.0):
                failures.append(y)
                return

    threads = [threading.Thread(target=work, args=(y,)) for y in states]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not failures


def test_no_compiler_falls_back_to_numpy_with_a_warning(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/e2h-cc")
    net = e2h.load(circuit("windkessel3.yaml"))
    with pytest.warns(c_runtime.CBackendWarning, match="not available.*e2h-cc.*not found"):
        model = e2h.compile(net, backend="c")
    assert model.backend == "numpy"
    res = model.simulate(t_end=0.8, t_eval=[0.8])
    ref = e2h.compile(net, backend="numpy").simulate(t_end=0.8, t_eval=[0.8])
    np.testing.assert_allclose(res.y, ref.y, rtol=1e-9)


def test_a_failing_compiler_falls_back_to_numpy_with_its_message(monkeypatch, tmp_path):
    fake = tmp_path / "broken-cc"
    fake.write_text("#!/bin/sh\necho 'broken-cc: internal error' >&2\nexit 3\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))
    with pytest.warns(c_runtime.CBackendWarning, match="(?s)exit 3.*internal error"):
        model = e2h.compile(circuit("rc_ladder.yaml"), backend="c")
    assert model.backend == "numpy"
