"""The equation sheet's numbers read back as the same doubles through the netlist's own
expression parser; pi is named; a table is summarised; the units a netlist writes in its
comments are kept."""
import math

import pytest

from e2h_netlist import expressions as ex
from e2h_netlist.codegen.sheet import equations_sheet, number_text, unit_in_comment
from e2h_netlist.compiler import load, program
from conftest import circuit

NUMBERS = [math.pi, 2 * math.pi, -math.pi / 2, 2 * math.pi / 0.36, 1 / 0.36, 0.36, 0.1 + 0.2,
           1e-9, 3.0, -2.5, 60 / 0.8, math.e, 1 / 3, 22.09e3]


@pytest.mark.parametrize("value", NUMBERS)
def test_numbers_read_back_exactly(value):
    text = number_text(value)
    assert ex.evaluate(ex.parse(text), {}) == value, text


def test_numbers_are_short_and_pi_is_named():
    assert number_text(math.pi) == "pi" and number_text(math.e) == "e"
    assert number_text(2 * math.pi) == "(2*pi)" and number_text(-math.pi / 2) == "(-pi/2)"
    assert number_text(0.36) == "0.36" and number_text(1 / 0.36) == "(1/0.36)"
    assert number_text(0.1 + 0.2) == "0.30000000000000004"  # the double the sum is


def test_units_from_comments():
    assert unit_in_comment(" proximal (characteristic) resistance, mmHg s/ml") == "mmHg s/ml"
    assert unit_in_comment(" mmHg*s/ml; aortic resistance (Table 2)") == "mmHg*s/ml"
    assert unit_in_comment(" ml/(mmHg*s); k0") == "ml/(mmHg*s)"
    assert unit_in_comment(" [-]; a ratio") == "-"
    assert unit_in_comment(" heart rate, beats/min") == "beats/min"
    assert unit_in_comment(" derived, defaults to RLTp") == ""


def test_sheet_prints_pi_tables_and_units(tmp_path):
    path = tmp_path / "sheet.yaml"
    path.write_text("""name: sheet
period: Tc
parameters:
  Tc: 0.8       # cycle length, s
  R: 1.2        # mmHg s/ml; resistance
  C: 1.5
signals:
  q: "10*sin(2*pi*t/Tc)"
  tab:
    table: {t: [0, 0.2, 0.4, 0.6, 0.8], value: [0, 3, 7, 2, 0]}
    periodic: true
elements:
  src: {type: flow_source, nodes: [ground, a], Q: q + tab}
  R1: {type: resistor, nodes: [a, ground], R: R}
  C1: {type: capacitor, nodes: [a, ground], C: C*0.36}
""")
    net = load(str(path))
    sheet = equations_sheet(net, program(net))
    assert "3.14159" not in sheet and "6.28318" not in sheet and "(2*pi)" in sheet
    assert "(1/0.36)" in sheet and "2.7777" not in sheet
    assert "5 points, t from 0.0 to 0.8, value from 0.0 to 7.0, linear, periodic, period 0.8" \
        in sheet
    assert "| Tc | 0.8 | s |  |" in sheet and "| R | 1.2 | mmHg s/ml |  |" in sheet
    assert "| C | 1.5 |  |  |" in sheet


def test_units_of_a_part_come_from_the_part_file():
    # left.Rp and left.C are defined in circuits/lib/windkessel.yaml, not in the top file
    net = load(circuit("windkessel_pair.yaml"))
    sheet = equations_sheet(net, program(net))
    assert "| left.Rp | 0.05 | mmHg s/ml |  |" in sheet
    assert "| left.C | 1.5 | ml/mmHg |  |" in sheet
    assert "| HR | 75.0 | beats/min |  |" in sheet


def test_a_declared_unit_is_shown_in_the_netlists_system():
    net = load("""name: cgs
units: {pressure: dyn/cm**2, volume: cm**3, time: s}
parameters:
  R: {value: 1, unit: mmHg*s/ml}
  HR: {value: 75, unit: 1/min}
elements:
  C1: {type: capacitor, nodes: [a, ground], C: 1, p0: 1}
  R1: {type: resistor, nodes: [a, ground], R: R}
""")
    sheet = equations_sheet(net, program(net))
    assert "| R | 1333.2238741499998 | (dyn/cm**2)*s/(cm**3) |  |" in sheet  # converted
    assert "| HR | 1.25 | 1/s |  |" in sheet
