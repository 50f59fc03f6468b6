"""The expression language: grammar, evaluation, and its sympy form."""
import math
import re

import numpy as np
import pytest
import sympy as sp

from e2h_netlist import expressions as ex
from e2h_netlist import symbolic


def value(text, **names):
    return ex.evaluate(ex.parse(text), names)


def numeric(text, t=0.0, **names):
    """The sympy form, evaluated numerically: must agree with the float evaluator."""
    syms = {n: sp.Symbol(n) for n in names}
    expr = ex.to_sympy(ex.parse(text), syms.__getitem__, lambda n: None, symbolic.T)
    f = sp.lambdify([symbolic.T, list(syms.values())], expr, modules="math")
    return f(t, list(names.values()))


@pytest.mark.parametrize("text, expected", [
    ("1 + 2 * 3", 7.0),
    ("2 ** 3 ** 2", 512.0),        # right-associative
    ("-2 ** 2", -4.0),             # the power binds tighter than the sign
    ("2 ** -1", 0.5),
    ("7 % 3", 1.0),
    ("-7 % 3", 2.0),               # floored: lies in [0, 3)
    ("7.5 % -2", -0.5),            # floored: takes the sign of the divisor
    ("10 / 4 / 5", 0.5),           # left to right
    ("min(3, 1, 2)", 1.0),
    ("max(3, 1, 2)", 3.0),
    ("abs(-2.5)", 2.5),
    ("where(1 < 2, 10, 20)", 10.0),
    ("where(2 <= 1, 10, 20)", 20.0),
    ("log(e)", 1.0),
    ("2.68e4", 26800.0),
    ("1E-3", 0.001),
    ("cos(pi)", -1.0),
])
def test_constant_expressions(text, expected):
    assert value(text) == pytest.approx(expected, rel=1e-15)


def test_tube_laws_follow_the_contract():
    k0, kp, kl = 0.005115, 23.0894, 58.223
    for dp in (-10.0, -0.3, 0.0, 5.0, 40.0):
        laplace = (1 / k0) * (1 + dp / (kp * kl)) ** -4
        starling = laplace if dp >= 0 else (1 / k0) * (1 - dp / kp) ** (4 / 3)
        names = dict(dp=dp, k0=k0, kp=kp, kl=kl)
        assert value("laplace_tube(dp, k0, kp, kl)", **names) == pytest.approx(laplace, rel=1e-14)
        assert value("starling_tube(dp, k0, kp, kl)", **names) == pytest.approx(starling, rel=1e-14)
        assert numeric("starling_tube(dp, k0, kp, kl)", **names) == pytest.approx(starling,
                                                                                 rel=1e-14)


@pytest.mark.parametrize("text", [
    "t % T", "where(t % T < 0.3, sin(pi*(t % T)/0.3), 0)", "min(t, T, 0.7)", "max(t, T)",
    "abs(t - T)", "sqrt(t) * exp(-t) + tanh(t) - tan(t/10) + log(1 + t)",
])
@pytest.mark.parametrize("t", [0.0, 0.25, 0.9, 1.7, 3.3])
def test_sympy_form_agrees_with_direct_evaluation(text, t):
    direct = ex.evaluate(ex.parse(re.sub(r"\bt\b", "tt", text)), {"tt": t, "T": 0.8})
    assert numeric(text, t=t, T=0.8) == pytest.approx(direct, rel=1e-13, abs=1e-15)


def test_names_nodes_and_time_are_collected():
    e = ex.parse("R0*(1 + P(aorta) - P(iop)) + where(t < T, q_in, 0)")
    assert e.names == {"R0", "T", "q_in"}
    assert e.nodes == {"aorta", "iop"}
    assert e.uses_time


@pytest.mark.parametrize("text, message", [
    ("1 +", "unexpected the end"),
    ("(1 + 2", "expected ')'"),
    ("foo(1)", "unknown function 'foo'"),
    ("sin(1, 2)", "sin() takes 1 argument, got 2"),
    ("min(1)", "min() takes at least 2 arguments"),
    ("1 < 2", "only be the first argument of where"),
    ("where(1, 2, 3)", "needs a comparison"),
    ("where(1 < 2 < 3, 1, 2)", "chained comparisons"),
    ("P(1)", "P() takes a node name"),
    ("sin", "is a function"),
    ("_x + 1", "underscore"),
    ("1 / 0", "division by zero"),
    ("sqrt(-1)", "not defined"),
    ("a._b", "no attribute access"),  # a.b is a dotted name (subcircuits)
    ("a.(b)", "no attribute access"),
    ("x[0]", "no subscripts"),
    ("'text'", "no strings"),
])
def test_invalid_expressions_say_why(text, message):
    with pytest.raises(ex.ExpressionError) as info:
        ex.parse(text)
    assert message in str(info.value)


def test_runaway_expressions_are_refused_quickly():
    with pytest.raises(ex.ExpressionError, match="overflows"):
        ex.parse("9**9**9")
    with pytest.raises(ex.ExpressionError, match="nested deeper"):
        ex.parse("(" * 4000 + "1" + ")" * 4000)
    with pytest.raises(ex.ExpressionError, match="longer than"):
        ex.parse("(" * 10000 + "1" + ")" * 10000)
    with pytest.raises(ex.ExpressionError, match="too large"):
        ex.parse("x ** 100000")
    with pytest.raises(ex.ExpressionError, match="longer than"):
        ex.parse("1+" * 6000 + "1")
    # a long flat sum is fine: n-ary, not a deep tree
    assert value("+".join(["1"] * 4000)) == 4000.0


def test_numbers_are_folded_to_finite_floats():
    e = ex.parse("2 * 3 + x")
    assert isinstance(e.tree, ex.Chain) and e.tree.first == ex.Number(6.0)
    assert math.isfinite(value("1e308 * 1e-10"))
    with pytest.raises(ex.ExpressionError):
        ex.parse("1e308 * 10")
    assert np.isclose(value("2 * x", x=1.5), 3.0)


def test_the_tree_is_typed_frozen_nodes():
    import dataclasses
    e = ex.parse("-x ** 2 + where(P(a) >= 1, sin(y), 0)")
    first, ((op, call),) = e.tree.first, e.tree.rest
    assert first == ex.Negate(ex.Power(ex.Name("x", 2), ex.Number(2.0), 4))
    assert op == "+" and isinstance(call, ex.Where)
    assert call.condition == ex.Comparison(">=", ex.Pressure("a", 17), ex.Number(1.0), 22)
    assert isinstance(call.args[1], ex.Call) and call.args[1].function.name == "sin"
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.operand = ex.Number(1.0)
    assert hash(e.tree) == hash(ex.parse("-x ** 2 + where(P(a) >= 1, sin(y), 0)").tree)


def test_where_evaluates_only_the_branch_it_selects():
    # the other branch divides by zero with these values
    assert value("where(x > 0, 1 / x, 1 / (x + 1))", x=0.0) == 1.0
    assert value("where(x > 0, 1 / x, 1 / (x + 1))", x=2.0) == 0.5
