"""Studies against closed forms: a Windkessel under a constant inflow has the mean pressure
P = Q * R, so the Sobol' indices, Morris effects and Monte Carlo means of P over
independent Q and R are known analytically; and the engine's bookkeeping (failed runs
kept, grids, chamber metrics) against independent computations."""
import math
import textwrap

import numpy as np
import pytest
from scipy import stats

import e2h_netlist as e2h
from e2h_netlist.errors import NetlistError
from e2h_netlist.metrics import ventricle_metrics
from e2h_netlist.study.run import run_study

from conftest import circuit

WINDKESSEL = """\
name: windkessel
period: 1
parameters:
  Q: 5
  R: 1
  C: 1
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: Q}
  Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 5}
  Rd: {type: resistor, nodes: [p, ground], R: R}
"""


@pytest.fixture
def windkessel(tmp_path):
    path = tmp_path / "windkessel.yaml"
    path.write_text(WINDKESSEL)
    return path


def study_file(tmp_path, text, name="study.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def moments_uniform(a, b):
    return (a + b) / 2, (b - a) ** 2 / 12


def moments_loguniform(a, b):
    mean = (b - a) / math.log(b / a)
    second = (b * b - a * a) / (2 * math.log(b / a))
    return mean, second - mean ** 2


def product_sobol(mq, vq, mr, vr):
    """Sobol' indices of Y = Q R, Q and R independent: Var E[Y|Q] = E[R]^2 Var Q, and
    Var Y = E[Q^2] E[R^2] - E[Q]^2 E[R]^2; with two inputs ST of one is 1 - S1 of the other."""
    var = (vq + mq ** 2) * (vr + mr ** 2) - (mq * mr) ** 2
    s1q, s1r = mr ** 2 * vq / var, mq ** 2 * vr / var
    return {"Q": (s1q, 1 - s1r), "R": (s1r, 1 - s1q)}


def test_sobol_indices_of_a_product_match_the_analytic_ones(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: product
        netlist: windkessel.yaml
        parameters:
          Q: {uniform: [1, 3]}
          R: {loguniform: [0.5, 2]}
        outputs:
          P_mean: {mean: "P[p]"}
          outflow: {mean: "Q[Rd]", scale: 60}
        method: {sobol: {N: 256, seed: 3}}
        solver: {tol: 1e-8}
        """)
    res = run_study(path, workers=1, output_dir=tmp_path / "out")
    assert (res.table["status"] == "ok").all() and len(res.table) == 256 * 4
    # the runs themselves: P = Q R at each run's periodic steady state
    np.testing.assert_allclose(res.table["P_mean"], res.table["Q"] * res.table["R"], rtol=1e-6)
    exact = product_sobol(*moments_uniform(1, 3), *moments_loguniform(0.5, 2))
    ind = res.indices[res.indices["output"] == "P_mean"].set_index("parameter")
    for name, (s1, st) in exact.items():
        assert abs(ind.loc[name, "S1"] - s1) <= ind.loc[name, "S1_conf"], (name, s1)
        assert abs(ind.loc[name, "ST"] - st) <= ind.loc[name, "ST_conf"], (name, st)
        assert ind.loc[name, "S1_conf"] < 0.25  # the intervals are informative
    # the outflow equals the inflow Q (x 60): all of its variance is Q's
    flow = res.indices[res.indices["output"] == "outflow"].set_index("parameter")
    assert abs(flow.loc["Q", "ST"] - 1) <= flow.loc["Q", "ST_conf"] + 1e-9
    assert abs(flow.loc["R", "ST"]) < 1e-6
    out = tmp_path / "out"
    for name in ("runs.csv", "table.parquet", "indices.csv", "report.md",
                 "figures/sobol_P_mean.png", "figures/scatter_P_mean.png"):
        assert (out / name).exists(), name
    report = (out / "report.md").read_text()
    assert "1024 in the design, 1024 succeeded, 0 failed" in report
    assert "| output | parameter | S1 | S1_conf | ST | ST_conf |" in report


def test_monte_carlo_mean_matches_the_analytic_mean(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: product_mc
        netlist: windkessel.yaml
        parameters:
          Q: {lognormal: [0.5, 0.3]}
          R: {normal: [1.0, 0.4], bounds: [0.2, 1.6]}
        outputs:
          P_mean: {mean: "P[p]"}
        method: {monte_carlo: {n: 600, seed: 7, latin: true}}
        """)
    res = run_study(path, workers=1)
    mean_q = math.exp(0.5 + 0.3 ** 2 / 2)
    r = stats.truncnorm((0.2 - 1.0) / 0.4, (1.6 - 1.0) / 0.4, loc=1.0, scale=0.4)
    assert res.table["R"].between(0.2, 1.6).all()  # truncated
    summary = res.summary.set_index("output").loc["P_mean"]
    assert abs(summary["mean"] - mean_q * r.mean()) < 3 * summary["sem"]
    assert abs(res.table["Q"].mean() - mean_q) < 3 * res.table["Q"].std() / math.sqrt(600)


def test_morris_effects_of_a_product(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: product_morris
        netlist: windkessel.yaml
        parameters:
          Q: {uniform: [1, 3]}
          R: {uniform: [0.5, 1.5]}
        outputs:
          P_mean: {mean: "P[p]"}
        method: {morris: {trajectories: 40, seed: 2}}
        """)
    res = run_study(path, workers=1)
    assert len(res.table) == 40 * 3
    ind = res.indices.set_index("parameter")
    # dP/du_Q = (3 - 1) R: mu* is (3 - 1) E[R] over R's (equally likely) levels; likewise R
    for name, width, other_mean in (("Q", 2.0, 1.0), ("R", 1.0, 2.0)):
        assert abs(ind.loc[name, "mu_star"] - width * other_mean) <= ind.loc[name,
                                                                            "mu_star_conf"]
        assert ind.loc[name, "mu"] > 0  # P grows with both


def test_grid_is_the_cross_product_with_response_curves(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: product_grid
        netlist: windkessel.yaml
        set: {C: 0.5}
        parameters:
          Q: {values: [1, 2, 4]}
          R: {values: [0.5, 1]}
        outputs:
          P_mean: {mean: "P[p]"}
          P_swing: {amplitude: "P[p]"}
        method: {grid: {}}
        solver: {tol: 1e-9}
        """)
    res = run_study(path, workers=1, output_dir=tmp_path / "grid")
    got = sorted(zip(res.table["Q"], res.table["R"]))
    assert got == sorted((q, r) for q in (1, 2, 4) for r in (0.5, 1))
    np.testing.assert_allclose(res.table["P_mean"], res.table["Q"] * res.table["R"], rtol=1e-7)
    assert (res.table["P_swing"].abs() < 1e-6).all()  # constant inflow: no pulse
    assert res.indices is None
    assert (tmp_path / "grid" / "figures" / "response_P_mean.png").exists()


def test_a_failing_run_keeps_its_row_and_the_analysis_refuses(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: failing
        netlist: windkessel.yaml
        parameters:
          Q: {uniform: [1, 3]}
          R: {uniform: [-0.3, 2]}
        outputs:
          P_mean: {mean: "P[p]"}
        method: {sobol: {N: 64, seed: 1}}
        """)
    res = run_study(path, workers=1)
    failed = res.table[res.table["status"] != "ok"]
    # every run with a negative R fails, and only those; none is given a value
    assert set(failed["run"]) == set(res.table.loc[res.table["R"] <= 0, "run"])
    assert len(failed) > 0 and failed["P_mean"].isna().all()
    assert failed["reason"].str.contains("must be positive").all()
    assert res.indices is None and "run(s) failed" in res.refused
    assert "nothing is imputed" in res.refused
    # asked to: the complete Saltelli blocks alone, as SALib computes them from those
    res2 = run_study(path, workers=1, allow_incomplete=True)
    group = 4
    ok = res2.table.set_index("run")["status"] == "ok"
    blocks = [b for b in range(64) if ok.loc[b * group:(b + 1) * group - 1].all()]
    assert 0 < len(blocks) < 64
    rows = np.concatenate([np.arange(b * group, (b + 1) * group) for b in blocks])
    y = res2.table.set_index("run").loc[rows, "P_mean"].to_numpy()
    from SALib.analyze import sobol

    direct = sobol.analyze({"num_vars": 2, "names": ["Q", "R"], "bounds": [[0, 1]] * 2}, y,
                           calc_second_order=False, num_resamples=100, seed=1)
    np.testing.assert_allclose(res2.indices["S1"], direct["S1"])
    np.testing.assert_allclose(res2.indices["ST"], direct["ST"])


def test_no_periodic_state_within_max_beats_is_a_failed_run(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: slow
        netlist: windkessel.yaml
        set: {C: 20}
        parameters:
          R: {values: [1, 2]}
        outputs:
          P_mean: {mean: "P[p]"}
        method: {grid: {}}
        solver: {max_beats: 4}
        """)
    res = run_study(path, workers=1).table.set_index("R")
    # R = 1 is the nominal point, already periodic; R = 2 relaxes with tau = R C = 40 beats
    assert res.loc[1.0, "status"] == "ok" and res.loc[1.0, "P_mean"] == pytest.approx(5.0)
    assert res.loc[2.0, "status"] == "failed" and math.isnan(res.loc[2.0, "P_mean"])
    assert "no periodic steady state within 4 beats" in res.loc[2.0, "reason"]


def test_chamber_metrics_match_the_metrics_module(tmp_path):
    path = study_file(tmp_path, f"""\
        study: heart
        netlist: {circuit("closed_loop_heart.yaml")}
        parameters:
          E_max: {{values: [1.5, 2.5]}}
        outputs:
          SV: {{stroke_volume: LV}}
          EF: {{ejection_fraction: LV}}
          EDV: {{end_diastolic_volume: LV}}
          ESV: {{end_systolic_volume: LV}}
          CO: {{cardiac_output: LV}}
          SP: {{max: "P[art]"}}
        method: {{grid: {{}}}}
        """)
    res = run_study(path, workers=1).table.set_index("E_max")
    model = e2h.compile(e2h.load(circuit("closed_loop_heart.yaml")), backend="c")
    for e_max in (1.5, 2.5):
        beat = model.periodic_steady_state(params={"E_max": e_max}, tol=1e-6)
        m = ventricle_metrics(beat, model, "LV", "aortic_valve", "mitral_valve")
        for key in ("SV", "EF", "EDV", "ESV", "CO"):
            assert res.loc[e_max, key] == pytest.approx(m[key], rel=2e-4), key
        assert res.loc[e_max, "SP"] == pytest.approx(float(beat.P["art"].max()), rel=2e-4)
    assert res.loc[2.5, "SV"] > res.loc[1.5, "SV"]  # a stronger ventricle ejects more


def test_a_varied_compliance_finds_the_cold_starts_periodic_state(tmp_path):
    """Every run starts from the nominal periodic state, yet must find the periodic state a
    cold start under its own parameters finds: a closed loop conserves its blood volume,
    and a larger arterial compliance holds a different volume at the nominal pressures."""
    path = study_file(tmp_path, f"""\
        study: compliance
        netlist: {circuit("closed_loop_heart.yaml")}
        parameters:
          C_art: {{values: [0.8, 2.5]}}
        outputs:
          SP: {{max: "P[art]"}}
          Pven: {{mean: "P[ven]"}}
        method: {{grid: {{}}}}
        """)
    res = run_study(path, workers=1).table.set_index("C_art")
    model = e2h.compile(e2h.load(circuit("closed_loop_heart.yaml")), backend="c")
    for c_art in (0.8, 2.5):
        beat = model.periodic_steady_state(params={"C_art": c_art}, tol=1e-8)
        assert res.loc[c_art, "SP"] == pytest.approx(float(beat.P["art"].max()), rel=1e-4)
        mean_ven = float(np.trapezoid(beat.P["ven"], beat.t) / (beat.t[-1] - beat.t[0]))
        assert res.loc[c_art, "Pven"] == pytest.approx(mean_ven, rel=1e-4)


def test_a_mapping_and_the_package_export(windkessel):
    res = e2h.run_study({"study": "m", "netlist": str(windkessel),
                         "parameters": {"R": {"values": [2.0]}},
                         "outputs": {"P": {"mean": "P[p]"}}, "method": {"grid": {}}},
                        workers=1)
    assert res.table.loc[0, "P"] == pytest.approx(10.0, rel=1e-6)
    assert list(res.table.columns[:3]) == ["run", "R", "P"]


def test_second_order_sobol_index_of_a_product(tmp_path, windkessel):
    path = study_file(tmp_path, """\
        study: product2
        netlist: windkessel.yaml
        parameters:
          Q: {uniform: [1, 3]}
          R: {uniform: [0.5, 1.5]}
        outputs:
          P_mean: {mean: "P[p]"}
        method: {sobol: {N: 256, seed: 5, second_order: true}}
        """)
    res = run_study(path, workers=1)
    assert len(res.table) == 256 * (2 * 2 + 2)
    exact = product_sobol(*moments_uniform(1, 3), *moments_uniform(0.5, 1.5))
    s2 = res.indices[res.indices["S2"].notna()]
    assert list(zip(s2["parameter"], s2["with"])) == [("Q", "R")]
    # the interaction is what the first-order indices leave: 1 - S1(Q) - S1(R)
    expected = 1 - exact["Q"][0] - exact["R"][0]
    assert abs(s2["S2"].iloc[0] - expected) <= s2["S2_conf"].iloc[0]


def test_kept_waveforms_are_written_to_dir_and_resumed(tmp_path):
    """keep= waveforms go to DIR/traces/, one Parquet file a run, checked against the run's
    own outputs and Ohm's law; a study cut short (its journal's last rows lost, their files
    left behind, as a kill between the two writes would) resumes: it computes only those
    runs and returns every run's waveforms, the earlier ones read back bit for bit."""
    import pandas as pd

    path = study_file(tmp_path, f"""\
        study: kept
        netlist: {circuit("windkessel3.yaml")}
        parameters:
          Rd: {{values: [0.8, 1.0, 1.25]}}
          C: {{values: [1.0, 2.0]}}
        outputs:
          P_mean: {{mean: "P[p]"}}
          P_max: {{max: "P[p]"}}
        method: {{grid: {{}}}}
        solver: {{tol: 1e-8}}
        """)
    out = tmp_path / "out"
    keep = {"P": ("p",), "Q": ("Rd",)}
    first = run_study(path, workers=1, output_dir=out, keep=keep, report_figures=False)
    assert first.computed == 6 and set(first.traces) == set(range(6))
    for row in first.table.to_dict("records"):
        frame = pd.read_parquet(out / "traces" / f"run_{row['run']:06d}.parquet")
        assert list(frame.columns) == ["t", "P[p]", "Q[Rd]"]
        t, p = frame["t"].to_numpy(), frame["P[p]"].to_numpy()
        assert t[0] == 0.0 and t[-1] == pytest.approx(60 / 75)
        assert p.max() == row["P_max"]
        assert np.trapezoid(p, t) / t[-1] == pytest.approx(row["P_mean"], rel=1e-6)
        np.testing.assert_allclose(frame["Q[Rd]"], p / row["Rd"], rtol=1e-12)
        np.testing.assert_array_equal(p, first.traces[row["run"]].P["p"])
    journal = out / "runs.csv"
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text("".join(lines[:4]))  # the header and three runs
    again = run_study(path, workers=1, output_dir=out, keep=keep, report_figures=False)
    assert again.computed == 3 and set(again.traces) == set(range(6))
    for run, trace in first.traces.items():
        np.testing.assert_array_equal(again.traces[run].t, trace.t)
        np.testing.assert_array_equal(again.traces[run].P["p"], trace.P["p"])
        np.testing.assert_array_equal(again.traces[run].Q["Rd"], trace.Q["Rd"])
        assert again.traces[run].period == trace.period
    with pytest.raises(NetlistError) as err:  # other waveforms: never old files for new names
        run_study(path, workers=1, output_dir=out, keep={"P": ("p",)}, report_figures=False)
    assert err.value.issues[0].code == "study-other-traces"
    assert "Q[Rd]" in str(err.value)


def test_a_predicted_start_nears_the_exact_periodic_state():
    """The beat model's start prediction on the three-element Windkessel, whose periodic
    state is known in closed form (a quadrature): moved from the nominal periodic state
    to another distal resistance, the start is far nearer the exact periodic state there
    than the nominal state is; from a point to itself it does not move; and a move is
    held to START_REACH of any state's size."""
    from e2h_netlist.study import predict
    from e2h_netlist.study.sampling import Design
    from test_steady import windkessel_exact

    model = e2h.compile(circuit("windkessel3.yaml"), backend="c")
    solver = {"tol": 1e-8, "rtol": 1e-10, "atol": 1e-10, "max_beats": 500}
    nominal = model.periodic_steady_state(tol=1e-8, rtol=1e-10, atol=1e-10).y[:, 0]
    values = np.exp(np.linspace(np.log(0.5), np.log(2.0), 64))[:, None]  # Rd, log-uniform
    design = Design(["Rd"], (np.arange(64)[:, None] + 0.5) / 64, values)
    bm = predict.beat_model(model, design, {}, nominal, len(design), solver)
    assert bm.states is not None and bm.states.shape == (1, 2, 1)
    p = dict(model.parameters)
    for rd in (0.7, 1.3):  # moves within START_REACH
        exact = windkessel_exact({**p, "Rd": rd})[0]
        moved = bm.start(nominal, None, {"Rd": rd})
        assert abs(moved[0] - exact) < 0.05 * abs(nominal[0] - exact)
        np.testing.assert_array_equal(bm.start(moved, {"Rd": rd}, {"Rd": rd}), moved)
    far = bm.start(nominal, None, {"Rd": 1e3})
    assert abs(far[0] - nominal[0]) == pytest.approx(predict.START_REACH * nominal[0])


def test_a_run_that_fails_from_the_predicted_start_runs_from_its_parents_state(windkessel):
    """A predicted start that the search cannot integrate (here: not a number) costs the
    run nothing: it runs again from its parent's state, as it would without the
    prediction, to the same periodic state."""
    from dataclasses import replace

    from e2h_netlist.study import engine, predict
    from e2h_netlist.study import spec as specs

    study = specs.load({"study": "w", "netlist": str(windkessel),
                        "parameters": {"R": {"values": [0.5, 2.0]}},
                        "outputs": {"P": {"mean": "P[p]"}}, "method": {"grid": {}}})
    model, base, spec = engine.prepare(study)

    class Broken(predict.BeatModel):
        def start(self, y, from_params, params):
            return np.full_like(y, np.nan)

    broken = Broken(np.eye(1), (("R", True, 0.0),), np.zeros((1, 2, 1, 1)), np.ones((1, 2, 1)))
    plain = engine.run_one(model, spec, 0, {"R": 2.0})
    row = engine.run_one(model, replace(spec, beat_model=broken), 0, {"R": 2.0})
    assert row["status"] == "ok", row["reason"]
    assert row["P"] == pytest.approx(10.0, rel=1e-5) and row["P"] == pytest.approx(plain["P"],
                                                                                    rel=1e-6)
