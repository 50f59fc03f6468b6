"""Subcircuits (docs/subcircuits.md): flattening is exact, names are instance paths, and
every mistake in a hierarchy is one located error with a stable code.

Exactness is checked the strong way: the hierarchical netlist and a flat text written
independently (by string templates here, not by the flattener's tokenizer) derive, each on
its own, the same program, compared as the generated C, Python and equation sheet.
"""
from __future__ import annotations

import csv
import io
import os
import re
import textwrap

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import e2h_netlist as e2h
from e2h_netlist import analysis, cache, equations, subcircuits
from e2h_netlist.cli import simulate_main
from e2h_netlist.codegen import program as programs
from e2h_netlist.codegen import writer
from conftest import ROOT, circuit


def generated(net) -> dict[str, str]:
    """The derived program as text, derived here (not read back from the cache)."""
    return writer.generated_files(net, programs.build(equations.derive(analysis.analyse(net))))


def without_unit_column(sheet: str) -> str:
    """The equation sheet without its tables' "unit" column: what the comments beside the
    parameters say (documentation read from the files, not the program), which a flat text
    written without those comments does not have."""
    out, column = [], None
    for line in sheet.splitlines():
        cells = line.split("|")
        if line.startswith("|") and "| unit |" in line:
            column = [c.strip() for c in cells].index("unit")
        if column is not None and line.startswith("|"):
            line = "|".join(cells[:column] + cells[column + 1:])
        elif not line.startswith("|"):
            column = None
        out.append(line)
    return "\n".join(out)


def assert_same_program(hierarchical, flat):
    a, b = e2h.load(hierarchical), e2h.load(flat)
    assert list(a.parameters) == list(b.parameters)
    assert list(a.elements) == list(b.elements)
    assert cache.netlist_key(a) == cache.netlist_key(b)
    files_a, files_b = generated(a), generated(b)
    for files in (files_a, files_b):
        files["equations.md"] = without_unit_column(files["equations.md"])
    assert files_a == files_b


def error_of(text_or_path) -> e2h.NetlistError:
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(text_or_path)
    return info.value


def flat_beds(inlet: str, rd: str) -> str:
    """Two Windkessel beds, left and right, written flat by hand: the elements of a netlist."""
    return "".join(
        f"  {b}.Rp: {{type: resistor, nodes: [{inlet}, {b}.p], R: {b}.Rp}}\n"
        f"  {b}.Cw: {{type: capacitor, nodes: [{b}.p, ground], C: {b}.C, p0: 80}}\n"
        f"  {b}.Rd: {{type: resistor, nodes: [{b}.p, ground], R: {b}.{rd}}}\n"
        for b in ("left", "right"))


WINDKESSEL = """
subcircuits:
  windkessel:
    ports: [inlet]
    parameters: {R: 1.0, C: 1.5, Rp: 0.05 * R}
    signals: {}
    elements:
      Rp: {type: resistor, nodes: [inlet, p], R: Rp}
      Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 80}
      Rd: {type: resistor, nodes: [p, ground], R: R}
"""

TOP = """name: pair
period: Tc
parameters: {HR: 75, Tc: 60 / HR, R_left: 1.2}
signals:
  q_in: "where(t % Tc < 0.3, 400*sin(pi*(t % Tc)/0.3), 0)"
"""

PAIR = TOP + WINDKESSEL + """
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: q_in}
  Ra: {type: resistor, nodes: [in, a], R: 0.01}
  left:  {type: windkessel, nodes: [a], parameters: {R: R_left}}
  right: {type: windkessel, nodes: [a]}
"""

PAIR_FLAT = """name: pair
period: Tc
parameters:
  HR: 75
  Tc: 60 / HR
  R_left: 1.2
  left.R: R_left
  left.C: 1.5
  left.Rp: 0.05 * left.R
  right.R: 1.0
  right.C: 1.5
  right.Rp: 0.05 * right.R
signals:
  q_in: "where(t % Tc < 0.3, 400*sin(pi*(t % Tc)/0.3), 0)"
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: q_in}
  Ra: {type: resistor, nodes: [in, a], R: 0.01}
""" + flat_beds("a", "R")


def test_contract_example_flattens_exactly():
    assert_same_program(PAIR, PAIR_FLAT)


def test_names_are_instance_paths_and_overrides_touch_one_instance():
    model = e2h.compile(PAIR)
    assert model.states == ["left.Cw", "right.Cw"]
    assert {"left.R", "left.C", "right.R"} <= set(model.parameters)
    t = np.linspace(0.0, 2.0, 41)
    base = model.simulate(t_end=2.0, t_eval=t)
    # left.R is bound to R_left: overriding either gives the same run
    a = model.simulate(t_end=2.0, t_eval=t, params={"left.R": 2.0})
    b = model.simulate(t_end=2.0, t_eval=t, params={"R_left": 2.0})
    assert np.array_equal(a.P["left.p"], b.P["left.p"])
    assert not np.allclose(a.P["left.p"], base.P["left.p"])
    # the right instance keeps its own R; its flow obeys its own Ohm's law
    assert np.allclose(a.Q["right.Rd"], a.P["right.p"] / 1.0, rtol=1e-12, atol=1e-12)
    assert np.allclose(a.Q["left.Rd"], a.P["left.p"] / 2.0, rtol=1e-12, atol=1e-12)


def test_an_instance_override_matches_an_independent_flat_model():
    """Two independent loaded beds; overriding one bed's parameter gives, for that bed, the
    run of a single flat bed with that value, and leaves the other bed as it was."""
    body = """parameters: {Rd: 1.0}
signals:
  q: "where(t % 0.8 < 0.3, 400*sin(pi*(t % 0.8)/0.3), 0)"
elements:
  src: {type: flow_source, nodes: [ground, in], Q: q}
  Rp: {type: resistor, nodes: [in, p], R: 0.05}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5, p0: 80}
  Rd: {type: resistor, nodes: [p, ground], R: Rd}
"""
    one = "name: one\nperiod: 0.8\n" + body  # the bed written flat, alone
    two = "name: two\nperiod: 0.8\nsubcircuits:\n  bed:\n    ports: []\n" + \
        textwrap.indent(body, "    ") + "elements:\n  left: {type: bed}\n  right: {type: bed}\n"
    # different systems take different adaptive steps: they agree to the integration
    # accuracy, which is set tight here
    t, tight = np.linspace(0, 3, 61), {"rtol": 1e-11, "atol": 1e-11}
    res = e2h.compile(two).simulate(t_end=3.0, t_eval=t, params={"left.Rd": 1.7}, **tight)
    ref = e2h.compile(one).simulate(t_end=3.0, t_eval=t, params={"Rd": 1.7}, **tight)
    base = e2h.compile(one).simulate(t_end=3.0, t_eval=t, **tight)
    assert np.allclose(res.P["left.p"], ref.P["p"], rtol=1e-8, atol=1e-8)
    assert np.allclose(res.P["right.p"], base.P["p"], rtol=1e-8, atol=1e-8)
    assert not np.allclose(ref.P["p"], base.P["p"], rtol=1e-3)


def test_csv_columns_carry_dotted_names(tmp_path):
    path = tmp_path / "pair.yaml"
    path.write_text(PAIR)
    out = tmp_path / "pair.csv"
    assert simulate_main([str(path), "--t-end", "0.5", "--set", "left.R=2", "-o", str(out)]) == 0
    header = next(csv.reader(io.StringIO(out.read_text())))
    assert {"P[left.p]", "Q[left.Rd]", "V[right.Cw]", "Q[right.Rp]"} <= set(header)


def test_generated_code_builds_and_runs_with_dotted_names(tmp_path):
    net = e2h.load(PAIR)
    written = writer.write_codegen(net, tmp_path / "pair", backend="c")  # builds and loads
    module = writer.import_module(tmp_path / "pair" / "pair_numpy.py", "pair_numpy")
    res = module.simulate(1.0, params={"left.R": 2.0}, t_eval=[0.5, 1.0])
    lib = e2h.compile(net).simulate(t_end=1.0, params={"left.R": 2.0}, t_eval=[0.5, 1.0])
    assert np.allclose(res.P["left.p"], lib.P["left.p"], rtol=1e-7)
    assert written.states == ["left.Cw", "right.Cw"]


def test_c_and_numpy_agree_on_dotted_names():
    # one integrator for both (the default path runs CVODE on C, BDF on numpy)
    a = e2h.compile(PAIR, backend="numpy").simulate(t_end=1.0, params={"right.C": 2.0},
                                                    method="BDF")
    b = e2h.compile(PAIR, backend="c").simulate(t_end=1.0, params={"right.C": 2.0},
                                                method="BDF")
    for name in a.P:
        assert np.array_equal(a.P[name], b.P[name]), name


# --- nested parts, unprefixed instances, includes -------------------------------------

NESTED = """name: nested
parameters: {G: 2.0}
subcircuits:
  cell:
    ports: [a]
    parameters: {R: 1.0, C: 0.5}
    signals: {s: "1 + 0.5*sin(2*pi*t)"}
    elements:
      R1: {type: resistor, nodes: [a, m], R: "R*s + 0.001*P(m)"}
      C1: {type: capacitor, nodes: [m, ground], C: C, p0: 10}
  pair:
    ports: [inlet]
    parameters: {K: 3.0}
    elements:
      Rin: {type: resistor, nodes: [inlet, hub], R: K / 10}
      x: {type: cell, nodes: [hub], parameters: {R: K * 2}}
      y: {type: cell, nodes: [hub]}
elements:
  src: {type: pressure_source, nodes: [root, ground], P: "50 + 10*sin(t)"}
  top: {type: pair, nodes: [root], parameters: {K: G + 1}}
  solo: {type: cell, prefix: "", nodes: [root]}
"""

NESTED_FLAT = """name: nested
parameters:
  G: 2.0
  top.K: G + 1
  top.x.R: top.K * 2
  top.x.C: 0.5
  top.y.R: 1.0
  top.y.C: 0.5
  R: 1.0
  C: 0.5
signals:
  top.x.s: "1 + 0.5*sin(2*pi*t)"
  top.y.s: "1 + 0.5*sin(2*pi*t)"
  s: "1 + 0.5*sin(2*pi*t)"
elements:
  src: {type: pressure_source, nodes: [root, ground], P: "50 + 10*sin(t)"}
  top.Rin: {type: resistor, nodes: [root, top.hub], R: top.K / 10}
  top.x.R1: {type: resistor, nodes: [top.hub, top.x.m], R: "top.x.R*top.x.s + 0.001*P(top.x.m)"}
  top.x.C1: {type: capacitor, nodes: [top.x.m, ground], C: top.x.C, p0: 10}
  top.y.R1: {type: resistor, nodes: [top.hub, top.y.m], R: "top.y.R*top.y.s + 0.001*P(top.y.m)"}
  top.y.C1: {type: capacitor, nodes: [top.y.m, ground], C: top.y.C, p0: 10}
  R1: {type: resistor, nodes: [root, m], R: "R*s + 0.001*P(m)"}
  C1: {type: capacitor, nodes: [m, ground], C: C, p0: 10}
"""


def test_nested_and_unprefixed_instances_flatten_exactly():
    assert_same_program(NESTED, NESTED_FLAT)


def test_an_unprefixed_instance_shares_the_enclosing_parameters():
    text = NESTED.replace("parameters: {G: 2.0}", "parameters: {G: 2.0, C: 0.25}")
    net = e2h.load(text)
    assert "C" in net.parameters and net.parameters["C"].expr.text == "0.25"
    assert net.elements["C1"].fields["C"].text == "C"
    flat = NESTED_FLAT.replace("  G: 2.0\n", "  G: 2.0\n  C: 0.25\n").replace("  C: 0.5\nsignals",
                                                                          "signals")
    assert_same_program(text, flat)


def test_include_paths_are_relative_to_the_including_file(tmp_path):
    (tmp_path / "lib" / "deep").mkdir(parents=True)
    (tmp_path / "lib" / "parts.yaml").write_text("include: [deep/cell.yaml]\n" + WINDKESSEL)
    (tmp_path / "lib" / "deep" / "cell.yaml").write_text(
        NESTED.split("subcircuits:\n", 1)[1].split("  pair:")[0].join(["subcircuits:\n", ""]))
    (tmp_path / "models").mkdir()
    path = tmp_path / "models" / "m.yaml"
    path.write_text(PAIR.replace(WINDKESSEL, "\ninclude: [../lib/parts.yaml]\n")
                    + "  c: {type: cell, nodes: [a]}\n")
    net = e2h.load(str(path))
    assert "c.R1" in net.elements and "left.Rd" in net.elements


def test_shipped_windkessel_pair_matches_its_flat_form():
    flat = """name: windkessel_pair
description: one pulsatile inflow into two three-element Windkessel beds (a part used twice)
period: Tc
parameters:
  HR: 75
  Tc: 60 / HR
  Tej: 0.3
  Qmax: 400
  R_ao: 0.02
  R_left: 2.0
  left.Rp: 0.05
  left.Rd: R_left
  left.C: 1.5
  right.Rp: 0.05
  right.Rd: 1.0
  right.C: 1.0
signals:
  q_in: "where(t % Tc < Tej, Qmax*sin(pi*(t % Tc)/Tej), 0)"
elements:
  inflow: {type: flow_source, nodes: [ground, root], Q: q_in}
  R_ao:   {type: resistor, nodes: [root, aorta], R: R_ao}
""" + flat_beds("aorta", "Rd")
    assert_same_program(circuit("windkessel_pair.yaml"), flat)


# --- random hierarchies --------------------------------------------------------------
# Parts are string templates: {x} is a name of the part's scope. The hierarchical text
# fills them with local names, the flat text with the instance paths, by hand, not by the
# flattener.

LEAVES = {
    "wk": {"parameters": {"R": "1.0", "C": "1.5", "Rp": "0.1 * {R}"}, "signals": {},
           "elements": [("Rp", "resistor", ["inlet", "p"], {"R": "{Rp}"}),
                        ("Cw", "capacitor", ["p", "ground"], {"C": "{C}", "p0": "10"}),
                        ("Rd", "resistor", ["p", "ground"], {"R": "{R} * (1 + 0.001*P({p}))"})]},
    "rc": {"parameters": {"R": "0.5", "C": "2.0"}, "signals": {"s": "1 + 0.1*sin(t)"},
           "elements": [("Rs", "resistor", ["inlet", "m"], {"R": "{R}*{s}"}),
                        ("Cm", "capacitor", ["m", "ground"], {"C": "{C}", "p0": "5"}),
                        ("Rg", "resistor", ["m", "ground"], {"R": "{R} + 1"})]},
}


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


@st.composite
def hierarchies(draw):
    parts = {k: dict(v, instances=[]) for k, v in LEAVES.items()}
    for level in range(draw(st.integers(0, 2))):
        name = f"bed{level}"
        children = draw(st.lists(st.sampled_from(sorted(parts)), min_size=1, max_size=3))
        instances = []
        for i, child in enumerate(children):
            bind = {}
            for pname in draw(st.lists(st.sampled_from(sorted(parts[child]["parameters"])),
                                       unique=True, max_size=2)):
                factor = draw(st.sampled_from(["0.5", "2", "1.25"]))
                bind[pname] = f"{{G}} * {factor}"
            instances.append((f"c{i}", child, bind))
        parts[name] = {"parameters": {"G": f"{1.0 + level}"}, "signals": {},
                       "elements": [("Rin", "resistor", ["inlet", "hub"], {"R": "{G} / 4"})],
                       "instances": instances, "instance_node": "hub"}
    top = draw(st.lists(st.sampled_from(sorted(parts)), min_size=1, max_size=3))
    return parts, [(f"i{k}", child, {}) for k, child in enumerate(top)]


def _fill(template: str, names) -> str:
    return template.format_map(names)


def hierarchical_text(parts, top) -> str:
    subcircuits = {}
    for name, p in parts.items():
        local = {n: n for n in list(p["parameters"]) + list(p["signals"]) + ["p", "m", "hub"]}
        elements = {e: {"type": kind, "nodes": list(nodes),
                        **{f: _fill(v, local) for f, v in fields.items()}}
                    for e, kind, nodes, fields in p["elements"]}
        for iname, child, bind in p["instances"]:
            elements[iname] = {"type": child, "nodes": [p["instance_node"]],
                               "parameters": {k: _fill(v, local) for k, v in bind.items()}}
        subcircuits[name] = {"ports": ["inlet"],
                             "parameters": {k: _fill(v, local) for k, v in p["parameters"].items()},
                             "signals": {k: _fill(v, local) for k, v in p["signals"].items()},
                             "elements": elements}
    elements = {"src": {"type": "pressure_source", "nodes": ["root", "ground"],
                        "P": "60 + 20*sin(2*pi*t)"}}
    for iname, child, _ in top:
        elements[iname] = {"type": child, "nodes": ["root"]}
    doc = {"name": "random", "subcircuits": subcircuits, "elements": elements}
    return yaml.dump(doc, Dumper=_NoAliases, sort_keys=False)


def flat_text(parts, top) -> str:
    params, signals, elements = {}, {}, {}
    elements["src"] = {"type": "pressure_source", "nodes": ["root", "ground"],
                       "P": "60 + 20*sin(2*pi*t)"}

    def expand(name, prefix, inlet, bound):
        p = parts[name]
        names = {n: prefix + n for n in list(p["parameters"]) + list(p["signals"])}
        nodes = {"inlet": inlet, "ground": "ground", "p": prefix + "p", "m": prefix + "m",
                 "hub": prefix + "hub"}
        for k, v in p["parameters"].items():
            params[prefix + k] = bound[k] if k in bound else _fill(v, {**names, **nodes})
        for k, v in p["signals"].items():
            signals[prefix + k] = _fill(v, names)
        for e, kind, enodes, fields in p["elements"]:
            elements[prefix + e] = {"type": kind, "nodes": [nodes[n] for n in enodes],
                                    **{f: _fill(v, {**names, **nodes}) for f, v in fields.items()}}
        for iname, child, bind in p["instances"]:
            expand(child, f"{prefix}{iname}.", nodes[p["instance_node"]],
                   {k: _fill(v, names) for k, v in bind.items()})

    for iname, child, _ in top:
        expand(child, f"{iname}.", "root", {})
    doc = {"name": "random", "parameters": params, "signals": signals, "elements": elements}
    return yaml.dump(doc, Dumper=_NoAliases, sort_keys=False)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hierarchies())
def test_random_hierarchies_flatten_exactly(tree):
    parts, top = tree
    assert_same_program(hierarchical_text(parts, top), flat_text(parts, top))


# --- Eye2Heart as parts ----------------------------------------------------------------

def test_eye2heart_parts_carry_the_model_values():
    """The parts' defaults are the values of the model's table, so that an instance that
    relies on them (the bilateral model's eyes) is the one-eye model's eye."""
    model = e2h.load(circuit("eye2heart.yaml"))
    lib = os.path.join(os.path.dirname(circuit("eye2heart.yaml")), "lib")
    seen = set()
    for fname in ("heart.yaml", "circulation.yaml", "ophthalmic.yaml", "eye.yaml"):
        with open(os.path.join(lib, fname)) as fh:
            for part in yaml.safe_load(fh)["subcircuits"].values():
                for pname, value in part["parameters"].items():
                    assert pname in model.parameters, pname
                    text = model.parameters[pname].expr.text
                    assert str(value) == text or float(value) == float(text), pname
                    seen.add(pname)
    assert seen == set(model.parameters)  # every parameter belongs to exactly one part


def test_eye2heart_keeps_the_model_names():
    net = e2h.load(circuit("eye2heart.yaml"))
    assert {"R_cra1a", "R_crv2b", "LV", "aortic_valve", "C_aorta"} <= set(net.elements)
    assert {"aorta", "a2e2", "e2v1", "cra1", "iop"} <= set(net.nodes)
    assert not any("." in name for name in list(net.elements) + net.nodes + list(net.parameters))


@pytest.fixture(scope="module")
def bilateral():
    return e2h.compile(circuit("eye2heart_bilateral.yaml"), backend="c")


@pytest.fixture(scope="module")
def one_eye():
    return e2h.compile(circuit("eye2heart.yaml"), backend="c")


def test_bilateral_equal_iops_give_identical_eyes(bilateral):
    beat = bilateral.periodic_steady_state(params={"IOP_left": 18, "IOP_right": 18})
    for element in ("R_cra1a", "R_crv2b", "R_ven1", "C_art"):
        left, right = beat.Q[f"left_eye.{element}"], beat.Q[f"right_eye.{element}"]
        assert np.max(np.abs(left - right)) <= 1e-12 * np.max(np.abs(left)) + 1e-15


def test_bilateral_unilateral_iop_follows_the_one_eye_trend(bilateral, one_eye):
    """Scenario A in one eye: raising its IOP from 15 to 30 mmHg changes its CRA and CRV
    flows as it changes the one-eye model's; the other eye moves only as much as the systemic
    pressures it shares do."""
    def mean(beat, name):
        return float(np.mean(beat.Q[name]))

    b15 = bilateral.periodic_steady_state(params={"IOP_left": 15, "IOP_right": 15})
    b30 = bilateral.periodic_steady_state(params={"IOP_left": 30, "IOP_right": 15})
    o15 = one_eye.periodic_steady_state(params={"IOP": 15})
    o30 = one_eye.periodic_steady_state(params={"IOP": 30})
    for seg in ("R_cra1a", "R_crv2b"):
        treated = mean(b30, f"left_eye.{seg}") / mean(b15, f"left_eye.{seg}") - 1
        single = mean(o30, seg) / mean(o15, seg) - 1
        assert single < -0.01  # scenario A: the flow falls with IOP
        assert treated == pytest.approx(single, rel=0.02)
        other = mean(b30, f"right_eye.{seg}") / mean(b15, f"right_eye.{seg}") - 1
        aorta = float(np.mean(b30.P["aorta"]) / np.mean(b15.P["aorta"])) - 1
        assert abs(other) <= 10 * abs(aorta) + 1e-6


# --- errors ------------------------------------------------------------------------------

def _part_file(tmp_path, body: str, top: str) -> str:
    (tmp_path / "lib").mkdir(exist_ok=True)
    (tmp_path / "lib" / "p.yaml").write_text(body)
    path = tmp_path / "m.yaml"
    path.write_text(top)
    return str(path)


def test_an_error_inside_a_part_names_the_part_file_line_and_instance_path(tmp_path):
    body = WINDKESSEL.replace("C: C, p0: 80", "C: C, p0: 80, q0: 1")
    path = _part_file(tmp_path, body, TOP + """include: [lib/p.yaml]
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: q_in}
  left: {type: windkessel, nodes: [in]}
""")
    err = error_of(path)
    lines = body.splitlines()
    line = next(i for i, text in enumerate(lines, 1) if "q0: 1" in text)
    assert err.file == os.path.join(str(tmp_path), "lib", "p.yaml") and err.line == line
    assert err.element == "left.Cw" and "unknown field 'q0'" in str(err)
    assert f"(in left, {path}:" in str(err)


def test_errors_in_nested_parts_name_the_whole_instance_path(tmp_path):
    text = NESTED.replace("C1: {type: capacitor, nodes: [m, ground], C: C, p0: 10}",
                          "C1: {type: capacitor, nodes: [m, ground], C: -C, p0: 10}")
    err = error_of(text)
    assert err.element == "top.x.C1" and "must be positive" in str(err)
    assert "(in top.x, <netlist>:" in str(err) and "< top, <netlist>:" in str(err)


@pytest.mark.parametrize("elements, code, words", [
    ("  a: {type: windkessle, nodes: [in]}", "subcircuit-unknown", "neither an element kind"),
    ("  a: {type: windkessel}", "subcircuit-port-unbound", "bind them"),
    ("  a: {type: windkessel, nodes: {}}", "subcircuit-port-unbound", "'inlet'"),
    ("  a: {type: windkessel, nodes: [in, x]}", "subcircuit-port-twice", "2 nodes for the 1"),
    ("  a: {type: windkessel, nodes: {outlet: in}}", "subcircuit-unknown-name", "no port"),
    ("  a: {type: windkessel, nodes: [in], parameters: {Q: 1}}",
     "subcircuit-unknown-parameter", "has no parameter 'Q'"),
    ("  a: {type: windkessel, nodes: [in], R: 1}", "subcircuit-instance", "unknown key 'R'"),
    ("  a: {type: windkessel, nodes: [in], prefix: x}", "subcircuit-instance", "prefix"),
    ("  a: {type: windkessel, nodes: [in]}\n  a.Rd: {type: resistor, nodes: [in, ground], R: 1}",
     "subcircuit-name-clash", "element 'a.Rd'"),
    ("  a: {type: windkessel, nodes: [in]}\n  Rx: {type: resistor, nodes: [a.p, ground], R: 1}",
     "subcircuit-name-clash", "node 'a.p'"),
    ("  a: {type: windkessel, nodes: [in], prefix: \"\"}\n"
     "  b: {type: windkessel, nodes: [in], prefix: \"\"}", "subcircuit-name-clash", "element 'Rp'"),
    ("  a: {type: windkessel, nodes: [in], prefix: \"\", parameters: {R_left: 2}}",
     "subcircuit-unknown-parameter", "no parameter 'R_left'"),
])
def test_instance_errors_have_stable_codes(elements, code, words):
    text = TOP + WINDKESSEL + "elements:\n  inflow: {type: flow_source, nodes: [ground, in], " \
        "Q: q_in}\n" + elements + "\n"
    err = error_of(text)
    assert code in [i.code for i in err.issues], str(err)
    assert words in str(err)
    assert all(i.line is not None for i in err.issues if i.code == code)


def test_a_parameter_clash_with_the_parent_is_an_error():
    text = PAIR.replace("R_left: 1.2}", "R_left: 1.2, left.C: 2}")
    err = error_of(text)
    assert [i.code for i in err.issues] == ["subcircuit-name-clash"]
    assert "parameter 'left.C'" in str(err)


SELF = "  a:\n    elements: {x: {type: a}}\n"
MUTUAL = "  a:\n    elements: {x: {type: b}}\n  b:\n    elements: {y: {type: a}}\n"
BODY = "\n    elements: {x: {type: resistor, nodes: [n, ground], R: 1}}\n"


@pytest.mark.parametrize("definitions, instance, code", [
    (SELF, "{type: a}", "subcircuit-recursion"),
    (MUTUAL, "{type: a}", "subcircuit-recursion"),
    ("  a:\n    ports: [p, p]" + BODY, "{type: a, nodes: [n, n]}", "subcircuit-port-twice"),
    ("  a:\n    ports: [ground]" + BODY, "{type: a, nodes: [n]}", "subcircuit-definition"),
    ("  resistor:" + BODY, "{type: resistor, nodes: [n, ground], R: 1}", "subcircuit-name-clash"),
    ("  a:" + BODY.replace("R: 1", "R: K"), "{type: a}", "unknown name 'i.K'"),
    ("  a:\n    parameters: {K: 1}" + BODY.replace("R: 1", "R: P(zz) + K"), "{type: a}",
     "subcircuit-unknown-name"),
    ("  a:\n    colour: red" + BODY, "{type: a}", "subcircuit-definition"),
    ("  a:\n    parameters: {sin: 1}" + BODY, "{type: a}", "subcircuit-definition"),
    ("  a:" + BODY.replace("[n, ground]", "[t, ground]"), "{type: a}", "subcircuit-definition"),
    ("  a:" + BODY.replace("[n, ground]", "[a.b, ground]"), "{type: a}", "subcircuit-definition"),
    ("  a:\n    ports: [p]\n", "{type: a, nodes: [n]}", "subcircuit-definition"),
    ("  a:" + BODY + "  a:" + BODY, "{type: a}", None),  # a YAML duplicate key
])
def test_definition_errors_have_stable_codes(definitions, instance, code):
    text = (f"name: d\nsubcircuits:\n{definitions}elements:\n"
            f"  R0: {{type: resistor, nodes: [n, ground], R: 1}}\n  i: {instance}\n")
    err = error_of(text)
    codes = [i.code for i in err.issues]
    if code is None:
        assert "duplicate" in str(err)
        return
    if " " in code:  # reported by the netlist builder, on the flat name
        assert code in str(err) and "(in i, <netlist>:" in str(err)
        return
    assert code in codes, str(err)
    assert err.issues[codes.index(code)].line is not None


def test_an_unknown_name_in_a_part_does_not_reach_the_parent():
    """A part may use only its own names: an unprefixed instance does not see the parent's
    parameter of the same name."""
    text = """name: leak
parameters: {K: 2}
subcircuits:
  a:
    ports: [n]
    elements: {x: {type: resistor, nodes: [n, ground], R: K}}
elements:
  R0: {type: resistor, nodes: [n, ground], R: 1}
  i: {type: a, prefix: "", nodes: [n]}
"""
    err = error_of(text)
    assert [i.code for i in err.issues] == ["subcircuit-unknown-name"]
    assert "unknown name 'K'" in str(err)


def test_bad_includes_are_located(tmp_path):
    err = error_of(_part_file(tmp_path, WINDKESSEL, "name: m\ninclude: [lib/nope.yaml]\n"
                              "elements:\n  R: {type: resistor, nodes: [a, ground], R: 1}\n"))
    assert err.issues[0].code == "subcircuit-include" and err.line == 2
    assert "nope.yaml" in str(err) and "no such file" in str(err)
    err = error_of(_part_file(tmp_path, "subcircuits:\n  w: {elements: [1, 2}\n",
                              "name: m\ninclude: [lib/p.yaml]\n"
                              "elements:\n  R: {type: resistor, nodes: [a, ground], R: 1}\n"))
    assert err.file.endswith(os.path.join("lib", "p.yaml")) and err.line == 2
    err = error_of(_part_file(tmp_path, "name: x\nelements: {}\n", "name: m\ninclude: "
                              "[lib/p.yaml]\nelements:\n  R: {type: resistor, nodes: [a, ground],"
                              " R: 1}\n"))
    assert err.issues[0].code == "subcircuit-include" and "unknown key 'name'" in str(err)


def test_cli_reports_an_error_inside_a_part_without_a_traceback(tmp_path, capsys):
    path = _part_file(tmp_path, WINDKESSEL.replace("R: R}", "R: R + nowhere}"),
                      TOP + "include: [lib/p.yaml]\nelements:\n  inflow: {type: flow_source, "
                      "nodes: [ground, in], Q: q_in}\n  left: {type: windkessel, nodes: [in]}\n")
    assert simulate_main([path, "-o", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "p.yaml" in err and "left.Rd" in err and "Traceback" not in err


def test_nesting_that_multiplies_elements_is_refused_quickly():
    """Ten levels of four instances would make a million elements: refused before the
    builder sees any of them."""
    leaf = "{R: {type: resistor, nodes: [a, ground], R: 1}}"
    parts = [f"  l0:\n    ports: [a]\n    elements: {leaf}\n"]
    for k in range(1, 11):
        inner = ", ".join(f"i{j}: {{type: l{k - 1}, nodes: [a]}}" for j in range(4))
        parts.append(f"  l{k}:\n    ports: [a]\n    elements: {{{inner}}}\n")
    text = "name: big\nsubcircuits:\n" + "".join(parts) + "elements:\n" \
        "  R0: {type: resistor, nodes: [n, ground], R: 1}\n  top: {type: l10, nodes: [n]}\n"
    err = error_of(text)
    assert [i.code for i in err.issues] == ["subcircuit-too-large"]


def test_every_code_is_documented():
    with open(os.path.join(ROOT, "docs", "issue-codes.md")) as fh:
        documented = set(re.findall(r"^\| `([a-z-]+)` \|", fh.read(), re.M))
    assert set(subcircuits.CODES) <= documented
    tested = open(__file__).read()
    assert all(f'"{code}"' in tested for code in subcircuits.CODES)


def test_the_composed_report_is_written(tmp_path):
    from e2h_netlist.studies.eye2heart import composed
    out, figure = tmp_path / "composed.md", tmp_path / "w.png"
    circuits = os.path.dirname(circuit("eye2heart.yaml"))
    assert composed.main(["--circuits", circuits, "-o", str(out), "--figure", str(figure),
                          "--tol", "1e-5"]) == 0
    text = out.read_text()
    assert figure.stat().st_size > 10_000
    for heading in ("Cardiovascular metrics at baseline", "Unilateral glaucoma", "the atria"):
        assert heading in text
    assert text.count("\n| ") >= 13 + 4 + 4 + 2
