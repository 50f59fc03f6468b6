"""CVODE's highest BDF order: the ``max_order`` option and the automatic choice.

A lightly damped L-C side branch on a windkessel, fed by a sinusoidal inflow, rings at
5000 rad/s damped at 10 /s: BDF orders 3-5 are unstable on that mode over a band of steps
(e2h_netlist/integrators/stability.py). Its exact solution (the linear system's matrix
exponential and the inflow's phasor) checks every cap and the automatic choice; bad values
of the option give one clear error, from the API and the command line.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import e2h_netlist as e2h
from e2h_netlist.errors import NetlistError

Q0, T, CA, ROUT, RB, L, CB = 5.0, 1.0, 1.0, 1.0, 0.02, 1e-3, 4e-5
TEXT = f"""
name: lc_side_branch
period: {T}
parameters: {{Q0: {Q0}, Ca: {CA}, Rout: {ROUT}, Rb: {RB}, L: {L}, Cb: {CB}}}
signals:
  inflow: "Q0*(1 + sin(2*pi*t))"
elements:
  src: {{type: flow_source, nodes: [ground, a], Q: inflow}}
  Cap: {{type: capacitor, nodes: [a, ground], C: Ca, p0: 0}}
  Ro: {{type: resistor, nodes: [a, ground], R: Rout}}
  Rb: {{type: resistor, nodes: [a, m], R: Rb}}
  Lb: {{type: inductor, nodes: [m, b], L: L}}
  Cbr: {{type: capacitor, nodes: [b, ground], C: Cb, p0: 0}}
"""
T_END = 6 * T


@pytest.fixture(scope="module")
def model():
    return e2h.compile(e2h.load(TEXT))


def exact(t: np.ndarray) -> np.ndarray:
    """[P(a), P(b), Q(Lb)] at t: Ca P(a)' = Q_in - P(a)/Rout - Q, Cb P(b)' = Q,
    L Q' = P(a) - Rb Q - P(b), from rest; the particular solution of the constant and the
    sinusoidal inflow plus the homogeneous one that meets the start."""
    a = np.array([[-1 / (ROUT * CA), 0, -1 / CA], [0, 0, 1 / CB], [1 / L, -1 / L, -RB / L]])
    b = np.array([Q0 / CA, 0.0, 0.0])
    constant = -np.linalg.solve(a, b)
    phasor = np.linalg.solve(2j * np.pi / T * np.eye(3) - a, b)  # the response to e^{iwt}

    def particular(s):
        return constant[:, None] + np.imag(phasor[:, None] * np.exp(2j * np.pi / T * s))

    start = -particular(np.zeros(1))[:, 0]
    return particular(t) + np.column_stack([scipy.linalg.expm(a * s) @ start for s in t])


def errors(res, ref):
    """The pressures' largest errors relative to their peaks."""
    return max(np.max(np.abs(res.P[n] - r)) / np.max(np.abs(r))
               for n, r in (("a", ref[0]), ("b", ref[1])))


def test_the_mode_is_one_that_holds_the_high_orders(model):
    from e2h_netlist.integrators import stability

    values, c = model.resolve()
    lam = stability.eigenvalues(model.functions, 0.0, model.start_vector(None, c), c)
    light = stability.lightly_damped(lam, 3)
    assert light.size == 2 and np.allclose(np.abs(light.imag), 5000.09, rtol=1e-4)
    assert stability.order_two_may_pay(model.functions, 0.0, model.start_vector(None, c), c)


@pytest.mark.parametrize("max_order", [None, 2, 5])
def test_every_cap_meets_the_exact_solution(model, max_order):
    t = np.linspace(0, T_END, 301)
    ref = exact(t)
    res = model.simulate(t_end=T_END, t_eval=t, rtol=1e-6, atol=1e-6, max_order=max_order)
    assert errors(res, ref) < 1e-4  # 100 rtol over 30,000 oscillations of the mode
    q = ref[2]
    assert np.max(np.abs(res.Q["Lb"] - q)) < 1e-3 * np.max(np.abs(ref[0]) / RB)


def test_the_cap_is_applied(model):
    # on the smooth part order 2 needs many more steps than the high orders at rtol 1e-8
    n2 = model.simulate(t_end=2 * T, rtol=1e-8, atol=1e-8, max_order=2).stats["steps"]
    n5 = model.simulate(t_end=2 * T, rtol=1e-8, atol=1e-8, max_order=5).stats["steps"]
    assert n2 > 1.5 * n5


def test_automatic_choice_takes_order_two_where_it_pays(model):
    t = np.linspace(0, T_END, 301)
    ref = exact(t)
    auto = model.simulate(t_end=T_END, t_eval=t, rtol=1e-6, atol=1e-6)
    high = model.simulate(t_end=T_END, t_eval=t, rtol=1e-6, atol=1e-6, max_order=5)
    assert auto.stats["order_trials"] >= 1 and auto.stats["order_2_periods"] >= 2
    assert high.stats["order_trials"] == 0 and high.stats["order_2_periods"] == 0
    assert auto.stats["steps"] < 0.5 * high.stats["steps"]
    assert errors(auto, ref) <= errors(high, ref)
    # a run too short for a trial and the periods after it keeps CVODE's own orders
    short = model.simulate(t_end=4 * T, rtol=1e-6, atol=1e-6)
    fixed = model.simulate(t_end=4 * T, rtol=1e-6, atol=1e-6, max_order=5)
    assert short.stats["order_trials"] == 0
    assert short.stats["steps"] == fixed.stats["steps"]
    np.testing.assert_array_equal(short.y, fixed.y)


def test_no_trial_without_lightly_damped_modes():
    m = e2h.compile(e2h.load(TEXT.replace("Rb: 0.02", "Rb: 5.0")))  # well damped
    res = m.simulate(t_end=T_END, rtol=1e-6, atol=1e-6)
    fixed = m.simulate(t_end=T_END, rtol=1e-6, atol=1e-6, max_order=5)
    assert res.stats["order_trials"] == 0
    np.testing.assert_array_equal(res.y, fixed.y)


@pytest.mark.parametrize("bad", [0, 6, -1, 2.5, True, "2"])
def test_bad_max_order_is_refused(model, bad):
    with pytest.raises(NetlistError, match="max_order must be a whole number from 1 to 5"):
        model.simulate(t_end=T, max_order=bad)
    with pytest.raises(NetlistError, match="max_order must be a whole number"):
        model.periodic_steady_state(max_order=bad)


@pytest.mark.parametrize("method", ["BDF", "Radau", "LSODA"])
def test_max_order_is_cvodes_alone(model, method):
    with pytest.raises(NetlistError, match=f"max_order caps CVODE.*{method}"):
        model.simulate(t_end=T, method=method, max_order=2)
    with pytest.raises(NetlistError, match="max_order caps CVODE"):
        model.periodic_steady_state(method=method, max_order=2)
    model.simulate(t_end=T, method=method)  # unset: fine


def test_periodic_steady_state_takes_the_cap(model):
    # the periodic state is the particular solution alone (the homogeneous one has decayed)
    beat = model.periodic_steady_state(tol=1e-6, max_order=2)
    assert beat.change < 1e-6
    periodic = exact(np.asarray(beat.t) + 200.0 * T)  # 200 periods on: the transient is gone
    assert np.max(np.abs(beat.P["a"] - periodic[0])) < 1e-5 * np.max(np.abs(periodic[0]))
    assert np.max(np.abs(beat.P["b"] - periodic[1])) < 1e-5 * np.max(np.abs(periodic[1]))


def test_command_line(tmp_path, capsys):
    from e2h_netlist import cli

    path = tmp_path / "lc.yaml"
    path.write_text(TEXT)
    out = tmp_path / "lc.csv"
    assert cli.simulate_main([str(path), "--t-end", "2", "--max-order", "2", "--points",
                              "11", "-o", str(out)]) == 0
    assert out.exists()
    with pytest.raises(SystemExit) as exc:
        cli.simulate_main([str(path), "--max-order", "7"])
    assert exc.value.code == 2
    assert "--max-order" in capsys.readouterr().err
    code = cli.simulate_main([str(path), "--t-end", "2", "--method", "BDF", "--max-order", "2"])
    err = capsys.readouterr().err
    assert code != 0 and "max_order caps CVODE" in err and "Traceback" not in err


def periodic_exact(t: np.ndarray, rb: float = RB) -> np.ndarray:
    """[P(a), P(b), Q(Lb)] of the periodic state alone (the particular solution), for a
    side branch of resistance ``rb``."""
    a = np.array([[-1 / (ROUT * CA), 0, -1 / CA], [0, 0, 1 / CB], [1 / L, -1 / L, -rb / L]])
    b = np.array([Q0 / CA, 0.0, 0.0])
    phasor = np.linalg.solve(2j * np.pi / T * np.eye(3) - a, b)
    return -np.linalg.solve(a, b)[:, None] + np.imag(phasor[:, None] * np.exp(2j * np.pi / T * t))


@pytest.mark.parametrize("rb", [RB, RB / 2])  # the mode damped by 10 /s and by 5 /s
@pytest.mark.parametrize("tol", [1e-6, 1e-4])
def test_periodic_steady_state_at_its_defaults(rb, tol):
    # CVODE's own orders, held at their stability limit by the ringing the start excites,
    # made a beat map too noisy to converge on; the choice carried across the beats
    # (cvode.BeatOrders) finds the periodic state, to tol, in a handful of beats
    m = e2h.compile(e2h.load(TEXT.replace(f"Rb: {RB}", f"Rb: {rb}")))
    beat = m.periodic_steady_state(tol=tol)
    assert beat.change < tol and beat.beats <= 12
    ref = periodic_exact(np.asarray(beat.t), rb)
    for k, node in ((0, "a"), (1, "b")):
        assert np.max(np.abs(beat.P[node] - ref[k])) < tol * np.max(np.abs(ref[k]))
    assert np.max(np.abs(beat.Q["Lb"] - ref[2])) < tol * np.max(np.abs(ref[0])) * np.sqrt(CB / L)


def test_a_search_from_rest_that_cannot_converge_says_by_how_much():
    # a capacitor filled and never emptied gains Q0 a beat: from rest (every state 0) the
    # change is measured against the first beat's scale, not against a zero start
    text = f"""
name: filling
period: {T}
parameters: {{Q0: {Q0}}}
signals:
  inflow: "Q0*(1 + sin(2*pi*t))"
elements:
  src: {{type: flow_source, nodes: [ground, a], Q: inflow}}
  Cap: {{type: capacitor, nodes: [a, ground], C: 1.0, p0: 0}}
"""
    m = e2h.compile(e2h.load(text))
    with pytest.raises(e2h.SimulationError, match="not converging") as exc:
        m.periodic_steady_state()
    change = float(str(exc.value).split("still changes by ")[1].split(" a beat")[0])
    # the capacitor gains Q0 T / C a beat, measured against the first beat's own scale,
    # which is that gain: exactly 1 (to the message's digits)
    assert change == pytest.approx(1.0, rel=1e-3)
