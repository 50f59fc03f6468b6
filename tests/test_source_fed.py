"""Inductors in series with flow sources and capacitors across pressure sources.

Such an element is driven: the sources fix its flow (its pressure across), it holds no
state, and the time derivative of the sources' signals gives the other quantity of its law.
The references are analytic solutions and, for tables, slopes computed here with numpy
from the table's points.
"""
from __future__ import annotations

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import analysis
from e2h_netlist.codegen import sheet, writer

# an inductor in series with a sinusoidal flow source, feeding an RC (a windkessel)
L_FED = """
name: l_fed
parameters: {L: 0.02, R: 1.2, C: 1.5, A: 5.0, w: 6.0, p0: 10.0}
signals:
  q: "A*sin(w*t)"
elements:
  inflow: {type: flow_source, nodes: [ground, m], Q: q}
  Lx: {type: inductor, nodes: [m, p], L: L, q0: 3}
  Cw: {type: capacitor, nodes: [p, ground], C: C, p0: p0}
  Rd: {type: resistor, nodes: [p, ground], R: R}
"""

# a capacitor across a sinusoidal pressure source, with a resistor beside it
C_FED = """
name: c_fed
parameters: {R: 2.0, C: 1.5, A: 5.0, w: 6.0, P0: 80}
signals:
  p: "P0 + A*sin(w*t)"
elements:
  src: {type: pressure_source, nodes: [s, ground], P: p}
  Cx: {type: capacitor, nodes: [s, ground], C: C, p0: 3}
  Rd: {type: resistor, nodes: [s, ground], R: R}
"""

# the same fed by tables: a periodic pressure table and a held flow table
TABLES = """
name: tables
parameters: {R: 2.0, C: 1.5, L: 0.05, Rl: 0.5, C2: 0.8}
signals:
  p_tab:
    table: {t: [0.0, 0.3, 0.5, 1.0], value: [0, 6, 2, 0]}
    periodic: true
  q_tab:
    table: {t: [0.2, 0.4, 0.9], value: [1, 4, -2]}
  p: "2*p_tab + 1"
elements:
  src: {type: pressure_source, nodes: [s, ground], P: p}
  Cx: {type: capacitor, nodes: [s, ground], C: C}
  Rd: {type: resistor, nodes: [s, ground], R: R}
  pump: {type: flow_source, nodes: [ground, m], Q: q_tab}
  Lx: {type: inductor, nodes: [m, n], L: L}
  Rl: {type: resistor, nodes: [n, k], R: Rl}
  C2: {type: capacitor, nodes: [k, ground], C: C2}
  R2: {type: resistor, nodes: [k, ground], R: R}
"""


def slope_reference(ts, vs, periodic, t):
    """A table's slope at t: that of the segment [t_i, t_i+1) holding t, zero outside."""
    ts, vs, t = np.asarray(ts, float), np.asarray(vs, float), np.asarray(t, float)
    if periodic:
        t = ts[0] + np.mod(t - ts[0], ts[-1] - ts[0])
    out = np.zeros_like(t)
    for i in range(len(ts) - 1):
        inside = (t >= ts[i]) & (t < ts[i + 1])
        out[inside] = (vs[i + 1] - vs[i]) / (ts[i + 1] - ts[i])
    return out


def both(text):
    net = e2h.load(text)
    return [e2h.compile(net, backend=b) for b in ("numpy", "c")]


def test_an_inductor_in_series_with_a_flow_source_holds_no_state():
    L, R, C, A, w, p0 = 0.02, 1.2, 1.5, 5.0, 6.0, 10.0
    tau = R * C
    t = np.linspace(0.0, 3.0, 61)
    # the RC node: C dp/dt = A sin(wt) - p/R, p(0) = p0
    k = A * R / (1 + (w * tau) ** 2)
    p = (p0 + k * w * tau) * np.exp(-t / tau) + k * (np.sin(w * t) - w * tau * np.cos(w * t))
    results = []
    for model in both(L_FED):
        assert model.states == ["Cw"]
        # one integrator for both backends (the default runs CVODE on C, BDF on numpy)
        res = model.simulate(t_end=3.0, t_eval=t, rtol=1e-10, atol=1e-10, method="BDF")
        assert np.allclose(res.Q["Lx"], A * np.sin(w * t), rtol=0, atol=1e-12)
        assert np.allclose(res.P["m"] - res.P["p"], L * A * w * np.cos(w * t), rtol=0, atol=1e-12)
        assert np.allclose(res.P["p"], p, rtol=1e-7, atol=1e-8)
        results.append(res)
    numpy_run, c_run = results
    for node in numpy_run.P:
        assert np.allclose(numpy_run.P[node], c_run.P[node], rtol=1e-12, atol=1e-12)


def test_a_capacitor_across_a_pressure_source_holds_no_state():
    R, C, A, w, P0 = 2.0, 1.5, 5.0, 6.0, 80.0
    t = np.linspace(0.0, 2.0, 41)
    for model in both(C_FED):
        assert model.states == []
        res = model.simulate(t_end=2.0, t_eval=t)
        pressure = P0 + A * np.sin(w * t)
        assert np.allclose(res.Q["Cx"], C * A * w * np.cos(w * t), rtol=0, atol=1e-12)
        assert np.allclose(res.V["Cx"], C * pressure, rtol=1e-14, atol=0)
        # the source's flow a -> b (s -> ground) is minus what it pushes into s
        assert np.allclose(res.Q["src"], -(C * A * w * np.cos(w * t) + pressure / R),
                           rtol=0, atol=1e-12)


def test_table_fed_elements_follow_the_piecewise_slope():
    """At a knot the slope is that of the segment being entered; a held table's slope is
    zero before its first and from its last point."""
    R, C, L = 2.0, 1.5, 0.05
    p_ts, p_vs = [0.0, 0.3, 0.5, 1.0], [0, 6, 2, 0]
    q_ts, q_vs = [0.2, 0.4, 0.9], [1, 4, -2]
    knots = [0.0, 0.2, 0.3, 0.4, 0.5, 0.9, 1.0, 1.3, 1.5]
    t = np.unique(np.concatenate([np.linspace(0.0, 1.7, 35), knots]))
    results = []
    for model in both(TABLES):
        assert model.states == ["C2"]
        res = model.simulate(t_end=1.7, t_eval=t, rtol=1e-10, atol=1e-10, method="BDF")
        p_rate = 2 * slope_reference(p_ts, p_vs, True, t)
        assert np.array_equal(res.Q["Cx"], C * p_rate)
        assert np.allclose(res.Q["Lx"], np.interp(t, q_ts, q_vs), rtol=0, atol=1e-12)
        assert np.allclose(res.P["m"] - res.P["n"], L * slope_reference(q_ts, q_vs, False, t),
                           rtol=0, atol=1e-12)
        results.append(res)
    numpy_run, c_run = results
    for what in ("P", "Q"):
        for name in getattr(numpy_run, what):
            assert np.allclose(getattr(numpy_run, what)[name], getattr(c_run, what)[name],
                               rtol=1e-12, atol=1e-12)


def test_the_generated_module_and_sheet_know_driven_elements(tmp_path):
    net = e2h.load(TABLES)
    written = writer.write_codegen(net, tmp_path / "tables", backend="numpy")
    assert written.states == ["C2"]
    module = writer.import_module(tmp_path / "tables" / "tables_numpy.py", "tables_fed")
    model = e2h.compile(net, backend="numpy")
    c = module.constants(module.parameters())
    y = module.initial(c)
    library_c = model.functions.constants(
        np.array([model.parameters[n] for n in model.equations.parameters]))
    for t in (0.0, 0.2, 0.3, 0.35, 0.4, 0.9, 1.25):
        out = module.outputs(t, y, c)
        q_cx = out[module.OUTPUTS.index("Q[Cx]")]
        assert q_cx == 1.5 * 2 * slope_reference([0.0, 0.3, 0.5, 1.0], [0, 6, 2, 0], True,
                                                 [t])[0]
        library = model.functions.outputs(np.array([t]), y.reshape(-1, 1), library_c)[:, 0]
        assert np.allclose(out, library, rtol=1e-14, atol=1e-14)
        assert np.allclose(module.rhs(t, y, c), model.functions.rhs(t, y, library_c),
                           rtol=1e-14, atol=1e-14)
    text = sheet.equations_sheet(net, model.program)
    assert "hold no state" in text and "| Cx | capacitor | src |" in text
    assert "| Lx | inductor | pump |" in text


def test_series_inductors_all_take_the_source_flow():
    """Two inductors in series with a flow source: both are driven."""
    text = """
name: series
signals: {q: "3*sin(2*t)"}
elements:
  F: {type: flow_source, nodes: [ground, a], Q: q}
  L1: {type: inductor, nodes: [a, b], L: 0.1}
  L2: {type: inductor, nodes: [c, b], L: 0.2}
  R: {type: resistor, nodes: [c, d], R: 1}
  C: {type: capacitor, nodes: [d, ground], C: 1}
"""
    verdict = analysis.analyse(e2h.load(text))
    assert verdict.valid, verdict.issues
    assert verdict.structure.driven == {"L1": [("F", 1)], "L2": [("F", -1)]}
    model = e2h.compile(e2h.load(text), backend="numpy")
    t = np.linspace(0, 1, 11)
    res = model.simulate(t_end=1.0, t_eval=t)
    assert model.states == ["C"]
    assert np.allclose(res.Q["L1"], 3 * np.sin(2 * t), atol=1e-12)
    assert np.allclose(res.Q["L2"], -3 * np.sin(2 * t), atol=1e-12)
    assert np.allclose(res.P["c"] - res.P["b"], 0.2 * -6 * np.cos(2 * t), atol=1e-12)


@pytest.mark.parametrize("text, code, culprit", [
    ("""
name: sources
elements:
  S1: {type: pressure_source, nodes: [a, ground], P: 1}
  S2: {type: pressure_source, nodes: [a, ground], P: 2}
  R1: {type: resistor, nodes: [a, ground], R: 1}
""", "pressure-loop", "S2"),
    ("""
name: two_capacitors
elements:
  S: {type: pressure_source, nodes: [s, ground], P: 1}
  C1: {type: capacitor, nodes: [s, m], C: 1}
  C2: {type: capacitor, nodes: [m, ground], C: 1}
  R1: {type: resistor, nodes: [s, ground], R: 1}
""", "pressure-loop", "C2"),
    ("""
name: sources
elements:
  F1: {type: flow_source, nodes: [ground, m], Q: 1}
  F2: {type: flow_source, nodes: [m, p], Q: 1}
  C1: {type: capacitor, nodes: [p, ground], C: 1}
""", "flow-cut-set", "F1"),
    ("""
name: parallel_inductors
elements:
  F: {type: flow_source, nodes: [ground, a], Q: 1}
  L1: {type: inductor, nodes: [a, ground], L: 1}
  L2: {type: inductor, nodes: [a, ground], L: 2}
""", "flow-cut-set", "F"),
    ("""
name: inductors_alone
elements:
  L1: {type: inductor, nodes: [ground, m], L: 1}
  L2: {type: inductor, nodes: [m, p], L: 1}
  C1: {type: capacitor, nodes: [p, ground], C: 1}
  R1: {type: resistor, nodes: [p, ground], R: 1}
""", "flow-cut-set", "L1"),
    ("""
name: chamber
elements:
  S: {type: pressure_source, nodes: [a, ground], P: 1}
  V: {type: chamber, nodes: [a, ground], E: 1, v0: 10}
  R1: {type: resistor, nodes: [a, ground], R: 1}
""", "pressure-loop", "V"),
])
def test_loops_and_cut_sets_without_one_storage_element_stay_refused(text, code, culprit):
    verdict = analysis.analyse(e2h.load(text))
    assert [(i.code, i.element) for i in verdict.issues] == [(code, culprit)]
