"""The shipped Eye2Heart sensitivity study: valid against the netlist, and a small version of
its design run through the engine gives outputs that obey the model's physics."""
from pathlib import Path

import numpy as np
import pytest
import yaml

import e2h_netlist as e2h
from e2h_netlist.metrics import UL_PER_MIN, mean_flow, ventricle_metrics
from e2h_netlist.study import engine, sampling
from e2h_netlist.study import spec as specs
from e2h_netlist.study.run import run_study

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "e2h_netlist" / "studies" / "eye2heart" / "sensitivity.yaml"


def small(n: int) -> dict:
    data = yaml.safe_load(STUDY.read_text())
    data["method"]["sobol"]["N"] = n
    return data


def test_the_shipped_study_reads_and_names_what_the_netlist_has():
    study = specs.load(STUDY)
    assert len(study.parameters) == 10
    assert set(study.outputs) == {"CRA_mean", "CRV_mean", "SP", "DP", "CO", "EF"}
    assert study.method.kind == "sobol" and study.method.options["N"] == 1024
    net = e2h.load(study.netlist)
    model = e2h.compile(net, backend="c")
    specs.check_against(study, net, model.program.output_names)  # raises if a name is wrong
    nominal = {k: net.resolve_parameters()[k] for k in study.parameters}
    for name, dist in study.parameters.items():  # every range holds the model's value
        low, high = (dist.args if dist.kind != "values" else (min(dist.args), max(dist.args)))
        assert low <= nominal[name] <= high, name


def test_a_small_design_obeys_the_model():
    res = run_study(small(2), workers=1)
    table = res.table
    assert len(table) == 2 * (10 + 2) and (table["status"] == "ok").all()
    # at a periodic state the retina passes what it takes in: CRA mean = CRV mean
    np.testing.assert_allclose(table["CRA_mean"], table["CRV_mean"], rtol=1e-3)
    assert (table["SP"] > table["DP"]).all()
    # one run recomputed on its own, from the netlist's initial state, with metrics.py
    model = e2h.compile(e2h.load(res.study.netlist), backend="c")
    row = table.iloc[5]
    params = {k: float(row[k]) for k in res.study.parameters}
    beat = model.periodic_steady_state(params=params, tol=1e-8)
    lv = ventricle_metrics(beat, model, "LV", "aortic_valve", "mitral_valve")
    assert row["CRA_mean"] == pytest.approx(mean_flow(beat, "R_cra1a", UL_PER_MIN), rel=1e-4)
    assert row["CO"] == pytest.approx(lv["CO"], rel=1e-4)
    assert row["EF"] == pytest.approx(lv["EF"], rel=1e-4)
    assert row["SP"] == pytest.approx(float(beat.P["aorta"].max()), rel=1e-4)
    # every run converged from the nominal periodic state, not from a fixed warm-up
    assert (table["beats"] < 100).all() and table["beats"].nunique() > 1
    assert res.indices is not None and len(res.indices) == 6 * 10


def test_each_run_starts_from_the_nominal_periodic_state():
    study = specs.load(small(2))
    model, base, spec = engine.prepare(study)
    nominal = model.periodic_steady_state(params=base, tol=study.solver["tol"],
                                          rtol=study.solver["rtol"], atol=study.solver["atol"])
    np.testing.assert_allclose(spec.y0, nominal.y[:, 0], rtol=0, atol=0)


def test_scenario_study_files_hold_the_scenarios_points():
    from e2h_netlist.studies.eye2heart import scenarios

    for name, path in scenarios.STUDY_FILES.items():
        study = specs.load(path)
        design = sampling.design(study)
        points = {(design.params(i)["IOP"], design.params(i)["E_LS_factor"])
                  for i in range(len(design))}
        assert points == set(scenarios.SCENARIOS[name]["points"]), name
        assert set(study.outputs) == {"SP", "DP", "EDV", "ESV", "CO", "CRA_mean", "CRV_mean"}


def test_scenarios_through_the_engine_match_the_direct_runs():
    """e2h-scenarios' path (the study engine, warm starts) against runs.run_all (each point
    from the netlist's initial state): the same periodic states, to the tolerance."""
    from e2h_netlist.studies.eye2heart import model, scenarios

    engine_runs = scenarios.run_scenarios(["B"], model.NETLIST, None, 1, 1e-6, "c")
    direct = scenarios.run_points(model.NETLIST, scenarios.SCENARIOS["B"]["points"], {}, 1,
                                  1e-6, "c")
    assert list(engine_runs) == list(direct)
    for point, run in engine_runs.items():
        for key in ("SP", "DP", "EDV", "ESV", "CO", "CRA_mean", "CRV_mean"):
            assert run.metrics[key] == pytest.approx(direct[point].metrics[key], rel=2e-5), key
        np.testing.assert_allclose(run.trace.V["LV"], direct[point].trace.V["LV"], rtol=1e-4)


def test_the_unilateral_glaucoma_study_runs_and_spares_the_other_eye():
    """Both eyes, IOP raised in the left one only (scenario A in one eye): the left eye's CRA
    and CRV flows fall as the one-eye model's do; the right eye's change only as much as
    the shared systemic pressures, which barely move."""
    path = ROOT / "e2h_netlist" / "studies" / "eye2heart" / "unilateral_glaucoma.yaml"
    table = run_study(path, workers=1).table.set_index("IOP_left")
    assert (table["status"] == "ok").all() and list(table.index) == [15, 20, 25, 30]
    assert np.all(np.diff(table["CRA_left"]) < 0) and np.all(np.diff(table["CRV_left"]) < 0)
    np.testing.assert_allclose(table["CRA_left"], table["CRV_left"], rtol=1e-4)  # mean balance
    one = e2h.compile(e2h.load(str(ROOT / "circuits" / "eye2heart.yaml")))
    flow = {iop: mean_flow(one.periodic_steady_state(params={"IOP": iop}, tol=1e-7),
                           "R_cra1a", UL_PER_MIN) for iop in (15, 30)}
    fall_one = 1 - flow[30] / flow[15]
    fall_left = 1 - table.loc[30, "CRA_left"] / table.loc[15, "CRA_left"]
    assert fall_left == pytest.approx(fall_one, rel=0.05)
    right = table["CRA_right"]
    assert (right.max() - right.min()) / right.mean() < 1e-5
    assert (table["MAP"].max() - table["MAP"].min()) / table["MAP"].mean() < 1e-5
