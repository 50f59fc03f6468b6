"""Eye2Heart: the netlist against docs/eye2heart-model.md, its periodic state against its §7
and against the independent hand-written implementation (bench/eye2heart_handwritten.py),
blood-volume conservation, and the physical trends of the scenarios."""

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import metrics
from e2h_netlist.studies.eye2heart import model as eye2heart
from e2h_netlist.studies.eye2heart import figures, report, scenarios
from e2h_netlist.studies.eye2heart.cli import validate_main
from conftest import circuit, handwritten


hw = handwritten()

SCENARIO_POINT = {"IOP": 30.0, "E_LS_factor": 0.5}  # the far corner of scenario C


@pytest.fixture(scope="module")
def model():
    return e2h.compile(e2h.load(str(eye2heart.NETLIST)))


@pytest.fixture(scope="module")
def baseline(model):
    return model.periodic_steady_state(tol=1e-6)


@pytest.fixture(scope="module")
def base_metrics(model, baseline):
    return metrics.compute(baseline, model, eye2heart.METRICS)


@pytest.fixture(scope="module")
def high_iop(model):
    beat = model.periodic_steady_state(params={"IOP": 30.0}, tol=1e-6)
    return metrics.compute(beat, model, eye2heart.METRICS)


@pytest.fixture(scope="module")
def corner(model):
    return model.periodic_steady_state(params=SCENARIO_POINT, tol=1e-6)


# --- the netlist ----------------------------------------------------------------------------------

SECTION_2 = {  # docs/eye2heart-model.md §2: every element, its kind
    "chamber": "LV RV",
    "valve": "mitral_valve aortic_valve tricuspid_valve pulmonary_valve",
    "capacitor": "C_aorta C_body C_vc C_pa C_lungs C_pv C_a2e C_eye C_crain C_cra1 C_art C_ven "
                 "C_crv2 C_crvout C_e2v",
    "inductor": "L_aorta L_body L_lungs L_pv L_a2e L_e2v",
    "resistor": "R_LV R_RV R_aorta2 R_body R_lungs1 R_lungs2 R_a2e1 R_a2e2 R_eye1 R_eye2 "
                "R_crain1 R_crain2 R_cra1a R_cra1b R_cra2a R_cra2b R_art1 R_art2 R_cap1 R_cap2 "
                "R_ven1 R_ven2 R_crv1a R_crv1b R_crv2a R_crv2b R_crvout1 R_crvout2 R_e2v1 R_e2v2",
    "pressure_source": "IOP RLTp",
}
NODES = ("ground lv rv pv vc pa aorta body lungs a2e1 a2e2 eye e2v1 e2v2 crain cra1 art ven crv2 "
         "crvout iop rltp").split()


def test_the_netlist_has_every_element_of_model_md_and_the_papers_23_states(model):
    net = model.netlist
    expected = {name: kind for kind, names in SECTION_2.items() for name in names.split()}
    assert {n: el.type for n, el in net.elements.items()} == expected
    assert set(NODES) <= set(net.nodes)
    assert len(model.states) == 23
    assert sorted(model.states) == sorted(hw.STATE_NAMES)
    kinds = [net.elements[s].type for s in model.states]
    assert (kinds.count("capacitor"), kinds.count("chamber"), kinds.count("inductor")) == \
        (15, 2, 6)
    for name in ("HR", "IOP", "RLTp", "P_LC", "E_LS", "E_RS", "E_LS_factor"):
        assert name in model.parameters
    h1 = net.variants["H1"].parameters
    assert h1 == {"R_crv2b": 1.35e3, "R_crvout1": 8165.8035, "R_crvout2": 8165.8035}


def test_the_netlists_defaults_are_the_handwritten_models(model):
    p = model.parameters
    for name, value in hw.default_params().items():
        assert p[name] == pytest.approx(value, rel=1e-12), name
    initial = model.initial_state()
    for name, value in zip(hw.STATE_NAMES, hw.initial_state()):
        assert initial[name] == pytest.approx(value, rel=1e-12), name


# --- the periodic state ---------------------------------------------------------------------------

def test_baseline_metrics_reproduce_model_md_section_7(base_metrics):
    for key, ref in eye2heart.REFERENCE.items():
        rel = eye2heart.REFERENCE_TOLERANCE.get(key, 0.005)
        assert base_metrics[key] == pytest.approx(ref, rel=rel), key


def test_periodic_state_identities(base_metrics):
    """Over a periodic beat what enters a compartment leaves it: the LV and RV eject the same
    volume and the CRA and CRV carry the same mean flow."""
    assert base_metrics["SV"] == pytest.approx(base_metrics["RV_SV"], rel=1e-4)
    assert base_metrics["CRA_mean"] == pytest.approx(base_metrics["CRV_mean"], rel=1e-4)


def _handwritten_beat(params):
    """The hand-written model's own periodic beat, reached from its own initial state.

    A beat-to-beat change below 2e-7 puts it within about 1e-6 of the periodic state (the
    beat map contracts by about 0.73 per beat), far inside the 1e-4 of the comparison."""
    sol = hw.run(params, beats=30)
    starts = hw.beat_starts(sol, params)
    for _ in range(30):
        if hw.beat_change(starts[-2], starts[-1]) < 2e-7:
            break
        sol = hw.run(params, beats=10, y0=starts[-1])
        starts = hw.beat_starts(sol, params)
    else:
        raise AssertionError("the hand-written model did not settle")
    beat, _ = hw.integrate_beat(starts[-1], params, rtol=1e-10, atol=1e-10)
    return beat


def _compare_trajectories(model, beat, params):
    ref = _handwritten_beat(params)
    y_ref = ref.sol(beat.t - beat.t[0])[:len(hw.STATE_NAMES)]
    for i, name in enumerate(hw.STATE_NAMES):
        ours = beat.y[model.states.index(name)]
        theirs = y_ref[i]
        scale = np.max(np.abs(theirs))
        assert np.max(np.abs(ours - theirs)) <= 1e-4 * scale, name


def test_baseline_trajectories_match_the_handwritten_model(model, baseline):
    _compare_trajectories(model, baseline, {})


def test_scenario_trajectories_match_the_handwritten_model(model, corner):
    params = {"IOP": SCENARIO_POINT["IOP"],
              "E_LS": hw.default_params()["E_LS"] * SCENARIO_POINT["E_LS_factor"]}
    _compare_trajectories(model, corner, params)


def test_blood_volume_is_conserved_over_40_beats(model):
    """The stressed volume sum C*(P(a) - P(b)) + V_LV + V_RV is a linear invariant: KCL makes
    the flows into the storage elements add up to zero at every state, and BDF (a linear
    multistep method whose Newton corrections use the exact Jacobian, whose rows add up to
    zero with the same weights) keeps any linear invariant up to rounding, whatever rtol and
    atol are. So a loose tolerance is used on purpose: the drift is round-off (1e-14), and
    only a circuit that loses or creates blood (a flow routed past a storage element, a
    volume counted with the wrong reference) breaks 1e-9."""
    period = model.period
    res = model.simulate(t_end=40 * period, rtol=1e-6, atol=1e-6)
    total = metrics.total_volume(res)
    assert total[0] == pytest.approx(eye2heart.TOTAL_STRESSED_VOLUME, abs=0.005)
    assert np.max(np.abs(total - total[0])) <= 1e-9 * total[0]
    # meaningful: the compartments themselves exchange tens of ml over a beat
    assert np.ptp(res.V["LV"]) > 60 and np.ptp(res.V["C_aorta"]) > 10


# --- the scenarios -------------------------------------------------------------------------

def test_scenario_definitions():
    a, b, c = (scenarios.SCENARIOS[k]["points"] for k in "ABC")
    assert a == tuple((iop, 1.0) for iop in (15.0, 20.0, 25.0, 30.0))
    assert b == tuple((15.0, f) for f in (1.0, 0.9, 0.7, 0.5))
    assert set(c) == {(i, f) for i, _ in a for _, f in b} and len(c) == 16
    assert scenarios.point_params(25, 0.7) == {"IOP": 25.0, "E_LS_factor": 0.7}
    assert [scenarios.factor_label(f) for f in (1.0, 0.9, 0.5)] == ["baseline", "-10 %", "-50 %"]


def test_raising_iop_lowers_retinal_flow_and_leaves_the_circulation_alone(base_metrics,
                                                                         high_iop):
    assert high_iop["CRA_mean"] < 0.99 * base_metrics["CRA_mean"]
    assert high_iop["CRV_mean"] < 0.99 * base_metrics["CRV_mean"]
    # the eye takes 0.04 % of the cardiac output: IOP cannot move the systemic circulation
    for key in ("SP", "DP", "CO", "EDV", "ESV", "P_ra"):
        assert high_iop[key] == pytest.approx(base_metrics[key], rel=1e-3), key


def test_a_weaker_ventricle_lowers_cardiac_output_and_pressures(model, corner, high_iop):
    weak = metrics.compute(corner, model, eye2heart.METRICS)  # same IOP, E_LS x 0.5
    assert weak["CO"] < 0.9 * high_iop["CO"]
    assert weak["SP"] < high_iop["SP"] - 10
    assert weak["ESV"] > high_iop["ESV"] + 10  # the ventricle empties less
    assert weak["CRA_mean"] < high_iop["CRA_mean"]


def test_validate_refuses_an_unknown_variant(capsys):
    assert validate_main(["--variant", "H7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no variant 'H7'" in err[0] and "H1" in err[0]


# --- the study package: its scenarios, tables and figures ---------------------------------------

def test_points_of_several_scenarios_are_run_once():
    points = scenarios.points_for(["A", "B"])
    assert len(points) == 7 and len(set(points)) == 7  # A and B share the baseline
    assert points[:4] == list(scenarios.SCENARIOS["A"]["points"])
    assert set(scenarios.points_for(["A", "B", "C"])) == set(scenarios.SCENARIOS["C"]["points"])


def test_a_number_agrees_with_the_paper_within_one_percent():
    assert not report._differs(100.0, 100.99) and report._differs(100.0, 101.01)
    assert report._differs((128, 69), (128.0, 70.0))  # a pair differs if either does
    assert report._verdict(5.26, 4.96, "transient") == "[transient](#why-transient)"
    table = report.text_table(["a", "value"], [["x", "1.5"], ["long name", "10.25"]],
                              right=(1,))
    # columns as wide as their widest cell, two spaces apart; column 1 right-aligned
    assert table.splitlines()[2:] == ["  x" + " " * 12 + "1.5", "  long name  10.25"]


def test_validation_figures_are_written(model, baseline, tmp_path):
    paths = figures.validation_figures(baseline, model, tmp_path, suffix="test")
    assert [p.name for p in paths] == ["wiggers.png", "pv_loops.png", "cra_crv_flow.png"]
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20000
