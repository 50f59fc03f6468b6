"""Bad calibration files: one located message with a stable code each, exit status 2."""
from __future__ import annotations

import textwrap

import pytest

from e2h_netlist.calibration import spec as specs
from e2h_netlist.calibration.cli import main
from e2h_netlist.calibration.fit import calibrate
from e2h_netlist.errors import NetlistError

NET = """\
name: wk
period: T
parameters: {T: 1.0, Q0: 2.0, R: 1.5, C: 0.5}
signals: {q: "Q0 + sin(2*pi*t/T)"}
elements:
  src: {type: flow_source, nodes: [ground, a], Q: q}
  Ca: {type: capacitor, nodes: [a, ground], C: C, p0: 5}
  R: {type: resistor, nodes: [a, ground], R: R}
"""

GOOD = """\
calibration: wk
netlist: wk.yaml
free:
  R: {start: 1.0, bounds: [0.1, 10], log: true}
targets:
  - {output: {mean: "P[a]"}, value: 3.0, sd: 0.1}
"""

# (replace this line of GOOD, by this text) -> (code, line of the problem)
CASES = [
    ("  R: {start: 1.0, bounds: [0.1, 10], log: true}",
     "  R: {start: 20.0, bounds: [0.1, 10], log: true}", "calibration-start-out-of-bounds", 4),
    ("  R: {start: 1.0, bounds: [0.1, 10], log: true}",
     "  R: {start: 1.0, bounds: [-1, 10], log: true}", "calibration-bad-free", 4),
    ("  R: {start: 1.0, bounds: [0.1, 10], log: true}",
     "  R: {start: 1.0, bounds: [10, 0.1]}", "calibration-bad-free", 4),
    ("  R: {start: 1.0, bounds: [0.1, 10], log: true}",
     "  R: {start: 1.0, step: 3}", "calibration-bad-free", 4),
    ("  R: {start: 1.0, bounds: [0.1, 10], log: true}",
     "  Rx: {start: 1.0}", "calibration-unknown-parameter", 4),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0}", "calibration-bad-target", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: {mean: \"P[a]\"}, sd: 0.1}", "calibration-bad-target", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: {mean: \"P[zz]\"}, value: 3.0, sd: 0.1}", "study-unknown-quantity", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1, set: {Qx: 1}}",
     "calibration-unknown-parameter", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1, set: {R: 1}}",
     "calibration-fitted-and-fixed", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: Pa, value: 3.0, sd: 0.1}", "calibration-unknown-output", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {parameter: Q0, value: 3.0, sd: 0.1}", "calibration-bad-target", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {waveform: \"P[a]\", table: {t: [0, 0.1], value: [1, 2]}, sd: 0.1}",
     "calibration-bad-waveform", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {waveform: \"P[a]\", table: {t: [0, 0.2, 0.1], value: [1, 2, 3]}, sd: 0.1}",
     "calibration-bad-waveform", 6),
    ("  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1}",
     "  - {output: {mean: \"P[a]\"}, value: 3.0, sd: 0.1, weight: 2}",
     "calibration-bad-target", 6),
    ("netlist: wk.yaml", "netlist: nowhere.yaml", "study-no-netlist", 2),
    ("calibration: wk", "calibration: 1wk", "calibration-bad-name", 1),
    ("calibration: wk", "calibration: wk\nsolver: {tol: 1e-3}", "calibration-tol-too-loose", 2),
    ("calibration: wk", "calibration: wk\nfit: {step: 0.7}", "calibration-bad-fit", 2),
    ("calibration: wk", "calibration: wk\nextra: 1", "calibration-unknown-key", 2),
]


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "wk.yaml").write_text(NET)
    return tmp_path


def test_the_good_file_fits(folder):
    (folder / "cal.yaml").write_text(GOOD)
    res = calibrate(folder / "cal.yaml", workers=1, report=False)
    assert res.values["R"] == pytest.approx(1.5, rel=1e-4)  # mean P = Q0 R


@pytest.mark.parametrize("old,new,code,line", CASES)
def test_bad_file_is_located_and_coded(folder, old, new, code, line, capsys):
    assert old in GOOD
    path = folder / "cal.yaml"
    path.write_text(GOOD.replace(old, new))
    with pytest.raises(NetlistError) as info:
        calibrate(path, workers=1, report=False)
    issue = info.value.issues[0]
    assert issue.code == code, str(info.value)
    assert issue.file == str(path) and issue.line == line, str(info.value)
    assert main([str(path), "-o", str(folder / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:{line}:" in err and "Traceback" not in err


def test_not_a_mapping_and_missing_sections(folder):
    path = folder / "cal.yaml"
    path.write_text("- 1\n")
    with pytest.raises(NetlistError) as info:
        specs.load(path)
    assert info.value.issues[0].code == "calibration-not-a-mapping"
    path.write_text("calibration: wk\nnetlist: wk.yaml\n")
    with pytest.raises(NetlistError) as info:
        specs.load(path)
    codes = {i.code for i in info.value.issues}
    assert {"study-missing", "calibration-missing"} <= codes  # free: and targets:


def test_a_fit_that_cannot_start_exits_1(folder, capsys):
    path = folder / "cal.yaml"
    path.write_text(GOOD + "solver: {max_beats: 1}\n")
    assert main([str(path), "-o", str(folder / "out"), "--quiet"]) == 1
    assert "starting point" in capsys.readouterr().err
