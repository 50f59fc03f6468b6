"""Units: a netlist's unit system, parameters with units, and the dimension of every field.

The references are independent of pint: the conversion factors are written out here from
their definitions (1 mmHg = 133.322387415 Pa = 1333.22387415 dyn/cm^2, 1 ml = 1 cm^3), and
the netlists "converted by hand" are plain netlists without any unit.
"""
from __future__ import annotations

import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import analysis, equations, units
from e2h_netlist import expressions as ex
from e2h_netlist.elements import ELEMENT_KINDS

MMHG = 1333.22387415  # dyn/cm^2 in one mmHg, by the definition of the mmHg
ROOT = Path(__file__).resolve().parents[1]

# A heart chamber filling through an inductor and a resistor, ejecting through a valve into
# a windkessel driven by a sinusoidal inflow: every kind of field with a dimension.
NETLIST = """
name: {name}
{units}
period: Tc
parameters:
  HR: {HR}
  Tc: 1/HR
  Tej: {Tej}
  Qmax: {Qmax}
  Rp: {Rp}
  Rd: {Rd}
  C: {C}
  L: {L}
  Rv: {Rv}
  Emax: {Emax}
  Emin: {Emin}
  V0: {V0}
  Pv: {Pv}
signals:
  act: "sin(pi*t/Tc)**2"
  q_in: "Qmax*sin(pi*t/Tej)**2"
elements:
  inflow: {{type: flow_source, nodes: [ground, art], Q: q_in}}
  Rp:     {{type: resistor, nodes: [art, p], R: Rp}}
  Cw:     {{type: capacitor, nodes: [p, ground], C: C, p0: {p0}}}
  Rd:     {{type: resistor, nodes: [p, ven], R: Rd}}
  venous: {{type: pressure_source, nodes: [ven, ground], P: Pv}}
  Lf:     {{type: inductor, nodes: [ven, fill], L: L, q0: {q0}}}
  Rf:     {{type: resistor, nodes: [fill, ch], R: Rp}}
  heart:  {{type: chamber, nodes: [ch, ground], E: "Emin + (Emax - Emin)*act", V0: V0,
           v0: {v0}}}
  out:    {{type: valve, nodes: [ch, art], R: Rv}}
"""

# the values in mmHg, ml and s
MMHG_VALUES = dict(HR=1.25, Tej=0.3, Qmax=50.0, Rp=0.05, Rd=1.1, C=1.5, L=0.0005, Rv=0.05,
                   Emax=1.0, Emin=0.06, V0=10.0, Pv=10.0, p0=80.0, q0=1.0, v0=120.0)
# the same, written in other units (with the factor that takes each to mmHg/ml/s)
WITH_UNITS = dict(HR=(75.0, "1/min"), Tej=(300.0, "ms"), Qmax=(3.0, "L/min"),
                  Rp=(0.05 * MMHG, "dyn*s/cm**5"), Rd=(1.1 * MMHG, "dyn*s/cm^5"),
                  C=(1.5 / MMHG, "cm**5/dyn"), L=(0.0005 * MMHG, "dyn*s**2/cm**5"),
                  Rv=(0.05 * 0.133322387415, "kPa*s/ml"), Emax=(1.0 * MMHG, "barye/cm**3"),
                  Emin=(0.06 * MMHG, "dyn/cm**5"), V0=(0.01, "L"), Pv=(10.0 * MMHG, "dyn/cm^2"))


def netlist(name: str, units_line: str, values: dict, fields: dict) -> str:
    return NETLIST.format(name=name, units=units_line, **values, **fields)


def entry(value: float, unit: str) -> str:
    return f"{{value: {value!r}, unit: '{unit}'}}"


def cgs_by_hand() -> dict:
    """MMHG_VALUES in dyn/cm^2, cm^3 and s, converted here without pint."""
    p = MMHG
    v = MMHG_VALUES
    return dict(HR=v["HR"], Tej=v["Tej"], Qmax=v["Qmax"], Rp=v["Rp"] * p, Rd=v["Rd"] * p,
                C=v["C"] / p, L=v["L"] * p, Rv=v["Rv"] * p, Emax=v["Emax"] * p,
                Emin=v["Emin"] * p, V0=v["V0"], Pv=v["Pv"] * p, p0=v["p0"] * p, q0=v["q0"],
                v0=v["v0"])


def run(text: str, **options):
    model = e2h.compile(e2h.load(text), backend="numpy")
    t = np.linspace(0.0, 1.6, 81)
    return model, model.simulate(t_end=1.6, t_eval=t, rtol=1e-9, atol=1e-12, **options)


def assert_close(a, b, rel=1e-12, scale=1.0):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float) * scale
    assert np.max(np.abs(a - b)) <= rel * max(np.max(np.abs(b)), 1e-300), \
        np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_parameters_with_units_convert_to_the_netlist_system():
    """Parameters written in CGS and other units, in a mmHg/ml/s netlist, equal the same
    netlist written by hand in mmHg/ml/s: parameters and the whole run."""
    fields = dict(p0=80.0, q0=1.0, v0=120.0)
    declared = {k: entry(*WITH_UNITS[k]) for k in WITH_UNITS}
    a = netlist("declared", "units: {pressure: mmHg, volume: ml, time: s}", declared, fields)
    plain = {k: MMHG_VALUES[k] for k in WITH_UNITS}
    b = netlist("by_hand", "", plain, fields)
    na, nb = e2h.load(a), e2h.load(b)
    assert na.units == {"pressure": "mmHg", "volume": "ml", "time": "s"}
    assert nb.units is None
    va, vb = na.resolve_parameters(), nb.resolve_parameters()
    for k in vb:
        assert va[k] == pytest.approx(vb[k], rel=1e-14), k
    _, ra = run(a)
    _, rb = run(b)
    for what in ("P", "Q", "V"):
        for name in getattr(rb, what):
            assert_close(getattr(ra, what)[name], getattr(rb, what)[name])


def test_a_cgs_netlist_gives_the_mmhg_results():
    """A netlist in svZeroDSolver's CGS system (its values in mmHg and ml, declared) and the
    same netlist converted by hand to CGS agree to 1e-12; and both, converted back, are the
    mmHg netlist's results: pressures / 1333.22387415, flows and volumes as they are."""
    fields_mmhg = dict(p0=entry(80.0, "mmHg"), q0=entry(1.0, "ml/s"), v0=entry(120.0, "ml"))
    declared = {k: entry(*WITH_UNITS[k]) for k in WITH_UNITS}
    cgs = "units: {pressure: dyn/cm**2, volume: cm**3, time: s}"
    # element fields take numbers in the netlist's units: the initial values as parameters
    text = netlist("cgs", cgs, declared, dict(p0="p0", q0="q0", v0="v0"))
    text = text.replace("  Pv:", "  p0: {p0}\n  q0: {q0}\n  v0: {v0}\n  Pv:".format(**fields_mmhg))
    by_hand = cgs_by_hand()
    plain = netlist("cgs_by_hand", "", {k: by_hand[k] for k in WITH_UNITS},
                    {k: by_hand[k] for k in ("p0", "q0", "v0")})
    mmhg = netlist("mmhg", "", {k: MMHG_VALUES[k] for k in WITH_UNITS},
                   {k: MMHG_VALUES[k] for k in ("p0", "q0", "v0")})
    _, rc = run(text)
    _, rh = run(plain)
    for what in ("P", "Q", "V"):
        for name in getattr(rh, what):
            assert_close(getattr(rc, what)[name], getattr(rh, what)[name])
    # the mmHg netlist: the same trajectory in other units (a pure rescaling of the pressure
    # states, which the integrator's relative error test does not see: atol is far below
    # rtol times every state, so it takes the same steps)
    _, rm = run(mmhg)
    for node in rm.P:
        assert_close(rc.P[node], rm.P[node], scale=MMHG)
    for what in ("Q", "V"):
        for name in getattr(rm, what):
            assert_close(getattr(rc, what)[name], getattr(rm, what)[name])


def test_a_derived_parameter_with_units():
    """Tc = 1/HR with HR in 1/min is a time in s; a unit on an expression checks it."""
    base = """
name: derived
units: {{pressure: mmHg, volume: ml, time: s}}
period: Tc
parameters:
  HR: {{value: 72, unit: 1/min}}
  Tc: {Tc}
  tau: {{value: 1.5, unit: s}}
  C: {{value: 1.2, unit: ml/mmHg}}
  Rd: {{value: "tau / C", unit: "mmHg*s/ml"}}
elements:
  inflow: {{type: flow_source, nodes: [ground, p], Q: 5}}
  Cw: {{type: capacitor, nodes: [p, ground], C: C, p0: 80}}
  Rd: {{type: resistor, nodes: [p, ground], R: Rd}}
"""
    for tc in ("1/HR", '{value: "1/HR", unit: min}'):
        net = e2h.load(base.format(Tc=tc))
        values = net.resolve_parameters()
        assert values["HR"] == pytest.approx(72 / 60, rel=1e-15)
        assert values["Tc"] == pytest.approx(60 / 72, rel=1e-15)
        assert net.period_value(values) == pytest.approx(60 / 72, rel=1e-15)
        assert values["Rd"] == pytest.approx(1.5 / 1.2, rel=1e-15)
        # overriding HR (in the netlist's units, 1/s) recomputes Tc
        assert net.resolve_parameters({"HR": 2.0})["Tc"] == 0.5
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(base.format(Tc='{value: "1/HR", unit: ml}'))
    (issue,) = info.value.issues
    assert issue.code == "wrong-dimension" and issue.element == "Tc"
    assert "volume" in issue.message and "time" in issue.message


def test_a_run_of_a_derived_unit_parameter_matches_its_analytic_solution():
    """A capacitor discharging through Rd = tau/C (units on both): p = p0 exp(-t/tau)."""
    text = """
name: discharge
units: {pressure: dyn/cm**2, volume: cm**3, time: s}
parameters:
  tau: {value: 1500, unit: ms}
  C: {value: 1.2, unit: ml/mmHg}
  Rd: "tau / C"
  p_start: {value: 80, unit: mmHg}
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: C, p0: p_start}
  Rd: {type: resistor, nodes: [p, ground], R: Rd}
"""
    model = e2h.compile(e2h.load(text), backend="numpy")
    t = np.linspace(0, 3, 31)
    res = model.simulate(t_end=3.0, t_eval=t, rtol=1e-11, atol=1e-9)
    assert np.allclose(res.P["p"], 80 * MMHG * np.exp(-t / 1.5), rtol=1e-8, atol=0)
    assert np.allclose(res.V["Cw"], 1.2 * 80 * np.exp(-t / 1.5), rtol=1e-8, atol=0)


@pytest.mark.parametrize("field, value, need", [
    ("R", entry(1.0, "ml/mmHg"), "pressure*time/volume"),
    ("C", entry(1.0, "mmHg*s/ml"), "volume/pressure"),
    ("p0", entry(1.0, "ml"), "pressure"),
    ("L", entry(1.0, "mmHg*s/ml"), "pressure*time**2/volume"),
    ("q0", entry(1.0, "ml"), "volume/time"),
    ("E", entry(1.0, "mmHg"), "pressure/volume"),
    ("U", entry(1.0, "ml"), "pressure"),
    ("V0", entry(1.0, "mmHg"), "volume"),
    ("v0", entry(1.0, "ml/s"), "volume"),
    ("Rv", entry(1.0, "s"), "pressure*time/volume"),
    ("Rclosed", entry(1.0, "s"), "pressure*time/volume"),
    ("Q", entry(1.0, "ml"), "volume/time"),
    ("P", entry(1.0, "s"), "pressure"),
])
def test_each_field_refuses_a_wrong_dimension(field, value, need):
    """Every field of every kind: one located, coded error naming the parameter and both
    dimensions."""
    text = f"""
name: fields
units: {{pressure: mmHg, volume: ml, time: s}}
parameters:
  X: {value}
elements:
  src: {{type: pressure_source, nodes: [s, ground], P: {"X" if field == "P" else 8}}}
  Lf: {{type: inductor, nodes: [s, a], L: {"X" if field == "L" else 0.01},
       q0: {"X" if field == "q0" else 0}}}
  Rf: {{type: resistor, nodes: [a, ch], R: {"X" if field == "R" else 0.05}}}
  heart: {{type: chamber, nodes: [ch, ground], E: {"X" if field == "E" else 2},
          U: {"X" if field == "U" else 0}, V0: {"X" if field == "V0" else 10},
          v0: {"X" if field == "v0" else 100}}}
  out: {{type: valve, nodes: [ch, p], R: {"X" if field == "Rv" else 0.01},
        R_closed: {"X" if field == "Rclosed" else 1e6}}}
  Cw: {{type: capacitor, nodes: [p, ground], C: {"X" if field == "C" else 1.5},
       p0: {"X" if field == "p0" else 80}}}
  pump: {{type: flow_source, nodes: [p, ground], Q: {"X" if field == "Q" else 1}}}
"""
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(text)
    (issue,) = info.value.issues
    assert issue.code == "wrong-dimension"
    assert issue.field == {"Rv": "R", "Rclosed": "R_closed"}.get(field, field)
    assert issue.line is not None and "'X'" in issue.message
    assert need in issue.message
    assert str(units.unit_dimension(value.split("'")[1])) in issue.message


@pytest.mark.parametrize("expression, why", [
    ("Rp + T", "'+' needs one dimension"),
    ("where(t < Rp, Rp, 0)", "'<' needs one dimension"),
    ("max(Rp, T)", "max() needs one dimension"),
    ("Rp*exp(T)", "exp() needs a dimensionless argument"),
    ("Rp**T", "an exponent must be dimensionless"),
    ("Rp**(T/T)", "needs a constant exponent"),
    ("laplace_tube(T, 1, 1, 1)", "laplace_tube() needs a pressure as argument 1"),
])
def test_expressions_whose_dimensions_do_not_fit(expression, why):
    text = f"""
name: inconsistent
units: {{pressure: mmHg, volume: ml, time: s}}
parameters:
  Rp: {{value: 0.05, unit: mmHg*s/ml}}
  T: {{value: 1, unit: s}}
elements:
  inflow: {{type: flow_source, nodes: [ground, p], Q: 5}}
  Rd: {{type: resistor, nodes: [p, ground], R: "{expression}"}}  # line 9
  Cw: {{type: capacitor, nodes: [p, ground], C: 1.5}}
"""
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(text)
    (issue,) = info.value.issues
    assert issue.code == "inconsistent-dimensions", issue
    assert (issue.element, issue.field, issue.line) == ("Rd", "R", 9)
    assert why in issue.message


def test_dimensions_propagate_through_expressions():
    d = {"Rp": units.unit_dimension("mmHg*s/ml"), "C": units.unit_dimension("ml/mmHg"),
         "k": None}

    def dim(text):
        return units.dimension_of(ex.parse(text), d.get)

    assert dim("Rp*C") == units.TIME
    assert dim("2*Rp + Rp") == units.parse_dimension("pressure*time/volume")
    assert dim("sqrt(P(a) - P(b))") == units.PRESSURE ** units.Fraction(1, 2)
    assert dim("Rp**2") == units.parse_dimension("pressure**2*time**2/volume**2")
    assert dim("laplace_tube(P(a) - 5, 1/Rp, P(b), 1)") == dim("Rp")
    assert dim("abs(t - Rp*C)") == units.TIME
    assert dim("k*Rp") is None  # a parameter without a unit: unknown, taken as it is
    assert dim("k + Rp") == dim("Rp")
    assert dim("80") is units.NUMBER and dim("5*sin(t/(Rp*C))") is units.NUMBER
    assert dim("t % (Rp*C)") == units.TIME


def test_every_field_of_every_kind_declares_a_dimension():
    for kind in ELEMENT_KINDS.values():
        for name, spec in kind.fields.items():
            assert spec.dimension is not None, (kind.type, name)
            assert isinstance(units.parse_dimension(spec.dimension), units.Dimension)


def test_the_flow_law_example_of_an_orifice_checks():
    """sqrt takes the square root of a dimension: CQ*sqrt(dp) is a flow."""
    text = """
name: orifice
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  CQ: {value: 1.0, unit: "ml/s/mmHg**0.5"}
elements:
  src: {type: pressure_source, nodes: [tank0, ground], P: 10}
  R0: {type: resistor, nodes: [tank0, tank], R: 0.1}
  Ct: {type: capacitor, nodes: [tank, ground], C: 1.0, p0: 10}
  out: {type: orifice, nodes: [tank, c2], CQ: CQ}
  C2: {type: capacitor, nodes: [c2, ground], C: 1.0}
"""
    e2h.load(text)
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(text.replace("ml/s/mmHg**0.5", "ml/s/mmHg"))
    assert info.value.issues[0].code == "wrong-dimension"


def test_units_parse_like_pint():
    system = units.UnitSystem.of({"pressure": "dyn/cm^2", "volume": "cm**3"})
    assert system.as_dict() == {"pressure": "dyn/cm^2", "volume": "cm**3", "time": "s"}
    value, d = system.convert(1.0, "mmHg")
    assert value == pytest.approx(MMHG, rel=1e-15) and d == units.PRESSURE
    value, d = system.convert(1.0, "mmHg*s/ml")
    assert value == pytest.approx(MMHG, rel=1e-15) and str(d) == "pressure*time/volume"
    assert units.UnitSystem.of({}).convert(2.0, "L/min")[0] == pytest.approx(2000 / 60)
    for bad in ("K", "mmHg*A", "", "furlongs_per_fortnight**(", {"a": 1}):
        with pytest.raises(units.UnitError):
            units.unit_dimension(bad)


def test_a_netlist_without_units_does_not_import_pint():
    code = ("import sys, e2h_netlist as e2h; e2h.compile(e2h.load('circuits/windkessel3.yaml'), "
            "backend='numpy'); print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_parameters_without_a_unit_are_taken_as_they_are():
    text = """
name: mixed
units: {pressure: dyn/cm**2, volume: ml, time: s}
parameters:
  Rd: 1000.0
  C: {value: 1.0, unit: ml/mmHg}
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: 5}
  Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 80}
  Rd: {type: resistor, nodes: [p, ground], R: Rd}
"""
    values = e2h.load(text).resolve_parameters()
    assert values["Rd"] == 1000.0
    assert values["C"] == pytest.approx(1 / MMHG, rel=1e-14)


def test_a_unit_without_a_unit_system_is_in_the_convention():
    """Without ``units:``, a parameter's unit converts to mmHg, ml and s."""
    text = """
name: convention
parameters:
  Rd: {value: 1333.22387415, unit: dyn*s/cm**5}
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: 5}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.0}
  Rd: {type: resistor, nodes: [p, ground], R: Rd}
"""
    net = e2h.load(text)
    assert net.units == units.CONVENTION
    assert math.isclose(net.resolve_parameters()["Rd"], 1.0, rel_tol=1e-15)


@pytest.mark.parametrize("circuit", ["windkessel3", "closed_loop_heart", "rc_ladder"])
def test_declaring_the_convention_changes_no_equation(circuit):
    """A shipped circuit with `units:` declared passes every dimension check and derives the
    very same equations as without."""
    text = (ROOT / "circuits" / f"{circuit}.yaml").read_text()
    plain = e2h.load(text)
    with_units = e2h.load("units: {pressure: mmHg, volume: ml, time: s}\n" + text)
    assert with_units.units == units.CONVENTION and plain.units is None
    a = equations.derive(analysis.analyse(plain))
    b = equations.derive(analysis.analyse(with_units))
    assert a.assignments == b.assignments and a.rhs == b.rhs and a.jacobian == b.jacobian


def test_units_pass_through_subcircuits():
    """A part's parameters with units (a number, an expression of the part's parameters) and
    an instance's binding: renamed by the flattening, converted by the loader."""
    text = """
name: parts
units: {pressure: dyn/cm**2, volume: cm**3, time: s}
subcircuits:
  wk:
    ports: [inlet]
    parameters:
      R: {value: 1.0, unit: mmHg*s/ml}
      C: {value: 1.5, unit: ml/mmHg}
      R2: {value: "2*R", unit: mmHg*s/ml}
    elements:
      Cw: {type: capacitor, nodes: [inlet, ground], C: C, p0: 80}
      Rd: {type: resistor, nodes: [inlet, ground], R: R2}
parameters:
  Rl: {value: 3, unit: mmHg*s/ml}
elements:
  inflow: {type: flow_source, nodes: [ground, a], Q: 5}
  left: {type: wk, nodes: [a], parameters: {R: Rl}}
  right: {type: wk, nodes: [a], parameters: {C: {value: 2.0, unit: ml/mmHg}}}
"""
    values = e2h.load(text).resolve_parameters()
    assert values["left.R2"] == pytest.approx(2 * 3 * MMHG, rel=1e-14)
    assert values["right.R2"] == pytest.approx(2 * MMHG, rel=1e-14)
    assert values["left.C"] == pytest.approx(1.5 / MMHG, rel=1e-14)
    assert values["right.C"] == pytest.approx(2.0 / MMHG, rel=1e-14)
    with pytest.raises(e2h.NetlistError) as info:
        e2h.load(text.replace("C: {value: 2.0, unit: ml/mmHg}", "C: {value: 2.0, unit: ml}"))
    # all problems at once: the two beds' capacitors in parallel are also a pressure loop
    assert [i.code for i in info.value.issues] == ["wrong-dimension", "pressure-loop"]
    issue = info.value.issues[0]
    assert issue.code == "wrong-dimension" and issue.element == "right.Cw"
