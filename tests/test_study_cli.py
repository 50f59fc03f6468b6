"""e2h-study as a user meets it: bad study files (one located message, exit 2), a study
killed with SIGKILL and started again (nothing lost, nothing twice, the same table as a
straight run), and the same table from a Dask cluster as from the process pool."""
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from e2h_netlist.errors import NetlistError
from e2h_netlist.study.cli import main
from e2h_netlist.study.run import run_study

ROOT = Path(__file__).resolve().parent.parent

# a pulsatile Windkessel: each run needs a few beats, so a kill lands in the middle
PULSATILE = """\
name: pulsatile
period: Tc
parameters:
  HR: 75
  Tc: 60 / HR
  R: 1
  C: 1.5
signals:
  q_in: "where(t % Tc < 0.3, 400*sin(pi*(t % Tc)/0.3), 0)"
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: q_in}
  Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 80}
  Rd: {type: resistor, nodes: [p, ground], R: R}
"""

STUDY = """\
study: pulsatile_mc
netlist: pulsatile.yaml
parameters:
  R: {uniform: [0.7, 1.3]}
  C: {lognormal: [0.4, 0.2]}
  HR: {normal: [75, 8], bounds: [55, 95]}
outputs:
  P_mean: {mean: "P[p]"}
  SP: {max: "P[p]"}
  PP: {amplitude: "P[p]"}
method: {monte_carlo: {n: N_RUNS, seed: 11}}
"""

VALUE_COLUMNS = ["run", "R", "C", "HR", "P_mean", "SP", "PP", "status", "reason", "beats"]


@pytest.fixture
def pulsatile(tmp_path):
    (tmp_path / "pulsatile.yaml").write_text(PULSATILE)
    return tmp_path


def write_study(directory, runs):
    path = directory / "study.yaml"
    path.write_text(STUDY.replace("N_RUNS", str(runs)))
    return path


def cli(*args):
    return subprocess.Popen([sys.executable, "-m", "e2h_netlist.study.cli", *map(str, args)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _stat(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None


def children(pid):
    return [int(p) for p in os.listdir("/proc") if p.isdigit() and (_stat(p) or [0, 0])[1]
            == str(pid)]


def alive(pid):
    stat = _stat(pid)
    return stat is not None and stat[0] != "Z"


def journal_rows(path):
    if not path.exists():
        return 0
    return max(path.read_bytes().count(b"\n") - 1, 0)


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table in /proc")
def test_killed_study_resumes_without_losing_or_repeating_a_run(pulsatile):
    runs = 400
    study = write_study(pulsatile, runs)
    out = pulsatile / "out"
    proc = cli(study, "-o", out, "--workers", "2", "--quiet")
    journal = out / "runs.csv"
    deadline = time.time() + 120
    while journal_rows(journal) < 40 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    workers = children(proc.pid)
    assert len(workers) == 2  # the process pool
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    # the pool's workers notice their main process is gone and exit
    deadline = time.time() + 30
    while any(alive(p) for p in workers) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(alive(p) for p in workers)
    partial = journal_rows(journal)
    assert 40 <= partial < runs, "the kill should land in the middle of the study"
    second = cli(study, "-o", out, "--workers", "2", "--quiet")
    stdout, stderr = second.communicate(timeout=300)
    assert second.returncode == 0, stderr.decode()
    assert "from an earlier run" in stderr.decode()
    table = pd.read_parquet(out / "table.parquet")
    assert len(table) == runs and table["run"].is_unique
    assert sorted(table["run"]) == list(range(runs))
    journal_table = pd.read_csv(journal)
    assert len(journal_table) == runs and journal_table["run"].is_unique
    straight = run_study(study, workers=2).table
    pd.testing.assert_frame_equal(table[VALUE_COLUMNS], straight[VALUE_COLUMNS])


def test_a_finished_study_run_again_computes_nothing(pulsatile):
    study = write_study(pulsatile, 20)
    first = run_study(study, workers=1, output_dir=pulsatile / "o")
    again = run_study(study, workers=1, output_dir=pulsatile / "o")
    assert first.computed == 20 and again.computed == 0
    pd.testing.assert_frame_equal(first.table, again.table)


def test_a_directory_of_another_study_is_refused(pulsatile, capsys):
    study = write_study(pulsatile, 10)
    run_study(study, workers=1, output_dir=pulsatile / "o")
    other = write_study(pulsatile, 12)
    assert main([str(other), "-o", str(pulsatile / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "holds the results of another study" in err and "Traceback" not in err


def test_dask_cluster_gives_the_process_pool_table(pulsatile):
    distributed = pytest.importorskip("dask.distributed")
    study = write_study(pulsatile, 60)
    pool = run_study(study, workers=2).table
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = run_study(study, client=client).table
        # the command line's --scheduler: the same cluster by its address
        assert main([str(study), "-o", str(pulsatile / "dask"), "--quiet",
                     "--scheduler", cluster.scheduler_address]) == 0
    pd.testing.assert_frame_equal(pool[VALUE_COLUMNS], dask[VALUE_COLUMNS])
    by_address = pd.read_parquet(pulsatile / "dask" / "table.parquet")
    pd.testing.assert_frame_equal(pool[VALUE_COLUMNS], by_address[VALUE_COLUMNS])
    assert (pool["status"] == "ok").all()


BAD = [
    # (what is wrong, study text, expected file:line, words in the message, issue code)
    ("unknown parameter", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [0.5, 2]}
          Rx: {uniform: [0.5, 2]}
        outputs: {P: {mean: "P[p]"}}
        method: {monte_carlo: {n: 4}}
        """, 5, "parameter 'Rx': the netlist has no parameter", "study-unknown-parameter"),
    ("reversed range", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [2, 0.5]}
        outputs: {P: {mean: "P[p]"}}
        method: {monte_carlo: {n: 4}}
        """, 4, "parameter 'R': uniform: the low end must be below the high end", "study-bad-distribution"),
    ("unknown node", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [0.5, 2]}
        outputs:
          P: {mean: "P[nowhere]"}
        method: {monte_carlo: {n: 4}}
        """, 6, "output 'P': mean: the netlist has no node 'nowhere'", "study-unknown-quantity"),
    ("not a chamber", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [0.5, 2]}
        outputs:
          SV: {stroke_volume: Cw}
        method: {monte_carlo: {n: 4}}
        """, 6, "output 'SV': stroke_volume: the netlist has no chamber 'Cw'", "study-not-a-chamber"),
    ("bad quantity", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [0.5, 2]}
        outputs:
          P: {mean: "pressure of p"}
        method: {monte_carlo: {n: 4}}
        """, 6, "expected P[node], Q[element] or V[element]", "study-bad-output"),
    ("sobol N", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [0.5, 2]}
          C: {uniform: [1, 2]}
        outputs: {P: {mean: "P[p]"}}
        method:
          sobol: {N: 100}
        """, 8, "N must be a power of two", "study-bad-method"),
    ("grid without values", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [0.5, 2]}
        outputs: {P: {mean: "P[p]"}}
        method: {grid: {}}
        """, 4, "parameter 'R': a grid crosses lists of values", "study-grid-needs-values"),
    ("missing netlist", """\
        study: s
        netlist: nothere.yaml
        parameters:
          R: {uniform: [0.5, 2]}
        outputs: {P: {mean: "P[p]"}}
        method: {monte_carlo: {n: 4}}
        """, 2, "no netlist file 'nothere.yaml'", "study-no-netlist"),
    ("unknown method", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {values: [1, 2]}
        outputs: {P: {mean: "P[p]"}}
        method: {fast: {}}
        """, 6, "unknown method 'fast'", "study-bad-method"),
    ("duplicate key", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {values: [1, 2]}
          R: {values: [3]}
        outputs: {P: {mean: "P[p]"}}
        method: {grid: {}}
        """, 5, "duplicate", "duplicate-name"),
    ("unknown variant", """\
        study: s
        netlist: pulsatile.yaml
        variant: H9
        parameters:
          R: {values: [1, 2]}
        outputs: {P: {mean: "P[p]"}}
        method: {grid: {}}
        """, 3, "the netlist has no variant 'H9'", "study-unknown-variant"),
    ("varied and fixed", """\
        study: s
        netlist: pulsatile.yaml
        set: {R: 2}
        parameters:
          R: {values: [1, 2]}
        outputs: {P: {mean: "P[p]"}}
        method: {grid: {}}
        """, 5, "parameter 'R': is both varied (parameters:) and fixed (set:)", "study-varied-and-fixed"),
    ("bounds on a uniform", """\
        study: s
        netlist: pulsatile.yaml
        parameters:
          R: {uniform: [1, 2], bounds: [1, 1.5]}
        outputs: {P: {mean: "P[p]"}}
        method: {monte_carlo: {n: 3}}
        """, 4, "bounds truncate a normal or lognormal distribution", "study-bad-distribution"),
]


@pytest.mark.parametrize("what,text,line,words,code", BAD, ids=[b[0] for b in BAD])
def test_bad_study_file_is_one_located_error(pulsatile, capsys, what, text, line, words, code):
    path = pulsatile / "bad.yaml"
    path.write_text(textwrap.dedent(text))
    assert main([str(path), "-o", str(pulsatile / "never"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:{line}:" in err, err
    assert words in err, err
    assert "Traceback" not in err
    assert not (pulsatile / "never").exists()
    with pytest.raises(NetlistError) as info:  # the API: the same issue, with its code
        run_study(path, workers=1)
    assert [i.code for i in info.value.issues] == [code]
    assert info.value.line == line


def test_every_study_issue_code_is_documented():
    used = set()
    for module in (ROOT / "e2h_netlist" / "study").glob("*.py"):
        used |= set(re.findall(r'"(study-[a-z-]+)"', module.read_text()))
    documented = set(re.findall(r"^\| `(study-[a-z-]+)` \|",
                                (ROOT / "docs" / "studies.md").read_text(), re.M))
    assert used and used == documented
    assert {b[4] for b in BAD if b[4].startswith("study-")} <= used


def test_missing_study_file_and_bad_workers(capsys, tmp_path):
    assert main([str(tmp_path / "none.yaml")]) == 2
    assert "cannot read the study file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main([str(tmp_path / "none.yaml"), "--workers", "0"])
    assert exc.value.code == 2


def test_ctrl_c_stops_cleanly_and_the_study_resumes(pulsatile):
    runs = 400
    study = write_study(pulsatile, runs)
    out = pulsatile / "int"
    proc = cli(study, "-o", out, "--workers", "2")
    journal = out / "runs.csv"
    deadline = time.time() + 120
    while journal_rows(journal) < 40 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    stderr = stderr.decode()
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "run the same command again" in stderr
    assert "Traceback" not in stderr
    kept = journal_rows(journal)
    assert 40 <= kept < runs
    assert main([str(study), "-o", str(out), "--quiet"]) == 0
    table = pd.read_parquet(out / "table.parquet")
    assert len(table) == runs and table["run"].is_unique


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table in /proc")
def test_a_worker_that_dies_costs_nothing(pulsatile):
    """SIGKILL one worker of the pool mid-study: the pool is restarted, the lost batches
    sent again, and the study ends complete, every run once."""
    import threading

    runs = 400
    study = write_study(pulsatile, runs)
    out = pulsatile / "died"
    killed = []

    def kill_one():
        deadline = time.time() + 120
        while journal_rows(out / "runs.csv") < 40 and time.time() < deadline:
            time.sleep(0.02)
        workers = children(os.getpid())
        if workers:
            os.kill(workers[0], signal.SIGKILL)
            killed.append(workers[0])

    killer = threading.Thread(target=kill_one)
    killer.start()
    res = run_study(study, workers=2, output_dir=out)
    killer.join()
    assert killed, "no worker to kill"
    table = res.table
    assert len(table) == runs and table["run"].is_unique
    assert (table["status"] == "ok").all()
    straight = run_study(study, workers=1).table
    pd.testing.assert_frame_equal(table[VALUE_COLUMNS], straight[VALUE_COLUMNS])


SOBOL = STUDY.replace("method: {monte_carlo: {n: N_RUNS, seed: 11}}",
                      "method: {sobol: {N: 16, seed: 5}}").replace("pulsatile_mc",
                                                                   "pulsatile_sobol")


@pytest.mark.parametrize("secants", [False, True])
def test_runs_started_from_their_block_neighbours_do_not_depend_on_the_batches(
        pulsatile, monkeypatch, secants):
    """A Sobol' design: runs start from the periodic state of an earlier run of their
    Saltelli block. One worker, a pool of two (other batches) and a study resumed from a
    journal cut in the middle of a block (parents recomputed, not recorded) give the same
    table, beats included, to the last bit; with the secants too (forced for this small
    design), whose predicted starts move each run's start from its parent's."""
    import numpy as np

    from e2h_netlist.study import engine, predict, sampling
    from e2h_netlist.study import spec as specs

    study = pulsatile / "sobol.yaml"
    study.write_text(SOBOL)
    design = sampling.design(specs.load(study))
    if secants:  # the beat model is made in this process, and travels with the work
        monkeypatch.setattr(predict, "SECANT_RUNS", 0)
        model, base, spec = engine.prepare(specs.load(study))
        bm = predict.beat_model(model, design, base, np.asarray(spec.y0), len(design),
                                specs.load(study).solver)
        assert bm.states is not None and bm.states.shape == (3, 2, 1)
    parent = predict.parents(design, {"R": 1.0, "C": 1.5, "HR": 75.0})
    group = design.group
    assert group == 5 and len(design) == 80
    runs = np.arange(len(design))
    within = parent >= 0
    assert within.sum() > len(design) // 2  # most runs start from a neighbour
    assert np.all(parent[within] < runs[within])  # an earlier run ...
    assert np.all(parent[within] // group == runs[within] // group)  # ... of its block
    assert np.all(parent[runs % group == 0] == -1)  # a block's first: the nominal state
    straight = run_study(study, workers=1).table
    pool = run_study(study, workers=2).table
    pd.testing.assert_frame_equal(pool[VALUE_COLUMNS], straight[VALUE_COLUMNS],
                                  check_exact=True)
    out = pulsatile / "cut"
    run_study(study, workers=1, output_dir=out, report_figures=False)
    journal = out / "runs.csv"
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text("".join(lines[:1 + 37]))  # 37 runs: the middle of the 8th block
    resumed = run_study(study, workers=2, output_dir=out, report_figures=False)
    assert resumed.computed == len(design) - 37
    pd.testing.assert_frame_equal(resumed.table[VALUE_COLUMNS], straight[VALUE_COLUMNS],
                                  check_exact=True)


def test_keep_writes_the_named_waveforms_of_every_run(pulsatile, capsys):
    """``--keep P[p],Q[Rd]``: each run's waveforms over its beat in DIR/traces/, the same
    numbers as the API's ``keep=``, and the mean of the kept pressure is the run's own
    P_mean output (Q through Rd is P / R at every time)."""
    study = write_study(pulsatile, 4)
    out = pulsatile / "out"
    assert main([str(study), "-o", str(out), "--workers", "1", "--quiet", "--no-figures",
                 "--keep", "P[p],Q[Rd]"]) == 0
    table = pd.read_parquet(out / "table.parquet")
    api = run_study(study, workers=1, keep={"P": ("p",), "Q": ("Rd",)})
    for _, row in table.iterrows():
        trace = pd.read_parquet(out / "traces" / f"run_{int(row['run']):06d}.parquet")
        assert list(trace.columns) == ["t", "P[p]", "Q[Rd]"]
        t, p = trace["t"].to_numpy(), trace["P[p]"].to_numpy()
        mean = float(((p[1:] + p[:-1]) / 2 * (t[1:] - t[:-1])).sum() / (t[-1] - t[0]))
        assert mean == pytest.approx(row["P_mean"], rel=1e-9)
        assert trace["Q[Rd]"].to_numpy() == pytest.approx(p / row["R"], rel=1e-9)
        kept = api.traces[int(row["run"])]
        assert kept.P["p"] == pytest.approx(p, rel=1e-12)


@pytest.mark.parametrize("keep, words", [("P[p];Q[Rd]", "separated by commas"),
                                         ("X[p]", "P[node], Q[element] or V[element]"),
                                         ("P[nowhere]", "has no P[nowhere]")])
def test_a_bad_keep_is_one_message_and_exit_2(pulsatile, capsys, keep, words):
    study = write_study(pulsatile, 2)
    with pytest.raises(SystemExit) as exc:
        status = main([str(study), "-o", str(pulsatile / "out"), "--workers", "1", "--quiet",
                       "--keep", keep])
        raise SystemExit(status)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
