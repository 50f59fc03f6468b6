"""Each element kind on its own: its fields, its checks, its role and its law.

The laws are compared with sympy written out here by hand from the physics (not read back
from the kinds), and the registry with the modules actually present in ``elements/``.
"""
from __future__ import annotations

import pkgutil
import textwrap

import numpy as np
import pytest
import sympy as sp
import yaml

import e2h_netlist as e2h
import e2h_netlist.elements as elements
from e2h_netlist.elements.stenosis import StenosisFlow
from e2h_netlist.elements import (ELEMENT_KINDS, INFINITY, MODE, PARAMETERS, STATE, TIME,
                                  ElementKind, Role)

x, q, dp = sp.symbols("x q dp", real=True)  # real, as the derivation makes them
R, Rc, C, L, E, U, V0, P, Q, CQ = sp.symbols("R R_closed C L E U V0 P Q CQ", positive=True)

ROLES = {
    "capacitor": Role.PRESSURE, "chamber": Role.PRESSURE, "pressure_source": Role.PRESSURE,
    "inductor": Role.FLOW, "flow_source": Role.FLOW,
    "resistor": Role.RESISTIVE, "valve": Role.SWITCHING, "orifice": Role.FLOW_LAW,
    "stenosis": Role.FLOW_LAW, "inertial_valve": Role.FLOW,
    "exponential_chamber": Role.PRESSURE, "sphere_chamber": Role.FLOW,
}


def same(a, b) -> bool:
    return sp.simplify(sp.sympify(a) - sp.sympify(b)) == 0


def test_the_registry_holds_one_kind_per_module_and_nothing_else():
    modules = {m.name for m in pkgutil.iter_modules(elements.__path__)} - {"base"}
    assert {type(k).__module__.rsplit(".", 1)[1] for k in ELEMENT_KINDS.values()} == modules
    assert set(ELEMENT_KINDS) == set(ROLES)
    assert list(ELEMENT_KINDS) == sorted(ELEMENT_KINDS)
    for name, kind in ELEMENT_KINDS.items():
        assert isinstance(kind, ElementKind) and kind.type == name


@pytest.mark.parametrize("name", sorted(ROLES))
def test_role_fields_and_example(name):
    kind = ELEMENT_KINDS[name]
    assert kind.role is ROLES[name]
    assert kind.role.chains == (kind.role in (Role.RESISTIVE, Role.SWITCHING))
    for spec in kind.fields.values():
        assert spec.depends in (PARAMETERS, TIME, STATE)
        assert not (spec.required and spec.default is not None)
    # a kind with a state says which field holds its initial value, and only such a kind
    assert (kind.initial_field is not None) == (kind.state is not None)
    assert kind.initial_field is None or kind.initial_field in kind.fields
    # the documented example is a netlist line of this kind, with its required fields
    (ename, entry), = yaml.safe_load(kind.example).items()
    assert entry["type"] == name and len(entry["nodes"]) == 2
    given = set(entry) - {"type", "nodes"}
    assert given <= set(kind.fields)
    assert {f for f, s in kind.fields.items() if s.required} <= given


def test_each_kind_answers_only_the_methods_of_its_role():
    f = {"R": R, "C": C, "L": L, "E": E, "U": U, "V0": V0, "P": P, "Q": Q, "CQ": CQ,
         "S": sp.Symbol("S", real=True), "Kp": sp.Symbol("Kp"), "Kv": sp.Symbol("Kv"),
         MODE: sp.Symbol("m")}  # a kind locked to a mode reads it there (the derivation's)

    def state(k):  # a kind with further states takes a mapping of each one to its symbol
        names = (k.state, *k.internal_states)
        return {n: sp.Symbol(n, real=True) for n in names} if k.internal_states else x

    calls = {
        Role.PRESSURE: lambda k: k.pressure_across(f, state(k)),
        Role.FLOW: lambda k: k.flow(f, state(k)),
        Role.RESISTIVE: lambda k: k.resistance(f, True),
        Role.FLOW_LAW: lambda k: k.flow_of_pressures(f, dp),
        Role.IMPLICIT: lambda k: k.residual(f, q, dp),
    }
    calls[Role.SWITCHING] = calls[Role.RESISTIVE]
    for kind in ELEMENT_KINDS.values():
        f.update({n: sp.Symbol(n, real=True) for n in kind.fields if n not in f})
        for role, call in calls.items():
            if role is kind.role or {role, kind.role} == {Role.RESISTIVE, Role.SWITCHING}:
                call(kind)
            else:
                with pytest.raises(NotImplementedError):
                    call(kind)


@pytest.mark.parametrize("r, s", [(2.0, 0.5), (0.0, 0.5), (3.0, -0.1), (1.5, 0.0)])
def test_stenosis_flow_solves_its_law(r, s):
    """Q = stenosis flow of dp satisfies dp = (R + S|Q|) Q, with the sign of dp, and its
    slope is 1 / (R + 2 S |Q|), the law differentiated."""
    k = ELEMENT_KINDS["stenosis"]
    f = {"R": sp.Float(r), "S": sp.Float(s)}
    law = k.flow_of_pressures(f, dp)
    for drop in (7.0, 0.3, -4.0, 1e-9):
        if s < 0 and abs(drop) > r * r / (4 * -s):
            continue
        q = _stenosis_value(law, drop)
        assert (r + s * abs(q)) * q == pytest.approx(drop, rel=1e-12)
        slope = float(sp.diff(law, dp).subs(dp, drop))
        assert slope == pytest.approx(1 / (r + 2 * s * abs(q)), rel=1e-9)
    assert _stenosis_value(law, 0.0) == 0.0


def _stenosis_value(law, drop):
    """The stenosis flow at a drop, by its own printed formula (what the code computes)."""
    _, r, s = law.args
    den = float(r) + np.sqrt(float(r) ** 2 + 4 * float(s) * abs(drop))
    assert isinstance(law, StenosisFlow)
    return 2 * drop / den if den != 0 else 0.0


def test_capacitor():
    k = ELEMENT_KINDS["capacitor"]
    f = {"C": C, "p0": sp.Float(0)}
    assert k.state == "pressure" and k.initial_field == "p0" and k.fields["C"].positive
    assert same(k.pressure_across(f, x), x)
    assert same(k.derivative(f, x, q, x), q / C)  # C dP/dt = Q
    assert same(k.volume(f, x), C * x)
    assert k.value_problems({"C": 2.0}) == [] and k.bounds == ()


def test_chamber():
    k = ELEMENT_KINDS["chamber"]
    f = {"E": E, "U": U, "V0": V0, "v0": sp.Float(100)}
    assert k.state == "volume" and k.initial_field == "v0" and k.fields["v0"].required
    assert k.fields["E"].depends == TIME and k.fields["U"].default == 0.0
    assert same(k.pressure_across(f, x), E * (x - V0) + U)
    assert same(k.derivative(f, x, q, dp), q)  # dV/dt = Q
    assert same(k.volume(f, x), x)
    assert k.value_problems({"v0": 0.0}) == []
    (problem,) = k.value_problems({"v0": -20.0})
    assert (problem.field, problem.code) == ("v0", "negative-initial-volume")
    assert "-20" in problem.message
    (bound,) = k.bounds
    assert (bound.output, bound.minimum, bound.code) == ("V", 0.0, "negative-volume")
    assert bound.message.format(value=-1.5, t=0.4) == \
        "the chamber volume became negative (-1.5) at t = 0.4"


def test_inductor():
    k = ELEMENT_KINDS["inductor"]
    f = {"L": L, "q0": sp.Float(0)}
    assert k.state == "flow" and k.fields["L"].positive
    assert same(k.flow(f, x), x)
    assert same(k.derivative(f, x, x, dp), dp / L)  # L dQ/dt = dp
    assert k.volume(f, x) is None


def test_sources():
    ps, fs = ELEMENT_KINDS["pressure_source"], ELEMENT_KINDS["flow_source"]
    assert ps.state is None and fs.state is None
    # a pressure source may follow node pressures (those the states fix: the analyser checks)
    assert ps.fields["P"].depends == STATE and fs.fields["Q"].depends == TIME
    assert same(ps.pressure_across({"P": P}, None), P)
    assert same(fs.flow({"Q": Q}, None), Q)


def test_resistor():
    k = ELEMENT_KINDS["resistor"]
    assert k.fields["R"].depends == STATE and k.fields["R"].positive
    assert same(k.resistance({"R": R}, True), R) and same(k.resistance({"R": R}, False), R)
    assert not k.is_one_way({"R": R})


def test_valve():
    k = ELEMENT_KINDS["valve"]
    assert k.fields["R"].positive and not k.fields["R_closed"].required
    assert k.fields["R_closed"].default is None  # absent: no backward flow at all
    assert same(k.resistance({"R": R}, True), R)
    assert k.resistance({"R": R}, False) is INFINITY and k.is_one_way({"R": R})
    assert same(k.resistance({"R": R, "R_closed": Rc}, False), Rc)
    assert not k.is_one_way({"R": R, "R_closed": Rc})
    assert k.value_problems({"R": 1.0, "R_closed": 1e6}) == []
    assert k.value_problems({"R": 1.0}) == []
    (problem,) = k.value_problems({"R": 2.0, "R_closed": 0.5})
    assert (problem.field, problem.code) == ("R_closed", "valve-closed-below-open")
    (problem,) = k.value_problems({"R": 2.0, "R_closed": 2.0})  # equal: not larger
    assert problem.code == "valve-closed-below-open"
    # a non-positive R is the loader's (Field.positive), not a second problem here
    assert k.value_problems({"R": -1.0, "R_closed": 0.5}) == []


def test_orifice():
    k = ELEMENT_KINDS["orifice"]
    assert k.fields["CQ"].positive and k.state is None
    law = k.flow_of_pressures({"CQ": CQ}, dp)
    # Bernoulli through an opening, Q = CQ sqrt(dp), and nothing backward
    for drop in (sp.Integer(4), sp.Rational(1, 4), sp.Rational(1, 10**6), sp.Integer(90)):
        assert same(law.subs(dp, drop), CQ * sp.sqrt(drop))
    for drop in (0, -1, -100):
        assert law.subs(dp, drop) == 0
    # its slope, which the derived Jacobian uses, is dQ/ddp = CQ / (2 sqrt(dp))
    assert same(sp.diff(law, dp).subs(dp, 9), CQ / 6)


TWO_TANKS = """
name: two_tanks
parameters: {C1: 2.0, C2: 0.5, CQ: 0.3}
elements:
  T1: {type: capacitor, nodes: [p1, ground], C: C1, p0: 100}
  T2: {type: capacitor, nodes: [p2, ground], C: C2, p0: 10}
  O: {type: orifice, nodes: [p1, p2], CQ: CQ}
"""


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_orifice_between_two_tanks_drains_as_torricelli_says(backend, tmp_path, monkeypatch):
    """d = P1 - P2 obeys dd/dt = -k sqrt(d), k = CQ (1/C1 + 1/C2): sqrt(d) falls linearly,
    sqrt(d(t)) = sqrt(d0) - k t / 2, and C1 P1 + C2 P2 (the volume) is kept."""
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path))
    model = e2h.compile(TWO_TANKS, backend=backend)
    if model.backend != backend:
        pytest.skip("the C backend cannot build here")
    k, d0 = 0.3 * (1 / 2.0 + 1 / 0.5), 90.0
    t_empty = 2 * np.sqrt(d0) / k
    t = np.linspace(0, 0.9 * t_empty, 40)
    r = model.simulate(t_end=t[-1], t_eval=t, rtol=1e-10, atol=1e-10)
    d = r.P["p1"] - r.P["p2"]
    np.testing.assert_allclose(np.sqrt(d), np.sqrt(d0) - k * t / 2, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(r.Q["O"], 0.3 * np.sqrt(d), rtol=1e-9)
    np.testing.assert_allclose(2.0 * r.P["p1"] + 0.5 * r.P["p2"], 2.0 * 100 + 0.5 * 10,
                               rtol=1e-9)
    # the capacitors' flows are the orifice's, out of one and into the other
    np.testing.assert_allclose(r.Q["T1"], -r.Q["O"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r.Q["T2"], r.Q["O"], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("p1", [5.0, 10.0])
def test_orifice_stays_shut_backward_and_at_no_drop(p1):
    model = e2h.compile(TWO_TANKS.replace("p0: 100", f"p0: {p1}"))  # P1 <= P2: no flow
    r = model.simulate(t_end=1.0)
    assert np.all(r.Q["O"] == 0)
    np.testing.assert_allclose(r.P["p1"], p1)
    np.testing.assert_allclose(r.P["p2"], 10)


def test_a_kinds_checks_run_at_load_and_for_every_override():
    text = """
        name: v
        parameters: {Ro: 1.0, Rc: 1000.0, v0: 50}
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 10}
          V: {type: valve, nodes: [a, lv], R: Ro, R_closed: Rc}
          LV: {type: chamber, nodes: [lv, ground], E: 1, v0: v0}
          R: {type: resistor, nodes: [lv, ground], R: 1}
        """
    net = e2h.load(textwrap.dedent(text))
    net.check_values(net.resolve_parameters())  # the defaults are fine
    with pytest.raises(e2h.NetlistError) as info:
        net.check_values(net.resolve_parameters({"Rc": 0.5, "v0": -1}))
    assert sorted((i.element, i.field, i.code) for i in info.value.issues) == [
        ("LV", "v0", "negative-initial-volume"), ("V", "R_closed", "valve-closed-below-open")]
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(textwrap.dedent(text).replace("Rc: 1000.0", "Rc: 0.1"))
    assert [(i.element, i.code) for i in info.value.issues] == [("V", "valve-closed-below-open")]
