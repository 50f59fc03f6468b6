"""All problems of a file at once and in line order, the structural ones among them; the
override or parameter a bad value comes from is named."""
import pytest

import e2h_netlist as e2h
from conftest import ROOT, circuit


def test_structural_problems_come_with_the_others_in_line_order():
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(f"{ROOT}/tests/invalid/structural_beside_others.yaml")
    issues = info.value.issues
    assert [i.code for i in issues] == ["unknown-name", "not-positive", "dangling-node"]
    assert [i.line for i in issues] == sorted(i.line for i in issues)
    assert info.value.line == issues[0].line == 10
    assert "(from the parameter R_d = -3)" in issues[1].message


def test_no_structural_guess_when_an_element_did_not_load():
    # Cw's type is unknown: the analyser would see p with one element less; it is not asked
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(f"{ROOT}/tests/invalid/several_problems.yaml")
    assert sorted(i.code for i in info.value.issues) == ["not-positive", "unknown-name",
                                                         "unknown-type"]
    assert [i.line for i in info.value.issues] == [7, 8, 9]


def test_an_override_is_named_when_it_is_the_cause():
    model = e2h.compile(circuit("windkessel3.yaml"))
    with pytest.raises(e2h.NetlistError, match=r"R must be positive, got -2 \(from the "
                                               r"override Rd = -2\)"):
        model.simulate(t_end=1.0, params={"Rd": -2.0})
    heart = e2h.compile(circuit("closed_loop_heart.yaml"))
    # a derived value: the override it follows is named, not only the field
    with pytest.raises(e2h.NetlistError, match=r"from the override R_sys = -1"):
        heart.simulate(t_end=1.0, params={"R_sys": -1.0, "HR": 70.0})
