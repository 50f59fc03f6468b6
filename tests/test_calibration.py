"""Calibration against closed forms and known parameters.

- two resistors in series behind a pulsatile flow source: the mean pressures at the
  periodic state are Q0 (R1 + R2) and Q0 R2 exactly (the capacitors carry no mean flow),
  so the fitted values, their sds and correlation are known in closed form;
- a synthetic patient of the closed-loop heart: targets from known parameters, a fit
  started elsewhere recovers them;
- a waveform of an RC circuit under a sinusoidal inflow (closed form), recorded with its
  clock shifted: the fit recovers R, C and the shift;
- targets that see only R1 + R2: the warning names R1 and R2 and the combination;
- the 95 % intervals cover the true values at the stated rate over seeded noisy data.
"""
from __future__ import annotations

import math
import os
import textwrap

import numpy as np
import pytest
from scipy import stats

import e2h_netlist as e2h
from conftest import circuit
from e2h_netlist.calibration.fit import CalibrationFailed
from e2h_netlist.metrics import beat_mean

TWO_R = """\
name: two_r
period: T
parameters:
  T: 1.0
  Q0: 2.0
  A: 1.0
  R1: 1.5
  R2: 3.0
signals:
  q_in: "Q0 + A*sin(2*pi*t/T)"
elements:
  src: {type: flow_source, nodes: [ground, a], Q: q_in}
  Ca: {type: capacitor, nodes: [a, ground], C: 0.5, p0: 5}
  R1: {type: resistor, nodes: [a, b], R: R1}
  Cb: {type: capacitor, nodes: [b, ground], C: 0.3, p0: 5}
  R2: {type: resistor, nodes: [b, ground], R: R2}
"""

RC = """\
name: rc
period: T
parameters:
  T: 0.8
  Q0: 5.0
  A: 3.0
  R: 1.2
  C: 0.25
signals:
  q_in: "Q0 + A*sin(2*pi*t/T)"
elements:
  src: {type: flow_source, nodes: [ground, p], Q: q_in}
  Cp: {type: capacitor, nodes: [p, ground], C: C, p0: 1}
  R: {type: resistor, nodes: [p, ground], R: R}
"""


@pytest.fixture
def two_r(tmp_path):
    path = tmp_path / "two_r.yaml"
    path.write_text(TWO_R)
    return str(path)


def fit(mapping, **kw):
    kw.setdefault("workers", 1)
    kw.setdefault("report", False)
    return e2h.calibrate(mapping, **kw)


def two_r_calibration(netlist, values=(9.0, 6.0), sd=0.1, log=True, start=(1.0, 1.0)):
    return {"calibration": "two_r", "netlist": netlist,
            "free": {"R1": {"start": start[0], "bounds": [0.1, 10], "log": log},
                     "R2": {"start": start[1], "bounds": [0.1, 10], "log": log}},
            "targets": [{"output": {"mean": "P[a]"}, "value": values[0], "sd": sd},
                        {"output": {"mean": "P[b]"}, "value": values[1], "sd": sd}]}


def test_two_resistors_recovered_with_closed_form_uncertainty(two_r):
    res = fit(two_r_calibration(two_r))
    assert res.success
    assert res.values["R1"] == pytest.approx(1.5, rel=1e-4)
    assert res.values["R2"] == pytest.approx(3.0, rel=1e-4)
    # P(b) = Q0 R2, P(a) - P(b) = Q0 R1: sd(R2) = sd / Q0, sd(R1) = sqrt(2) sd / Q0, and
    # corr = -1/sqrt(2)  (forward differences: the derivatives to about the step, 1e-3)
    sds = res.parameters.set_index("parameter")["sd"]
    assert sds["R2"] == pytest.approx(0.1 / 2.0, rel=3e-3)
    assert sds["R1"] == pytest.approx(math.sqrt(2) * 0.1 / 2.0, rel=3e-3)
    assert res.correlation.loc["R1", "R2"] == pytest.approx(-1 / math.sqrt(2), abs=3e-3)
    assert res.covariance.loc["R2", "R2"] == pytest.approx(0.05 ** 2, rel=6e-3)
    table = res.residuals.set_index("target")
    assert abs(table.loc["target1", "residual_sd"]) < 1e-3
    assert table.loc["target2", "fitted"] == pytest.approx(6.0, rel=1e-6)
    assert not res.unidentified and not res.warnings
    assert res.evaluations > 0 and res.seconds > 0


def test_closed_loop_synthetic_patient_recovered():
    """Targets from the closed loop at its own parameters; the fit starts 30-50 % away."""
    path = circuit("closed_loop_heart.yaml")
    model = e2h.compile(e2h.load(path))
    beat = model.periodic_steady_state(tol=1e-10)
    sp, dp = float(beat.P["art"].max()), float(beat.P["art"].min())
    sv = float(beat.V["LV"].max() - beat.V["LV"].min())
    cal = {"calibration": "loop", "netlist": path,
           "free": {"E_max": {"start": 3.0, "bounds": [0.5, 10], "log": True},
                    "R_sys": {"start": 0.7, "bounds": [0.1, 5], "log": True},
                    "C_art": {"start": 2.0, "bounds": [0.2, 10], "log": True}},
           "targets": [{"output": {"max": "P[art]"}, "value": sp, "sd": 2.0},
                       {"output": {"min": "P[art]"}, "value": dp, "sd": 2.0},
                       {"output": {"stroke_volume": "LV"}, "value": sv, "sd": 2.0}]}
    res = fit(cal)
    assert res.success, res.message
    truth = {"E_max": 2.0, "R_sys": 1.0, "C_art": 1.3}
    for name, value in truth.items():
        assert res.values[name] == pytest.approx(value, rel=1e-4), name
    assert res.dof == 0


def rc_waveform(t, R=1.2, C=0.25, Q0=5.0, A=3.0, T=0.8):
    w = 2 * np.pi / T
    return Q0 * R + A * R / np.sqrt(1 + (w * R * C) ** 2) * np.sin(w * t - np.arctan(w * R * C))


def test_waveform_target_recovers_r_c_and_the_shift(tmp_path):
    path = tmp_path / "rc.yaml"
    path.write_text(RC)
    clock = np.linspace(0.0, 0.78, 40)  # the recording's own clock ...
    offset = 0.3  # ... starts 0.3 s into the model's period
    values = rc_waveform(clock + offset)
    (tmp_path / "p.csv").write_text("t,value\n" + "".join(f"{float(a)!r},{float(b)!r}\n"
                                                           for a, b in zip(clock, values)))
    cal = {"calibration": "rc", "netlist": str(path),
           "free": {"R": {"start": 2.0, "bounds": [0.1, 10], "log": True},
                    "C": {"start": 0.1, "bounds": [0.01, 10], "log": True}},
           "targets": [{"name": "p_wave", "waveform": "P[p]", "csv": str(tmp_path / "p.csv"),
                        "sd": 0.05}]}
    res = fit(cal)
    assert res.success, res.message
    assert res.values["R"] == pytest.approx(1.2, rel=1e-4)
    assert res.values["C"] == pytest.approx(0.25, rel=1e-4)
    assert res.waveforms["p_wave"]["shift"] == pytest.approx(offset, abs=1e-5)
    assert res.residuals.set_index("target").loc["p_wave", "samples"] == 40
    # with align: none the table's times are read as the period's own: offset ignored
    cal["targets"][0]["align"] = "none"
    res_none = fit(cal)
    assert abs(res_none.values["C"] / 0.25 - 1) > 1e-2 or res_none.chi2 > 1.0


def test_only_the_sum_visible_is_flagged_naming_both(two_r):
    """P(a) = Q0 (R1 + R2) at two inflows: R1 and R2 apart are not determined."""
    cal = two_r_calibration(two_r)
    cal["targets"] = [
        {"output": {"mean": "P[a]"}, "value": 9.0, "sd": 0.1},
        {"output": {"mean": "P[a]"}, "value": 13.5, "sd": 0.1, "set": {"Q0": 3.0}}]
    res = fit(cal)
    assert len(res.unidentified) == 1
    combo = res.unidentified[0]
    w = combo.weights
    # the null direction of (R1, R2)·(ΔR1/R1, ΔR2/R2): weights in the ratio -R2 : R1
    assert w["R1"] * w["R2"] < 0
    assert w["R1"] / w["R2"] == pytest.approx(-res.values["R2"] / res.values["R1"], rel=1e-3)
    assert combo.sd > 1.0
    text = " ".join(res.warnings)
    assert "R1" in text and "R2" in text and "do not determine" in text
    # the sum itself is determined: R1 + R2 = 4.5 (the fit ends when the chi-square stops
    # improving by chi2_tol: here within 1e-3 sd of the sum's optimum, 1e-5 relative)
    assert res.values["R1"] + res.values["R2"] == pytest.approx(4.5, rel=1e-4)


def test_a_single_target_for_two_parameters_is_flagged(two_r):
    cal = two_r_calibration(two_r)
    cal["targets"] = cal["targets"][:1]
    res = fit(cal)
    assert len(res.unidentified) == 1 and math.isinf(res.unidentified[0].sd)
    assert res.parameters["sd"].apply(math.isinf).all()


def test_confidence_intervals_cover_at_the_stated_rate(two_r):
    """40 noisy data sets (seeded): each 95 % interval covers the true value at a rate
    within the binomial band, and the stated sd matches the estimates' spread."""
    rng = np.random.default_rng(12)
    n, sd = 40, 0.3
    covered = {"R1": 0, "R2": 0}
    estimates = {"R1": [], "R2": []}
    stated = {"R1": [], "R2": []}
    for _ in range(n):
        pa, pb = 9.0 + sd * rng.standard_normal(), 6.0 + sd * rng.standard_normal()
        res = fit(two_r_calibration(two_r, (pa, pb), sd, log=False, start=(1.4, 2.7)))
        table = res.parameters.set_index("parameter")
        for name, truth in (("R1", 1.5), ("R2", 3.0)):
            covered[name] += bool(table.loc[name, "low"] <= truth <= table.loc[name, "high"])
            estimates[name].append(table.loc[name, "value"])
            stated[name].append(table.loc[name, "sd"])
    low = stats.binom.ppf(0.001, n, 0.95)  # a 1-in-1000 band below; none above but n
    for name in covered:
        assert low <= covered[name] <= n, (name, covered[name])
        spread = np.var(estimates[name], ddof=1) / np.mean(stated[name]) ** 2
        lo, hi = stats.chi2.ppf([0.001, 0.999], n - 1) / (n - 1)
        assert lo <= spread <= hi, (name, spread)


def test_restart_from_the_saved_iterate(two_r, tmp_path):
    out = tmp_path / "out"
    first = fit(two_r_calibration(two_r), output_dir=out)
    assert (out / "state.json").is_file()
    second = fit(two_r_calibration(two_r), output_dir=out)
    assert second.restarted_from is not None
    assert second.evaluations < first.evaluations
    assert second.values["R1"] == pytest.approx(first.values["R1"], rel=1e-6)


def test_a_start_without_periodic_state_is_reported(two_r):
    cal = two_r_calibration(two_r)
    cal["solver"] = {"max_beats": 2}
    with pytest.raises(CalibrationFailed, match="starting point .* has no periodic steady"):
        fit(cal)


def test_parameter_target_and_bound_hit(two_r):
    """A measured parameter is a residual of its own; a bound the data push against is
    named."""
    cal = two_r_calibration(two_r)
    cal["free"]["R2"]["bounds"] = [0.1, 2.5]
    cal["free"]["R1"]["start"] = 1.0
    cal["targets"].append({"parameter": "R1", "value": 1.4, "sd": 0.05})
    res = fit(cal)
    assert res.values["R2"] == pytest.approx(2.5, rel=1e-3)
    row = res.parameters.set_index("parameter").loc["R2"]
    assert row["at_bound"] == "upper"
    assert any("R2 is at its upper bound" in w for w in res.warnings)
    assert res.residuals.set_index("target").loc["target3", "kind"] == "parameter"


def test_report_and_figures_written(two_r, tmp_path):
    res = fit(two_r_calibration(two_r), output_dir=tmp_path / "rep", report=True)
    text = res.report.read_text()
    for part in ("## Parameters", "## Targets", "## Correlations", "## What the data determine",
                 "```yaml", "R1", "target1"):
        assert part in text
    assert all(p.is_file() and p.stat().st_size > 1000 for p in res.figures)


NETLIST_WITH_COMMENTS = "# top comment, kept\n" + TWO_R.replace(
    "  T: 1.0\n", "  T: 1.0     # the period\n") + """\
variants:
  # about old
  old:
    description: an old one
    parameters: {R1: 1.0}
  # about other, kept with it
  other: {description: x, parameters: {R2: 2.0}}
# trailing comment, kept
"""


def test_write_variant_inserts_and_replaces_as_text(tmp_path):
    path = tmp_path / "net.yaml"
    path.write_text(NETLIST_WITH_COMMENTS)
    res = fit(two_r_calibration(str(path)))
    res.write_variant("fitted")
    text = path.read_text()
    for line in NETLIST_WITH_COMMENTS.splitlines():
        assert line in text.splitlines()  # nothing removed, comments included
    net = e2h.load(str(path))
    assert net.variants["fitted"].parameters["R1"] == pytest.approx(res.values["R1"], rel=1e-9)
    assert set(net.variants) == {"old", "other", "fitted"}
    # replacing "old": its lines go, the comment above "other" stays with it
    res.write_variant("old")
    text = path.read_text()
    assert "an old one" not in text and "# about other, kept with it" in text
    assert "# trailing comment, kept" in text
    net = e2h.load(str(path))
    assert net.variants["old"].parameters["R2"] == pytest.approx(res.values["R2"], rel=1e-9)
    assert net.variants["other"].parameters == {"R2": 2.0}
    assert res.variant("x").startswith("  x:\n")


def test_cli_fits_writes_variant_and_exits_0(two_r, tmp_path, capsys):
    from e2h_netlist.calibration.cli import main

    cal = tmp_path / "cal.yaml"
    cal.write_text(textwrap.dedent(f"""\
        calibration: two_r
        netlist: {os.path.basename(two_r)}
        free:
          R1: {{start: 1.0, bounds: [0.1, 10], log: true}}
          R2: {{start: 1.0, bounds: [0.1, 10], log: true}}
        outputs:
          Pa: {{mean: "P[a]"}}
        targets:
          - {{output: Pa, value: 9.0, sd: 0.1}}
          - {{output: {{mean: "P[b]"}}, value: 6.0, sd: 0.1}}
        """))
    code = main([str(cal), "-o", str(tmp_path / "o"), "--workers", "1", "--quiet",
                 "--write-variant", "fitted"])
    out = capsys.readouterr().out
    assert code == 0
    assert "R1" in out and "95 % interval" in out and "report:" in out
    assert "fitted" in e2h.load(two_r).variants


def test_a_warm_start_keeps_the_cold_starts_blood_volume():
    """A closed loop's periodic state depends on its volume: a warm start from another
    compliance's periodic state is moved onto the cold start's volume."""
    from e2h_netlist.study.warmstart import conserve

    model = e2h.compile(e2h.load(circuit("closed_loop_heart.yaml")))
    old = model.periodic_steady_state(tol=1e-8)
    params = {"C_art": 2.0}
    y = conserve(model, params, old.y[:, 0].copy())
    _, c = model.resolve(params)
    cold = model.functions.initial(c.tolist())
    states = model.states
    C = {"C_art": 2.0, "C_ven": 40.0}

    def volume(v):
        return sum(C[s] * v[i] if s in C else v[i] for i, s in enumerate(states))

    assert volume(y) == pytest.approx(volume(cold), rel=1e-12)
    assert abs(volume(old.y[:, 0]) - volume(cold)) > 1.0  # it was a different volume
    warm = model.periodic_steady_state(params=params, tol=1e-9, y0=y)
    ref = model.periodic_steady_state(params=params, tol=1e-9)
    assert float(warm.P["art"].max()) == pytest.approx(float(ref.P["art"].max()), rel=1e-7)


def test_failed_evaluations_are_kept_with_their_reason(tmp_path):
    """R = 1/(1 - k) turns negative beyond k = 1; the first step lands there: that trial
    point fails, is rejected, and is listed with its reason."""
    path = tmp_path / "k.yaml"
    path.write_text(textwrap.dedent("""\
        name: k
        period: 1
        parameters: {Q0: 2.0, k: 0.0}
        signals: {q: "Q0 + sin(2*pi*t)"}
        elements:
          src: {type: flow_source, nodes: [ground, a], Q: q}
          Ca: {type: capacitor, nodes: [a, ground], C: 0.5, p0: 5}
          R: {type: resistor, nodes: [a, ground], R: "1/(1 - k)"}
        """))
    cal = {"calibration": "k", "netlist": str(path),
           "free": {"k": {"start": 0.0, "bounds": [0.0, 2.0]}},
           "targets": [{"output": {"mean": "P[a]"}, "value": 20.0, "sd": 0.1}]}
    res = fit(cal)
    assert res.values["k"] == pytest.approx(0.9, rel=1e-4)  # mean P = Q0 / (1 - k)
    assert res.failures and all(f["reason"] for f in res.failures)
    assert any(f["values"]["k"] >= 1.0 for f in res.failures)
    assert any("evaluation(s) failed" in w for w in res.warnings)
