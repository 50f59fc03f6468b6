"""The command line's options: output sampling, columns, the ground column, periodic beats
written from 0 with their start in the sidecar, the summary, sweeps (checked against direct
runs and against the physics: more peripheral resistance, higher arterial pressure),
warnings as one line, e2h-plot and e2h-draw. The commands run in this process."""
import io
import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import e2h_netlist as e2h
from e2h_netlist import cli
from e2h_netlist.results import Result
from conftest import ROOT, circuit

WK = circuit("windkessel3.yaml")
HEART = circuit("closed_loop_heart.yaml")


def run(main, argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_points_dt_outputs_and_no_ground_column(tmp_path, capsys):
    path = tmp_path / "wk.csv"
    code, _, err = run(cli.simulate_main, [WK, "--t-end", "1.6", "--points", "9", "-o",
                                           str(path)], capsys)
    assert code == 0, err
    df = pd.read_csv(path)
    np.testing.assert_allclose(df["t"], np.linspace(0, 1.6, 9), rtol=0, atol=1e-12)
    assert "P[ground]" not in df.columns
    assert list(df.columns) == ["t", "P[in]", "P[p]", "Q[inflow]", "Q[Rp]", "Q[Cw]", "Q[Rd]",
                                "V[Cw]"]
    # the sampled values are the model's at those times
    model = e2h.compile(WK)
    ref = model.simulate(t_end=1.6, t_eval=np.linspace(0, 1.6, 9))
    np.testing.assert_allclose(df["P[p]"], ref.P["p"], rtol=1e-8)
    meta = json.loads((tmp_path / "wk.meta.json").read_text())
    assert meta["units"]["Q[Rp]"] == "ml/s" and meta["time"] == "absolute"

    code, out, err = run(cli.simulate_main, [WK, "--t-end", "1", "--dt", "0.25", "--outputs",
                                             "P[p],Q[Rp]", "--ground"], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0] == "t,P[p],Q[Rp]"  # --outputs wins; --ground adds only to all columns
    assert [float(line.split(",")[0]) for line in lines[1:]] == [0, 0.25, 0.5, 0.75, 1.0]
    code, out, _ = run(cli.simulate_main, [WK, "--t-end", "1", "--points", "2", "--ground"],
                       capsys)
    df = pd.read_csv(io.StringIO(out))
    assert (df["P[ground]"] == 0).all()


def test_bad_outputs_and_settings_are_one_message(capsys):
    code, out, err = run(cli.simulate_main, [WK, "--t-end", "1", "--outputs", "P[zz]"], capsys)
    assert code == 2 and out == "" and err.startswith("error: no node 'zz'")
    code, _, err = run(cli.simulate_main, [WK, "--set", "Rd=1:2"], capsys)
    assert code == 2 and "NAME=START:STOP:N" in err
    code, _, err = run(cli.simulate_main, [WK, "--set", "Rd=1:2:1"], capsys)
    assert code == 2 and "N >= 2" in err
    code, _, err = run(cli.simulate_main, [WK, "--dt", "-1", "--t-end", "1"], capsys)
    assert code == 2 and "--dt must be positive" in err


def test_periodic_beat_is_written_from_zero_with_its_start(tmp_path, capsys):
    path = tmp_path / "beat.csv"
    code, _, err = run(cli.simulate_main, [WK, "--periodic", "--points", "81", "-o", str(path)],
                       capsys)
    assert code == 0, err
    df = pd.read_csv(path)
    meta = json.loads((tmp_path / "beat.meta.json").read_text())
    assert df["t"].iloc[0] == 0 and df["t"].iloc[-1] == pytest.approx(0.8)
    assert meta["time"] == "from t_start" and meta["period"] == pytest.approx(0.8)
    assert meta["t_start"] > 0
    assert meta["t_start"] == pytest.approx(0.8 * round(meta["t_start"] / 0.8))
    beat = e2h.compile(WK).periodic_steady_state()
    assert df["P[p]"].iloc[0] == pytest.approx(beat.P["p"][0], rel=1e-5)
    # periodic: the beat ends where it starts
    assert df["P[p]"].iloc[-1] == pytest.approx(df["P[p]"].iloc[0], rel=1e-5)
    back = Result.from_csv(path)
    assert back.t[0] == pytest.approx(meta["t_start"])


def test_summary_prints_the_chambers(capsys):
    code, out, err = run(cli.simulate_main, [HEART, "--periodic", "--summary"], capsys)
    assert code == 0, err
    assert "one periodic beat" in out and "mitral_valve" in out and "aortic_valve" in out
    assert "P[art]" in out and "t," not in out  # no CSV without -o


def test_sweep_prints_a_table_of_summaries(tmp_path, capsys):
    path = tmp_path / "sweep.csv"
    code, _, err = run(cli.simulate_main, [HEART, "--periodic", "--set", "R_sys=0.6:1.6:3",
                                           "-o", str(path)], capsys)
    assert code == 0, err
    table = pd.read_csv(path)
    np.testing.assert_allclose(table["R_sys"], [0.6, 1.1, 1.6])
    art = table["mean P[art]"].to_numpy()
    assert art[0] < art[1] < art[2]  # more peripheral resistance, higher arterial pressure
    model = e2h.compile(HEART)
    direct = model.periodic_steady_state(params={"R_sys": 1.1}).summary()
    assert table["mean P[art]"].iloc[1] == pytest.approx(
        direct.quantities.loc["P[art]", "mean"], rel=1e-9)
    assert table["LV SV"].iloc[1] == pytest.approx(direct.chambers.loc["LV", "SV"], rel=1e-9)
    code, out, err = run(cli.simulate_main, [HEART, "--periodic", "--set", "R_sys=0.6:1.6:2",
                                             "--outputs", "P[art]"], capsys)
    assert code == 0, err
    assert out.split()[:4] == ["R_sys", "mean", "P[art]", "max"]


def test_a_warning_is_one_line(capsys):
    code, _, err = run(cli.simulate_main, [WK, "--t-end", "0.5", "--points", "2", "--method",
                                           "CVODE", "--backend", "numpy"], capsys)
    assert code == 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: windkessel3: CVODE is not")


def test_plot_from_a_netlist_and_from_a_csv(tmp_path, capsys):
    code, _, err = run(cli.plot_main, [HEART, "-o", str(tmp_path / "a")], capsys)
    assert code == 0, err
    for name in ("wiggers.png", "pv_loops.png", "pressures.png", "flows.png", "volumes.png"):
        assert (tmp_path / "a" / name).stat().st_size > 10_000
    csv = tmp_path / "wk.csv"
    assert cli.simulate_main([WK, "--periodic", "--points", "50", "-o", str(csv)]) == 0
    code, _, err = run(cli.plot_main, [str(csv), "-o", str(tmp_path / "b"), "--quantities",
                                       "P[p],P[in]"], capsys)
    assert code == 0, err
    assert (tmp_path / "b" / "quantities.png").is_file()
    assert not (tmp_path / "b" / "wiggers.png").exists()  # no chamber in a Windkessel
    with pytest.raises(SystemExit) as info:  # argparse's own refusal: exit 2, one message
        cli.plot_main([HEART, "--kinds", "nope"])
    assert info.value.code == 2 and "unknown figure 'nope'" in capsys.readouterr().err


def test_draw_command(tmp_path, capsys):
    code, _, err = run(cli.draw_main, [HEART, "-o", str(tmp_path / "c.svg")], capsys)
    assert code == 0 and "(schematic)" in err
    assert "R_sys" in (tmp_path / "c.svg").read_text()
    code, _, err = run(cli.draw_main, [HEART, "-o", str(tmp_path / "c.pdf")], capsys)
    assert code == 2 and ".svg or .png" in err


@pytest.mark.parametrize("netlist", ["windkessel3.yaml", "closed_loop_heart.yaml",
                                     "eye2heart.yaml"])
def test_a_cached_small_run_imports_neither_sympy_nor_networkx(netlist, tmp_path):
    """Once a netlist has been compiled, the next process that simulates it reads the
    checked netlist (Eye2Heart's with the parts it includes), the runtime entry and the
    library from the cache: it writes the same CSV as the first run, having imported
    neither sympy, networkx nor scipy (bench/bench_startup.py measures the time)."""
    code = ("import sys\n"
            "from e2h_netlist import cli\n"
            f"code = cli.simulate_main([{circuit(netlist)!r}, '--t-end', '1.6', '-o', sys.argv[1]])\n"
            "heavy = [m for m in ('sympy', 'networkx', 'scipy')\n"
            "         if m in sys.modules]\n"
            "print(f'exit {code} heavy:' + ','.join(heavy))\n")
    env = dict(os.environ, E2H_CACHE_DIR=str(tmp_path / "cache"))
    outs = []
    for name in ("first.csv", "cached.csv"):
        out = subprocess.run([sys.executable, "-c", code, str(tmp_path / name)],
                             capture_output=True, text=True, check=True, cwd=ROOT, env=env)
        outs.append(out.stdout.strip().splitlines()[-1])
    assert outs[0].startswith("exit 0 heavy:sympy")  # the first one derived the equations
    assert outs[1] == "exit 0 heavy:"
    assert (tmp_path / "cached.csv").read_text() == (tmp_path / "first.csv").read_text()


def test_help_imports_none_of_the_heavy_parts():
    """--help and a mistyped option answer before sympy, scipy, numpy, pandas or matplotlib
    are imported (the start-up itself is measured by bench/bench_startup.py)."""
    code = ("import sys\n"
            "from e2h_netlist import cli\n"
            "try:\n"
            "    cli.simulate_main(['--help'])\n"
            "except SystemExit:\n"
            "    pass\n"
            "heavy = [m for m in ('sympy', 'scipy', 'numpy', 'pandas', 'matplotlib', 'networkx')\n"
            "         if m in sys.modules]\n"
            "print('heavy:' + ','.join(heavy))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    assert out.strip().splitlines()[-1] == "heavy:"
