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
from e2h_netlist.elements import ELEMENT_KINDS, MODE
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


VALVE_ON_A_SINE = """
name: valve_on_a_sine
parameters: {L: 0.05, A: 10.0, P1: 4.0, w: 6.283185307179586}
elements:
  up: {type: pressure_source, nodes: [a, ground], P: A*sin(w*t)}
  V: {type: inertial_valve, nodes: [a, b], L: L}
  down: {type: pressure_source, nodes: [b, ground], P: P1}
"""


def _sine_valve_exact(t, L=0.05, A=10.0, P1=4.0, w=2 * math.pi):
    """L dQ/dt = A sin(w t) - P1 while open: it opens where the drop turns positive, at
    t_o = asin(P1/A)/w in each period, Q = A/(L w) (cos w t_o - cos w t) - P1 (t - t_o)/L
    from there, and closes where that falls back to 0 (t_c, found by brentq on the formula);
    shut from the start (the drop is -P1 there) and between t_c and the next opening."""
    from scipy.optimize import brentq

    period = 2 * math.pi / w
    t_o = math.asin(P1 / A) / w

    def q(s):
        return A / (L * w) * (np.cos(w * t_o) - np.cos(w * (s + t_o))) - P1 / L * s

    open_for = brentq(q, 0.26 * period, 0.99 * period)  # t_c - t_o
    phase = np.mod(np.asarray(t, dtype=float) - t_o, period)
    before = np.asarray(t, dtype=float) < t_o
    return np.where((phase < open_for) & ~before, q(phase), 0.0), t_o, t_o + open_for, period


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_inertial_valve_on_a_sine_opens_and_closes_at_the_exact_times(backend, rtol):
    """Between a sinusoidal pressure and a constant one, over three periods: its flow at two
    output times only (one in a shut phase: exactly 0; one open), at 581, and at the
    solver's own steps, against the exact solution; the steps stop at every exact opening
    and closing time, and the flow is exactly 0 while shut. CVODE on the C backend, scipy's
    BDF on numpy's: the mode of the valve is set at every restart by either."""
    model = e2h.compile(e2h.load(VALVE_ON_A_SINE), backend=backend)
    method = "CVODE" if backend == "c" else "BDF"
    _, t_o, t_c, period = _sine_valve_exact(0.0)
    scale = 30.0 * rtol if backend == "c" else 200.0 * rtol  # of the peak flow
    peak = np.max(_sine_valve_exact(np.linspace(0, 1, 2001))[0])
    for t_end in (2.9, 2.3):  # the valve shut there, and open
        res = model.simulate(t_end=t_end, t_eval=[0.0, t_end], rtol=rtol, atol=1e-2 * rtol,
                             method=method)
        exact = _sine_valve_exact(res.t)[0]
        assert res.Q["V"][0] == 0.0 and exact[0] == 0.0
        if exact[-1] == 0.0:
            assert res.Q["V"][-1] == 0.0
        else:
            assert abs(res.Q["V"][-1] - exact[-1]) <= scale * peak
    t = np.linspace(0, 2.9, 581)
    res = model.simulate(t_end=2.9, t_eval=t, rtol=rtol, atol=1e-2 * rtol, method=method)
    exact = _sine_valve_exact(t)[0]
    assert np.max(np.abs(res.Q["V"] - exact)) <= scale * peak
    shut = exact == 0.0
    assert shut.sum() > 200 and np.all(res.Q["V"][shut] == 0.0)
    steps = model.simulate(t_end=2.9, rtol=rtol, atol=1e-2 * rtol, method=method)
    # the opening is where the sources' drop turns positive: exact; the closing where the
    # flow falls to 0: within the flow's error over its slope there
    slope = abs(10.0 * math.sin(2 * math.pi * t_c) - 4.0) / 0.05
    for k in range(3):
        assert np.min(np.abs(steps.t - (t_o + k * period))) < 1e-9
        assert np.min(np.abs(steps.t - (t_c + k * period))) < 2 * scale * peak / slope + 1e-9
    exact = _sine_valve_exact(steps.t)[0]
    assert np.max(np.abs(steps.Q["V"] - exact)) <= scale * peak
    # at a located closing the step ends on its far side, a few ulps of time past Q = 0
    assert np.min(steps.Q["V"]) > -1e-11 * peak


def test_inertial_valve_on_a_sine_both_backends_agree():
    """CVODE (C backend) and scipy's BDF (numpy backend), each at rtol 1e-10, agree."""
    t = np.linspace(0, 2.9, 291)
    runs = [e2h.compile(e2h.load(VALVE_ON_A_SINE), backend=b).simulate(
        t_end=2.9, t_eval=t, rtol=1e-10, atol=1e-12, method=m)
        for b, m in (("c", "CVODE"), ("numpy", "BDF"))]
    peak = np.max(runs[0].Q["V"])
    assert np.max(np.abs(runs[0].Q["V"] - runs[1].Q["V"])) < 1e-8 * peak
    assert np.array_equal(runs[0].Q["V"] == 0.0, runs[1].Q["V"] == 0.0)


@pytest.mark.parametrize("method,rtol,atol,t_end", [
    ("CVODE", 1e-6, 1e-12, 0.5), ("CVODE", 1e-8, 1e-12, None), ("CVODE", 1e-10, 1e-12, 0.5),
    ("CVODE", 1e-8, 1e-8, 0.7), ("BDF", 1e-6, 1e-8, None)])
def test_closed_loop_with_coronaries_at_two_output_times(method, rtol, atol, t_end):
    """svZeroDSolver's closedLoopHeart_withCoronaries, imported, with only two output times:
    schedules on which CVODE stopped with repeated convergence failures and scipy's BDF
    with a step below the spacing of floats, when the valves' laws were evaluated live at
    every Newton iterate (a tricuspid valve closed since t = 0 left at Q = 4e-19 against a
    negative pressure across: no implicit step out). Each now runs, and its end state
    agrees with a run at rtol 1e-10 and 581 output times."""
    import os

    imp = import_svzerod(os.path.join(os.path.dirname(__file__), "svzerod_cases",
                                      "closedLoopHeart_withCoronaries.json"))
    t_end = imp.t_end if t_end is None else t_end
    backend = "c" if method == "CVODE" else "numpy"
    model = e2h.compile(imp.netlist, backend=backend)
    res = model.simulate(t_end=t_end, t_eval=[0.0, t_end], rtol=rtol, atol=atol,
                         method=method)
    ref_model = model if backend == "c" else e2h.compile(imp.netlist, backend="c")
    ref = ref_model.simulate(t_end=t_end, t_eval=np.linspace(0.0, t_end, 581), rtol=1e-10,
                             atol=1e-12, method="CVODE")
    for name in res.P:
        p = ref.P[name]
        assert abs(res.P[name][-1] - p[-1]) <= 3e3 * rtol * np.max(np.abs(p)) + 1e-9, name
    for name in res.V:
        v = ref.V[name]
        assert abs(res.V[name][-1] - v[-1]) <= 3e3 * rtol * np.max(np.abs(v)) + 1e-9, name


def test_inertial_valve_closing_is_located_as_a_switch():
    """The closing is a state event (docs/events.md): CVODE stops there."""
    model = e2h.compile(_valve_between_sources(), backend="c")
    res = model.simulate(t_end=3.0, rtol=1e-10, atol=1e-12)
    assert res.stats["switches"] >= 1


def test_inertial_valve_law_and_checks():
    """The law in each mode (open 1, closed 0), its switching function, and the mode it
    goes on in: from the state at a start, and from its mode at a restart."""
    k = ELEMENT_KINDS["inertial_valve"]
    x, a, m = sp.symbols("x a m", real=True)
    L, R = sp.symbols("L R", positive=True)
    f = {"L": L, "R": R, MODE: m}
    rate = k.derivative(f, x, k.flow(f, x), a)
    assert sp.simplify(rate.subs(m, 1) - (a - R * x) / L) == 0  # open: inductor and R
    assert rate.subs(m, 0) == 0 and k.flow(f, x).subs(m, 0) == 0  # closed: frozen, no flow
    assert k.flow(f, x).subs(m, 1) == x
    g = k.mode_switch(f, x, a)
    assert g.subs(m, 1) == x and g.subs(m, 0) == a  # the flow open, the pressure closed
    closed, opened = k.modes.index("closed"), k.modes.index("open")
    # values: the switching function in each mode, (pressure across, flow)
    assert k.next_mode(None, [-1.0, 0.0], False) == closed  # a start: no flow, no push
    assert k.next_mode(None, [-1.0, 2.0], False) == opened  # flowing: open
    assert k.next_mode(None, [0.5, 0.0], False) == opened  # pushed: open
    assert k.next_mode(opened, [-1.0, 3e-19], True) == closed  # its flow's fall located
    assert k.next_mode(opened, [-1.0, 3e-19], False) == opened  # still flowing forward
    assert k.next_mode(closed, [-1.0, 4e-19], False) == closed  # held, whatever Q reads
    assert k.next_mode(closed, [0.0, 0.0], True) == opened  # its pressure's rise located
    assert k.next_mode(closed, [0.0, 0.0], False) == closed
    assert k.next_mode(closed, [2.0, 0.0], False) == opened  # a jump of the pressure
    assert k.mode_state(closed, -1e-18) == 0.0 and k.mode_state(opened, 0.25) == 0.25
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
