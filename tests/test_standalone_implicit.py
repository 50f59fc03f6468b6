"""The standalone numpy module of a circuit with implicit algebra against the library.

``e2h-compile --backend numpy`` writes ``<name>_numpy.py`` for an implicit circuit too: it
holds the library's Newton iteration (newton.py's text) and each cluster's step function.
It must compute what the library's numpy backend computes (the same printed expressions, the
same iteration, IEEE arithmetic: to the last bit at the same points), run without this
package, and its ``simulate`` must follow the library's run; a cluster without a solution
is an ArithmeticError naming it.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist.codegen import writer
from conftest import netlist
from test_implicit import CHAIN, JUNCTION, ORIFICE_INTO_NODE

HERE = os.path.dirname(os.path.abspath(__file__))

# the implicit circuits of test_implicit.py, each checked there against a root solve: a
# chain of stenoses (one cluster of two unknowns, R = 0 and S < 0 among them), a junction of
# stenoses fed by an inductor, an orifice flow law into a compliance-free node
CIRCUITS = {"chain": CHAIN, "junction": JUNCTION, "orifice_node": ORIFICE_INTO_NODE}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Each module as e2h-compile --backend numpy writes it: the command, as a user runs
    it, for one; the library's writer (what the command calls) for the others."""
    tmp = tmp_path_factory.mktemp("standalone")
    paths = {}
    for name, text in CIRCUITS.items():
        if name == "orifice_node":
            path = tmp / f"{name}.yaml"
            path.write_text(text)
            run = subprocess.run([sys.executable, "-c", "import sys; from e2h_netlist.cli "
                                  "import compile_main; sys.exit(compile_main())", str(path),
                                  "--backend", "numpy", "-o", str(tmp / name)],
                                 capture_output=True, text=True, cwd=os.path.dirname(HERE))
            assert run.returncode == 0, run.stderr
        else:
            writer.write_codegen(netlist(text), tmp / name, backend="numpy")
        paths[name] = tmp / name / f"{name}_numpy.py"
    return paths


@pytest.mark.parametrize("name", sorted(CIRCUITS))
def test_the_module_computes_what_the_library_computes(written, name):
    module = writer.import_module(written[name], f"{name}_implicit")
    model = e2h.compile(netlist(CIRCUITS[name]), backend="numpy")
    assert model.equations.blocks  # implicit clusters
    c = model.resolve()[1].tolist()
    cm = module.constants(module.parameters())
    assert cm == c
    rng = np.random.default_rng(7)
    y0 = model.start_vector(None, np.array(c))
    for _ in range(6):  # the same points in the same order: the same warm starts
        y = y0 + rng.uniform(-20, 20, len(y0))
        t = rng.uniform(0, 3)
        assert np.array_equal(module.rhs(t, y, cm), model.functions.rhs(t, y, c))
        assert np.array_equal(module.jac_values(t, y, cm), model.functions.jac_values(t, y, c))
        ours = dict(zip(module.OUTPUTS, module.outputs(t, y, cm)))
        lib = model.functions.outputs(np.array([t]), y[:, None], c)[:, 0]
        for name, value in zip(model.program.output_names, lib):
            assert ours[name] == pytest.approx(value, rel=1e-13, abs=1e-12), name


def test_the_modules_simulate_follows_the_library(written):
    """The junction's run: Kirchhoff's law at J holds for the module's flows too."""
    module = writer.import_module(written["junction"], "junction_implicit_run")
    model = e2h.compile(netlist(JUNCTION), backend="numpy")
    t = np.linspace(0.0, 2.0, 41)
    ours = module.simulate(2.0, t_eval=t, rtol=1e-10, atol=1e-10)
    lib = model.simulate(t_end=2.0, t_eval=t, rtol=1e-10, atol=1e-10, method="BDF")
    for node in ("J", "c1", "c2", "c3"):
        np.testing.assert_allclose(ours.P[node], lib.P[node], rtol=1e-7, atol=1e-7)
    for el in ("S1", "S2", "S3", "Lin"):
        np.testing.assert_allclose(ours.Q[el], lib.Q[el], rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(ours.Q["S1"] + ours.Q["S2"] + ours.Q["S3"], ours.Q["Lin"],
                               rtol=0, atol=1e-9)


def test_the_module_runs_without_the_package(written, tmp_path):
    """Run in a fresh interpreter whose path holds the module alone (numpy and scipy from
    the environment, nothing of e2h_netlist)."""
    script = ("import json, sys; sys.modules['e2h_netlist'] = None; "
              "import orifice_node_numpy as m; r = m.simulate(5.0, t_eval=[5.0]); "
              "print(json.dumps([r.P['m'][0], r.Q['AV'][0]]))")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=os.path.dirname(written["orifice_node"]),
                         env={**os.environ, "PYTHONPATH": ""})
    assert run.returncode == 0, run.stderr
    pm, qav = json.loads(run.stdout)
    lib = e2h.compile(netlist(ORIFICE_INTO_NODE), backend="numpy").simulate(t_end=5.0,
                                                                             t_eval=[5.0])
    assert pm == pytest.approx(lib.P["m"][0], rel=1e-6)
    assert qav == pytest.approx(lib.Q["AV"][0], rel=1e-6)


def test_a_cluster_without_a_solution_is_an_arithmetic_error(written):
    module = writer.import_module(written["chain"], "chain_implicit_fail")
    cm = module.constants(module.parameters())
    y = np.asarray(module.initial(cm), dtype=float)
    with pytest.raises(ArithmeticError, match="chain: the implicit algebra of cluster 0 "
                                              "has no solution found at t = 0.5"):
        module.rhs(0.5, y * np.nan, cm)
