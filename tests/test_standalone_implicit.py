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

HERE = os.path.dirname(os.path.abspath(__file__))

# stenoses joined at compliance-free nodes m and J (one cluster of two unknowns), one with
# R = 0, one with S < 0; an orifice flow law out of J; a table-driven inflow
STENOSES = """
name: stenoses
parameters: {Pin: 100.0, CQ: 0.8}
signals:
  p_in: {table: {t: [0.0, 0.3, 0.7, 1.0], value: [90, 130, 100, 90]}, periodic: true}
elements:
  src: {type: pressure_source, nodes: [a, ground], P: "p_in*Pin/100"}
  ST1: {type: stenosis, nodes: [a, m], R: 0.0, S: 0.02}
  ST2: {type: stenosis, nodes: [m, J], R: 1.5, S: -0.004}
  leak: {type: resistor, nodes: [m, ground], R: 20.0}
  ST3: {type: stenosis, nodes: [J, c1], R: 0.7, S: 0.05}
  AV: {type: resistor, nodes: [J, c2], Q: "CQ*sqrt(max(P(J) - P(c2), 0))"}
  C1: {type: capacitor, nodes: [c1, ground], C: 0.5, p0: 10}
  C2: {type: capacitor, nodes: [c2, ground], C: 0.8, p0: 40}
  R1: {type: resistor, nodes: [c1, ground], R: 3.0}
  R2: {type: resistor, nodes: [c2, ground], R: 2.0}
"""


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The module as e2h-compile --backend numpy writes it (the command, as a user runs it)."""
    tmp = tmp_path_factory.mktemp("standalone")
    path = tmp / "stenoses.yaml"
    path.write_text(STENOSES)
    run = subprocess.run([sys.executable, "-c", "import sys; from e2h_netlist.cli import "
                          "compile_main; sys.exit(compile_main())", str(path), "--backend",
                          "numpy", "-o", str(tmp / "out")],
                         capture_output=True, text=True, cwd=os.path.dirname(HERE))
    assert run.returncode == 0, run.stderr
    return tmp / "out" / "stenoses_numpy.py"


def test_the_module_computes_what_the_library_computes(written):
    module = writer.import_module(written, "stenoses_implicit")
    model = e2h.compile(netlist(STENOSES), backend="numpy")
    assert [b.nodes for b in model.equations.blocks] == [["m", "J"]]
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
        # Kirchhoff at J holds for the module's flows: its Newton iteration converged
        assert ours["Q[ST2]"] == pytest.approx(ours["Q[ST3]"] + ours["Q[AV]"], abs=1e-10)


def test_the_modules_simulate_follows_the_library(written):
    module = writer.import_module(written, "stenoses_implicit_run")
    model = e2h.compile(netlist(STENOSES), backend="numpy")
    t = np.linspace(0.0, 3.0, 31)
    ours = module.simulate(3.0, t_eval=t, rtol=1e-10, atol=1e-10)
    lib = model.simulate(t_end=3.0, t_eval=t, rtol=1e-10, atol=1e-10, method="BDF")
    for node in ("m", "J", "c1", "c2"):
        np.testing.assert_allclose(ours.P[node], lib.P[node], rtol=1e-7, atol=1e-7)
    for el in ("ST1", "ST2", "AV"):
        np.testing.assert_allclose(ours.Q[el], lib.Q[el], rtol=1e-7, atol=1e-7)


def test_the_module_runs_without_the_package(written, tmp_path):
    """Run in a fresh interpreter whose path holds the module alone (numpy and scipy from
    the environment, nothing of e2h_netlist)."""
    script = ("import json, sys; sys.modules['e2h_netlist'] = None; import stenoses_numpy as m; "
              "r = m.simulate(1.0, t_eval=[1.0]); print(json.dumps([r.P['J'][0], r.Q['AV'][0]]))")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=os.path.dirname(written), env={**os.environ, "PYTHONPATH": ""})
    assert run.returncode == 0, run.stderr
    pj, qav = json.loads(run.stdout)
    lib = e2h.compile(netlist(STENOSES), backend="numpy").simulate(t_end=1.0, t_eval=[1.0])
    assert pj == pytest.approx(lib.P["J"][0], rel=1e-6)
    assert qav == pytest.approx(lib.Q["AV"][0], rel=1e-6)


def test_a_cluster_without_a_solution_is_an_arithmetic_error(written):
    module = writer.import_module(written, "stenoses_implicit_fail")
    cm = module.constants(module.parameters())
    y = np.asarray(module.initial(cm), dtype=float)
    with pytest.raises(ArithmeticError, match="stenoses: the implicit algebra of cluster 0 "
                                              "has no solution found at t = 0.5"):
        module.rhs(0.5, y * np.nan, cm)
