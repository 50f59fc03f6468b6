"""Implicit algebra solved, not refused: stenoses, flow-law resistors, tube laws of their own
pressure, each against an independent computation.

The references are written here by hand: the residuals of Kirchhoff's current law in the
element laws as a netlist states them (P(a) - P(b) = (R + S|Q|)Q for a stenosis), solved by
scipy's ``fsolve`` / ``brentq``; Torricelli's law for a tank draining through an orifice;
central differences of the right-hand side for the Jacobian (the implicit-function theorem).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

import e2h_netlist as e2h
from conftest import netlist

BACKENDS = ["numpy", "c"]


def compiled(text, backend, tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path))
    model = e2h.compile(netlist(text), backend=backend)
    if model.backend != backend:
        pytest.skip("the C backend cannot build here")
    return model


def outputs(model, t, y):
    """Every output by name at one (t, y)."""
    c = model.resolve()[1].tolist()
    out = model.functions.outputs(np.array([t]), np.array(y, dtype=float)[:, None], c)[:, 0]
    return dict(zip(model.program.output_names, out))


def stenosis_flow(dp, R, S):
    """Q from dp = (R + S|Q|) Q, by a root solve (not the kind's closed form)."""
    if dp == 0:
        return 0.0
    if S < 0:  # the branch through 0 ends where d/dQ (R + S Q) Q = R + 2 S Q = 0
        hi = R / (2 * -S)
        assert abs(dp) <= (R + S * hi) * hi, "beyond the law's largest drop"
    else:
        hi = 1.01 * (abs(dp) / R if R > 0 else np.sqrt(abs(dp) / S))
    q = brentq(lambda q: (R + S * q) * q - abs(dp), 0.0, hi, xtol=1e-15, rtol=1e-15)
    return np.sign(dp) * q


# a chain of stenoses through compliance-free nodes m1 and m2 (one cluster of two unknowns),
# one with R = 0, one with S < 0, and a leak to ground at m1
CHAIN = """
name: chain
parameters: {Pin: 100.0}
elements:
  src: {type: pressure_source, nodes: [a, ground], P: "Pin*(1 + 0.2*sin(t))"}
  ST1: {type: stenosis, nodes: [a, m1], R: 0.0, S: 0.02}
  ST2: {type: stenosis, nodes: [m1, m2], R: 1.5, S: -0.004}
  leak: {type: resistor, nodes: [m1, ground], R: 20.0}
  ST3: {type: stenosis, nodes: [m2, c], R: 0.7, S: 0.05}
  C: {type: capacitor, nodes: [c, ground], C: 0.5, p0: 10}
  Rout: {type: resistor, nodes: [c, ground], R: 3.0}
"""


def chain_reference(t, pc):
    pa = 100.0 * (1 + 0.2 * np.sin(t))

    def residual(u):
        m1, m2 = u
        q1 = stenosis_flow(pa - m1, 0.0, 0.02)
        q2 = stenosis_flow(m1 - m2, 1.5, -0.004)
        q3 = stenosis_flow(m2 - pc, 0.7, 0.05)
        return [q1 - q2 - m1 / 20.0, q2 - q3]

    u, info, ok, msg = fsolve(residual, [0.5 * (pa + pc), pc + 1.0], xtol=1e-13,
                              full_output=True)
    assert ok in (1, 2, 3) and np.abs(residual(u)).max() < 1e-11, msg  # 3: at rounding
    return u


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_stenosis_chain_against_a_root_solve(backend, tmp_path, monkeypatch):
    model = compiled(CHAIN, backend, tmp_path, monkeypatch)
    assert [len(b.z) for b in model.equations.blocks] == [2]
    for t, pc in [(0.0, 10.0), (1.3, 60.0), (4.0, 95.0), (2.0, 0.0), (5.5, 140.0)]:
        out = outputs(model, t, [pc])
        m1, m2 = chain_reference(t, pc)
        assert out["P[m1]"] == pytest.approx(m1, rel=1e-12, abs=1e-11)
        assert out["P[m2]"] == pytest.approx(m2, rel=1e-12, abs=1e-11)
        # the stenosis law itself holds for the flows reported
        q = out["Q[ST2]"]
        assert out["P[m1]"] - out["P[m2]"] == pytest.approx((1.5 - 0.004 * abs(q)) * q,
                                                            rel=1e-12, abs=1e-11)


# a junction J without compliance: an inductor brings the flow in, three stenoses take it
# to three compliances; the unknown pressure of J solves one equation
JUNCTION = """
name: junction
elements:
  src: {type: pressure_source, nodes: [s, ground], P: "80 + 40*sin(6*t)"}
  Lin: {type: inductor, nodes: [s, J], L: 0.01, q0: 5}
  S1: {type: stenosis, nodes: [J, c1], R: 0.5, S: 0.01}
  S2: {type: stenosis, nodes: [J, c2], R: 0.0, S: 0.03}
  S3: {type: stenosis, nodes: [J, c3], R: 1.0, S: -0.002}
  C1: {type: capacitor, nodes: [c1, ground], C: 0.2, p0: 60}
  C2: {type: capacitor, nodes: [c2, ground], C: 0.3, p0: 70}
  C3: {type: capacitor, nodes: [c3, ground], C: 0.4, p0: 50}
  R1: {type: resistor, nodes: [c1, ground], R: 8}
  R2: {type: resistor, nodes: [c2, ground], R: 9}
  R3: {type: resistor, nodes: [c3, ground], R: 10}
"""
JUNCTION_LAWS = [(0.5, 0.01), (0.0, 0.03), (1.0, -0.002)]


def junction_reference(q_in, pcs):
    def outflow(u):
        return sum(stenosis_flow(u - p, R, S) for p, (R, S) in zip(pcs, JUNCTION_LAWS)) - q_in

    reach = 1.0 ** 2 / (4 * 0.002) * (1 - 1e-12)  # S3's largest drop, either way
    return brentq(outflow, pcs[2] - reach, pcs[2] + reach, xtol=1e-14, rtol=1e-15)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_junction_of_stenoses_against_a_root_solve(backend, tmp_path, monkeypatch):
    model = compiled(JUNCTION, backend, tmp_path, monkeypatch)
    assert [b.nodes for b in model.equations.blocks] == [["J"]]
    order = model.states
    for q_in, pcs in [(5.0, (60, 70, 50)), (-3.0, (60, 70, 50)), (40.0, (10, 90, 30)),
                      (0.0, (50, 50, 50)), (0.5, (80.0, 80.0, 80.0))]:
        state = {"Lin": q_in, "C1": pcs[0], "C2": pcs[1], "C3": pcs[2]}
        out = outputs(model, 0.3, [state[n] for n in order])
        u = junction_reference(q_in, pcs)
        assert out["P[J]"] == pytest.approx(u, rel=1e-12, abs=1e-12)
        # Kirchhoff at J holds for the flows reported
        assert out["Q[S1]"] + out["Q[S2]"] + out["Q[S3]"] == pytest.approx(q_in, abs=1e-11)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("text", [CHAIN, JUNCTION], ids=["chain", "junction"])
def test_the_implicit_jacobian_against_central_differences(text, backend, tmp_path,
                                                           monkeypatch):
    model = compiled(text, backend, tmp_path, monkeypatch)
    f = model.functions
    c = model.resolve()[1].tolist()
    rng = np.random.default_rng(3)
    n = len(model.states)
    for _ in range(4):
        y = model.start_vector(None, np.array(c)) + rng.uniform(-20, 20, n)
        t = rng.uniform(0, 3)
        J = np.zeros((n, n))
        J[f.rows, f.cols] = f.jac_values(t, y, c)
        for j in range(n):
            h = 1e-6 * max(1.0, abs(y[j]))
            e = np.zeros(n)
            e[j] = h
            fd = (f.rhs(t, y + e, c) - f.rhs(t, y - e, c)) / (2 * h)
            np.testing.assert_allclose(J[:, j], fd, rtol=2e-6, atol=1e-6 * np.abs(fd).max())


def test_c_and_numpy_agree_along_a_run(tmp_path, monkeypatch):
    runs = [compiled(JUNCTION, b, tmp_path, monkeypatch).simulate(  # one integrator for both
        t_end=2.0, t_eval=np.linspace(0, 2, 41), method="BDF") for b in BACKENDS]
    for name in ("J", "c1", "c2", "c3"):
        np.testing.assert_allclose(runs[0].P[name], runs[1].P[name], rtol=1e-10, atol=1e-10)
    for name in ("S1", "S2", "S3", "Lin"):
        np.testing.assert_allclose(runs[0].Q[name], runs[1].Q[name], rtol=1e-10, atol=1e-10)



@pytest.mark.parametrize("backend", BACKENDS)
def test_forget_makes_a_solve_independent_of_the_ones_before(backend, tmp_path, monkeypatch):
    """Newton's method starts from the thread's last solution, so the last bits of a solve
    depend on what was evaluated before it (measured: some of these random points differ);
    ``forget`` (called at the start of every run) makes each solve after it give exactly
    what it gives first in a fresh process."""
    model = compiled(JUNCTION, backend, tmp_path, monkeypatch)
    f = model.functions
    _, c = model.resolve()
    c = list(c)
    y0 = np.array([model.initial_state()[s] for s in model.states])
    rng = np.random.default_rng(0)
    points = [y0 * (1 + 0.5 * rng.standard_normal(y0.size)) for _ in range(60)]
    others = [y0 * (1 + 0.5 * rng.standard_normal(y0.size)) for _ in range(60)]
    fresh = []
    for y in points:
        f.forget()
        fresh.append(f.rhs(0.0, y, c))
    stale = forgotten = 0
    for y, other, expected in zip(points, others, fresh):
        f.rhs(0.0, other, c)
        stale += not np.array_equal(f.rhs(0.0, y, c), expected)
        f.rhs(0.0, other, c)
        f.forget()
        forgotten += not np.array_equal(f.rhs(0.0, y, c), expected)
    assert stale > 0  # the dependence forget removes is there
    assert forgotten == 0

TANK = """
name: tank
parameters: {C: 2.0, CQ: 0.3}
elements:
  T: {type: capacitor, nodes: [p, ground], C: C, p0: 90}
  AV: {type: resistor, nodes: [p, ground], Q: "CQ*sqrt(max(P(p) - P(ground), 0))"}
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_tank_drains_through_an_orifice_flow_law_as_torricelli_says(backend, tmp_path,
                                                                     monkeypatch):
    """C dP/dt = -CQ sqrt(P): sqrt(P) = sqrt(P0) - CQ t / (2C) until the tank is empty at
    t* = 2 C sqrt(P0) / CQ, and it stays empty: the run goes past the kink of the root
    (unbounded slope there) without NaN or stalling."""
    model = compiled(TANK, backend, tmp_path, monkeypatch)
    t_empty = 2 * 2.0 * np.sqrt(90.0) / 0.3
    t = np.linspace(0, 1.5 * t_empty, 61)
    r = model.simulate(t_end=t[-1], t_eval=t, rtol=1e-10, atol=1e-10)
    expected = np.maximum(np.sqrt(90.0) - 0.3 * t / (2 * 2.0), 0.0) ** 2
    np.testing.assert_allclose(r.P["p"], expected, atol=1e-6)
    assert np.all(np.isfinite(r.Q["AV"])) and r.stats["nfev"] < 5000


ORIFICE_INTO_NODE = """
name: orifice_node
elements:
  T: {type: capacitor, nodes: [p, ground], C: 2.0, p0: 50}
  AV: {type: resistor, nodes: [p, m], Q: "0.4*sqrt(max(P(p) - P(m), 0))"}
  Rm: {type: resistor, nodes: [m, ground], R: 0.5}
  Rn: {type: resistor, nodes: [m, ground], R: 1.0}
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_flow_law_into_a_compliance_free_node_against_a_root_solve(backend, tmp_path,
                                                                    monkeypatch):
    """Formerly refused as implicit: the orifice's flow decides m's pressure, which decides
    the flow. Compared with scipy's solve_ivp on a right-hand side that solves m by brentq."""
    model = compiled(ORIFICE_INTO_NODE, backend, tmp_path, monkeypatch)
    g = 1 / 0.5 + 1 / 1.0

    def node(p):
        return brentq(lambda m: 0.4 * np.sqrt(max(p - m, 0.0)) - g * m, 0.0, max(p, 1e-300),
                      xtol=1e-15, rtol=1e-15) if p > 0 else 0.0

    def rhs(t, y):
        return [-g * node(y[0]) / 2.0]

    t = np.linspace(0, 20, 21)
    ref = solve_ivp(rhs, (0, 20), [50.0], t_eval=t, rtol=1e-11, atol=1e-11)
    r = model.simulate(t_end=20, t_eval=t, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(r.P["p"], ref.y[0], rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(r.P["m"], [node(p) for p in ref.y[0]], rtol=1e-7, atol=1e-8)


FORMERLY_INVALID = """
name: o
elements:
  src: {type: pressure_source, nodes: [a, ground], P: 10}
  O: {type: orifice, nodes: [a, m], CQ: 1}
  R1: {type: resistor, nodes: [m, ground], R: 1}
  R2: {type: resistor, nodes: [m, ground], R: 2}
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_formerly_invalid_orifice_into_a_free_node_against_a_root_solve(backend, tmp_path,
                                                                           monkeypatch):
    """tests/invalid/ held this as implicit-algebra: CQ sqrt(10 - m) = m (1/1 + 1/2)."""
    model = compiled(FORMERLY_INVALID, backend, tmp_path, monkeypatch)
    m = brentq(lambda u: np.sqrt(10 - u) - 1.5 * u, 0, 10, xtol=1e-15)
    r = model.simulate(t_end=1.0)
    np.testing.assert_allclose(r.P["m"], m, rtol=1e-13)
    np.testing.assert_allclose(r.Q["O"], r.Q["R1"] + r.Q["R2"], rtol=1e-13)


NO_ROOT = """
name: no_root
elements:
  F: {type: flow_source, nodes: [ground, m], Q: "t"}
  Rq: {type: resistor, nodes: [m, ground], Q: "0.5*tanh(P(m))"}
  C1: {type: capacitor, nodes: [c, ground], C: 1, p0: 1}
  Rg: {type: resistor, nodes: [c, ground], R: 1}
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_newton_failure_stops_the_run_naming_the_elements_and_the_time(backend, tmp_path,
                                                                       monkeypatch):
    """The flow law carries at most 0.5: once the source's t passes 0.5 the balance at m
    has no root. (scipy's BDF; CVODE's driver, given a right-hand side that fails for every
    t > 0.5, creeps towards 0.5 in ever smaller steps, with an explicit circuit as well.)"""
    model = compiled(NO_ROOT, backend, tmp_path, monkeypatch)
    with pytest.raises(e2h.SimulationError) as info:
        model.simulate(t_end=5.0)
    (issue,) = info.value.issues
    assert issue.code == "implicit-not-converged"
    assert issue.element == "Rq" and "'m'" in str(issue) and "F" in str(issue)
    t_fail = float(str(issue).split("t = ")[1].split(":")[0])
    # no root from t = 0.5 on (0.5*tanh(P) < 0.5 for every finite P), found within a step;
    # the message prints t to 6 digits, so a failure just past 0.5 reads 0.5
    assert 0.5 <= t_fail < 0.6


STENOSIS_TANK = """
name: stenosis_tank
parameters: {S: 0.04}
elements:
  T: {type: capacitor, nodes: [p, ground], C: 2.0, p0: 90}
  ST: {type: stenosis, nodes: [p, ground], R: 0, S: S}
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_stenosis_without_linear_loss_drains_a_tank_like_an_orifice(backend, tmp_path,
                                                                     monkeypatch):
    """R = 0: Q = sqrt(P/S), so sqrt(P) = sqrt(P0) - t / (2 C sqrt(S)), empty and staying so
    from t* = 2 C sqrt(S P0)."""
    model = compiled(STENOSIS_TANK, backend, tmp_path, monkeypatch)
    t_empty = 2 * 2.0 * np.sqrt(0.04 * 90.0)
    t = np.linspace(0, 1.3 * t_empty, 41)
    r = model.simulate(t_end=t[-1], t_eval=t, rtol=1e-10, atol=1e-10, method="BDF")
    expected = np.maximum(np.sqrt(90.0) - t / (2 * 2.0 * np.sqrt(0.04)), 0.0) ** 2
    np.testing.assert_allclose(r.P["p"], expected, atol=1e-6)


@pytest.mark.parametrize("resistance", ["0", "Rx"])
def test_cvode_gets_past_an_emptied_stenosis_tank(resistance, tmp_path, monkeypatch):
    """Once the tank is empty (P = 0 at t*, in finite time) the flow law's slope is
    unbounded; an implicit step beside P = 0 oscillates about it and CVODE's steps stayed
    tiny until its step limit. P = 0 is located as a root (events.py), and the run goes on
    from there; also where R is a parameter that happens to be 0."""
    text = STENOSIS_TANK.replace("{S: 0.04}", "{S: 0.04, Rx: 0}").replace(
        "R: 0,", f"R: {resistance},")
    model = compiled(text, "c", tmp_path, monkeypatch)
    t_empty = 2 * 2.0 * np.sqrt(0.04 * 90.0)
    t = np.linspace(0, 1.3 * t_empty, 41)
    r = model.simulate(t_end=t[-1], t_eval=t, rtol=1e-10, atol=1e-10, method="CVODE")
    expected = np.maximum(np.sqrt(90.0) - t / (2 * 2.0 * np.sqrt(0.04)), 0.0) ** 2
    np.testing.assert_allclose(r.P["p"], expected, atol=1e-6)


@pytest.mark.parametrize("fields, code, field", [
    ("R: -1, S: 0.1", "negative-resistance", "R"),
    ("R: 0, S: 0", "stenosis-without-resistance", "S"),
    ("R: 0, S: -0.1", "stenosis-without-resistance", "S"),
])
def test_stenosis_values_are_checked(fields, code, field):
    with pytest.raises(e2h.NetlistError) as info:
        e2h.compile(netlist(f"""
            name: s
            elements:
              C1: {{type: capacitor, nodes: [a, ground], C: 1}}
              ST: {{type: stenosis, nodes: [a, ground], {fields}}}
            """))
    (issue,) = info.value.issues
    assert (issue.code, issue.element, issue.field) == (code, "ST", field)


@pytest.mark.parametrize("fields", ["R: 1, Q: 2", "C: 1"])
def test_a_resistor_has_exactly_one_of_R_and_Q(fields):
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(f"""
name: r
elements:
  C1: {{type: capacitor, nodes: [a, ground], C: 1}}
  R1: {{type: resistor, nodes: [a, ground], {fields}}}
""")
    codes = [i.code for i in info.value.issues]
    assert "resistor-law" in codes
    issue = info.value.issues[codes.index("resistor-law")]
    assert issue.element == "R1" and issue.line == 5


def test_a_stenosis_past_the_end_of_its_law_stops_with_its_code():
    """S < 0: the largest drop the law carries is R^2 / (4|S|), at the flow R / (2|S|) = 5;
    the flow source pushes Q = t through it, so the run stops at t = 5."""
    model = e2h.compile(netlist("""
        name: fold
        elements:
          F: {type: flow_source, nodes: [ground, a], Q: "t"}
          ST: {type: stenosis, nodes: [a, c], R: 1, S: -0.1}
          C: {type: capacitor, nodes: [c, ground], C: 1}
          Rc: {type: resistor, nodes: [c, ground], R: 1}
        """))
    with pytest.raises(e2h.SimulationError) as info:
        model.simulate(t_end=10)
    (issue,) = info.value.issues
    assert issue.code in ("stenosis-no-flow", "implicit-not-converged")
    assert issue.element == "ST"
    t_fail = float(str(issue).split("t = ")[1].split(" ")[0].rstrip(":"))
    assert t_fail == pytest.approx(5.0, abs=0.1)


def test_explicit_circuits_have_no_implicit_part():
    model = e2h.compile(netlist("""
        name: w
        elements:
          inflow: {type: flow_source, nodes: [ground, in], Q: 1}
          Ra: {type: resistor, nodes: [in, p], R: 1}
          Cw: {type: capacitor, nodes: [p, ground], C: 1}
          Rd: {type: resistor, nodes: [p, ground], R: 3}
        """))
    assert model.equations.blocks == [] and model.program.z == []
