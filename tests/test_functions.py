"""The function registry: every function means the same in every place it is used.

For each entry, at sample points, the float implementation (what parameters and constant
folding use), the sympy form evaluated by sympy at 30 digits, the numpy form (sympy's numpy
printer, run by numpy), the Python form (the standalone module's printer, run by math) and
the C form (the C backend's printer, compiled by the system compiler and called) must agree;
the reference is sympy's high-precision value, computed independently of all four.
"""
import ctypes
import pickle

import numpy as np
import pytest
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from e2h_netlist import cache
from e2h_netlist import expressions as ex
from e2h_netlist.codegen.c_backend import CPrinter
from e2h_netlist.codegen.standalone import PythonPrinter
from e2h_netlist.codegen.writer import import_module
from e2h_netlist.functions import REGISTRY

K0, KP, KL = 0.005115, 23.0894, 58.223
SAMPLES = {
    "sin": [(-1.3,), (0.2,), (2.5,)],
    "cos": [(-1.3,), (0.2,), (2.5,)],
    "tan": [(-1.3,), (0.2,), (1.5,)],
    "exp": [(-3.7,), (0.2,), (5.5,)],
    "log": [(0.3,), (2.0,), (17.5,)],
    "sqrt": [(0.3,), (2.0,), (17.5,)],
    "tanh": [(-2.1,), (0.2,), (0.9,)],
    "abs": [(-2.5,), (0.0,), (3.1,)],
    "min": [(3.0, 1.0), (-1.0, 4.0, 2.0), (2.0, 2.5, 0.5, 7.0)],
    "max": [(3.0, 1.0), (-1.0, 4.0, 2.0), (2.0, 2.5, 0.5, 7.0)],
    "laplace_tube": [(-10.0, K0, KP, KL), (0.0, K0, KP, KL), (40.0, K0, KP, KL)],
    "starling_tube": [(-10.0, K0, KP, KL), (-0.3, K0, KP, KL), (5.0, K0, KP, KL)],
    # where(x0 < x1, x2, x3): both branches
    "where": [(1.0, 2.0, 10.0, 20.0), (3.0, 2.0, 10.0, 20.0)],
}
NOT_VALUES = {"P"}  # takes a node name, not a value: tested by the parser's tests


def symbols(n):
    return sp.symbols(f"x0:{n}", real=True)


def sympy_form(name, xs):
    function = REGISTRY[name]
    if name == "where":
        return function.to_sympy(sp.Lt(xs[0], xs[1]), xs[2], xs[3])
    return function.to_sympy(*xs)


def float_form(name, args):
    if name == "where":
        return args[2] if args[0] < args[1] else args[3]
    return REGISTRY[name].to_float(*args)


CASES = [(name, args) for name, points in SAMPLES.items() for args in points]


def reference(name, args):
    xs = symbols(len(args))
    exact = sympy_form(name, xs).subs({x: sp.Float(a, 30) for x, a in zip(xs, args)})
    return float(sp.N(exact, 30))


def test_every_value_function_has_samples():
    assert set(SAMPLES) == set(REGISTRY) - NOT_VALUES


@pytest.mark.parametrize("name, args", CASES)
def test_float_implementation_agrees_with_sympy(name, args):
    assert float_form(name, args) == pytest.approx(reference(name, args), rel=1e-14, abs=1e-300)


@pytest.mark.parametrize("name, args", CASES)
def test_the_parser_and_evaluator_use_the_registry(name, args):
    names = {f"x{i}": a for i, a in enumerate(args)}
    shown = ", ".join(names)
    if name == "where":
        text = "where(x0 < x1, x2, x3)"
    else:
        text = f"{name}({shown})"
    assert ex.evaluate(ex.parse(text), names) == float_form(name, args)
    folded = ex.parse(text.replace("x0", repr(args[0])).replace("x1", repr(args[1]))
                      if name == "where" else f"{name}({', '.join(map(repr, args))})")
    if name != "where":  # where is never folded: the other branch may be undefined
        assert folded.is_number and folded.tree.value == float_form(name, args)


@pytest.mark.parametrize("name, args", CASES)
def test_numpy_form_agrees(name, args):
    xs = symbols(len(args))
    printer = NumPyPrinter({"fully_qualified_modules": True})
    text = printer.doprint(sympy_form(name, xs))
    numpy_name = REGISTRY[name].numpy_name
    if numpy_name is not None:
        assert text.startswith(f"{numpy_name}(")
    f = sp.lambdify(list(xs), sympy_form(name, xs), modules="numpy")
    value = f(*(np.array([a]) for a in args))
    assert float(np.asarray(value).reshape(-1)[0]) == pytest.approx(reference(name, args),
                                                                    rel=1e-14, abs=1e-300)


def test_python_form_agrees(tmp_path):
    lines = ["import math", ""]
    for k, (name, args) in enumerate(CASES):
        xs = symbols(len(args))
        text = PythonPrinter({x: f"x[{i}]" for i, x in enumerate(xs)}).line(
            sympy_form(name, xs))
        python_name = REGISTRY[name].python_name
        if python_name is not None:
            assert text.startswith(f"{python_name}(")
        lines += [f"def case_{k}(x):", f"    return {text}", ""]
    path = tmp_path / "registry_cases.py"
    path.write_text("\n".join(lines))
    module = import_module(path, "registry_cases")
    for k, (name, args) in enumerate(CASES):
        value = getattr(module, f"case_{k}")(list(args))
        assert value == pytest.approx(reference(name, args), rel=1e-14, abs=1e-300), name


def test_c_form_agrees(tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path))
    lines = ["#include <math.h>", ""]
    for k, (name, args) in enumerate(CASES):
        xs = symbols(len(args))
        text = CPrinter({x: f"x[{i}]" for i, x in enumerate(xs)}).line(sympy_form(name, xs))
        c_name = REGISTRY[name].c_name
        if c_name is not None:
            assert text.startswith(f"{c_name}(")
        lines += [f"double case_{k}(const double *x) {{ return {text}; }}"]
    library = ctypes.CDLL(str(cache.shared_library("\n".join(lines) + "\n")))
    for k, (name, args) in enumerate(CASES):
        f = getattr(library, f"case_{k}")
        f.argtypes, f.restype = [ctypes.POINTER(ctypes.c_double)], ctypes.c_double
        value = f((ctypes.c_double * len(args))(*args))
        assert value == pytest.approx(reference(name, args), rel=1e-14, abs=1e-300), name


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_arity_is_checked_from_the_registry(name):
    function = REGISTRY[name]
    too_many = function.max_args is not None
    count = function.max_args + 1 if too_many else function.min_args - 1
    text = f"{name}({', '.join(['1'] * count)})"
    with pytest.raises(ex.ExpressionError, match=rf"{name}\(\) takes .* got {count}"):
        ex.parse(text)
    assert name in ex.RESERVED


def test_the_non_smooth_message_names_the_registrys_non_smooth_functions():
    with pytest.raises(ex.ExpressionError) as info:
        ex.parse("abs(abs(abs(abs(x))))")
    listed = [f.name for f in REGISTRY.values() if not f.smooth]
    assert f"non-smooth functions ({', '.join(listed)})" in str(info.value)
    assert listed == ["abs", "min", "max", "where", "starling_tube"]


def test_entries_pickle_as_the_registrys_own():
    assert all(pickle.loads(pickle.dumps(f)) is f for f in REGISTRY.values())
    e = ex.parse("sin(x) + 1")
    back = pickle.loads(pickle.dumps(e))
    assert back == e and back.tree.first.function is REGISTRY["sin"]
