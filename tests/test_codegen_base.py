"""What every generator shares (codegen/base.py): input names, CSE, printing by name."""
from types import SimpleNamespace

import pytest
import sympy as sp

from e2h_netlist import compiler
from e2h_netlist.codegen import base
from e2h_netlist.codegen.c_backend import CGenerator, CPrinter
from e2h_netlist.codegen.standalone import PythonPrinter
from conftest import netlist

RC = """
name: rc
parameters: {R: 2.0, C: 1.5, tau: "R*C"}
elements:
  C1: {type: capacitor, nodes: [a, ground], C: C, p0: 10}
  R1: {type: resistor, nodes: [a, ground], R: R}
"""


def test_inputs_are_named_by_position_whatever_the_user_called_them():
    prog = compiler.program(netlist(RC))
    names = base.input_names(prog)
    assert names[prog.eq.t] == "t"
    assert [names[x] for x in prog.eq.x] == [f"y[{i}]" for i in range(len(prog.eq.x))]
    assert [names[s] for s in prog.c] == [f"c[{i}]" for i in range(len(prog.c))]
    assert list(base.parameter_names(prog).values()) == ["p[0]", "p[1]", "p[2]"]


def test_later_constants_are_inlined_into_earlier_ones():
    p0, c1, c2 = sp.symbols("p0 c1 c2")
    prog = SimpleNamespace(constants=[(c1, p0 + 1), (c2, 2 * c1)])
    assert base.inlined_constants(prog) == {c1: p0 + 1, c2: 2 * (p0 + 1)}


def test_common_subexpressions_become_named_temporaries():
    x, y = sp.symbols("x y")
    names = {x: "y[0]", y: "y[1]"}
    block, reduced = base.straight_line([sp.sin(x + y) ** 2, sp.sin(x + y) + 1], names)
    assert len(block) == 1
    temp, expr = block[0]
    assert expr == sp.sin(x + y) and names[sp.Symbol(temp)] == temp
    printer = CPrinter(names)
    assert printer.line(expr) == "sin(y[0] + y[1])"
    assert [printer.line(e) for e in reduced] == [f"pow({temp}, 2)", f"{temp} + 1"]


def test_an_unnamed_symbol_is_a_bug_reported_not_printed():
    x, stray = sp.symbols("x stray")
    with pytest.raises(AssertionError, match="unnamed symbols.*stray"):
        base.straight_line([x + stray], {x: "y[0]"})


@pytest.mark.parametrize("printer", [CPrinter, PythonPrinter])
def test_what_a_target_cannot_print_is_refused(printer):
    """By sympy's strict printer or by ``line``: never as text with an undefined name in it."""
    x = sp.Symbol("x")
    with pytest.raises((AssertionError, NotImplementedError), match="mystery"):
        printer({x: "y[0]"}).line(sp.Function("mystery")(x))


def test_each_generator_spells_its_own_temporaries():
    x = sp.Symbol("x")
    prog = compiler.program(netlist(RC))
    assert CGenerator(prog).temporary("x0", x > 1, "y[0] > 1") == "const int x0 = y[0] > 1;"
    assert CGenerator(prog).temporary("x0", x + 1, "y[0] + 1") == "const double x0 = y[0] + 1;"
    comments = CGenerator(prog).jacobian_comments()
    assert comments == [f"d {prog.eq.states[i]}' / d {prog.eq.states[j]}"
                        for i, j in zip(prog.jac_rows, prog.jac_cols)]
