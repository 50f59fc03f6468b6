"""Newton's method for an implicit cluster where its residual cannot be balanced.

A compliance-free node at a large pressure whose flows are tiny (a patient model's junction,
1.3e5 dyn/cm^2 with flows of 3e-5 cm^3/s at an instant): one float of pressure changes the
residual by more than a fraction newton.BALANCE of its flows, so no float balances it. From
the last solution (the warm start every evaluation after the first makes) the Newton step
is below the floats' spacing; the iteration must still end there, at the sign change within
rounding, not fail. Checked on both backends against the law's closed form: the stenosis
carries the inductor's flow Q, so P(J) = P(c) + (R + S|Q|) Q.
"""
from __future__ import annotations

import numpy as np
import pytest

import e2h_netlist as e2h
from conftest import netlist

TINY = """
name: tiny_flow
parameters: {Ps: 131456.3}
elements:
  src: {type: pressure_source, nodes: [s, ground], P: Ps}
  L: {type: inductor, nodes: [s, J], L: 10.0, q0: 2.7e-5}
  ST: {type: stenosis, nodes: [J, c], R: 7.459184919443781, S: 0.0023755519859598724}
  C: {type: capacitor, nodes: [c, ground], C: 1.0e-6, p0: 131456.26}
  Rd: {type: resistor, nodes: [c, ground], R: 1.0e9}
"""
R, S = 7.459184919443781, 0.0023755519859598724


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_a_cluster_at_a_large_pressure_with_tiny_flows_is_solved_again_and_again(
        backend, tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path))
    model = e2h.compile(netlist(TINY), backend=backend)
    if model.backend != backend:
        pytest.skip("the C backend cannot build here")
    assert [b.nodes for b in model.equations.blocks] == [["J"]]
    f = model.functions
    c = model.resolve()[1].tolist()
    order = model.states
    names = model.program.output_names
    rng = np.random.default_rng(5)
    for _ in range(40):
        q = rng.uniform(1e-5, 5e-5)
        pc = 131456.26 + rng.uniform(-0.05, 0.05)
        y = np.array([{"L": q, "C": pc}[n] for n in order])
        for _ in range(3):  # each evaluation starts from the one before: its solution
            f.rhs(0.1, y, c)  # raises where no solution is found
        out = dict(zip(names, f.outputs(np.array([0.1]), y[:, None], c)[:, 0]))
        assert out["P[J]"] == pytest.approx(pc + (R + S * q) * q, rel=1e-15, abs=1e-10)
        assert out["Q[ST]"] == pytest.approx(q, rel=1e-6)
