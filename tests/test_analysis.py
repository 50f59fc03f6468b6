"""The analyser on its own: the verdict, its located issues and codes, and the structure.

Each code of ``analysis.CODES`` is produced by a small circuit made for it, located at the
element at fault; a valid verdict holds the groups, chains and clusters the derivation uses.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import e2h_netlist as e2h
from conftest import circuit, netlist
from e2h_netlist import analysis, equations
from e2h_netlist.elements import ELEMENT_KINDS, ElementKind, Field, Role

ROOT = Path(__file__).resolve().parent.parent

BAD = {
    "pressure-reads-free-node": ("""
        name: f
        elements:
          S: {type: pressure_source, nodes: [s, ground], P: 10}
          R1: {type: resistor, nodes: [s, m], R: 1}
          R2: {type: resistor, nodes: [m, ground], R: 1}
          F: {type: pressure_source, nodes: [f, ground], P: "2*P(m)"}
          R3: {type: resistor, nodes: [f, ground], R: 1}
        """, "F"),
    "pressure-reads-itself": ("""
        name: f
        elements:
          S: {type: pressure_source, nodes: [s, ground], P: "P(f) + 1"}
          F: {type: capacitor, nodes: [f, s], C: 1}
          R3: {type: resistor, nodes: [f, ground], R: 1}
        """, "S"),
    "dangling-node": ("""
        name: d
        elements:
          C1: {type: capacitor, nodes: [a, ground], C: 1}
          R1: {type: resistor, nodes: [a, ground], R: 1}
          R2: {type: resistor, nodes: [a, b], R: 1}
        """, "R2"),
    "floating-part": ("""
        name: f
        elements:
          C1: {type: capacitor, nodes: [a, ground], C: 1}
          R1: {type: resistor, nodes: [a, ground], R: 1}
          Cx: {type: capacitor, nodes: [x, y], C: 1}
          Rx: {type: resistor, nodes: [x, y], R: 1}
        """, "Cx"),
    "pressure-loop": ("""
        name: l
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 1}
          C1: {type: capacitor, nodes: [a, m], C: 1}
          C2: {type: capacitor, nodes: [m, ground], C: 1}
          R1: {type: resistor, nodes: [a, ground], R: 1}
        """, "C2"),
    "flow-cut-set": ("""
        name: c
        elements:
          F: {type: flow_source, nodes: [ground, a], Q: 1}
          L1: {type: inductor, nodes: [a, ground], L: 1}
          L2: {type: inductor, nodes: [a, ground], L: 1}
        """, "F"),
    "ideal-valves-in-series": ("""
        name: v
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 10}
          V1: {type: valve, nodes: [a, m], R: 1}
          V2: {type: valve, nodes: [m, b], R: 1}
          C1: {type: capacitor, nodes: [b, ground], C: 1}
        """, "V1"),
    "valve-only-node": ("""
        name: v
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 10}
          V: {type: valve, nodes: [a, m], R: 1}
          F: {type: flow_source, nodes: [m, ground], Q: 1}
        """, "V"),
    "piecewise-cluster": ("""
        name: p
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 10}
          R1: {type: resistor, nodes: [a, m1], R: 1}
          R2: {type: resistor, nodes: [m1, ground], R: 1}
          V: {type: valve, nodes: [m1, m2], R: 1}
          R3: {type: resistor, nodes: [m2, ground], R: 1}
          R4: {type: resistor, nodes: [m2, ground], R: 2}
          R5: {type: resistor, nodes: [m1, m2], R: 3}
        """, "V"),
}


def test_every_code_is_tested_and_documented():
    # implicit-algebra needs a kind of the IMPLICIT role, which no shipped kind has: it is
    # tested with one made for it (test_a_law_implicit_in_the_flow_is_reported_by_role)
    assert set(BAD) | {"implicit-algebra"} == set(analysis.CODES)
    documented = set(re.findall(r"^\| `([a-z-]+)` \|", (ROOT / "docs" / "issue-codes.md")
                                .read_text(), re.M))
    assert set(analysis.CODES) <= documented


@pytest.mark.parametrize("code", sorted(BAD))
def test_each_problem_gets_its_code_at_its_element(code):
    text, culprit = BAD[code]
    net = netlist(text)
    verdict = analysis.analyse(net)  # a verdict, not an exception
    assert not verdict.valid and verdict.structure is None
    assert verdict.codes == [code]
    (issue,) = verdict.issues
    assert issue.element == culprit and issue.line == net.elements[culprit].line
    # the derivation starts only from a valid verdict: it raises the same issues
    with pytest.raises(e2h.NetlistError) as info:
        equations.derive(verdict)
    assert info.value.issues == list(verdict.issues)
    # and compile() raises them too, with the message as the analyser wrote it
    with pytest.raises(e2h.NetlistError) as info:
        e2h.compile(net)
    assert [i.code for i in info.value.issues] == [code]
    assert str(info.value) == str(issue)


@pytest.mark.parametrize("name", ["windkessel3.yaml", "rc_ladder.yaml",
                                  "closed_loop_heart.yaml", "eye2heart.yaml"])
def test_shipped_circuits_are_valid(name):
    verdict = analysis.analyse(e2h.load(circuit(name)))
    assert verdict.valid and verdict.issues == ()
    assert verdict.raise_if_invalid() is verdict.structure


def test_structure_of_a_windkessel_with_a_series_run():
    net = netlist("""
        name: w
        elements:
          inflow: {type: flow_source, nodes: [ground, in], Q: 1}
          Ra: {type: resistor, nodes: [in, m], R: 1}
          Rb: {type: resistor, nodes: [m, p], R: 2}
          Cw: {type: capacitor, nodes: [p, ground], C: 1}
          Rd: {type: resistor, nodes: [p, ground], R: 3}
        """)
    s = analysis.analyse(net).raise_if_invalid()
    assert s.states == ["Cw"]
    assert s.root == {"ground": "ground", "p": "ground", "in": "in", "m": "m"}
    # Ra and Rb in series through the compliance-free m: one chain from the free node `in`
    chains = {tuple(c.elements): c for c in s.chains}
    assert set(chains) == {("Ra", "Rb"), ("Rd",)}
    run = chains[("Ra", "Rb")]
    assert (run.a, run.b, run.interior, run.signs) == ("in", "p", ["m"], [1, 1])
    assert s.clusters == [["in"]]  # the one unknown pressure, fixed by KCL at `in`
    assert s.flow_laws == []


def test_a_flow_law_inside_one_pressure_group_is_explicit():
    net = netlist("""
        name: o
        elements:
          T1: {type: capacitor, nodes: [p1, ground], C: 1, p0: 10}
          T2: {type: capacitor, nodes: [p2, ground], C: 1}
          O: {type: orifice, nodes: [p1, p2], CQ: 1}
        """)
    s = analysis.analyse(net).raise_if_invalid()
    assert s.flow_laws == ["O"] and s.chains == [] and s.clusters == []


def test_a_flow_law_into_a_compliance_free_node_makes_an_implicit_cluster():
    net = netlist("""
        name: o
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 10}
          O: {type: orifice, nodes: [a, m], CQ: 1}
          R1: {type: resistor, nodes: [m, ground], R: 1}
          R2: {type: resistor, nodes: [m, ground], R: 2}
        """)
    s = analysis.analyse(net).raise_if_invalid()
    assert s.clusters == [["m"]] and s.implicit == [True] and s.linking == ["O"]
    assert s.flow_laws == []


def test_a_resistance_of_its_own_pressure_and_clusters_that_need_each_other():
    net = netlist("""
        name: i
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 10}
          R1: {type: resistor, nodes: [a, m], R: 1 + P(m)**2}
          R2: {type: resistor, nodes: [m, ground], R: 1}
          R3: {type: resistor, nodes: [a, n], R: 1 + P(k)}
          R4: {type: resistor, nodes: [n, ground], R: 1}
          R5: {type: resistor, nodes: [a, k], R: 1 + P(n)}
          R6: {type: resistor, nodes: [k, ground], R: 1}
          R7: {type: resistor, nodes: [a, j], R: 1 + P(n)}
          R8: {type: resistor, nodes: [j, ground], R: 2}
          R9: {type: resistor, nodes: [j, ground], R: 3}
        """)
    s = analysis.analyse(net).raise_if_invalid()
    # m decides its own resistance; n and k need each other: one system; j needs n only and
    # stays linear, solved after it
    clusters = {tuple(c): imp for c, imp in zip(s.clusters, s.implicit)}
    assert clusters == {("m",): True, ("n", "k"): True, ("j",): False}
    assert s.clusters.index(["j"]) > s.clusters.index(["n", "k"])


class _Implicit(ElementKind):
    """g(Q, dp) = dp - (R + S|Q|) Q = 0 (a stenosis), for the analyser's hook only."""

    type = "test_implicit"
    role = Role.IMPLICIT
    fields = {"R": Field(), "S": Field()}

    def residual(self, f, flow, across):
        return across - (f["R"] + f["S"] * abs(flow)) * flow


def test_a_law_implicit_in_the_flow_is_reported_by_role(monkeypatch):
    monkeypatch.setitem(ELEMENT_KINDS, "test_implicit", _Implicit())
    net = netlist("""
        name: s
        elements:
          C1: {type: capacitor, nodes: [a, ground], C: 1}
          ST: {type: test_implicit, nodes: [a, ground], R: 1, S: 2}
        """)
    verdict = analysis.analyse(net)
    assert verdict.codes == ["implicit-algebra"]
    assert verdict.issues[0].element == "ST" and verdict.issues[0].line == 5


def test_independent_problems_are_all_in_one_verdict():
    net = netlist("""
        name: two
        elements:
          S: {type: pressure_source, nodes: [a, ground], P: 1}
          S2: {type: pressure_source, nodes: [a, ground], P: 1}
          R1: {type: resistor, nodes: [a, ground], R: 1}
          F: {type: flow_source, nodes: [ground, b], Q: 1}
          F2: {type: flow_source, nodes: [b, ground], Q: 1}
        """)
    verdict = analysis.analyse(net)
    assert sorted(verdict.codes) == ["flow-cut-set", "pressure-loop"]
    assert {i.element for i in verdict.issues} == {"S2", "F"}
