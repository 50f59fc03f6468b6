"""The big-circuit path (the derivation's straight line printed as it is) on random trees.

Seeded random vessel trees — any branching, vessels with and without inductors, valves,
parameters and derived constants, a time signal with ``where`` and ``%`` — are compiled
through the straight-line path and through the common-subexpression path the small
circuits take. The straight line's C and numpy functions must agree to the last bit (they
print the same operations in the same order); both paths must agree to rounding, the
Jacobian included, since they are the same equations. A last test checks that compile
time grows about linearly with the tree (a ratio, not an absolute time).
"""
import importlib.util
import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import analysis, c_runtime, equations
from e2h_netlist.codegen import program as programs
from e2h_netlist.codegen.numpy_backend import NumpyFunctions
from e2h_netlist.errors import NetlistError
from conftest import ROOT

_spec = importlib.util.spec_from_file_location("vessel_tree",
                                               os.path.join(ROOT, "bench", "vessel_tree.py"))
vt = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("vessel_tree", vt)
_spec.loader.exec_module(vt)


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))


def random_tree(seed: int, n: int) -> str:
    """A random tree netlist of n vessels: every kind of step the straight line meets."""
    rng = np.random.default_rng(seed)
    lines = [f"name: random_tree_{seed}", "period: T",
             "parameters:", "  T: 0.8", "  Rs: 1.3", "  Cs: 0.7", "  Rv: 0.01",
             "  Rfar: Rs * 2 + 0.5",
             "signals:",
             "  q_in: \"where(t % T < 0.3, 300*sin(pi*(t % T)/0.3), 0) + 5\"",
             "elements:",
             "  inflow: {type: flow_source, nodes: [ground, src], Q: q_in}",
             "  Vin: {type: valve, nodes: [src, n1], R: Rv, R_closed: 1000}",
             "  Csrc: {type: capacitor, nodes: [src, ground], C: 0.05, p0: 1}"]
    children = {1: []}
    for k in range(2, n + 1):
        parent = int(rng.integers(1, k))
        children.setdefault(parent, []).append(k)
        children[k] = []
    for k in range(1, n + 1):
        a, m, b = f"n{k}", f"m{k}", f"j{k}"
        r, c = rng.uniform(0.01, 0.2), rng.uniform(0.001, 0.05)
        scaled = rng.random() < 0.3
        lines.append(f"  R{k}: {{type: resistor, nodes: [{a}, {m}], "
                     f"R: {f'Rs * {r!r}' if scaled else repr(r)}}}")
        lines.append(f"  C{k}: {{type: capacitor, nodes: [{m}, ground], "
                     f"C: {f'Cs * {c!r}' if scaled else repr(c)}, p0: {rng.uniform(0, 5)!r}}}")
        if rng.random() < 0.7:
            lines.append(f"  L{k}: {{type: inductor, nodes: [{m}, {b}], "
                         f"L: {rng.uniform(1e-4, 1e-2)!r}, q0: {rng.uniform(-1, 1)!r}}}")
        else:
            lines.append(f"  S{k}: {{type: resistor, nodes: [{m}, {b}], R: {r / 3!r}}}")
        for child in children[k]:
            lines.append(f"  J{child}: {{type: resistor, nodes: [{b}, n{child}], "
                         f"R: {rng.uniform(0.001, 0.01)!r}}}")
        if not children[k]:
            lines += [f"  Rp{k}: {{type: resistor, nodes: [{b}, w{k}], R: {rng.uniform(0.5, 2)!r}}}",
                      f"  Cw{k}: {{type: capacitor, nodes: [w{k}, ground], "
                      f"C: {rng.uniform(0.01, 0.1)!r}}}",
                      f"  Rd{k}: {{type: resistor, nodes: [w{k}, ground], R: Rfar}}"]
    return "\n".join(lines) + "\n"


def both_paths(text):
    net = e2h.load(text)
    eq = equations.derive(analysis.analyse(net))
    return net, eq, programs.build(eq, straight=True), programs.build(eq, straight=False)


def backends(net, eq, fast, reference):
    """(numpy and C of the straight line, numpy of the inlined program, c, y0), the
    constants and the initial state checked: the same bits in both backends, the inlined
    program's numbers to rounding."""
    assert fast.steps and reference.steps is None
    numpy_fast, ref = NumpyFunctions(fast), NumpyFunctions(reference)
    c_fast = c_runtime.functions_or_fallback(fast)
    assert c_fast.backend == "c"
    values = net.resolve_parameters()
    p = np.array([values[name] for name in eq.parameters])
    c = numpy_fast.constants(p)
    assert np.array_equal(c, c_fast.constants(p))
    np.testing.assert_allclose(c, ref.constants(p), rtol=1e-14)
    c = c.tolist()
    y0 = numpy_fast.initial(c)
    assert np.array_equal(y0, c_fast.initial(c))
    np.testing.assert_allclose(y0, ref.initial(c), rtol=1e-14)
    return numpy_fast, c_fast, ref, c, y0


def assert_jacobian_is_the_derivative(f, t, y, c, rtol):
    """The analytic Jacobian of ``f`` at (t, y) against central differences of its rhs."""
    J = np.zeros((len(y), len(y)))
    J[f.rows, f.cols] = f.jac_values(t, y, c)
    for j in range(len(y)):
        h = 1e-6 * max(1.0, abs(y[j]))
        up, down = y.copy(), y.copy()
        up[j] += h
        down[j] -= h
        column = (f.rhs(t, up, c) - f.rhs(t, down, c)) / (2 * h)
        np.testing.assert_allclose(J[:, j], column, rtol=rtol, atol=rtol * np.abs(J).max())


@pytest.mark.parametrize("seed", range(6))
def test_straight_line_is_bit_identical_between_backends_and_matches_cse(seed):
    n = [3, 8, 15, 30, 45, 60][seed]
    net, eq, fast, reference = both_paths(random_tree(seed, n))
    numpy_fast, c_fast, ref, c, y0 = backends(net, eq, fast, reference)
    rng = np.random.default_rng(100 + seed)
    for t in (0.0, 0.17, 0.5, 1.31):
        # pressures of either sign: the valve's both branches are taken
        y = rng.normal(size=len(eq.x)) * 20
        for name in ("rhs", "jac_values"):
            a, b = getattr(numpy_fast, name)(t, y, c), getattr(c_fast, name)(t, y, c)
            assert np.array_equal(a, b), name
            r = getattr(ref, name)(t, y, c)
            np.testing.assert_allclose(a, r, rtol=1e-11, atol=1e-11 * np.abs(r).max())
    ts = np.linspace(0.0, 1.0, 5)
    ys = rng.normal(size=(len(eq.x), ts.size)) * 20
    a, b = numpy_fast.outputs(ts, ys, c), c_fast.outputs(ts, ys, c)
    assert np.array_equal(a, b)
    r = ref.outputs(ts, ys, c)
    np.testing.assert_allclose(a, r, rtol=1e-11, atol=1e-11 * np.abs(r).max())


def test_straight_line_jacobian_is_the_derivative():
    """The analytic Jacobian of the straight line against central differences of its rhs."""
    net, eq, fast, _ = both_paths(random_tree(7, 20))
    f = NumpyFunctions(fast)
    values = net.resolve_parameters()
    c = f.constants(np.array([values[name] for name in eq.parameters])).tolist()
    y = np.random.default_rng(7).normal(size=len(eq.x)) * 20
    assert_jacobian_is_the_derivative(f, 0.2, y, c, rtol=1e-5)


def test_big_tree_takes_the_straight_path_and_simulates_alike():
    """A tree above the threshold compiles to the straight line by default; numpy and C
    simulate it to the same numbers."""
    text = vt.tree_netlist(vt.make_tree(127))
    model = e2h.compile(text, backend="numpy")
    assert model.program.steps is not None
    c_model = e2h.compile(text, backend="c")
    assert c_model.backend == "c"
    a = model.simulate(t_end=0.05, rtol=1e-6, atol=1e-8, method="BDF")
    b = c_model.simulate(t_end=0.05, rtol=1e-6, atol=1e-8, method="BDF")
    assert np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)


def _cold_compile_seconds(vessels, cache_dir, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(cache_dir))
    text = vt.tree_netlist(vt.make_tree(vessels))
    start = time.process_time()
    e2h.compile(text)
    return time.process_time() - start


def test_compile_time_grows_about_linearly(tmp_path, monkeypatch):
    """2047 vessels are 8 times 255: a cold compile (numpy backend, CPU seconds, empty
    cache) may take at most 3 times as long again as linear growth would."""
    small = min(_cold_compile_seconds(255, tmp_path / f"a{i}", monkeypatch) for i in range(2))
    big = _cold_compile_seconds(2047, tmp_path / "b", monkeypatch)
    ratio = big / small
    assert ratio < 3 * 2047 / 255, f"2047 vessels: {big:.2f} s, 255: {small:.2f} s"


def test_standalone_module_of_a_big_program_computes_what_the_backend_computes(tmp_path):
    """e2h-compile's numpy module prints the same straight line: the same bits."""
    from e2h_netlist.codegen import standalone

    net, eq, fast, _ = both_paths(random_tree(3, 30))
    path = tmp_path / "big_module.py"
    path.write_text(standalone.module_source(net, fast))
    spec = importlib.util.spec_from_file_location("big_module", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    f = NumpyFunctions(fast)
    p = module.parameters()
    c = module.constants(p)
    assert np.array_equal(np.array(c), f.constants(np.array(p)))
    assert np.array_equal(module.initial(c), f.initial(c))
    y = np.random.default_rng(3).normal(size=len(eq.x)) * 20
    for t in (0.1, 0.6):
        assert np.array_equal(module.rhs(t, y, c), f.rhs(t, y, c))
        assert np.array_equal(module.jac_values(t, y, c), f.jac_values(t, y, c))
        assert np.array_equal(np.array(module.outputs(t, y, c)), f.outputs(t, y, c))


def _flow_depth_reference(text):
    """The character-by-character scan the fast one replaced: the line of the first bracket
    nested too deep, or None."""
    from e2h_netlist.yamlsource import MAX_FLOW_DEPTH

    depth, line, quote, comment, last = 0, 1, None, False, "\n"
    for i, ch in enumerate(text):
        if ch == "\n":
            line, quote, comment, last = line + 1, None, False, "\n"
            continue
        if comment:
            continue
        if quote:
            if ch == quote and not (quote == '"' and text[i - 1] == "\\"):
                quote = None
        elif ch in "'\"" and last in "\n:[{,-?":
            quote = ch
        elif ch == "#" and (i == 0 or text[i - 1] in " \t"):
            comment = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_FLOW_DEPTH:
                return line
        elif ch in "]}":
            depth = max(depth - 1, 0)
        if ch not in " \t":
            last = ch
    return None


def test_flow_depth_scan_agrees_with_the_character_scan():
    from e2h_netlist.errors import NetlistError
    from e2h_netlist.yamlsource import _check_flow_depth

    rng = np.random.default_rng(11)
    alphabet = list("[[[{{]}'\"#\\ \t\n:,-?ax")
    for _ in range(400):
        text = "".join(rng.choice(alphabet, size=int(rng.integers(1, 400))))
        expected = _flow_depth_reference(text)
        try:
            _check_flow_depth(text, "f.yaml")
            got = None
        except NetlistError as exc:
            got = exc.issues[0].line
        assert got == expected, repr(text)


def test_a_big_netlist_is_read_once(tmp_path, monkeypatch):
    """compile() of a big netlist's text keeps what it read: a second compile parses no YAML;
    one that includes other files is kept too, and read again once one of them changes."""
    from e2h_netlist import compiler

    text = vt.tree_netlist(vt.make_tree(127))
    first = e2h.compile(text)
    monkeypatch.setattr(compiler, "load", lambda *a, **k: pytest.fail("parsed again"))
    second = e2h.compile(text)
    assert list(second.netlist.elements) == list(first.netlist.elements)
    assert second.parameters == first.parameters
    monkeypatch.undo()
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))
    parsed, load = [], compiler.load
    monkeypatch.setattr(compiler, "load", lambda *a, **k: parsed.append(a) or load(*a, **k))
    part = tmp_path / "lib" / "part.yaml"
    part.parent.mkdir()
    part.write_text((Path(ROOT) / "circuits" / "lib" / "windkessel.yaml").read_text())
    including = tmp_path / "tree.yaml"
    including.write_text("include: [lib/part.yaml]\n" + text)
    first = compiler.read(including)
    assert len(parsed) == 1 and compiler.read(including).name == first.name
    assert len(parsed) == 1  # from the cache
    part.write_text(part.read_text().replace("Rd: 1.0 ", "Rd: 1.5 "))
    compiler.read(including)
    assert len(parsed) == 2  # the part changed: read and checked again
    compiler.read(including)
    assert len(parsed) == 2
    part.write_text(part.read_text().replace("ports: [inlet]", "ports: [inlet"))
    with pytest.raises(NetlistError):  # a part broken since: the error, never the old netlist
        compiler.read(including)



@pytest.mark.parametrize("spelling", ['"include": [lib/part.yaml]\n', "'include' : [lib/part.yaml]\n"])
def test_an_included_part_edited_since_is_read_again_however_the_key_is_written(
        tmp_path, monkeypatch, spelling):
    """The cached netlist follows its parts whatever the YAML spelling of ``include``: an
    edited part's new value is the one compiled, never the cached one."""
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))
    part = tmp_path / "lib" / "part.yaml"
    part.parent.mkdir()
    part.write_text((Path(ROOT) / "circuits" / "lib" / "windkessel.yaml").read_text())
    netlist = tmp_path / "wk.yaml"
    netlist.write_text(spelling + "name: wk\nelements:\n"
                       "  Qin: {type: flow_source, nodes: [ground, a], Q: 5}\n"
                       "  left: {type: windkessel, nodes: [a]}\n")
    assert e2h.compile(netlist).parameters["left.Rd"] == 1.0
    part.write_text(part.read_text().replace("Rd: 1.0 ", "Rd: 1.5 "))
    assert e2h.compile(netlist).parameters["left.Rd"] == 1.5

def _implicit_cases():
    import test_implicit as ti

    return {"chain": ti.CHAIN, "junction": ti.JUNCTION,
            "orifice": ti.ORIFICE_INTO_NODE, "formerly_invalid": ti.FORMERLY_INVALID,
            "stenosis_tank": ti.STENOSIS_TANK,
            "stenosis_tree": vt.tree_netlist(vt.make_tree(15, stenosis=2.0))}


@pytest.mark.parametrize("case", list(_implicit_cases()))
def test_implicit_clusters_on_the_straight_line(case):
    """Circuits with Newton blocks on the straight line: numpy and C the same bits, the
    inlined (common-subexpression) program's numbers to rounding, and the Jacobian the
    derivative of the right-hand side (central differences)."""
    net, eq, fast, reference = both_paths(_implicit_cases()[case])
    assert eq.blocks or case == "stenosis_tank"  # explicit: a stenosis of S alone, printed
    numpy_fast, c_fast, ref, c, y0 = backends(net, eq, fast, reference)
    rng = np.random.default_rng(5)
    n = len(eq.x)
    points = [(t, y0 + rng.uniform(-20, 20, n)) for t in (0.0, 0.4, 1.7)]
    # both backends called alike: Newton's method starts from each one's last solution
    for t, y in points:
        for name in ("rhs", "jac_values"):
            a, b = getattr(numpy_fast, name)(t, y, c), getattr(c_fast, name)(t, y, c)
            assert np.array_equal(a, b), name
            r = getattr(ref, name)(t, y, c)
            np.testing.assert_allclose(a, r, rtol=1e-10, atol=1e-10 * np.abs(r).max(initial=0))
    ts = np.linspace(0.0, 1.0, 4)
    ys = y0[:, None] + rng.uniform(-5, 5, (n, ts.size))
    a, b = numpy_fast.outputs(ts, ys, c), c_fast.outputs(ts, ys, c)
    assert np.array_equal(a, b)
    r = ref.outputs(ts, ys, c)
    np.testing.assert_allclose(a, r, rtol=1e-10, atol=1e-10 * np.abs(r).max())
    for t, y in points:
        assert_jacobian_is_the_derivative(numpy_fast, t, y, c, rtol=2e-6)


def test_a_big_stenosis_tree_takes_the_straight_path_and_simulates_alike():
    """A tree with a stenosis on every vessel (a Newton block per junction) above the
    threshold compiles to the straight line; numpy and C simulate it to the same numbers."""
    text = vt.tree_netlist(vt.make_tree(127, stenosis=2.0))
    model = e2h.compile(text, backend="numpy")
    assert model.program.steps is not None and model.program.blocks
    c_model = e2h.compile(text, backend="c")
    assert c_model.backend == "c"
    a = model.simulate(t_end=0.005, rtol=1e-6, atol=1e-8, method="BDF")
    b = c_model.simulate(t_end=0.005, rtol=1e-6, atol=1e-8, method="BDF")
    assert np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)
