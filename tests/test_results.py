"""Results for any circuit: the short repr, the DataFrame with units, CSV and its sidecar
read back, the summary (checked against independent trapezoid means and against mass
conservation over a periodic beat), the chamber valves found from the graph, and the
warning for metrics over a run that is not a periodic beat."""
import json
import math
import pickle
import warnings

import numpy as np
import pytest
from scipy.integrate import trapezoid

import e2h_netlist as e2h
from e2h_netlist import metrics
from e2h_netlist.results import Result, meta_path, unit_of
from conftest import circuit, netlist


@pytest.fixture(scope="module")
def heart():
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="numpy")
    beat = model.periodic_steady_state(tol=1e-7)
    return model, beat


def _mean(t, values):
    return trapezoid(values, t) / (t[-1] - t[0])


def test_repr_is_one_short_line(heart):
    model, beat = heart
    text = repr(beat)
    assert "\n" not in text and len(text) < 200
    assert text.startswith("<Beat closed_loop_heart: t = ")
    assert f"{len(beat.t)} points, 3 states (LV, C_art, C_ven)" in text
    res = model.simulate(t_end=1.0)
    assert repr(res).startswith("<Result closed_loop_heart: t = 0 to 1 s, ")


def test_dataframe_has_every_column_its_unit_and_the_start(heart):
    _, beat = heart
    df = beat.to_dataframe()
    assert list(df.columns) == beat.columns(ground=True)
    np.testing.assert_array_equal(df["P[art]"].to_numpy(), beat.P["art"])
    np.testing.assert_array_equal(df["V[LV]"].to_numpy(), beat.V["LV"])
    units = df.attrs["units"]
    assert units["t"] == "s" and units["P[lv]"] == "mmHg" and units["Q[R_sys]"] == "ml/s" \
        and units["V[C_art]"] == "ml"
    assert df.attrs["t_start"] == beat.t[0] > 0
    rel = beat.to_dataframe(columns=["P[art]", "Q[R_sys]"], from_start=True)
    assert list(rel.columns) == ["t", "P[art]", "Q[R_sys]"]
    assert rel["t"].iloc[0] == 0.0
    assert rel["t"].iloc[-1] == pytest.approx(beat.t[-1] - beat.t[0], rel=1e-12)
    assert "P[ground]" not in beat.columns(ground=False)
    with pytest.raises(e2h.NetlistError, match="no node 'aorta'"):
        beat.to_dataframe(columns=["P[aorta]"])
    assert unit_of("Q[x]") == "ml/s"


def test_csv_and_sidecar_read_back(heart, tmp_path):
    _, beat = heart
    path = tmp_path / "beat.csv"
    side = beat.to_csv(path, ground=False, from_start=True)
    assert side == meta_path(path) == tmp_path / "beat.meta.json"
    meta = json.loads(side.read_text())
    assert meta["t_start"] == float(beat.t[0]) and meta["time"] == "from t_start"
    assert meta["units"]["P[art]"] == "mmHg" and "P[ground]" not in meta["units"]
    assert meta["period"] == pytest.approx(1.0) and meta["params"]["HR"] == 60.0
    header = path.read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "P[lv]"] and "P[ground]" not in header
    back = Result.from_csv(path)
    np.testing.assert_allclose(back.t, beat.t, rtol=1e-9)  # absolute again
    for node in ("lv", "art", "ven"):
        np.testing.assert_allclose(back.P[node], beat.P[node], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(back.V["LV"], beat.V["LV"], rtol=1e-9)
    assert back.params["R_sys"] == 1.0


def test_from_csv_refuses_what_is_not_a_result(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,P(x)\n0,1\n1,2\n")
    with pytest.raises(e2h.NetlistError, match="not a result CSV"):
        Result.from_csv(bad)
    bad.write_text("t,pressure\n0,1\n1,2\n")
    with pytest.raises(e2h.NetlistError, match="column 'pressure' names no quantity"):
        Result.from_csv(bad)


def test_summary_means_and_chambers(heart):
    model, beat = heart
    s = beat.summary()
    assert s.periodic
    q = s.quantities
    assert "P[ground]" not in q.index
    for node, values in beat.P.items():
        if node != "ground":
            assert q.loc[f"P[{node}]", "mean"] == pytest.approx(_mean(beat.t, values), rel=1e-12)
            assert q.loc[f"P[{node}]", "max"] == values.max()
            assert q.loc[f"P[{node}]", "unit"] == "mmHg"
    # over a periodic beat what enters the ventricle leaves it and crosses the periphery
    mean_q = {e: q.loc[f"Q[{e}]", "mean"] for e in ("mitral_valve", "aortic_valve", "R_sys")}
    assert mean_q["mitral_valve"] == pytest.approx(mean_q["R_sys"], rel=1e-4)
    assert mean_q["aortic_valve"] == pytest.approx(mean_q["R_sys"], rel=1e-4)
    lv = s.chambers.loc["LV"]
    assert lv["inflow_valve"] == "mitral_valve" and lv["outflow_valve"] == "aortic_valve"
    assert lv["EDV"] == beat.V["LV"].max() and lv["ESV"] == beat.V["LV"].min()
    # the stroke volume is what the aortic valve passes in one beat
    ejected = trapezoid(beat.Q["aortic_valve"], beat.t)
    assert lv["SV"] == pytest.approx(ejected, rel=2e-3)
    direct = metrics.ventricle_metrics(beat, model, "LV", "aortic_valve", "mitral_valve")
    assert {k: lv[k] for k in direct} == direct
    flat = s.flat(means_only=True)
    assert flat["mean P[art]"] == q.loc["P[art]", "mean"] and flat["LV CO"] == lv["CO"]
    text = str(s)
    assert "one periodic beat" in text and "mitral_valve" in text and "EDV (ml)" in text


def test_metrics_warn_over_a_start_up_run_and_not_over_a_beat(heart):
    model, beat = heart
    res = model.simulate(t_end=10.0)
    with pytest.warns(metrics.NotPeriodicWarning, match="not a periodic beat"):
        metrics.mean_pressure(res, "art")
    with pytest.warns(metrics.NotPeriodicWarning) as caught:
        s = res.summary()
    assert len(caught) == 1 and not s.periodic  # once, not once per quantity
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        metrics.mean_pressure(beat, "art")
        metrics.ventricle_metrics(beat, model, "LV", "aortic_valve")
        beat.summary()
    assert metrics.periodic_change(beat) < 1e-6
    assert metrics.periodic_change(res) > metrics.PERIODIC_TOL


def test_chamber_valves_are_found_through_resistor_chains():
    net = e2h.load(circuit("eye2heart.yaml"))  # the aortic valve sits behind R_LV
    found = metrics.chamber_valves(net)
    assert found["LV"].inflow == ("mitral_valve",) and found["LV"].outflow == ("aortic_valve",)
    assert found["RV"].inflow == ("tricuspid_valve",)
    assert found["RV"].outflow == ("pulmonary_valve",)
    # a leaky valve is not one-way: not counted; a valve pointing the other way fills
    net = netlist("""
        name: two
        elements:
          A: {type: chamber, nodes: [a, ground], E: 1, v0: 10}
          R1: {type: resistor, nodes: [a, m], R: 1}
          out: {type: valve, nodes: [m, b], R: 1}
          leak: {type: valve, nodes: [b, a], R: 1, R_closed: 100}
          Cb: {type: capacitor, nodes: [b, ground], C: 1}
          fill: {type: valve, nodes: [b, a], R: 2}
        """)
    found = metrics.chamber_valves(net)["A"]
    assert found.outflow == ("out",) and found.inflow == ("fill",)


def test_a_result_pickles_without_its_model(heart):
    _, beat = heart
    back = pickle.loads(pickle.dumps(beat))
    assert back.model is None and back.beats == beat.beats
    np.testing.assert_array_equal(back.P["art"], beat.P["art"])
    assert math.isclose(back.period, beat.period)


def test_units_follow_the_netlists_system(tmp_path):
    model = e2h.compile(netlist("""
        name: kpa
        units: {pressure: kPa, time: ms}
        parameters:
          R: {value: 1.0, unit: mmHg*s/ml}
        elements:
          C1: {type: capacitor, nodes: [a, ground], C: 1, p0: 10}
          R1: {type: resistor, nodes: [a, ground], R: R}
        """))
    res = model.simulate(t_end=1.0, t_eval=[0.0, 0.5, 1.0])
    assert res.units == {"t": "ms", "P": "kPa", "Q": "ml/ms", "V": "ml"}
    df = res.to_dataframe()
    assert df.attrs["units"]["P[a]"] == "kPa" and df.attrs["units"]["Q[R1]"] == "ml/ms"
    with pytest.warns(metrics.NotPeriodicWarning):  # a decay, not a beat
        summary = res.summary()
    assert summary.quantities.loc["P[a]", "unit"] == "kPa"
    side = res.to_csv(tmp_path / "kpa.csv")
    assert json.loads(side.read_text())["system"] == {"pressure": "kPa", "volume": "ml",
                                                     "time": "ms"}
    assert Result.from_csv(tmp_path / "kpa.csv").units["Q"] == "ml/ms"
    assert metrics.chamber_units(model.netlist.units)["CO"] == "1000 ml per 60 ms"
