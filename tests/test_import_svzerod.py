"""The svZeroDSolver import against svZeroDSolver itself, analytic solutions and its refusals.

Each configuration in tests/svzerod_cases/ is run through svZeroDSolver (the ``svzerod``
package) at three step sizes, each half the last, and through the import (compiled, with
CVODE at rtol 1e-10; bench/svzerod_compare.py measures the default path). svZeroDSolver's remaining error at the finest step is estimated from the three
(generalised-alpha is second order: the differences fall four-fold per halving; where a
switch costs an order two-fold), and our result must lie within twice that estimate (plus
100 × our own rtol of the peak) of its finest run, quantity by quantity, over the last cycle
(the largest difference; for the closed loop with valves its root mean square).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist.errors import NetlistError
from e2h_netlist.importers import import_svzerod
from e2h_netlist.importers.compare import (norm, peak, refined_error_estimate, run_ours,
                                           run_svzerod)

svzerod = pytest.importorskip("svzerod")

HERE = os.path.dirname(__file__)
CASES = os.path.join(HERE, "svzerod_cases")
RTOL = 1e-10


def case(name):
    return os.path.join(CASES, name + ".json")


def table_knots(imp):
    """The times at which a table signal's slope jumps: its knots, repeated by its period."""
    out = [np.zeros(0)]
    for sig in imp.mapping.get("signals", {}).values():
        if isinstance(sig, dict) and "table" in sig:
            ts = np.asarray(sig["table"]["t"], dtype=float)
            if sig.get("periodic"):
                span = ts[-1] - ts[0]
                k = np.arange(0.0, np.ceil((imp.t_end - ts[0]) / span) + 1)
                ts = (ts[None, :] + span * k[:, None]).ravel()
            out.append(ts)
    return np.concatenate(out)


def compare_live(name, levels=(1, 2, 4), atol=1e-12, kind="max", fast=True, knots=False):
    """Our run against svZeroDSolver's finest of ``levels`` (step divisors).

    ``knots``: leave out the samples at a table's knots. A driven element (a capacitor across
    a pressure source, an inductor in series with a flow source) takes its flow (pressure
    across) from the derivative of the source's table, which jumps there: ours is the slope
    of the segment being entered, a fixed-step sample the slope of the step that ends there.
    Every other sample is compared as in every case."""
    path = case(name)
    with open(path) as fh:
        cfg = json.load(fh)
    imp = import_svzerod(path)
    runs = [run_svzerod(cfg, imp, k) for k in levels]
    ref = runs[-1]
    # the compiled CVODE path: the same equations as the default path, fast enough to run
    # the whole of svZeroDSolver's run at rtol 1e-10 in a test
    options = {"backend": "c", "method": "CVODE"} if fast else {}
    ours, _, _, _ = run_ours(imp, ref.t, rtol=RTOL, atol=atol, **options)
    last = ref.t >= imp.t_end - imp.period - 1e-9
    if knots:
        last &= ~np.isclose(ref.t[:, None], table_knots(imp)[None, :], rtol=0,
                            atol=1e-9).any(axis=1)
    checked = 0
    for n in ref.values:
        a, b, c = (r.values[n][last] for r in runs)
        est = refined_error_estimate(a, b, c, kind)
        err = norm(ours[n][last] - c, kind)
        tol = 2.0 * est + 100 * RTOL * peak(c)
        assert err <= tol, (f"{name}: {n} ({imp.names.to_netlist(n)}): |ours - svZeroDSolver| "
                            f"= {err:.3e} > {tol:.3e} (its estimated error {est:.3e}, peak "
                            f"{peak(c):.3e})")
        checked += 1
    assert checked >= 4
    return imp, ours, ref


LIVE = [
    ("steadyFlow_RLC_R", (1, 2, 4)),             # svZeroDSolver's own test cases
    ("steadyFlow_bifurcationR_R1", (1, 2, 4)),
    ("pulsatileFlow_R_RCR", (1, 2, 4)),
    ("pulsatileFlow_R_coronary", (1, 2, 4)),
    ("closed_loop_two_hill", (4, 8, 16)),        # valves: its asymptotic range starts finer
    ("vessel_rcl_rcr", (1, 2, 4)),               # ours, a block or two each
    ("bifurcation_vessel_junction", (1, 2, 4)),
    ("junction_coronary", (1, 2, 4)),
    ("closed_loop_rcr", (1, 2, 4)),
    ("pressure_vessel_crl", (1, 2, 4)),
    ("chamber_tanh_valve", (1, 2, 4)),
    ("chamber_inductor", (1, 2, 4)),
    ("chamber_tanh_implicit", (1, 2, 4)),        # a tanh valve into a compliance-free node
    ("pulsatileFlow_CStenosis_steadyPressure", (1, 2, 4)),  # a stenosis with R = 0
    ("pressure_crl", (1, 2, 4)),                 # a capacitor across a pressure source
    ("flow_inductor", (8, 16, 32)),              # an inductor in series with a flow source:
    # after a knot of its table, svZeroDSolver's generalised-alpha step carries the jump of
    # the flow's slope on for some steps: its asymptotic range starts finer
]
DRIVEN = {"pressure_crl", "flow_inductor"}  # driven by a table: see compare_live's knots


@pytest.mark.parametrize("name,levels", LIVE, ids=[n for n, _ in LIVE])
def test_matches_svzerodsolver(name, levels):
    if name == "closed_loop_two_hill":
        # SI units (volumes ~1e-4 m^3): a smaller atol; and the root mean square over the
        # cycle, since at a sample just after an activation onset or a valve switch its fixed
        # step is first order and locally erratic, which a maximum would single out
        compare_live(name, levels, atol=1e-14, kind="rms")
    elif name in ("steadyFlow_bifurcationR_R1", "pulsatileFlow_CStenosis_steadyPressure"):
        # no state at all (the capacitor is across the pressure source): CVODE has nothing
        # to do
        compare_live(name, levels, fast=False)
    else:
        compare_live(name, levels, knots=name in DRIVEN)


# The contract's elements that the core does not run yet (docs/netlist-format.md): the
# import writes them; these flip to failures-to-fix once the core supports them.
PENDING = [pytest.param(name, marks=pytest.mark.xfail(strict=True, raises=raises,
                                                    reason=reason), id=name)
           for name, raises, reason in [
               ("stenosis_vessel", AssertionError,
                "runs (the stenosis's algebra agrees), but the last of its 4 cycles still "
                "differs by a start-up transient decaying with the RCR's Rd C = 0.75 s: "
                "svZeroDSolver's output at t = 0 has a flow of 3.36 where its table has 1 "
                "(its initial state is not the import's)"),
           ]]


@pytest.mark.parametrize("name", PENDING)
def test_pending_core_support(name):
    compare_live(name)


def test_stenosis_written_as_the_contract_has_it():
    imp = import_svzerod(case("stenosis_vessel"))
    el = imp.mapping["elements"]["v0_R"]
    assert el["type"] == "stenosis" and el["nodes"] == ["INFLOW__v0", "v0__c"]
    assert imp.mapping["parameters"][el["S"]] == 20.0
    assert imp.mapping["parameters"][el["R"]] == 100.0


def test_tanh_valve_law_as_a_pressure_dependent_resistance():
    imp = import_svzerod(case("chamber_tanh_implicit"))
    R = imp.mapping["elements"]["aortic"]["R"]
    assert R == ("0.5*(aortic_Rmax + aortic_Rmin) + 0.5*(aortic_Rmax - aortic_Rmin)*"
                 "tanh(aortic_Steepness*(P(aortic__vessel) - P(ventricle)))")


def test_steady_initialisation_tends_to_the_operating_point():
    """steadyFlow_RLC_R: Q = 5, R = 100 (vessel) and 100 (outlet), Pd = 100. svZeroDSolver's
    31 damped steps bring the capacitor after the vessel's resistance close to 600 and the
    inductor to 5 (not exactly: 3.1 s of its fastest modes); the run then holds them."""
    imp = import_svzerod(case("steadyFlow_RLC_R"))
    els = imp.mapping["elements"]
    assert els["branch0_seg0_C"]["p0"] == pytest.approx(600.0, rel=1e-6)
    assert els["branch0_seg0_L"]["q0"] == pytest.approx(5.0, rel=1e-6)
    res = e2h.compile(imp.netlist).simulate(t_end=5.0, t_eval=[4.0, 5.0])
    names = imp.names
    assert np.allclose(names.values(res, "pressure:INFLOW:branch0_seg0"), 1100.0, rtol=1e-9)
    assert np.allclose(names.values(res, "pressure:branch0_seg0:OUT"), 600.0, rtol=1e-9)


def test_steady_initial_with_a_tabulated_inflow_uses_the_sample_mean():
    """svZeroDSolver's steady value of a table is the mean of its samples (not of the
    interpolant): vessel_rcl_rcr's seven samples average 23.5/7. With the vessel's C and L
    made small, its steady iteration reaches the operating point."""
    with open(case("vessel_rcl_rcr")) as fh:
        cfg = json.load(fh)
    cfg["vessels"][0]["zero_d_element_values"].update(C=1e-7, L=1e-3)
    imp = import_svzerod(cfg)
    q = 23.5 / 7
    els = imp.mapping["elements"]
    assert els["v0_L"]["q0"] == pytest.approx(q, rel=1e-9)
    # RCR: Pd + Rd*q at its capacitor; the vessel's capacitor adds Rp*q
    assert els["OUT_C"]["p0"] == pytest.approx(500 + 1500 * q, rel=1e-9)
    assert els["v0_C"]["p0"] == pytest.approx(500 + 1700 * q, rel=1e-9)


def test_resistive_junction_against_its_steady_solution():
    """resistive_junction (svZeroDSolver 3.2 crashes on it, so the check is analytic): two
    constant inflows 2 and 3 through R = 10, 20 into the centre, R = 30 to an outlet
    resistance 100 at Pd = 50: P_c = 50 + 5*(30 + 100) and each inlet R*Q above it."""
    cfg = {"simulation_parameters": {"number_of_cardiac_cycles": 1,
                                     "number_of_time_pts_per_cardiac_cycle": 11},
           "boundary_conditions": [
               {"bc_name": "A", "bc_type": "FLOW", "bc_values": {"Q": [2.0, 2.0], "t": [0, 1]}},
               {"bc_name": "B", "bc_type": "FLOW", "bc_values": {"Q": [3.0, 3.0], "t": [0, 1]}},
               {"bc_name": "OUT", "bc_type": "RESISTANCE", "bc_values": {"R": 100.0, "Pd": 50.0}}],
           "junctions": [{"junction_name": "J", "junction_type": "resistive_junction",
                          "inlet_blocks": ["A", "B"], "outlet_blocks": ["OUT"],
                          "junction_values": {"R": [10.0, 20.0, 30.0]}}]}
    imp = import_svzerod(cfg)
    res = e2h.compile(imp.netlist).simulate(t_end=1.0, t_eval=[0.0, 1.0])
    pc = 50 + 5 * (30 + 100)
    n = imp.names
    assert np.allclose(n.values(res, "pressure:A:J"), pc + 10 * 2, rtol=1e-10)
    assert np.allclose(n.values(res, "pressure:B:J"), pc + 20 * 3, rtol=1e-10)
    assert np.allclose(n.values(res, "pressure:J:OUT"), 50 + 5 * 100, rtol=1e-10)
    assert np.allclose(n.values(res, "flow:J:OUT"), 5.0, rtol=1e-10)


def test_table_not_starting_at_zero_keeps_svzerodsolver_semantics():
    """fmod(t, T) with T = t[-1] - t[0]; before t[0] the first segment is extrapolated."""
    imp = import_svzerod(case("pressure_vessel_crl"))
    sig = imp.mapping["signals"]["PIN_P"]["table"]
    # t = [0.1, 0.3, 0.5, 0.8, 1.1], P = [1200, 1400, 1100, 900, 1200]: period 1
    assert sig["t"] == [0.0, 0.1, 0.3, 0.5, 0.8, 1.0]
    assert sig["value"][0] == pytest.approx(1100.0)   # extrapolated from (0.1, 1200), (0.3, 1400)
    assert sig["value"][-1] == pytest.approx(1100.0)  # 900 + 300*(0.2/0.3)


def test_name_map_both_ways():
    imp = import_svzerod(case("bifurcation_vessel_junction"))
    names = imp.names
    assert names.to_netlist("pressure:INFLOW:v0") == "P[INFLOW__v0]"
    assert names.to_netlist("flow:INFLOW:v0") == "Q[v0_R]"
    assert names.to_netlist("flow:J0:v1") == "Q[v1_R]"
    assert names.to_netlist("pressure:J0:v1") == "P[J0__v1]"  # after the junction's L
    assert names.to_netlist("pressure:v0:J0") == "P[J0]"
    assert names.to_netlist("pressure_c:OUT1") == "P[OUT1__c]"
    assert names.to_svzerod("Q[v1_R]") == ["flow:J0:v1"]
    assert names.to_svzerod("P[INFLOW__v0]") == ["pressure:INFLOW:v0"]
    for svz in names:  # every one of ours that is a single name maps back to it
        ours = names.entry(svz).netlist_name
        if ours is not None:
            assert svz in names.to_svzerod(ours)
    # a flow that no one element carries is a signed sum: v0's outflow is its R's minus C's
    assert names.to_netlist("flow:v0:J0") == "Q[v0_R] - Q[v0_C]"


def test_frame_has_svzerodsolver_column_names():
    imp = import_svzerod(case("steadyFlow_bifurcationR_R1"))
    res = e2h.compile(imp.netlist).simulate(t_end=1.0, t_eval=[0.0, 1.0])
    frame = imp.names.frame(res)
    assert list(frame.columns)[0] == "time"
    assert np.allclose(frame["flow:J0:branch1_seg0"], 2.5, rtol=1e-10)
    assert np.allclose(frame["pressure:branch0_seg0:J0"], 600.0, rtol=1e-10)


def test_units_mmhg_converts_and_maps_back():
    cgs = import_svzerod(case("vessel_rcl_rcr"))
    mm = import_svzerod(case("vessel_rcl_rcr"), units="mmHg")
    dyn_per_mmhg = 133.322387415 * 10  # Pa -> dyn/cm^2
    p = cgs.mapping["parameters"]
    q = mm.mapping["parameters"]
    assert q["v0_R_poiseuille"] == pytest.approx(p["v0_R_poiseuille"] / dyn_per_mmhg, rel=1e-9)
    assert q["v0_C"] == pytest.approx(p["v0_C"] * dyn_per_mmhg, rel=1e-9)
    assert q["OUT_Pd"] == pytest.approx(p["OUT_Pd"] / dyn_per_mmhg, rel=1e-9)
    t = np.linspace(3.0, 4.0, 11)
    a = e2h.compile(cgs.netlist).simulate(t_end=4.0, t_eval=t, rtol=1e-10, atol=1e-12)
    b = e2h.compile(mm.netlist).simulate(t_end=4.0, t_eval=t, rtol=1e-10, atol=1e-14)
    for n in ("pressure:INFLOW:v0", "flow:v0:OUT", "pressure_c:OUT"):
        x, y = cgs.names.values(a, n), mm.names.values(b, n)
        assert np.allclose(x, y, rtol=1e-7), n


@pytest.mark.parametrize("mutate,expected", [
    (lambda c: c["vessels"][0].update(zero_d_element_type="BloodVesselRC"),
     "block 'v0' (BloodVesselRC): block type 'BloodVesselRC' is not supported"),
    (lambda c: c["boundary_conditions"][1].update(bc_type="SimplifiedRCR"),
     "block 'OUT' (SimplifiedRCR): block type 'SimplifiedRCR' is not supported"),
    (lambda c: c["boundary_conditions"][1].update(bc_type="ClosedLoopCoronaryLeft"),
     "block 'OUT' (ClosedLoopCoronaryLeft): block type 'ClosedLoopCoronaryLeft' is not "
     "supported: its intramyocardial pressure is the left ventricle's"),
    (lambda c: c["vessels"][0]["zero_d_element_values"].update(R_poiseuille=[1.0, 2.0]),
     "block 'v0' (BloodVessel): 'R_poiseuille' varies in time"),
    (lambda c: c["vessels"][0]["zero_d_element_values"].update(foo=1.0),
     "block 'v0' (BloodVessel): unknown or unsupported value 'foo'"),
    (lambda c: c["simulation_parameters"].update(use_cycle_to_cycle_error=True),
     "simulation parameter 'use_cycle_to_cycle_error' is not supported"),
    (lambda c: c.update(closed_loop_blocks=[{"name": "CLH",
                                             "closed_loop_type": "ClosedLoopHeartAndPulmonary"}]),
     "closed-loop block 'CLH' (ClosedLoopHeartAndPulmonary) is not supported"),
    (lambda c: c["vessels"][0]["boundary_conditions"].update(outlet="NOPE"),
     "connected to 'NOPE', which no block is named"),
])
def test_unsupported_is_one_clear_error(mutate, expected):
    with open(case("vessel_rcl_rcr")) as fh:
        cfg = json.load(fh)
    mutate(cfg)
    with pytest.raises(NetlistError) as info:
        import_svzerod(cfg)
    assert expected in str(info.value)


def test_steady_initial_with_a_chamber_is_refused():
    with open(case("chamber_inductor")) as fh:
        cfg = json.load(fh)
    cfg["simulation_parameters"]["steady_initial"] = True
    with pytest.raises(NetlistError, match="steady_initial .* with a chamber is not supported"):
        import_svzerod(cfg)


def test_cli_writes_a_netlist_and_the_names(tmp_path):
    out, names = tmp_path / "rcr.yaml", tmp_path / "names.csv"
    cmd = [sys.executable, "-m", "e2h_netlist.importers.cli", "svzerod",
           case("pulsatileFlow_R_RCR"), "-o", str(out), "--names", str(names)]
    run = subprocess.run(cmd, capture_output=True, text=True,
                         cwd=os.path.dirname(HERE))
    assert run.returncode == 0, run.stderr
    net = e2h.load(str(out))
    assert set(net.elements) == {"INFLOW", "branch0_seg0_R", "OUT_Rp", "OUT_C", "OUT_Rd"}
    rows = names.read_text().splitlines()
    assert rows[0] == "svzerod,netlist"
    assert "flow:branch0_seg0:OUT,Q[OUT_Rp]" in rows
    mm = tmp_path / "rcr_mmhg.yaml"
    run = subprocess.run(cmd[:5] + ["-o", str(mm), "--units", "mmHg"], capture_output=True,
                         text=True, cwd=os.path.dirname(HERE))
    assert run.returncode == 0, run.stderr
    a, b = e2h.load(str(out)), e2h.load(str(mm))
    assert "mmHg, ml, s" in b.description
    ra, rb = a.resolve_parameters(), b.resolve_parameters()
    assert rb["OUT_Rd"] == pytest.approx(ra["OUT_Rd"] / 1333.22387415, rel=1e-9)


def test_cli_error_is_one_message(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"simulation_parameters": {"number_of_cardiac_cycles": 1,
                                                         "number_of_time_pts_per_cardiac_cycle": 2},
                               "boundary_conditions": [{"bc_name": "X", "bc_type": "WEIRD",
                                                        "bc_values": {}}],
                               "vessels": [{"vessel_name": "v", "vessel_id": 0,
                                            "zero_d_element_type": "BloodVessel",
                                            "zero_d_element_values": {"R_poiseuille": 1.0},
                                            "boundary_conditions": {"inlet": "X",
                                                                    "outlet": "X"}}]}))
    cmd = [sys.executable, "-m", "e2h_netlist.importers.cli", "svzerod", str(bad)]
    run = subprocess.run(cmd, capture_output=True, text=True, cwd=os.path.dirname(HERE))
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    assert "block 'X' (WEIRD): block type 'WEIRD' is not supported" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_steady_initial_state_matches_svzerodsolvers_own():
    """svZeroDSolver's output at t = 0 is the state its steady initialisation reached: the
    differential variables (capacitor pressures, inductor flows) must be ours. Here that
    iteration is far from converged (vessel capacitors behind the outlets' resistances), so
    only the same iteration gives the same numbers."""
    path = case("bifurcation_vessel_junction")
    with open(path) as fh:
        cfg = json.load(fh)
    imp = import_svzerod(path)
    run = run_svzerod(cfg, imp)
    assert run.t[0] == 0.0
    els = imp.mapping["elements"]
    checks = {"pressure_c:OUT1": els["OUT1_C"]["p0"], "pressure_c:OUT2": els["OUT2_C"]["p0"],
              "flow:J0:v1": els["J0_L0"]["q0"], "flow:J0:v2": els["J0_L1"]["q0"]}
    for name, ours in checks.items():
        assert run.values[name][0] == pytest.approx(ours, rel=1e-9), name
