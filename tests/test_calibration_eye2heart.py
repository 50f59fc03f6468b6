"""The Eye2Heart calibration files shipped in its study package.

- personalise.yaml: a synthetic patient; its targets are the model's outputs at the stated
  parameters (regenerated here), and the fit, started from the netlist's values, recovers
  those parameters;
- venous_outflow.yaml: the paper's four CRA flows; its names check against the netlist
  (the fit itself runs in bench/bench_calibrate.py and is shown in the README).
"""
from __future__ import annotations

from pathlib import Path

import pytest

import e2h_netlist as e2h
from e2h_netlist.calibration import spec as specs
from e2h_netlist.study.engine import output_value
from e2h_netlist.studies.eye2heart import paper

HERE = Path(e2h.__file__).parent / "studies" / "eye2heart"
TRUE = {"HR": 68.0, "E_LS": 1.6, "R_body": 1.15, "C_body": 1.2, "R_cra1a": 3.0e4}


@pytest.fixture(scope="module")
def personalise():
    return specs.load(HERE / "personalise.yaml")


def test_the_synthetic_patient_is_the_model_at_the_stated_parameters(personalise):
    model = e2h.compile(e2h.load(personalise.netlist), backend="c")
    beat = model.periodic_steady_state(params=TRUE, tol=1e-10)
    for t in personalise.targets:
        if t.output is not None:
            assert output_value(beat, t.output) == pytest.approx(t.value, rel=1e-8), t.name
        else:
            assert TRUE[t.parameter] == t.value


def test_personalisation_recovers_the_patient():
    res = e2h.calibrate(HERE / "personalise.yaml", workers=2, report=False)
    assert res.success, res.message
    for name, value in TRUE.items():
        assert res.values[name] == pytest.approx(value, rel=1e-4), name
    assert not res.unidentified
    table = res.parameters.set_index("parameter")
    assert (table["low"] < table["value"]).all() and (table["value"] < table["high"]).all()


def test_venous_outflow_file_holds_the_papers_flows():
    cal = specs.load(HERE / "venous_outflow.yaml")
    flows = {dict(t.conditions)["IOP"]: t.value for t in cal.targets}
    assert flows == dict(zip((15.0, 20.0, 25.0, 30.0), paper.PAPER_A["CRA_mean"]))
    net = e2h.load(cal.netlist)
    model = e2h.compile(net, backend="c")
    specs.check_against(cal, net, model.program.output_names)
    assert set(cal.free["R_crvout"].sets) == {"R_crvout1", "R_crvout2"}
