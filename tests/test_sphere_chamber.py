"""The spherical chamber (an element kind with four states) against a hand-written ODE.

The reference is the law written out here again from the mechanics (docs/netlist-format.md,
``sphere_chamber``) in plain numpy and integrated by scipy's Radau at a tight tolerance; the
circuit is a pressure source feeding the chamber through a resistor, so that the chamber's
pressure is P_s - R Q with Q its own flow. Both backends, the analytic Jacobian against
central differences, and the kind's refusals.
"""
from __future__ import annotations

import textwrap

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import e2h_netlist as e2h

PARAMS = dict(rho=1e3, thick0=0.01, radius0=0.05, eta=10.0, W1=1e4, W2=40.0, C0=300.0,
              C1=2.0, C2=50.0, C3=4.0, sigma_max=1.85e5, Ps=8000.0, R=1e6)


def netlist(p=PARAMS, initial="v0: 0.0005, radius_init: 0.002, velo_init: -0.01, "
                              "tau_init: 100") -> str:
    return textwrap.dedent(f"""\
        name: sphere
        period: 1.0
        parameters: {{T: 1.0}}
        signals:
          f: "0.5*(1 + tanh(((t % T) - 0.17)/0.005))*0.5*(1 - tanh(((t % T) - 0.484)/0.005))"
          act: "30*f - 30*(1 - f)"
        elements:
          src: {{type: pressure_source, nodes: [s, ground], P: {p['Ps']}}}
          Rin: {{type: resistor, nodes: [s, lv], R: {p['R']}}}
          LV: {{type: sphere_chamber, nodes: [lv, ground], rho: {p['rho']}, thick0: {p['thick0']},
                radius0: {p['radius0']}, eta: {p['eta']}, W1: {p['W1']}, W2: {p['W2']},
                C0: {p['C0']}, C1: {p['C1']}, C2: {p['C2']}, C3: {p['C3']},
                sigma_max: {p['sigma_max']}, A: act, {initial}}}
        """)


def activation(t):
    tc = np.mod(t, 1.0)
    f = 0.5 * (1 + np.tanh((tc - 0.17) / 0.005)) * 0.5 * (1 - np.tanh((tc - 0.484) / 0.005))
    return 30 * f - 30 * (1 - f)


def handwritten(t, y, p=PARAMS):
    """d/dt (V, r, v, tau): the wall's momentum, its stress, the active stress, the volume."""
    V, r, v, tau = y
    r0, d0 = p["radius0"], p["thick0"]
    lam = 1 + r / r0
    q = 4 * np.pi * (r0 + r) ** 2 * v  # dV/dt, the flow into the chamber
    pressure = p["Ps"] - p["R"] * q
    b = 1 - 3 * lam ** 4 + 2 * lam ** 6
    elastic = (4 * (1 - lam ** -6) * (p["W1"] + p["W2"] * lam ** 2)
               + 8 * p["C0"] * p["C1"] * (lam ** 6 - 1) * b * np.exp(p["C1"] * b ** 2 / lam ** 8)
               / lam ** 10
               + 4 * p["C2"] * p["C3"] * (lam ** 2 - 1) * np.exp(p["C3"] * (lam ** 2 - 1) ** 2))
    # the viscous stress eta dC/dt (1 + 2 C^-6) of the Cauchy-Green C = lambda^2
    cdot = 2 * lam * v / r0
    stress = tau + elastic + p["eta"] * cdot * (1 + 2 * lam ** -12)
    a = activation(t)
    return [q, v, (lam ** 2 * pressure - d0 / r0 * lam * stress) / (p["rho"] * d0),
            -abs(a) * tau + p["sigma_max"] * max(a, 0.0)]


@pytest.fixture(scope="module")
def models():
    net = e2h.load(netlist())
    return {b: e2h.compile(net, backend=b) for b in ("numpy", "c")}


def test_the_states_are_the_volume_and_the_walls(models):
    m = models["numpy"]
    assert m.states == ["LV", "LV:radius", "LV:velo", "LV:tau"]
    assert m.equations.state_kinds == ["volume", "radius", "velo", "tau"]
    assert m.initial_state() == {"LV": 0.0005, "LV:radius": 0.002, "LV:velo": -0.01,
                                 "LV:tau": 100.0}


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_against_a_handwritten_ode(models, backend):
    t = np.linspace(0.0, 1.0, 201)
    ref = solve_ivp(handwritten, (0, 1.0), [0.0005, 0.002, -0.01, 100.0], method="Radau",
                    t_eval=t, rtol=1e-11, atol=[1e-15, 1e-13, 1e-12, 1e-7], max_step=2e-3)
    assert ref.success
    res = models[backend].simulate(t_end=1.0, t_eval=t, rtol=1e-10, atol=1e-13)
    ours = np.vstack([res.V["LV"], res.y[1], res.y[2], res.y[3]])
    for i in range(4):
        scale = np.max(np.abs(ref.y[i]))
        assert np.max(np.abs(ours[i] - ref.y[i])) <= 1e-8 * scale, (backend, i)
    # the chamber's flow is its volume's rate, and its pressure the source's less R Q
    q = 4 * np.pi * (0.05 + ref.y[1]) ** 2 * ref.y[2]
    assert np.max(np.abs(res.Q["LV"] - q)) <= 1e-6 * np.max(np.abs(q))
    assert np.max(np.abs(res.P["lv"] - (8000 - 1e6 * res.Q["LV"]))) <= 1e-9 * 8000
    assert np.max(np.abs(res.Q["Rin"] - res.Q["LV"])) <= 1e-9 * np.max(np.abs(q))


def test_the_backends_agree(models):
    t = np.linspace(0.0, 1.0, 51)
    a = models["numpy"].simulate(t_end=1.0, t_eval=t, rtol=1e-10, atol=1e-13)
    b = models["c"].simulate(t_end=1.0, t_eval=t, rtol=1e-10, atol=1e-13)
    for i in range(4):
        assert np.max(np.abs(a.y[i] - b.y[i])) <= 1e-7 * np.max(np.abs(a.y[i]))


def test_the_jacobian_against_central_differences(models):
    for m in models.values():
        _, c = m.resolve()
        c = c.tolist()
        f = m.functions
        rng = np.random.default_rng(3)
        for t in (0.1, 0.3, 0.47, 0.8):
            y = np.array([0.0005, 0.002, -0.01, 100.0]) * (1 + 0.2 * rng.standard_normal(4))
            jac = np.zeros((4, 4))
            np.add.at(jac, (f.rows, f.cols), f.jac_values(t, y, c))
            for j in range(4):
                h = 1e-6 * max(abs(y[j]), 1e-6)
                up, down = y.copy(), y.copy()
                up[j] += h
                down[j] -= h
                fd = (np.asarray(f.rhs(t, up, c)) - np.asarray(f.rhs(t, down, c))) / (2 * h)
                scale = np.abs(jac[:, j]) + np.abs(fd) + 1e-9 * np.max(np.abs(jac))
                assert np.all(np.abs(jac[:, j] - fd) <= 1e-5 * scale), (t, j)


@pytest.mark.parametrize("change, culprit", [
    ({"eta": -1.0}, "eta \\(the wall.s viscosity\\) must not be negative"),
    ({"radius0": -0.05}, "radius0"),
])
def test_refusals(change, culprit):
    with pytest.raises(e2h.NetlistError, match=culprit):
        e2h.load(netlist({**PARAMS, **change}))


def test_an_inverted_wall_is_refused():
    with pytest.raises(e2h.NetlistError, match="radius_init must exceed -radius0"):
        e2h.load(netlist(initial="radius_init: -0.06"))


def test_units_check_and_convert_its_fields():
    """A density in kg/m^3 and lengths in cm become the netlist's mmHg, ml, s (a length is
    ml^(1/3), a density mmHg s^2/ml^(2/3)); an area where a length belongs is refused."""
    text = textwrap.dedent("""\
        name: sphere_units
        units: {pressure: mmHg, volume: ml, time: s}
        parameters:
          rho: {value: 1060, unit: kg/m**3}
          d0: {value: 1, unit: cm}
          r0: {value: 3, unit: cm}
          W1: {value: 1e4, unit: Pa}
        elements:
          src: {type: pressure_source, nodes: [s, ground], P: 8}
          Rin: {type: resistor, nodes: [s, lv], R: 0.01}
          LV: {type: sphere_chamber, nodes: [lv, ground], rho: rho, thick0: d0, radius0: r0,
               W1: W1}
        """)
    p = e2h.load(text).resolve_parameters()
    assert p["rho"] == pytest.approx(1.06 / 1333.22387415, rel=1e-9)  # g/cm^3 over dyn/cm^2
    assert p["d0"] == pytest.approx(1.0) and p["r0"] == pytest.approx(3.0)
    assert p["W1"] == pytest.approx(1e4 / 133.322387415, rel=1e-9)
    with pytest.raises(e2h.NetlistError, match="thick0 of a sphere_chamber needs a "
                                               r"volume\*\*\(1/3\)"):
        e2h.load(text.replace("{value: 1, unit: cm}", "{value: 1, unit: cm**2}"))
