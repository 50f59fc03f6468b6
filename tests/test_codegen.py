"""``e2h-compile`` and the committed ``codegen/<name>/`` directories.

The committed files must be what the compiler writes today (regenerate with
``e2h-compile circuits/<name>.yaml`` when a change of the compiler changes them); the
standalone numpy module must compute what the library computes; the C files must build
on their own, and a C program using the header must get the library's numbers.
"""
import os
import shutil
import subprocess

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist.cli import compile_main
from e2h_netlist.codegen import writer
from conftest import ROOT, circuit, netlist
from test_c_backend import WRITTEN

SHIPPED = ["windkessel3", "rc_ladder", "closed_loop_heart", "eye2heart"]
CODEGEN = os.path.join(ROOT, "codegen")
CC = shutil.which(os.environ.get("CC") or "cc")


@pytest.fixture(autouse=True)
def private_cache(tmp_path_factory, monkeypatch):
    # an empty cache: the derivation behind the files is run here, not read back
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))


@pytest.mark.parametrize("name", SHIPPED)
def test_committed_codegen_is_up_to_date(name, tmp_path):
    net = e2h.load(circuit(f"{name}.yaml"))
    written = writer.write_codegen(net, tmp_path / name, backend="numpy")
    assert written.states == e2h.compile(net).states
    committed = os.path.join(CODEGEN, name)
    assert sorted(os.listdir(committed)) == sorted(p.name for p in written.files)
    for path in written.files:
        with open(os.path.join(committed, path.name), "rb") as fh:
            assert path.read_bytes() == fh.read(), (
                f"codegen/{name}/{path.name} is out of date: run e2h-compile "
                f"circuits/{name}.yaml")


def test_e2h_compile_writes_and_reports(tmp_path, capsys):
    assert compile_main([circuit("closed_loop_heart.yaml"), "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "closed_loop_heart: 3 states: LV, C_art, C_ven"
    assert sorted(os.listdir(tmp_path)) == ["closed_loop_heart.c", "closed_loop_heart.h",
                                            "closed_loop_heart_numpy.py", "equations.md"]
    assert len(out) == 5 and all(line.startswith("wrote ") for line in out[1:])


def test_e2h_compile_refuses_a_bad_netlist(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nelements:\n  R1: {type: resistor, nodes: [a, ground], R: -1}\n")
    assert compile_main([str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "R1" in err and "Traceback" not in err


@pytest.mark.parametrize("name", SHIPPED)
def test_standalone_module_computes_what_the_library_computes(name):
    module = writer.import_module(os.path.join(CODEGEN, name, f"{name}_numpy.py"), name)
    model = e2h.compile(circuit(f"{name}.yaml"))
    f = model.functions
    values, c = model.resolve({"R_body": 1.1} if name == "eye2heart" else None)
    p = module.parameters({"R_body": 1.1} if name == "eye2heart" else None)
    assert p == [values[n] for n in module.PARAMETERS]
    cm = module.constants(p)
    np.testing.assert_allclose(cm, c, rtol=1e-13)
    cl = c.tolist()
    y0 = f.initial(cl)
    np.testing.assert_allclose(module.initial(cm), y0, rtol=1e-13)
    assert module.STATES == model.states
    rng = np.random.default_rng(7)
    for _ in range(20):
        y = y0 * (1 + 0.2 * rng.standard_normal(y0.size))
        t = rng.uniform(0, 3)
        np.testing.assert_allclose(module.rhs(t, y, cm), f.rhs(t, y, cl), rtol=1e-12,
                                   atol=1e-12 * np.max(np.abs(f.rhs(t, y, cl))))
        dense = np.zeros((y0.size, y0.size))
        dense[f.rows, f.cols] = f.jac_values(t, y, cl)
        np.testing.assert_allclose(module.jac(t, y, cm), dense, rtol=1e-12,
                                   atol=1e-12 * np.max(np.abs(dense)))


def test_standalone_simulate_follows_the_library():
    module = writer.import_module(os.path.join(CODEGEN, "windkessel3", "windkessel3_numpy.py"),
                                  "windkessel3")
    t_eval = np.linspace(0, 1.6, 41)
    # both converged (the library stops at the inflow's switches, solve_ivp steps over
    # them): the same equations give the same trajectory
    mine = module.simulate(1.6, params={"HR": 90}, t_eval=t_eval, rtol=1e-12, atol=1e-12)
    ref = e2h.compile(circuit("windkessel3.yaml")).simulate(t_end=1.6, params={"HR": 90},
                                                            t_eval=t_eval, rtol=1e-12,
                                                            atol=1e-12)
    np.testing.assert_allclose(mine.y, ref.y, rtol=1e-9)
    for node, values in ref.P.items():
        np.testing.assert_allclose(mine.P[node], values, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="unknown parameters"):
        module.parameters({"HRx": 1})


def test_equations_sheet_reads_by_name():
    with open(os.path.join(CODEGEN, "windkessel3", "equations.md"), encoding="utf-8") as fh:
        sheet = fh.read()
    # Kirchhoff at the Windkessel node and the capacitor law, in the netlist's names
    assert "d P[p]/dt = Q[Cw]/C" in sheet
    assert "Q[Cw] = -Q[Rd] + Q[Rp]" in sheet
    assert "Q[Rd] = G[Rd]*P[p]" in sheet and "G[Rd] = 1/Rd" in sheet
    for generated_name in ("c[", "par_", "x_Cw", "sig_"):
        assert generated_name not in sheet


@pytest.mark.skipif(CC is None, reason="no C compiler")
@pytest.mark.parametrize("name", SHIPPED)
def test_committed_c_builds_and_runs_with_its_header(name, tmp_path):
    """A C program of our own: defaults from the header, constants, initial state, rhs."""
    directory = os.path.join(CODEGEN, name)
    main = tmp_path / "main.c"
    main.write_text(f"""
#include <stdio.h>
#include "{name}.h"
int main(void)
{{
    double c[E2H_{name.upper()}_N_CONSTANTS], y[E2H_{name.upper()}_N_STATES + 1];
    double dydt[E2H_{name.upper()}_N_STATES + 1];
    e2h_{name}_constants(e2h_{name}_default_parameters, c);
    e2h_{name}_initial(c, y);
    e2h_{name}_rhs(0.25, y, c, dydt);
    for (int i = 0; i < E2H_{name.upper()}_N_STATES; ++i)
        printf("%s %.17g\\n", e2h_{name}_state_names[i], dydt[i]);
    return 0;
}}
""")
    exe = tmp_path / "main"
    build = subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2",
                            "-I", directory, str(main), os.path.join(directory, f"{name}.c"),
                            "-o", str(exe), "-lm"], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    printed = dict(line.split() for line in run.stdout.splitlines())
    model = e2h.compile(circuit(f"{name}.yaml"))
    _, c = model.resolve()
    expected = model.functions.rhs(0.25, model.functions.initial(c.tolist()), c.tolist())
    assert list(printed) == model.states
    np.testing.assert_allclose([float(v) for v in printed.values()], expected, rtol=1e-12,
                               atol=1e-12 * np.max(np.abs(expected)))


@pytest.mark.parametrize("name", sorted(WRITTEN))
def test_any_names_make_valid_python_and_c(name, tmp_path):
    """C and Python keywords, sympy's names: the generated files still build and agree."""
    net = netlist(WRITTEN[name])
    written = writer.write_codegen(net, tmp_path, backend="c")
    module = writer.import_module(tmp_path / f"{name}_numpy.py", name)
    model = e2h.compile(net)
    _, c = model.resolve()
    cl, cm = c.tolist(), module.constants(module.parameters())
    y0 = model.functions.initial(cl)
    for t in (0.0, 0.37, 1.9):
        np.testing.assert_allclose(module.rhs(t, y0, cm), model.functions.rhs(t, y0, cl),
                                   rtol=1e-12)
    assert written.states == model.states
    if CC is not None:
        build = subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                                "-c", str(tmp_path / f"{name}.c"), "-o", str(tmp_path / "x.o")],
                               capture_output=True, text=True)
        assert build.returncode == 0, build.stderr
