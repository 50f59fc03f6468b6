"""The library API (README; docs/netlist-format.md): overrides, restarts, methods, results."""
import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import equations
from conftest import circuit

WK = circuit("windkessel3.yaml")


@pytest.fixture(scope="module")
def windkessel():
    return e2h.compile(e2h.load(WK))


def test_derived_parameters_follow_overrides(windkessel):
    assert windkessel.parameters["Tc"] == pytest.approx(0.8)
    values = windkessel.netlist.resolve_parameters({"HR": 60})
    assert values["Tc"] == pytest.approx(1.0)
    # overriding a derived parameter replaces its expression
    values = windkessel.netlist.resolve_parameters({"Tc": 0.5})
    assert values["Tc"] == 0.5 and values["HR"] == 75


def test_overrides_never_rederive(windkessel, monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("simulate re-derived the equations")

    monkeypatch.setattr(equations, "derive", fail)
    base = windkessel.simulate(t_end=2.0, rtol=1e-9, atol=1e-9)
    stiffer = windkessel.simulate(t_end=2.0, params={"Rd": 2.0}, rtol=1e-9, atol=1e-9)
    # a larger peripheral resistance raises the mean pressure (steady state: Rd * mean inflow)
    assert stiffer.P["p"].mean() > base.P["p"].mean() * 1.2
    assert stiffer.params["Rd"] == 2.0


def test_heart_rate_override_changes_the_inflow_period(windkessel):
    res = windkessel.simulate(t_end=2.0, params={"HR": 60}, t_eval=np.linspace(0, 2, 2001))
    q = res.Q["inflow"]
    # the inflow pulse starts again at t = 1.0 s (Tc = 60/HR) and is zero just before
    assert q[np.searchsorted(res.t, 0.95)] == 0.0
    assert q[np.searchsorted(res.t, 1.05)] > 0.0


def test_unknown_parameter_is_an_error(windkessel):
    with pytest.raises(e2h.NetlistError, match="unknown parameter 'Rx'"):
        windkessel.simulate(t_end=1.0, params={"Rx": 1.0})


def test_nonpositive_override_is_an_error(windkessel):
    with pytest.raises(e2h.NetlistError, match="R must be positive, got -1"):
        windkessel.simulate(t_end=1.0, params={"Rd": -1})


def test_restart_continues_the_same_trajectory(windkessel):
    full = windkessel.simulate(t_end=2.0, t_eval=[2.0], rtol=1e-11, atol=1e-11)
    first = windkessel.simulate(t_end=1.0, rtol=1e-11, atol=1e-11)
    second = windkessel.simulate(t0=1.0, t_end=2.0, y0=first.final_state, t_eval=[2.0],
                                 rtol=1e-11, atol=1e-11)
    assert second.P["p"][-1] == pytest.approx(full.P["p"][-1], rel=1e-8)


def test_restart_rejects_unknown_state(windkessel):
    with pytest.raises(e2h.NetlistError, match="y0 names no state"):
        windkessel.simulate(t_end=1.0, y0={"nope": 1.0})


@pytest.mark.parametrize("method", ["BDF", "LSODA", "Radau"])
def test_methods_agree(windkessel, method):
    ref = windkessel.simulate(t_end=1.6, t_eval=[1.6], rtol=1e-11, atol=1e-11, method="Radau")
    res = windkessel.simulate(t_end=1.6, t_eval=[1.6], rtol=1e-9, atol=1e-9, method=method)
    assert res.P["p"][-1] == pytest.approx(ref.P["p"][-1], rel=1e-6)


def test_results_name_every_node_element_and_volume(windkessel):
    res = windkessel.simulate(t_end=0.5)
    assert set(res.P) == {"ground", "in", "p"}
    assert set(res.Q) == {"inflow", "Rp", "Cw", "Rd"}
    assert set(res.V) == {"Cw"}
    assert windkessel.states == ["Cw"]
    assert all(len(v) == len(res.t) for v in (*res.P.values(), *res.Q.values()))


def test_default_run_length_is_ten_periods(windkessel):
    res = windkessel.simulate()
    assert res.t[-1] == pytest.approx(8.0)


def test_load_accepts_yaml_text_and_paths():
    with open(WK) as fh:
        text = fh.read()
    assert e2h.load(text).elements.keys() == e2h.load(WK).elements.keys()


def test_implicit_algebra_is_solved_not_refused(compile_text):
    """R1 depends on P(n), which depends on R1: formerly refused, now solved by Newton's
    method; P(n) against a root solve of Kirchhoff's law at n written by hand."""
    from scipy.optimize import brentq
    m = compile_text("""
        name: implicit
        elements:
          src: {type: pressure_source, nodes: [s, ground], P: 10}
          R1: {type: resistor, nodes: [s, n], R: "1 + 0.01*P(n)"}
          R2: {type: resistor, nodes: [n, c], R: 2}
          C1: {type: capacitor, nodes: [c, ground], C: 1}
          R3: {type: resistor, nodes: [n, ground], R: 5}
    """)
    res = m.simulate(t_end=3.0)
    for pc, pn in zip(res.P["c"], res.P["n"]):
        ref = brentq(lambda u: (10 - u) / (1 + 0.01 * u) - (u - pc) / 2 - u / 5, -50, 100,
                     xtol=1e-14)
        assert pn == pytest.approx(ref, rel=1e-12, abs=1e-12)


def test_periodic_steady_state_of_the_windkessel(windkessel):
    beat = windkessel.periodic_steady_state(tol=1e-9)
    assert beat.t[-1] - beat.t[0] == pytest.approx(0.8)
    # at a periodic state the capacitor ends the beat where it began ...
    assert beat.P["p"][-1] == pytest.approx(beat.P["p"][0], rel=1e-7)
    # ... so the mean outflow Rd carries equals the mean inflow (mass balance over a beat)
    q_in = np.trapezoid(beat.Q["inflow"], beat.t)
    q_out = np.trapezoid(beat.Q["Rd"], beat.t)
    assert q_out == pytest.approx(q_in, rel=1e-5)
    assert beat.beats > 1


def test_overrides_are_held_to_the_same_checks_as_the_netlist(compile_text):
    m = compile_text("""
        name: leaky_override
        parameters: {rv: 0.5, rc: 10}
        elements:
          src: {type: pressure_source, nodes: [s, ground], P: "sin(t)"}
          V1: {type: valve, nodes: [s, c], R: rv, R_closed: rc}
          C1: {type: capacitor, nodes: [c, ground], C: 1}
          R1: {type: resistor, nodes: [c, ground], R: 1}
    """)
    with pytest.raises(e2h.NetlistError, match="R_closed must be larger than R") as info:
        m.simulate(t_end=1.0, params={"rv": 20})
    assert info.value.element == "V1"


def test_names_that_float_reads_are_names_too(compile_text):
    m = compile_text("""
        name: float_names
        parameters: {nan: 2.0, Infinity: 0.5}
        elements:
          C1: {type: capacitor, nodes: [a, ground], C: Infinity, p0: 1}
          R1: {type: resistor, nodes: [a, ground], R: nan}
    """)
    res = m.simulate(t_end=1.0, t_eval=[1.0], rtol=1e-11, atol=1e-11)
    assert res.P["a"][-1] == pytest.approx(np.exp(-1.0 / (2.0 * 0.5)), rel=1e-8)


def test_a_resolved_set_is_remembered_and_a_refused_one_refused_every_time():
    """Model.resolve remembers the last set that passed (a run resolves its set twice):
    the values are those of a fresh model, a caller's edits do not reach the next call, and
    a set that fails is checked, and refused, at every call, also between good ones."""
    model = e2h.compile(e2h.load(WK))
    fresh = e2h.compile(e2h.load(WK))
    values, c = model.resolve({"Rd": 2.0, "HR": 60})
    values["Rd"], c[:] = -5.0, np.nan  # the caller's copy
    again, c_again = model.resolve({"Rd": 2.0, "HR": 60})
    ref, c_ref = fresh.resolve({"Rd": 2.0, "HR": 60})
    assert again == ref and again["Tc"] == pytest.approx(1.0)
    np.testing.assert_array_equal(c_again, c_ref)
    for _ in range(2):
        with pytest.raises(e2h.NetlistError, match="R must be positive, got -1"):
            model.resolve({"Rd": -1.0, "HR": 60})
    # another set is resolved afresh; the same numbers as ints give the same values
    assert model.resolve({"Rd": 3.0, "HR": 60})[0] == fresh.resolve({"Rd": 3.0, "HR": 60})[0]
    assert model.resolve({"Rd": 2, "HR": 60})[0] == ref
    assert model.resolve()[0] == fresh.resolve()[0] == fresh.parameters
