"""The element kinds of svZeroDSolver's closed-loop heart, each against an exact solution:
the inertial valve, the exponential chamber, and the pressure source that follows a node's
pressure; their checks; and the analytic Jacobian of a circuit holding all three against
central differences, on both backends.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import e2h_netlist as e2h
from e2h_netlist.analysis import analyse
from e2h_netlist.elements import ELEMENT_KINDS
from e2h_netlist.errors import NetlistError
from e2h_netlist.importers import import_svzerod

BACKENDS = ["numpy", "c"]


VALVE_BETWEEN_SOURCES = """
name: valve_between_sources
parameters: {L: 0.5, R: 2.0, P0: 10.0, P1: 4.0, P2: 3.0, t1: 1.0, t2: 2.0}
signals:
  dp: "where(t <= t1, P0, where(t <= t2, -P1, P2))"
elements:
  up: {type: pressure_source, nodes: [a, ground], P: dp}
  V: {type: inertial_valve, nodes: [a, b], L: L, R: R}
  down: {type: pressure_source, nodes: [b, ground], P: 0}
"""


def _valve_between_sources():
    return e2h.load(VALVE_BETWEEN_SOURCES)


def _valve_exact(t, L=0.5, R=2.0, P0=10.0, P1=4.0, P2=3.0, t1=1.0, t2=2.0):
    """L dQ/dt = dp - R Q from Q = 0: it rises to q1 under P0, decelerates under -P1 and
    closes at t_c, stays shut at 0 until the drop turns positive at t2, then opens again."""
    tau = L / R
    q1 = P0 / R * (1 - math.exp(-t1 / tau))
    t_close = t1 + tau * math.log(1 + R * q1 / P1)
    q = np.where(t < t1, P0 / R * (1 - np.exp(-t / tau)),
                 (q1 + P1 / R) * np.exp(-(t - t1) / tau) - P1 / R)
    q = np.where((t >= t_close) & (t < t2), 0.0, q)
    q = np.where(t >= t2, P2 / R * (1 - np.exp(-(t - t2) / tau)), q)
    return q, t_close


@pytest.mark.parametrize("backend", BACKENDS)
def test_inertial_valve_closes_when_its_flow_stops_and_stays_shut(backend):
    """Between two pressure sources (the drop P0, then -P1, then P2): its flow follows the
    inertance's law, stops at the exact closing time, stays exactly 0 (no drift: the
    state's derivative is 0 there) while the drop is negative, and opens again from 0."""
    model = e2h.compile(_valve_between_sources(), backend=backend)
    q_exact, t_close = _valve_exact(np.array([0.0]))
    t = np.sort(np.concatenate([np.linspace(0, 3, 601), [t_close - 1e-7, t_close + 1e-7]]))
    res = model.simulate(t_end=3.0, t_eval=t, rtol=1e-10, atol=1e-12)
    q_exact, _ = _valve_exact(t)
    assert np.max(np.abs(res.Q["V"] - q_exact)) < 1e-8 * np.max(q_exact)
    shut = (t > t_close) & (t < 2.0)
    assert np.all(res.Q["V"][shut] == 0.0)  # passed flow, exactly
    assert res.Q["V"][np.searchsorted(t, t_close - 1e-7)] > 0
    assert np.all(res.Q["V"] >= 0)
    assert res.Q["V"][-1] == pytest.approx(q_exact[-1], rel=1e-8)


def test_inertial_valve_closing_is_located_as_a_switch():
    """The closing is a state event (docs/events.md): CVODE stops there."""
    model = e2h.compile(_valve_between_sources(), backend="c")
    res = model.simulate(t_end=3.0, rtol=1e-10, atol=1e-12)
    assert res.stats["switches"] >= 1


def test_inertial_valve_law_and_checks():
    k = ELEMENT_KINDS["inertial_valve"]
    x, a = sp.symbols("x a", real=True)
    L, R = sp.symbols("L R", positive=True)
    rate = k.derivative({"L": L, "R": R}, x, k.flow({"L": L, "R": R}, x), a)
    assert sp.simplify(rate.subs({x: 2, a: -1}) - (-1 - 2 * R) / L) == 0  # open: flowing
    assert sp.simplify(rate.subs({x: -1e-30, a: 3}) - (3 + 1e-30 * R) / L) == 0  # opening
    assert rate.subs({x: 0, a: -1}) == 0 and rate.subs({x: -1e-30, a: 0}) == 0  # closed
    assert k.flow({}, x).subs(x, -1e-30) == 0 and k.flow({}, x).subs(x, 2) == 2
    assert [p.code for p in k.value_problems({"R": -1.0, "q0": -2.0})] == \
        ["negative-resistance", "negative-valve-flow"]
    assert k.value_problems({"R": 0.0, "q0": 0.0}) == []
    with pytest.raises(NetlistError, match="q0 .* must not be negative"):
        e2h.load(VALVE_BETWEEN_SOURCES.replace("R: R}", "R: R, q0: -1}"))


@pytest.mark.parametrize("backend", BACKENDS)
def test_exponential_chamber_drains_as_its_law_says(backend):
    """A chamber with P = Kp (exp(Kv (V - V0)) - 1) (E = 0) draining through R into ground:
    w = exp(-Kv (V - V0)) obeys dw/dt = (Kv Kp / R)(1 - w), so V is known exactly. Its V0
    reads the pressure of a source node (Vaso - k P(s)), as the import's left atrium does."""
    net = e2h.load("""
name: exponential_drain
parameters: {Kp: 9.2, Kv: 0.008, Vaso: 9.4, k: 1.1, Ps: 8.0, R: 0.1, v0: 150.0}
elements:
  src: {type: pressure_source, nodes: [s, ground], P: Ps}
  Rs: {type: resistor, nodes: [s, ground], R: 1.0}
  A: {type: exponential_chamber, nodes: [a, ground], E: 0, Kp: Kp, Kv: Kv, V0: Vaso - k*P(s),
      v0: v0}
  R: {type: resistor, nodes: [a, ground], R: R}
""")
    model = e2h.compile(net, backend=backend)
    t = np.linspace(0, 2.0, 41)
    res = model.simulate(t_end=2.0, t_eval=t, rtol=1e-11, atol=1e-12)
    Kp, Kv, V0, R = 9.2, 0.008, 9.4 - 1.1 * 8.0, 0.1
    w0 = math.exp(-Kv * (150.0 - V0))
    w = 1 - (1 - w0) * np.exp(-Kv * Kp * t / R)
    assert np.allclose(res.V["A"], V0 - np.log(w) / Kv, rtol=1e-8)
    assert np.allclose(res.P["a"], Kp * (1 / w - 1), rtol=1e-8)


def test_exponential_chamber_law():
    k = ELEMENT_KINDS["exponential_chamber"]
    x = sp.Symbol("x", real=True)
    E, Kp, Kv, V0 = sp.symbols("E Kp Kv V0", positive=True)
    f = {"E": E, "Kp": Kp, "Kv": Kv, "V0": V0, "v0": sp.Float(40)}
    law = k.pressure_across(f, x)
    assert sp.simplify(law - (E * (x - V0) + Kp * (sp.exp(Kv * (x - V0)) - 1))) == 0
    assert k.derivative(f, x, sp.Symbol("q"), 0) == sp.Symbol("q") and k.volume(f, x) == x
    assert k.fields["V0"].depends == "state" and k.fields["Kv"].depends == "parameters"
    assert [p.code for p in k.value_problems({"v0": -1.0})] == ["negative-initial-volume"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_pressure_source_following_a_chamber(backend):
    """Kim's intramyocardial compliance: Cim from m to a node held at k P(v), v a chamber,
    m fed from a source Ps through R. The chamber (E, V0) exchanges volume with a capacitor
    Cw through Rv: d = P_v - P_w decays at lam = (E + 1/Cw)/Rv, so P_v = P_inf + b e^(-lam t)
    with b = E d0/(Rv lam); u = P_m - k P_v obeys R Cim du/dt = Ps - u - k P_v: u = Ps - k
    P_inf + B e^(-lam t) + D e^(-t/tau), tau = R Cim, B = -k b / (1 - lam tau)."""
    net = e2h.load("""
name: following_source
parameters: {Ps: 100.0, R: 2.0, C: 0.25, kfr: 0.5, E: 2.0, V0: 10.0}
elements:
  src: {type: pressure_source, nodes: [s, ground], P: Ps}
  R: {type: resistor, nodes: [s, m], R: R}
  Cim: {type: capacitor, nodes: [m, pim], C: C, p0: 5.0}
  Pim: {type: pressure_source, nodes: [pim, ground], P: kfr*P(v)}
  LV: {type: chamber, nodes: [v, ground], E: E, V0: V0, v0: 40.0}
  Rv: {type: resistor, nodes: [v, w], R: 1.0}
  Cw: {type: capacitor, nodes: [w, ground], C: 1.0, p0: 20.0}
""")
    model = e2h.compile(net, backend=backend)
    t = np.linspace(0, 3.0, 31)
    res = model.simulate(t_end=3.0, t_eval=t, rtol=1e-11, atol=1e-12)
    k, Ps, tau, E, Rv, Cw = 0.5, 100.0, 2.0 * 0.25, 2.0, 1.0, 1.0
    pv0, d0 = 2.0 * (40.0 - 10.0), 2.0 * (40.0 - 10.0) - 20.0
    lam = (E + 1 / Cw) / Rv
    b = E * d0 / (Rv * lam)
    p_inf = pv0 - b
    B = -k * b / (1 - lam * tau)
    D = 5.0 - (Ps - k * p_inf) - B
    u = Ps - k * p_inf + B * np.exp(-lam * t) + D * np.exp(-t / tau)
    assert np.allclose(res.P["v"], p_inf + b * np.exp(-lam * t), rtol=1e-9)
    assert np.allclose(res.P["pim"], k * res.P["v"], rtol=1e-12)
    assert np.allclose(res.P["m"] - res.P["pim"], u, rtol=1e-8)
    assert np.allclose(res.V["Cim"], 0.25 * u, rtol=1e-8)


def _refused(text):
    verdict = analyse(e2h.load(text))
    return verdict.codes


def test_a_law_that_reads_pressures_is_checked_where_it_sits():
    base = """
name: follow
elements:
  src: {type: pressure_source, nodes: [s, ground], P: 10}
  R1: {type: resistor, nodes: [s, m], R: 1}
  R2: {type: resistor, nodes: [m, ground], R: 1}
  C1: {type: capacitor, nodes: [c, ground], C: 1}
  Rc: {type: resistor, nodes: [c, ground], R: 1}
"""
    # following a compliance-free node: its pressure is solved after the forest's
    assert _refused(base + "  F: {type: pressure_source, nodes: [f, ground], P: 2*P(m)}\n"
                    "  Rf: {type: resistor, nodes: [f, ground], R: 1}\n") == \
        ["pressure-reads-free-node"]
    # following a capacitor's node: fine
    assert _refused(base + "  F: {type: pressure_source, nodes: [f, ground], P: 2*P(c)}\n"
                    "  Rf: {type: resistor, nodes: [f, ground], R: 1}\n") == []
    # two sources that follow each other
    assert _refused(base + "  F: {type: pressure_source, nodes: [f, ground], P: 2*P(g)}\n"
                    "  G: {type: pressure_source, nodes: [g, ground], P: 2*P(f)}\n"
                    "  Rf: {type: resistor, nodes: [f, g], R: 1}\n") == \
        ["pressure-reads-itself", "pressure-reads-itself"]
    # a capacitor across a following source is a loop of pressure-fixing elements
    assert _refused(base + "  F: {type: pressure_source, nodes: [f, ground], P: 2*P(c)}\n"
                    "  Cf: {type: capacitor, nodes: [f, ground], C: 1}\n") == ["pressure-loop"]


def _dense_jacobian(model, t, y, c):
    f = model.functions
    jac = np.zeros((len(y), len(y)))
    np.add.at(jac, (f.rows, f.cols), f.jac_values(t, y, c))
    return jac


@pytest.fixture(scope="module")
def heart():
    return import_svzerod("tests/svzerod_cases/closedLoopHeart_withCoronaries.json")


@pytest.mark.parametrize("backend", BACKENDS)
def test_heart_jacobian_matches_central_differences(heart, backend):
    """svZeroDSolver's heart with its coronaries (every new kind: inertial valves open and
    closed, exponential atria, a left atrium whose law reads the pulmonary pressure,
    sources following the ventricles): the derived Jacobian against central differences
    at states along a run, away from the valves' switches."""
    model = e2h.compile(heart.netlist, backend=backend)
    _, c = model.resolve()
    c = c.tolist()
    times = np.linspace(0.05, 1.0, 7)
    run = model.simulate(t_end=1.0169, t_eval=times, rtol=1e-10, atol=1e-12)
    checked = np.zeros(len(model.states), dtype=int)
    for k, t in enumerate(times):
        y = run.y[:, k].copy()
        jac = _dense_jacobian(model, t, y, c)
        terms = np.abs(jac) @ np.abs(y)
        for j in range(len(y)):
            h = 1e-6 * max(abs(y[j]), 1e-2)
            up, down = y.copy(), y.copy()
            up[j] += h
            down[j] -= h
            fu, fd = model.functions.rhs(t, up, c), model.functions.rhs(t, down, c)
            f0 = model.functions.rhs(t, y, c)
            if not np.allclose(fu - f0, f0 - fd, rtol=1e-3, atol=1e-9 * np.max(np.abs(f0))):
                continue  # a switch lies within h: no derivative to compare there
            fdiff = (fu - fd) / (2 * h)
            # the difference quotient's own rounding: ulps of the terms f sums (their
            # size |J| |y|: flows of 1e4 that cancel to a rate of 30) over h
            rounding = 256 * np.finfo(float).eps * (terms + np.abs(f0)) / h
            scale = np.abs(jac[:, j]) + np.abs(fdiff)
            assert np.all(np.abs(jac[:, j] - fdiff) <= 1e-5 * scale + rounding), \
                (t, model.states[j])
            checked[j] += 1
    # a closed valve sits on its switch (Q = 0): its own column is skipped there
    assert np.all(checked >= 2) and checked.sum() > 0.8 * len(times) * len(model.states)


def test_heart_backends_agree(heart):
    """The C and numpy functions of the heart give the same right-hand side and Jacobian
    along a run, and the same run."""
    models = [e2h.compile(heart.netlist, backend=b) for b in BACKENDS]
    _, c = models[0].resolve()
    c = c.tolist()
    t = np.linspace(0, 1.0169, 101)
    runs = [m.simulate(t_end=1.0169, t_eval=t, rtol=1e-10, atol=1e-12, method="BDF")
            for m in models]
    for k in range(0, 101, 10):
        y = runs[0].y[:, k]
        f = [m.functions.rhs(t[k], y, c) for m in models]
        j = [m.functions.jac_values(t[k], y, c) for m in models]
        assert np.allclose(f[0], f[1], rtol=1e-12, atol=1e-12 * np.max(np.abs(f[0])))
        assert np.allclose(j[0], j[1], rtol=1e-12, atol=1e-12 * np.max(np.abs(j[0])))
    for name in ("P_LV:CLH", "V_LA:CLH", "Q_LV:CLH", "volume_im:LCA",
                 "pressure:LCA:J_heart_inlet"):
        a, b = (heart.names.values(r, name) for r in runs)
        assert np.allclose(a, b, rtol=1e-6, atol=1e-6 * np.max(np.abs(a))), name
