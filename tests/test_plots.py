"""The generic figures, on circuits/closed_loop_heart.yaml (not a study's circuit): each
writes a PNG of the expected size with the lines drawn in it, and each line holds exactly
the samples of the quantity it is named after; valve events sit where the pressure across
the valve changes sign."""
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.image import imread
from scipy.integrate import trapezoid

import e2h_netlist as e2h
from e2h_netlist import NetlistError, plots
from conftest import circuit


@pytest.fixture(scope="module")
def heart():
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="numpy")
    beat = model.periodic_steady_state(tol=1e-6)
    runs = {f"HR {hr:g}": model.periodic_steady_state(params={"HR": hr}, tol=1e-6)
            for hr in (60.0, 90.0)}
    return model, beat, runs


def _written(path, fig):
    """The PNG is the figure's size at plots.DPI and has the first line's colour in it."""
    image = imread(path)
    width, height = fig.get_size_inches() * plots.DPI
    assert image.shape[:2] == (round(height), round(width))
    colour = np.array(to_rgb(plots.COLORS[0]))
    assert np.any(np.all(np.abs(image[..., :3] - colour) < 0.02, axis=-1))


def _lines(ax):
    return {line.get_label(): line for line in ax.get_lines() if not
            line.get_label().startswith("_")}


def test_samples_reads_a_named_quantity_or_says_what_is_wrong(heart):
    _, beat, _ = heart
    np.testing.assert_array_equal(plots.samples(beat, "P[art]"), beat.P["art"])
    np.testing.assert_array_equal(plots.samples(beat, "Q[R_sys]"), beat.Q["R_sys"])
    with pytest.raises(NetlistError, match="'P\\(art\\)' names no quantity"):
        plots.samples(beat, "P(art)")
    with pytest.raises(NetlistError, match="no node 'aorta'"):
        plots.samples(beat, "P[aorta]")


def test_valve_events_are_where_the_pressure_across_changes_sign(heart):
    model, beat, _ = heart
    events = plots.valve_events(beat, model, {"inflow": "mitral_valve",
                                              "outflow": "aortic_valve"})
    assert set(events) == {"inflow opens", "inflow closes", "outflow opens", "outflow closes"}
    t = beat.t - beat.t[0]
    for label, valve, (a, b) in (("inflow", "mitral_valve", ("ven", "lv")),
                                 ("outflow", "aortic_valve", ("lv", "art"))):
        drop = beat.P[a] - beat.P[b]
        for what, sign in (("opens", 1), ("closes", -1)):
            when = events[f"{label} {what}"]
            i = np.searchsorted(t, when)
            assert np.sign(drop[i - 1]) == -sign and np.sign(drop[i]) == sign, valve
    # the beat starts at systole: the inflow valve closes before the outflow valve opens
    assert events["inflow closes"] < events["outflow opens"] < events["outflow closes"]


def test_wiggers_draws_the_named_pressures_volumes_and_flows(heart, tmp_path):
    model, beat, _ = heart
    path = tmp_path / "w" / "wiggers.png"
    events = plots.valve_events(beat, model, {"aortic": "aortic_valve"})
    fig = plots.wiggers(beat, path, {"ventricle": "P[lv]", "arteries": "P[art]"},
                        volumes=["V[LV]"], flows={"peripheral": "Q[R_sys]"}, events=events,
                        flow_scale=60.0, flow_unit="ml/min", title="closed loop")
    _written(path, fig)
    top, middle, bottom = fig.axes
    t = beat.t - beat.t[0]
    for ax, expected in ((top, {"ventricle": beat.P["lv"], "arteries": beat.P["art"]}),
                         (middle, {"V[LV]": beat.V["LV"]}),
                         (bottom, {"peripheral": 60.0 * beat.Q["R_sys"]})):
        lines = _lines(ax)
        assert set(lines) == set(expected)
        for label, values in expected.items():
            np.testing.assert_array_equal(lines[label].get_xdata(), t)
            np.testing.assert_allclose(lines[label].get_ydata(), values, rtol=1e-15)
        # each event is a vertical line at its time on every panel
        verticals = [ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_label()[0] == "_"]
        assert sorted(verticals) == pytest.approx(sorted(events.values()))
    assert bottom.get_ylabel() == "flow (ml/min)"


def test_pv_loops_and_waveforms_draw_the_named_lines(heart, tmp_path):
    _, beat, runs = heart
    fig = plots.pv_loops(beat, tmp_path / "pv.png", {"ventricle": ("V[LV]", "P[lv]")})
    _written(tmp_path / "pv.png", fig)
    (loop,) = _lines(fig.axes[0]).values()
    np.testing.assert_array_equal(loop.get_xdata(), beat.V["LV"])
    np.testing.assert_array_equal(loop.get_ydata(), beat.P["lv"])

    fig = plots.waveforms(beat, tmp_path / "q.png", ["Q[R_sys]", "Q[aortic_valve]"],
                          ylabel="flow (ml/s)", title="flows", means=True, unit="ml/s")
    _written(tmp_path / "q.png", fig)
    lines = _lines(fig.axes[0])
    np.testing.assert_array_equal(lines["Q[R_sys]"].get_ydata(), beat.Q["R_sys"])
    np.testing.assert_array_equal(lines["Q[aortic_valve]"].get_ydata(), beat.Q["aortic_valve"])
    # over a periodic beat what the ventricle ejects flows on through the periphery
    mean_sys = trapezoid(beat.Q["R_sys"], beat.t) / (beat.t[-1] - beat.t[0])
    mean_av = trapezoid(beat.Q["aortic_valve"], beat.t) / (beat.t[-1] - beat.t[0])
    assert mean_sys == pytest.approx(mean_av, rel=1e-4)
    # equal means are one line, labelled for both, not two lines drawn over each other
    assert f"Q[R_sys] = Q[aortic_valve]: mean {mean_sys:.2f} ml/s" in lines
    assert not any(label.startswith("Q[aortic_valve]: mean") for label in lines)


def test_figures_of_several_runs_and_of_a_sweep(heart, tmp_path):
    _, _, runs = heart
    fig = plots.waveforms_by_run(runs, tmp_path / "runs.png", "P[art]", ylabel="P (mmHg)",
                                 title="arterial pressure", unit="mmHg")
    _written(tmp_path / "runs.png", fig)
    lines = list(_lines(fig.axes[0]).values())
    assert len(lines) == 2
    for line, beat in zip(lines, runs.values()):
        np.testing.assert_array_equal(line.get_ydata(), beat.P["art"])
        np.testing.assert_allclose(line.get_xdata(), beat.t - beat.t[0], atol=1e-12)
    # a faster heart: a shorter beat
    assert lines[1].get_xdata()[-1] == pytest.approx(60 / 90, rel=1e-9)

    fig = plots.pv_loops_by_run(runs, tmp_path / "loops.png", "V[LV]", "P[lv]")
    _written(tmp_path / "loops.png", fig)
    for line, beat in zip(_lines(fig.axes[0]).values(), runs.values()):
        np.testing.assert_array_equal(line.get_xdata(), beat.V["LV"])

    series = {"model": ([60.0, 90.0], {"MAP": [float(np.mean(b.P["art"])) for b in
                                                runs.values()]})}
    reference = {"model": ([60.0, 90.0], {"MAP": [90.0, 95.0]})}
    fig = plots.sweep(series, tmp_path / "sweep.png", "HR (1/min)", {"MAP": "MAP (mmHg)"},
                      title="sweep", reference=reference, reference_prefix="measured, ")
    _written(tmp_path / "sweep.png", fig)
    lines = _lines(fig.axes[0])
    assert list(lines["model"].get_ydata()) == series["model"][1]["MAP"]
    assert list(lines["measured, model"].get_ydata()) == [90.0, 95.0]
