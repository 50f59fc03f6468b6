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
from e2h_netlist.importers.compare import (norm, peak, refined_error_estimate, restart_config,
                                           run_ours, run_svzerod)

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


# the heart block's valves: svZeroDSolver's flow variable, the pressures up and down
HEART_VALVES = {"Q_RA:CLH": ("pressure:J_heart_inlet:CLH", "P_RV:CLH"),
                "Q_RV:CLH": ("P_RV:CLH", "P_pul:CLH"),
                "Q_LA:CLH": ("P_LA:CLH", "P_LV:CLH"),
                "Q_LV:CLH": ("P_LV:CLH", "pressure:CLH:J_heart_outlet")}


def passed_flows(run, valves):
    """The flow each of svZeroDSolver's inertial valves passes, v Q with its own rule (v = 0
    where P_up <= P_down and Q <= 0, ClosedLoopHeartPulmonary::get_valve_positions): while
    closed its output holds whatever its last Newton update left in Q (measured: about -0.83
    over a whole closed phase at one step, 3e-12 at a quarter of it, 4e-4 at an eighth),
    which no equation of its reads (every one takes v Q)."""
    for q, (up, down) in valves.items():
        closed = (run.values[up] <= run.values[down]) & (run.values[q] <= 0)
        run.values[q] = np.where(closed, 0.0, run.values[q])


def compare_live(name, levels=(1, 2, 4), atol=1e-12, kind="max", fast=True, knots=False,
                 restart=0, valves=None, skip=0, mutate=None):
    """Our run against svZeroDSolver's finest of ``levels`` (step divisors).

    ``knots``: leave out the samples at a table's knots. A driven element (a capacitor across
    a pressure source, an inductor in series with a flow source) takes its flow (pressure
    across) from the derivative of the source's table, which jumps there: ours is the slope
    of the segment being entered, a fixed-step sample the slope of the step that ends there.
    Every other sample is compared as in every case.

    ``restart``: start our run this many periods in, from svZeroDSolver's finest state there
    (``compare.restart_config``), past svZeroDSolver's start-up where a stenosis makes it
    jump (docs/svzerod-import.md, "svZeroDSolver's start-up").

    ``mutate``: a function that changes the configuration (a dict) before both runs."""
    path = case(name)
    with open(path) as fh:
        cfg = json.load(fh)
    if mutate:
        mutate(cfg)
    imp = import_svzerod(cfg if mutate else path)
    if restart:  # its state at the restart is needed: every cycle's output
        cfg["simulation_parameters"]["output_all_cycles"] = True
    runs = [run_svzerod(cfg, imp, k) for k in levels]
    for run in runs if valves else ():
        passed_flows(run, valves)
    ref = runs[-1]
    start = restart * (imp.simulation["points_per_cycle"] - 1)
    ours_imp = import_svzerod(restart_config(cfg, ref, start)) if restart else imp
    # the compiled CVODE path: the default path's backend and method, fast enough to run
    # the whole of svZeroDSolver's run at rtol 1e-10 in a test
    options = {"backend": "c", "method": "CVODE"} if fast else {}
    t = ref.t[start:] - (ref.t[start] if restart else 0.0)  # ours starts at 0
    ours, _, _, _ = run_ours(ours_imp, t, rtol=RTOL, atol=atol, **options)
    last = ref.t[start:] >= imp.t_end - imp.period - 1e-9
    last[np.flatnonzero(last)[:skip]] = False
    if knots:
        last &= ~np.isclose(ref.t[start:, None], table_knots(imp)[None, :], rtol=0,
                            atol=1e-9).any(axis=1)
    checked = 0
    for n in ref.values:
        a, b, c = (r.values[n][start:][last] for r in runs)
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
    ("chamber_inductor_exponential", (4, 8, 16)),  # the pressure between its inductor and
    # the aortic valve (L/Rmax far below a step once the valve shuts) converges four-fold per
    # halving only from step / 4 on (at 1, 2, 4 its differences are 8.8, then 7.3)
    ("chamber_tanh_implicit", (1, 2, 4)),        # a tanh valve into a compliance-free node
    ("pulsatileFlow_CStenosis_steadyPressure", (1, 2, 4)),  # a stenosis with R = 0
    ("pressure_crl", (1, 2, 4)),                 # a capacitor across a pressure source
    ("vessel_rc", (4, 8, 16)),                   # BloodVesselRC, flow-law resistors; its
    # vessel's L-C ringing after the table's knots puts svZeroDSolver's asymptotic range finer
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


# Full runs that do not agree, and why: these flip to failures to look at once they do.
PENDING = [pytest.param(name, marks=pytest.mark.xfail(strict=True, raises=raises,
                                                    reason=reason), id=name)
           for name, raises, reason in [
               ("stenosis_vessel", AssertionError,
                "svZeroDSolver's start-up: its inflow starts at the steady mean of its table "
                "(3.36) and relaxes to the table's 1 over its first steps (generalised-alpha "
                "on an algebraic variable, the error times -0.5 per step); its vessel's "
                "capacitor integrates C d/dt[P_in - (R + S|Q|)Q] by the chain rule at the "
                "step's alpha point, exact for the linear part, not for S|Q|Q across that "
                "jump, so the capacitor's pressure jumps by about 115 whatever the step, a "
                "transient that decays with Rd C = 0.75 s: compared from after it below"),
           ]]


@pytest.mark.parametrize("name", PENDING)
def test_pending_full_run(name):
    compare_live(name)


def test_patient_model_from_the_vascular_model_repository():
    """0104_0001, svZeroDSolver's copy of a Vascular Model Repository patient model: 18
    vessels, every one with a stenosis coefficient, 13 junctions (implicit clusters), a
    measured inflow of 250 samples, five RCR outlets, 9 cycles; on CVODE (the default path),
    compared over its last cycle as every case. Its stenoses make svZeroDSolver's start-up
    jump (as in stenosis_vessel), a trace of which its outlets' time constants (Rd C up to
    1.9 s) carry to the last cycle at every step size (its runs stop converging there, below
    2e-5 of a flow's peak): our run starts from its state one period in."""
    imp, ours, ref = compare_live("vmr_0104_0001", levels=(8, 16, 32), restart=1)
    assert len(imp.mapping["elements"]) == 70
    assert sum(el["type"] == "stenosis" for el in imp.mapping["elements"].values()) == 18
    assert len(ref.values) > 60


def test_stenosis_vessel_from_after_svzerodsolvers_startup():
    """stenosis_vessel compared from t = 1 period on: our run starts from svZeroDSolver's
    state there (its finest run's), past its start-up (test_pending_full_run), and is
    compared over its last cycle with the same tolerance as every case."""
    imp, ours, ref = compare_live("stenosis_vessel", restart=1)
    assert len(ref.values) == 5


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


def test_result_answers_to_svzerodsolvers_names():
    """res.svzerod(name): the result of a model compiled from the import's netlist knows
    svZeroDSolver's names (the import records them on the netlist); here the analytic
    split of steadyFlow_bifurcationR_R1 (5 in, two equal branches, 100 at the outlets)."""
    imp = import_svzerod(case("steadyFlow_bifurcationR_R1"))
    res = e2h.compile(imp.netlist).simulate(t_end=1.0, t_eval=[0.0, 1.0])
    assert np.allclose(res.svzerod("flow:J0:branch1_seg0"), 2.5, rtol=1e-10)
    assert np.allclose(res.svzerod("flow:INFLOW:branch0_seg0"), 5.0, rtol=1e-10)
    assert np.allclose(res.svzerod("pressure:branch0_seg0:J0"), 600.0, rtol=1e-10)
    assert np.array_equal(res.svzerod("pressure:branch0_seg0:J0"),
                          imp.names.values(res, "pressure:branch0_seg0:J0"))
    with pytest.raises(NetlistError, match="'flow:NOPE:X' is not a result name"):
        res.svzerod("flow:NOPE:X")
    # converted units: the names convert back
    mm = import_svzerod(case("steadyFlow_bifurcationR_R1"), units="mmHg")
    res = e2h.compile(mm.netlist).simulate(t_end=1.0, t_eval=[0.0, 1.0])
    assert np.allclose(res.svzerod("pressure:branch0_seg0:J0"), 600.0, rtol=1e-9)
    assert np.allclose(res.P["J0"], 600.0 / 1333.22387415, rtol=1e-9)


def test_result_of_a_netlist_not_imported_has_no_svzerodsolver_names():
    imp = import_svzerod(case("steadyFlow_bifurcationR_R1"))
    res = e2h.compile(e2h.load(imp.yaml())).simulate(t_end=1.0, t_eval=[0.0, 1.0])
    with pytest.raises(NetlistError, match="not imported from svzerod"):
        res.svzerod("flow:J0:branch1_seg0")


def test_coronary_volume_im_is_the_change_of_its_capacitors_volume():
    """svZeroDSolver's volume_im of a CORONARY: Cim's volume less its volume at t = 0
    (compared live in pulsatileFlow_R_coronary and junction_coronary); at t = 0 it is 0."""
    imp = import_svzerod(case("pulsatileFlow_R_coronary"))
    res = e2h.compile(imp.netlist).simulate(t_end=0.5, t_eval=[0.0, 0.5])
    v = res.svzerod("volume_im:OUT")
    assert v[0] == pytest.approx(0.0, abs=1e-15)
    assert v[1] == pytest.approx(res.V["OUT_Cc"][1] - res.V["OUT_Cc"][0], rel=1e-12)


def test_coronary_from_a_given_initial_state_matches_svzerodsolver():
    """A CORONARY without steady_initial, from a given state that is not its operating
    point: svZeroDSolver offsets its intramyocardial pressure by P_Cim_0 - Pim_0 of that
    state, P_Cim_0 = P_in - (Ra1 + Ra2) Q_in (a given state's time derivatives are 0) and
    Pim_0 = Pim(0), here 100 (the table made to differ from its sample mean, 260, and from
    0). Measured with each of those instead of Pim(0) the pressures differ from
    svZeroDSolver's by 5.9 and 3.6 where its estimated error is 0.04, without the offset by
    66; with it they agree within that estimate, volume_im (given 0.3) included."""
    def mutate(cfg):
        cfg["simulation_parameters"].update(steady_initial=False, number_of_cardiac_cycles=2)
        cfg["initial_condition"] = {"pressure_all": 3000.0, "flow_all": 2.0,
                                    "volume_im:COR": 0.3, "pressure:v2:COR": 5000.0,
                                    "flow:v2:COR": 4.0}
        bc = next(b for b in cfg["boundary_conditions"] if b["bc_name"] == "COR")
        bc["bc_values"]["Pim"] = [100.0, 300.0, 600.0, 200.0, 100.0]
    imp, ours, ref = compare_live("junction_coronary", mutate=mutate)
    assert ours["volume_im:COR"][0] == pytest.approx(0.3, rel=1e-12)
    assert ref.values["volume_im:COR"][0] == pytest.approx(0.3, rel=1e-12)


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
     "block 'v0' (BloodVesselRC): unknown or unsupported value 'R_poiseuille'"),
    (lambda c: c["boundary_conditions"][1].update(bc_type="SimplifiedRCR"),
     "block 'OUT' (SimplifiedRCR): block type 'SimplifiedRCR' is not supported: "
     "svZeroDSolver 3.2 names it"),
    (lambda c: c["boundary_conditions"][1].update(
        bc_type="ClosedLoopCoronaryLeft",
        bc_values={"Ra": 1.0, "Ram": 1.0, "Rv": 1.0, "Ca": 1.0, "Cim": 1.0}),
     "block 'OUT' (ClosedLoopCoronaryLeft): it reads a ventricle of a "
     "ClosedLoopHeartAndPulmonary block, and the configuration has none"),
    (lambda c: c["vessels"][0]["zero_d_element_values"].update(R_poiseuille=[1.0, 2.0]),
     "block 'v0' (BloodVessel): 'R_poiseuille' varies in time"),
    (lambda c: c["vessels"][0]["zero_d_element_values"].update(foo=1.0),
     "block 'v0' (BloodVessel): unknown or unsupported value 'foo'"),
    (lambda c: c["simulation_parameters"].update(coupled_simulation=True),
     "simulation parameter 'coupled_simulation' is not supported"),
    (lambda c: c.update(closed_loop_blocks=[{"name": "CLH",
                                             "closed_loop_type": "ClosedLoopHeartAndPulmonary"}]),
     "closed_loop_blocks[0]: needs outlet_blocks, a list of block names"),
    (lambda c: c.update(closed_loop_blocks=[{"closed_loop_type": "ClosedLoopHeart"}]),
     "closed_loop_blocks[0]: closed_loop_type 'ClosedLoopHeart' is not supported"),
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


def test_heart_block_loses_volume_as_svzerodsolvers_law_does():
    """ClosedLoopHeartAndPulmonary (svZeroDSolver's closedLoopHeart_singleVessel): its
    equations, read from ClosedLoopHeartPulmonary.cpp, fill the left atrium with the right
    ventricle's outflow Q_RV while the pulmonary compliance drains through Rpd: the total
    volume of its compartments changes. Checked on svZeroDSolver's own run (the atrium's
    volume rate is Q_RV - Q_LA, not the pulmonary flow (P_pul - P_LA)/Rpd - Q_LA; the total
    moves by tens of ml), and on the import's: its netlist's own compartments conserve the
    blood (it is a circuit), the volume it reports as V_LA:CLH (its left atrium's plus the
    pulmonary compliance's) gives svZeroDSolver's moving total, to 1e-6 of it."""
    with open(case("closedLoopHeart_singleVessel")) as fh:
        cfg = json.load(fh)
    sp = cfg["simulation_parameters"]
    sp.update(number_of_cardiac_cycles=1, number_of_time_pts_per_cardiac_cycle=20001,
              output_all_cycles=True, output_variable_based=True)
    solver = svzerod.Solver(cfg)
    solver.run()
    t = np.asarray(solver.get_times())

    def get(name):
        return np.asarray(solver.get_single_result(name), dtype=float)

    p = cfg["closed_loop_blocks"][0]["parameters"]
    rcr = cfg["boundary_conditions"][0]["bc_values"]

    def svz_total(value):
        return (value("V_RA:CLH") + value("V_RV:CLH") + value("V_LA:CLH") + value("V_LV:CLH")
                + p["Cp"] * value("P_pul:CLH") + p["Cpa"] * value("pressure:CLH:J_heart_outlet")
                + rcr["C"] * value("P_c:RCR_aorta"))

    total = svz_total(get)
    assert np.ptp(total) > 20.0  # ml, in a model holding about 280
    rate = np.gradient(get("V_LA:CLH"), t)[100:-100]
    q_rv = (get("Q_RV:CLH") - get("Q_LA:CLH"))[100:-100]
    q_pul = ((get("P_pul:CLH") - get("P_LA:CLH")) / p["Rpd"] - get("Q_LA:CLH"))[100:-100]
    assert np.max(np.abs(rate - q_rv)) < 0.02 * np.max(np.abs(rate)) < np.max(np.abs(rate - q_pul))

    imp = import_svzerod(cfg)
    res = e2h.compile(imp.netlist).simulate(t_end=imp.t_end, t_eval=t, rtol=1e-10, atol=1e-12)
    ours = svz_total(lambda n: imp.names.values(res, n))
    assert np.max(np.abs(ours - total)) < 1e-3 * np.ptp(total)  # svZeroDSolver's own step
    held = sum(res.V[n] for n in res.V)  # every chamber's and capacitor's volume
    assert np.ptp(held) < 1e-6 * np.max(held)
    assert np.allclose(ours - held, p["Cp"] * res.P["CLH__P_pul"], rtol=1e-9)


def test_closed_loop_heart_single_vessel_matches_svzerodsolver():
    """svZeroDSolver's closedLoopHeart_singleVessel (10 cycles): every result, its valve
    flows as the flows they pass. At its own step and twice and four times finer its runs
    are not yet in their asymptotic range (the aortic pressure's differences fall 3.5-fold
    and ours lies 1.5 times beyond its estimate); at 4, 8, 16 times finer they are."""
    compare_live("closedLoopHeart_singleVessel", (4, 8, 16), valves=HEART_VALVES)


def test_closed_loop_heart_with_coronaries_matches_svzerodsolver():
    """svZeroDSolver's closedLoopHeart_withCoronaries: the heart block, two ClosedLoopRCRs and
    a left and a right ClosedLoopCoronary whose intramyocardial pressures follow the
    ventricles' (iml P_LV, imr P_RV), one cycle from its given state. That state gives the
    volumes, P_pul and (as 0) the flows, and leaves the algebraic unknowns at 0, which
    svZeroDSolver outputs at t = 0 (P_LV = 0 where its ventricle's law gives 22.4) and then
    relaxes by -(1 - alpha_f)/alpha_f = -0.5 a step (docs/svzerod-import.md,
    "svZeroDSolver's start-up"): the comparison starts at its 8th output sample, 32 steps
    into its coarsest run (0.5**32 = 2e-10 of that start left)."""
    imp, ours, ref = compare_live("closedLoopHeart_withCoronaries", (4, 8, 16),
                                  valves=HEART_VALVES, skip=8)
    assert imp.mapping["elements"]["LCA_Pim"]["P"] == "CLH_iml*P(CLH__P_LV)"
    assert imp.mapping["elements"]["RCA_Pim"]["P"] == "CLH_imr*P(CLH__P_RV)"
    assert len(ref.values) == 44


def test_exponential_chamber_law_and_its_refusals():
    """ChamberElastanceInductorExponential: the chamber's law is its exponential one, and a
    value of ChamberElastanceInductor's that it has not (svZeroDSolver refuses it too), or a
    missing one, is one error naming the block."""
    with open(case("chamber_inductor_exponential")) as fh:
        cfg = json.load(fh)
    imp = import_svzerod(cfg)
    (el,) = [e for e in imp.mapping["elements"].values() if e["type"] == "exponential_chamber"]
    assert el["Kv"] == "ventricle_Kxv" and el["V0"] == "ventricle_Vaso"
    assert el["E"] == "ventricle_act*ventricle_Emax"
    assert el["Kp"] == "(1 - ventricle_act)*ventricle_Kxp"
    for mutate, expected in (
            (lambda v: v.update(Emin=0.06), "unknown or unsupported value 'Emin'"),
            (lambda v: v.pop("Kxv"), "missing value 'Kxv'")):
        bad = json.loads(json.dumps(cfg))
        mutate(bad["chambers"][0]["values"])
        with pytest.raises(NetlistError) as info:
            import_svzerod(bad)
        assert "block 'ventricle' (ChamberElastanceInductorExponential)" in str(info.value)
        assert expected in str(info.value)


@pytest.mark.parametrize("name,block", [("chamber_sphere", "ventricle"),
                                        ("chamber_inductor_exponential", "ventricle"),
                                        ("closedLoopHeart_singleVessel", "CLH")])
def test_steady_initial_with_a_sphere_exponential_chamber_or_heart_is_refused(name, block):
    with open(case(name)) as fh:
        cfg = json.load(fh)
    cfg["simulation_parameters"]["steady_initial"] = True
    with pytest.raises(NetlistError, match=f"{block}.*steady_initial .* is not supported with "
                                           "this block"):
        import_svzerod(cfg)


def steady_on(cfg):
    cfg["simulation_parameters"]["steady_initial"] = True


STEADY_CHAMBERS = ["chamber_inductor", "chamber_tanh_valve", "closed_loop_two_hill"]


@pytest.mark.parametrize("name", STEADY_CHAMBERS)
def test_steady_initial_with_chambers_matches_svzerodsolvers_own(name):
    """With steady_initial svZeroDSolver's steady phase runs the chambers' activation, each
    step's E(t) and V0(t) at its alpha_f point (i + alpha_f) T/10: its output at t = 0 holds
    the chambers' volumes (and the inductor's flow) the import's repetition reaches (measured
    to 3e-13 relative; E held at t = 0 instead gives chamber_inductor's Vc 191.99, not
    189.68)."""
    with open(case(name)) as fh:
        cfg = json.load(fh)
    steady_on(cfg)
    cfg["simulation_parameters"]["output_all_cycles"] = True  # its output from t = 0
    imp = import_svzerod(cfg)
    run = run_svzerod(cfg, imp)
    assert run.t[0] == 0.0
    els = imp.mapping["elements"]
    checks = {n: els[imp.names.to_netlist(n).split("[")[1].rstrip("]")]["v0"]
              for n in run.values if n.startswith("Vc:")}
    if name == "chamber_inductor":
        checks["flow:ventricle:aortic"] = els["ventricle_L"]["q0"]
    assert len(checks) >= 1
    for n, ours in checks.items():
        assert run.values[n][0] == pytest.approx(ours, rel=1e-9), n


@pytest.mark.parametrize("name", STEADY_CHAMBERS[:2])
def test_steady_initial_with_chambers_runs_as_svzerodsolver(name):
    """The whole run from that steady start, compared live as above (the closed loop is
    left to the test above: svZeroDSolver's first step after its steady phase jumps, its
    algebraic state being the steady phase's at 3.07 periods, by a first-order amount that a
    closed loop's volume keeps: Vc:RA 1.1e-8 after one step at 1/4 of its step, 1.4e-9 at
    1/32, and still 1e-11 in the third cycle)."""
    compare_live(name, mutate=steady_on)


def test_steady_initial_that_svzerodsolver_cannot_solve_is_refused():
    """chamber_tanh_implicit with steady_initial: svZeroDSolver's own steady Newton iteration
    stops (\"Maximum number of non-linear iterations reached\"); the import's stops too."""
    with open(case("chamber_tanh_implicit")) as fh:
        cfg = json.load(fh)
    steady_on(cfg)
    with pytest.raises(RuntimeError, match="non-linear iterations"):
        svzerod.Solver(cfg).run()
    with pytest.raises(NetlistError, match="steady initialisation does not converge"):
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


def test_simplified_rcr_is_refused_as_svzerodsolver_refuses_it():
    """SimplifiedRCR appears in svZeroDSolver 3.2 only as a name an external coupling may
    connect to: svZeroDSolver itself stops on it, so there is no law to translate."""
    with open(case("vessel_rcl_rcr")) as fh:
        cfg = json.load(fh)
    cfg.pop("_origin")
    cfg["boundary_conditions"][1]["bc_type"] = "SimplifiedRCR"
    with pytest.raises(Exception, match="Invalid block type SimplifiedRCR"):
        svzerod.Solver(cfg)
    with pytest.raises(NetlistError, match="no law of its to translate"):
        import_svzerod(cfg)


def test_vessel_rc_keeps_the_flow_and_its_law():
    """BloodVesselRC: Q_in = Q_out exactly, and Cp dP_in/dt + (P_in - P_out)/Rpd = Q_in on
    our own run (its capacitor's flow is Cp dP_in/dt: the capacitor holds the inlet's
    pressure), with the flow Cp dP_in/dt given back at the outlet."""
    imp = import_svzerod(case("vessel_rc"))
    res = e2h.compile(imp.netlist).simulate(t_end=2.0, t_eval=np.linspace(1.0, 2.0, 201),
                                            rtol=1e-10, atol=1e-12)
    n = imp.names
    q_in, q_out = n.values(res, "flow:J0:pul"), n.values(res, "flow:pul:OUT")
    p_in, p_out = n.values(res, "pressure:J0:pul"), n.values(res, "pressure:pul:OUT")
    assert np.allclose(q_in, q_out, rtol=0, atol=1e-9 * np.max(np.abs(q_in)))
    assert np.allclose(res.P["pul__m"], p_in, rtol=1e-9)
    rpd = imp.mapping["parameters"]["pul_Rpd"]
    assert np.allclose(res.Q["pul_C"] + (p_in - p_out) / rpd, q_in, rtol=0,
                       atol=1e-7 * np.max(np.abs(q_in)))


def test_vessel_rc_behind_a_pressure_inlet_is_refused():
    with open(case("vessel_rc")) as fh:
        cfg = json.load(fh)
    cfg["boundary_conditions"][0] = {"bc_name": "INFLOW", "bc_type": "PRESSURE",
                                     "bc_values": {"P": [1000.0, 1000.0], "t": [0.0, 1.0]}}
    cfg["vessels"] = cfg["vessels"][1:]
    cfg["vessels"][0]["boundary_conditions"]["inlet"] = "INFLOW"
    cfg.pop("junctions")
    with pytest.raises(NetlistError, match=r"block 'pul' \(BloodVesselRC\): its inlet is a "
                                           "PRESSURE boundary condition"):
        import_svzerod(cfg)


def test_cycle_error_with_rcr_outlets_runs_svzerodsolvers_number_of_cycles():
    """svZeroDSolver's pulsatileFlow_bifurcationR_RCR_cycle_error: with an RCR outlet its
    cycle-to-cycle error option decides the number of cycles before the run, ceil(-max(Rd C)
    / T ln(1 %)) = 33 (the case's own description says so), instead of the 3 it asks for;
    the import runs as many, and the whole comparison holds over the last of them."""
    imp = import_svzerod(case("pulsatileFlow_bifurcationR_RCR_cycle_error"))
    assert imp.simulation["cycles"] == 33 and imp.t_end == pytest.approx(33.0)
    assert "; 33 cycles of 5 points" in imp.mapping["description"]
    imp, ours, ref = compare_live("pulsatileFlow_bifurcationR_RCR_cycle_error", (16, 32, 64))
    assert len(ref.t) == 33 * 4 + 1 and ref.t[-1] == pytest.approx(33.0)


def compare_cycles(name, levels=(1, 2, 4), cfg=None):
    """svZeroDSolver's stopping rule without an RCR outlet, ours (``run_cycles``) against its
    own at three step sizes: the same number of cycles in every run, and the last cycle
    compared as in ``compare_live``."""
    if cfg is None:
        with open(case(name)) as fh:
            cfg = json.load(fh)
    imp = import_svzerod(cfg)
    assert imp.simulation["cycle_rule"] == "caps"
    runs = [run_svzerod(cfg, imp, k) for k in levels]
    model = e2h.compile(imp.netlist, backend="c")
    ours = imp.run_cycles(model, rtol=RTOL, atol=1e-12, method="CVODE")
    pts = imp.simulation["points_per_cycle"]
    for r in runs:  # its extra cycles' times restart at each cycle: the same times mod T
        assert len(r.t) == len(ours.t) == ours.cycles * (pts - 1) + 1
        shift = (ours.t - r.t) / imp.period
        assert np.allclose(shift, np.round(shift), rtol=0, atol=1e-9)
    assert max(ours.errors.values()) <= imp.simulation["cycle_error"]
    checked = 0
    for n in runs[-1].values:
        a, b, c = (r.values[n][-pts:] for r in runs)
        est = refined_error_estimate(a, b, c)
        err = norm(ours.values[n][-pts:] - c)
        tol = 2.0 * est + 100 * RTOL * peak(c)
        assert err <= tol, f"{name}: {n}: {err:.3e} > {tol:.3e} (its estimate {est:.3e})"
        checked += 1
    assert checked >= 4
    return imp, ours


def test_cycle_error_without_rcr_stops_where_svzerodsolver_stops():
    """No RCR outlet: svZeroDSolver runs its 3 cycles, then one more at a time until the
    means over the last two cycles at the vessel's cap (its outlet node: 3.2 marks a vessel
    with both boundary conditions as an outlet) change by at most 0.5 %: 8 more here, in
    every run of its and in ours (the change after 10 cycles is 0.52 %, after 11 0.32 %)."""
    imp, ours = compare_cycles("cycle_error_caps")
    assert (ours.cycles, ours.extra) == (11, 8)
    assert set(ours.errors) == {"flow:v0:OUT", "pressure:v0:OUT"}


def test_svzerodsolvers_coronary_cycle_error_case():
    """svZeroDSolver's pulsatileFlow_R_coronary_cycle_error, unchanged: 20 cycles and then
    11 more by its stopping rule (its own message), compared live as above. A CORONARY
    without steady_initial: its intramyocardial offset P_Cim_0 - Pim_0 taken from the given
    (here empty, all-zero) initial state, -1000 (docs/svzerod-import.md, "Initial state")."""
    imp, ours = compare_cycles("pulsatileFlow_R_coronary_cycle_error")
    assert ours.cycles == 31


@pytest.mark.parametrize("mutate,expected", [
    (lambda sp: sp.update(number_of_cardiac_cycles=1),
     "use_cycle_to_cycle_error needs number_of_cardiac_cycles of at least 2"),
    (lambda sp: sp.update(sim_cycle_to_cycle_percent_error=0.0),
     "sim_cycle_to_cycle_percent_error must be a number between 0 and 100"),
    (lambda sp: sp.update(use_cycle_to_cycle_error="yes"),
     "use_cycle_to_cycle_error must be true or false"),
    (lambda sp: sp.update(number_of_cardiac_cycles=2, output_all_cycles=False),
     "appends one stray sample"),
])
def test_cycle_error_options_refused_by_name(mutate, expected):
    with open(case("cycle_error_caps")) as fh:
        cfg = json.load(fh)
    mutate(cfg["simulation_parameters"])
    with pytest.raises(NetlistError, match=expected):
        import_svzerod(cfg)


# svZeroDSolver's tests/cases/pulsatileFlow_R_RCR_<suffix>.json: the blocks of
# pulsatileFlow_R_RCR (stored in svzerod_cases/, the same inflow table, vessel and RCR in
# each), with these simulation_parameters, which only choose what its output holds
_RCR_RUN = {"number_of_cardiac_cycles": 10, "number_of_time_pts_per_cardiac_cycle": 201}
RCR_OUTPUT_CASES = {
    "mean": dict(_RCR_RUN, output_all_cycles=True, output_mean_only=True),
    "mean_derivative": dict(_RCR_RUN, output_all_cycles=True, output_mean_only=True,
                            output_derivative=True),
    "mean_derivative_variable": dict(_RCR_RUN, output_all_cycles=True, output_mean_only=True,
                                     output_derivative=True, output_variable_based=True),
    "mean_variable": dict(_RCR_RUN, output_all_cycles=True, output_mean_only=True,
                          output_variable_based=True),
    "variable": dict(_RCR_RUN, output_all_cycles=True),
    "derivative": dict(_RCR_RUN, output_derivative=True),
    "derivative_variable": dict(_RCR_RUN, absolute_tolerance=1e-9, output_derivative=True,
                                output_variable_based=True, rho_infty=0.0),
    # ours: the output interval, with and without every cycle
    "interval": dict(_RCR_RUN, output_interval=7),
    "interval_all_cycles": dict(_RCR_RUN, output_interval=7, output_all_cycles=True),
}


@pytest.mark.parametrize("suffix", list(RCR_OUTPUT_CASES))
def test_output_options_give_svzerodsolvers_output_table(suffix):
    """Each output option of svZeroDSolver 3.2 on its pulsatileFlow_R_RCR cases: the import's
    output_frame has svZeroDSolver's rows, names, times and columns (its get_full_result),
    and its values agree with svZeroDSolver's refined runs within its own error estimate
    (on the last cycle's rows; a mean-only row: the mean over the output times). Its
    time-derivative columns are refused by name."""
    with open(case("pulsatileFlow_R_RCR")) as fh:
        cfg = json.load(fh)
    cfg.pop("_origin")
    cfg["simulation_parameters"] = dict(RCR_OUTPUT_CASES[suffix])
    imp = import_svzerod(cfg)
    solver = svzerod.Solver(cfg)
    solver.run()
    theirs = solver.get_full_result()
    t = imp.output_times()
    assert len(t) == len(solver.get_times())
    res = e2h.compile(imp.netlist, backend="c").simulate(t_end=imp.t_end, t_eval=t, rtol=RTOL,
                                                         atol=1e-12, method="CVODE")
    derivative = imp.simulation["output_derivative"]
    if derivative:
        with pytest.raises(NetlistError, match="output_derivative: svZeroDSolver's time-"):
            imp.output_frame(res)
        imp.simulation["output_derivative"] = False
    ours = imp.output_frame(res)
    kept = [c for c in theirs.columns if c != "ydot" and not c.startswith("d_")]
    assert list(ours.columns) == kept and (len(kept) < len(theirs.columns)) == derivative
    assert sorted(ours["name"]) == sorted(theirs["name"])
    key = ["name", "time"]
    merged = ours.merge(theirs[kept], on=key, suffixes=("", "_svz")) if not \
        imp.simulation["output_mean_only"] else ours.merge(theirs[kept], on="name",
                                                           suffixes=("", "_svz"))
    assert len(merged) == len(ours) == len(theirs)
    # values: against svZeroDSolver at two and four times its step, at the output times
    runs = [run_svzerod(cfg, imp, k) for k in (1, 2, 4)]
    frames = []
    for r in runs:  # (run_svzerod outputs every step: those at the output times kept)
        keep = np.isclose(r.t[:, None], t[None, :], rtol=0, atol=1e-9).any(axis=1)
        r.t, r.values = r.t[keep], {n: v[keep] for n, v in r.values.items()}
        assert np.allclose(r.t, t, rtol=0, atol=1e-9)
        frames.append(imp.output_frame(r))
    last = None if imp.simulation["output_mean_only"] else \
        np.asarray(ours["time"]) >= (ours["time"].max() - imp.period + 1e-9)
    for col in kept[2:]:
        a, b, c = (np.asarray(f[col], dtype=float) for f in frames)
        x = np.asarray(ours[col], dtype=float)
        if last is not None:
            a, b, c, x = a[last], b[last], c[last], x[last]
        est = refined_error_estimate(a, b, c)
        err = norm(x - c)
        assert err <= 2.0 * est + 100 * RTOL * peak(c), (suffix, col, err, est)


def test_cycle_error_output_table_is_svzerodsolvers():
    """The stopping rule's output: with output_all_cycles, every cycle, the extra ones
    included (svZeroDSolver's rows, its times restarting in each extra cycle); without, the
    last of number_of_cardiac_cycles, not of the extra cycles (svZeroDSolver does not store
    those): its rows, times and values within its refined error estimate."""
    with open(case("cycle_error_caps")) as fh:
        cfg = json.load(fh)
    cfg.pop("_origin")
    for all_cycles in (True, False):
        cfg["simulation_parameters"]["output_all_cycles"] = all_cycles
        imp = import_svzerod(cfg)
        run = imp.run_cycles(e2h.compile(imp.netlist, backend="c"), rtol=RTOL, atol=1e-12,
                             method="CVODE")
        ours = imp.output_frame(run)
        solver = svzerod.Solver(cfg)
        solver.run()
        theirs = solver.get_full_result()
        assert list(ours.columns) == list(theirs.columns) and len(ours) == len(theirs)
        shift = np.asarray(ours["time"]) - np.asarray(theirs["time"])  # whole periods
        assert np.allclose(shift, np.round(shift), rtol=0, atol=1e-9)
        if all_cycles:
            continue
        assert np.array_equal(ours["time"], theirs["time"])  # 0 to 1: the third cycle
        runs = [run_svzerod(cfg, imp, k) for k in (1, 2, 4)]
        for col, name in (("pressure_in", "pressure:INFLOW:v0"),
                          ("pressure_out", "pressure:v0:OUT"), ("flow_out", "flow:v0:OUT")):
            a, b, c = (r.values[name] for r in runs)
            est = refined_error_estimate(a, b, c)
            err = norm(np.asarray(ours[col]) - c)
            assert err <= 2.0 * est + 100 * RTOL * peak(c), (col, err, est)


# every simulation parameter svZeroDSolver 3.2 reads, with a value it takes, and whether the
# import accepts it (None) or refuses it by name
SVZ_SIMULATION_PARAMETERS = [
    ("number_of_cardiac_cycles", 3, None),
    ("number_of_time_pts_per_cardiac_cycle", 51, None),
    ("use_cycle_to_cycle_error", True, None),
    ("sim_cycle_to_cycle_percent_error", 2.0, None),
    ("absolute_tolerance", 1e-9, None),
    ("maximum_nonlinear_iterations", 20, None),
    ("max_iter_error_to_warning", True, None),
    ("steady_initial", False, None),
    ("rho_infty", 0.2, None),
    ("output_variable_based", True, None),
    ("output_interval", 5, None),
    ("output_mean_only", True, None),
    ("output_derivative", True, None),
    ("output_all_cycles", True, None),
    ("cardiac_period", 1.0, None),
    ("coupled_simulation", True, "simulation parameter 'coupled_simulation' is not supported"),
    ("number_of_time_pts", 11, "simulation parameter 'number_of_time_pts' is not supported"),
    ("external_step_size", 0.1, "simulation parameter 'external_step_size' is not supported"),
]


@pytest.mark.parametrize("key,value,refusal", SVZ_SIMULATION_PARAMETERS,
                         ids=[k for k, _, _ in SVZ_SIMULATION_PARAMETERS])
def test_every_simulation_parameter_is_taken_or_refused_by_name(key, value, refusal):
    with open(case("vessel_rcl_rcr")) as fh:
        cfg = json.load(fh)
    cfg.pop("_origin")
    cfg["simulation_parameters"][key] = value
    if refusal is None:
        svzerod.Solver(cfg).run()  # svZeroDSolver takes it too
        imp = import_svzerod(cfg)
        if key in imp.simulation:
            assert imp.simulation[key] == value or key == "cardiac_period"
    else:
        with pytest.raises(NetlistError, match=refusal):
            import_svzerod(cfg)


def test_vessel_rc_steady_initial_state_matches_svzerodsolvers_own():
    """svZeroDSolver keeps BloodVesselRC's Cp in its steady phase: the import's steady
    iteration takes the block's own two equations, and ends where svZeroDSolver's does."""
    path = case("vessel_rc")
    with open(path) as fh:
        cfg = json.load(fh)
    imp = import_svzerod(path)
    run = run_svzerod(cfg, imp)
    els = imp.mapping["elements"]
    checks = {"pressure:J0:pul": els["pul_C"]["p0"], "pressure_c:OUT": els["OUT_C"]["p0"],
              "flow:v0:J0": els["v0_L"]["q0"]}
    for name, ours in checks.items():
        assert run.values[name][0] == pytest.approx(ours, rel=1e-9), name
