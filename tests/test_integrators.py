"""The compiled integrator (SUNDIALS CVODE on the C backend) against exact solutions and scipy.

Linear RC ladders have an exact solution, the matrix exponential of their nodal equations;
the circuits with valves and chambers are compared with scipy's BDF, the reference path.
CVODE runs at tolerances tightened to match scipy's accuracy (cvode.tolerances), so the two
agree to about 100 times rtol: 1e-6 at the default rtol of 1e-8.
"""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.linalg import expm

import e2h_netlist as e2h
from e2h_netlist import SimulationError
from e2h_netlist.integrators import cvode
from e2h_netlist.steady import relative_change
from conftest import circuit, netlist

pytest.importorskip("sksundae", reason="SUNDIALS comes with scikit-sundae (the 'fast' extra)")


def c_model(source):
    """The C-backend model of a shipped circuit (by name) or of netlist text."""
    model = e2h.compile(source if "\n" in source else circuit(source + ".yaml"), backend="c")
    assert model.backend == "c", "the C backend is needed for CVODE"
    return model


def ladder_text(n, R=0.5, C=2.0, R_out=1.0):
    lines = [f"name: ladder{n}", "parameters:", f"  R: {R}", f"  C: {C}", f"  R_out: {R_out}",
             "elements:"]
    for k in range(1, n):
        lines.append(f"  R{k}: {{type: resistor, nodes: [n{k}, n{k + 1}], R: R}}")
    lines.append(f"  R_out: {{type: resistor, nodes: [n{n}, ground], R: R_out}}")
    for k in range(1, n + 1):
        lines.append(f"  C{k}: {{type: capacitor, nodes: [n{k}, ground], C: C, "
                     f"p0: {100.0 * (1 - (k - 1) / n):g}}}")
    return "\n".join(lines) + "\n"


def ladder_exact(n, t, R=0.5, C=2.0, R_out=1.0):
    """Node pressures of the ladder: p' = A p with A from Kirchhoff's current law."""
    G = np.zeros((n, n))
    for k in range(n - 1):
        G[k, k] += 1 / R
        G[k + 1, k + 1] += 1 / R
        G[k, k + 1] -= 1 / R
        G[k + 1, k] -= 1 / R
    G[n - 1, n - 1] += 1 / R_out
    A = -G / C
    p0 = np.array([100.0 * (1 - k / n) for k in range(n)])
    return np.array([expm(A * ti) @ p0 for ti in t]).T


def test_the_sundials_index_type_is_read_from_the_library():
    # the driver's prototypes depend on it: it must match what scikit-sundae was built with
    from sksundae import _cy_common
    declared = {"int": "int", "long int": "long long", "long long": "long long",
                "int64_t": "long long", "int32_t": "int"}[_cy_common.SUNDIALS_INT_TYPE]
    assert cvode.runtime().index_type == declared


@pytest.mark.parametrize("n", [4, 80])  # 80 states: the sparse (SuperLU_MT) solver
def test_rc_ladder_matches_the_matrix_exponential(n):
    model = c_model(ladder_text(n))
    t = np.linspace(0.0, 20.0, 41)
    res = model.simulate(t_end=20.0, t_eval=t, method="CVODE")
    got = np.array([res.P[f"n{k}"] for k in range(1, n + 1)])
    exact = ladder_exact(n, t)
    assert res.stats["message"].startswith("CVODE")
    # relative to the initial pressures: the exact ones decay to nothing
    assert np.max(np.abs(got - exact)) / 100.0 < 1e-7


@pytest.mark.parametrize("source", ["ladder", "eye2heart"])
def test_dense_band_and_sparse_linear_solvers_agree(source):
    model = c_model(ladder_text(70) if source == "ladder" else source)
    values, c = model.resolve()
    y0 = model.functions.initial(c)
    t_end = 5.0 if source == "ladder" else model.period
    ends = {}
    for kind in (cvode.DENSE, cvode.BAND, cvode.SPARSE):
        s = cvode.Solver(model.functions, kind)
        s.start(c, 0.0, y0, t_end, 1e-11, 1e-11, None)
        out, _, _ = s.advance(t_end, [t_end])
        ends[kind] = out[-1]
    # the same method; the band solver reorders the states, so its steps differ a little
    for kind in (cvode.BAND, cvode.SPARSE):
        assert relative_change(ends[cvode.DENSE], ends[kind]) < 1e-8, kind


@pytest.mark.parametrize("name, beats", [("windkessel3", 10), ("closed_loop_heart", 5),
                                         ("eye2heart", 3)])
def test_cvode_agrees_with_scipy_bdf(name, beats):
    model = c_model(name)
    T = model.period
    t = np.linspace(0.0, beats * T, 20 * beats + 1)
    ref = model.simulate(t_end=beats * T, t_eval=t, method="BDF")
    res = model.simulate(t_end=beats * T, t_eval=t, method="CVODE")
    assert res.stats["message"].startswith("CVODE")
    scale = np.max(np.abs(ref.y), axis=1, keepdims=True)
    assert np.max(np.abs(res.y - ref.y) / scale) < 1e-6
    # the outputs too (valve flows included), against the circuit's largest flow: a small
    # flow is a difference of pressures, and scipy's own error in it is about 1e-6 of it
    flow_scale = max(np.max(np.abs(q)) for q in ref.Q.values())
    for element, q in ref.Q.items():
        assert np.max(np.abs(res.Q[element] - q)) < 1e-6 * flow_scale, element


def test_solver_steps_restart_and_parameter_overrides():
    model = c_model("closed_loop_heart")
    T = model.period
    whole = model.simulate(t_end=2 * T, method="CVODE")  # the solver's own steps
    assert whole.t[0] == 0.0 and whole.t[-1] == 2 * T and np.all(np.diff(whole.t) > 0)
    first = model.simulate(t_end=T, method="CVODE")
    second = model.simulate(t0=T, t_end=2 * T, y0=first.final_state, method="CVODE")
    assert relative_change(whole.y[:, -1], second.y[:, -1]) < 1e-6
    # an override reaches the compiled run (and the same solver serves both)
    name = next(iter(model.parameters))
    changed = {name: model.parameters[name] * 1.2}
    bdf = model.simulate(t_end=T, params=changed, method="BDF", t_eval=[0.0, T])
    fast = model.simulate(t_end=T, params=changed, method="CVODE", t_eval=[0.0, T])
    assert relative_change(bdf.y[:, -1], fast.y[:, -1]) < 1e-6
    assert relative_change(first.y[:, -1], fast.y[:, -1]) > 1e-4
    assert np.array_equal(fast.y[:, 0], bdf.y[:, 0])  # t0 itself: the initial state


def test_a_resistance_that_stops_being_positive_is_named():
    model = c_model("""
        name: shrinking
        parameters: {Ps: 20}
        elements:
          src: {type: pressure_source, nodes: [s, ground], P: Ps}
          R1: {type: resistor, nodes: [s, c], R: "2 - 0.2*P(c)"}
          C1: {type: capacitor, nodes: [c, ground], C: 1, p0: 0}
        """.replace("\n        ", "\n"))
    with pytest.raises(SimulationError) as info:
        model.simulate(t_end=20.0, method="CVODE")
    assert info.value.element == "R1" and "R must stay positive" in str(info.value)


def test_without_compiled_functions_cvode_falls_back_to_bdf_with_a_warning():
    model = e2h.compile(circuit("windkessel3.yaml"), backend="numpy")
    assert "backend" in cvode.unavailable(model.functions)
    t = np.linspace(0.0, 1.6, 9)
    with pytest.warns(cvode.CvodeWarning, match="using scipy's BDF"):
        res = model.simulate(t_end=1.6, t_eval=t, method="CVODE")
    ref = model.simulate(t_end=1.6, t_eval=t, method="BDF")
    assert np.array_equal(res.y, ref.y)


def test_dense_output_is_left_to_scipy():
    model = c_model("windkessel3")
    with pytest.warns(cvode.CvodeWarning, match="dense output"):
        res = model.simulate(t_end=0.8, method="CVODE", dense_output=True)
    assert res.dense(0.4).shape == (len(model.states),)


def test_without_sundials_the_runs_fall_back_to_scipy_and_say_why(tmp_path):
    # a fresh process: the SUNDIALS libraries are looked for once per process
    script = textwrap.dedent(f"""
        import warnings
        import e2h_netlist as e2h
        from e2h_netlist.integrators import cvode
        model = e2h.compile({circuit("windkessel3.yaml")!r}, backend="c")
        assert model.backend == "c"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = model.simulate(t_end=0.8, method="CVODE")
        assert res.stats["method"] == "BDF", res.stats  # scipy's
        print([str(w.message) for w in caught if w.category is cvode.CvodeWarning][0])
        print(model.periodic_steady_state().method)  # "auto": quietly scipy's BDF
        """)
    env = dict(os.environ, E2H_SUNDIALS_DIR=str(tmp_path))
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    warning, method = run.stdout.strip().splitlines()
    assert "CVODE is not available" in warning and "libsundials_core" in warning
    assert "using scipy's BDF" in warning
    assert method == "BDF"


NO_STATE = """
name: nostate
period: 1.0
parameters: {R1: 2.0}
signals:
  drive: "where(t % 1 < 0.3, 10*sin(t), 1)"
elements:
  src: {type: pressure_source, nodes: [a, ground], P: drive}
  R1: {type: resistor, nodes: [a, ground], R: R1}
"""


def test_a_circuit_without_a_state_runs_on_the_default_path():
    """Nothing to integrate: the default path (CVODE) evaluates the outputs where asked,
    and at a grid and the breakpoints when no times are given; no fallback."""
    model = c_model(NO_STATE)
    assert model.method_for(None) == "CVODE"

    def flow(t):
        return np.where(t % 1 < 0.3, 10 * np.sin(t), 1.0) / 2.0

    t = np.linspace(0, 2, 11)
    res = model.simulate(t_end=2.0, t_eval=t, params={"R1": 2.0})
    assert res.stats["method"] == "CVODE"
    np.testing.assert_allclose(res.Q["R1"], flow(t), rtol=1e-14, atol=0)
    res = model.simulate(t_end=2.0)
    assert {0.3, 1.0, 1.3} <= set(np.round(res.t, 12)) and res.t[-1] == 2.0
    np.testing.assert_allclose(res.Q["R1"], flow(res.t), rtol=1e-14, atol=0)
    # the checks still run: a resistance that stops being positive is named
    shrinking = c_model(NO_STATE.replace("R: R1}", 'R: "R1 - t"}'))
    with pytest.raises(SimulationError) as info:
        shrinking.simulate(t_end=3.0)
    assert info.value.issues[0].element == "R1"
