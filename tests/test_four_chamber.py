"""The four-chamber Eye2Heart (circuits/eye2heart_4chamber.yaml): its baseline against the
clinical ranges of the validation tables, and the atria doing what atria do.

The ranges are those the validation tables cite (Maceira 2006 for the ventricles, Sesso 2000
for the central pressures, Lock 2006 for the right atrial pressure); the atrial contribution
to left-ventricular filling is typically 20-30 % at rest.
"""
from types import SimpleNamespace

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import metrics
from e2h_netlist.metrics import MetricSet, Ventricle
from conftest import circuit

RANGES = {  # metric: (low, high)
    "EDV": (102, 183), "ESV": (27, 68), "SV": (67, 123), "CO": (4, 8), "EF": (58, 76),
    "RV_EDV": (98, 190), "RV_ESV": (22, 78), "RV_SV": (64, 124), "RV_EF": (54, 78),
    "SP": (124.1 - 11.1, 124.1 + 11.1), "DP": (77.5 - 7.1, 77.5 + 7.1),
}
HEART = MetricSet(ventricles=(Ventricle("", "LV", "mitral_valve", "aortic_valve"),
                              Ventricle("RV_", "RV", "tricuspid_valve", "pulmonary_valve")),
                  maxima={"SP": metrics.Quantity("P", "aorta")},
                  minima={"DP": metrics.Quantity("P", "aorta")})


@pytest.fixture(scope="module")
def four():
    model = e2h.compile(circuit("eye2heart_4chamber.yaml"), backend="c")
    return model, model.periodic_steady_state()


def test_window_flow_fraction_of_a_steady_flow_is_the_window_share():
    t = np.linspace(2.0, 3.0, 10001)
    beat = SimpleNamespace(t=t, Q={"x": np.full_like(t, 3.0)})
    assert metrics.window_flow_fraction(beat, "x", 0.9, 0.2, 1.0) == pytest.approx(0.2, abs=1e-3)


def test_the_four_chamber_model_keeps_the_one_eye_names():
    net = e2h.load(circuit("eye2heart_4chamber.yaml"))
    one = e2h.load(circuit("eye2heart.yaml"))
    assert set(one.elements) <= set(net.elements)
    assert set(net.elements) - set(one.elements) == {"LA", "RA", "R_pv_la", "R_vc_ra"}
    for name, p in one.parameters.items():  # nothing of the one-eye model is retuned
        assert net.parameters[name].expr.text == p.expr.text or \
            float(net.parameters[name].expr.text) == float(p.expr.text), name


def test_baseline_lies_in_the_clinical_ranges(four):
    model, beat = four
    got = metrics.compute(beat, model, HEART)
    for name, (low, high) in RANGES.items():
        assert low <= got[name] <= high, (name, got[name])
    assert 1 <= metrics.mean_pressure(beat, "ra") <= 5  # 3 ± 2 mmHg, Lock 2006


def test_atrial_contraction_fills_the_ventricle_before_systole(four):
    model, beat = four
    p = model.parameters
    tc = 60 / p["HR"]
    start, width = p["T_pwb"] * tc, p["T_pww"] * tc
    share = metrics.window_flow_fraction(beat, "mitral_valve", start, width, tc)
    assert 0.20 <= share <= 0.30
    right = metrics.window_flow_fraction(beat, "tricuspid_valve", start, width, tc)
    assert 0.05 < right < share  # the right atrium empties partly back into the vena cava
    # the atrial kick: during the pulse the LA empties and the LV fills, before systole
    t = beat.t - beat.t[0]
    before = np.argmin(np.abs(t - start))
    after = np.argmin(np.abs(t - (start + width - 0.01 * tc)))
    assert beat.V["LA"][after] < beat.V["LA"][before] - 5
    assert beat.V["LV"][after] > beat.V["LV"][before] + 10
    assert beat.P["la"][before:after].max() > beat.P["la"][before] + 2  # it contracts
