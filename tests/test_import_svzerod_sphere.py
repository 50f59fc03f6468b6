"""svZeroDSolver's ChamberSphere imported as a ``sphere_chamber``, against svZeroDSolver 3.2.

Two cases in tests/svzerod_cases/: svZeroDSolver's own chamber_sphere (its Mooney-Rivlin
wall, double_tanh activation, ValveTanh valves with Rmin = 0, one cycle), written in 3.2's
format (its ``_origin`` says why), and one of ours with the exponential material, a
half_cosine activation and a given initial state of the wall. svZeroDSolver runs each at
three step sizes and our result must lie within twice its estimated remaining error at the
finest (plus 100 times our rtol of the peak), result by result, as every live case
(test_import_svzerod.compare_live). Its first steps relax its algebraic variables from the
initial state, which gives every pressure as 0 (or ``pressure_all``) where the boundary
conditions say otherwise (docs/svzerod-import.md, "svZeroDSolver's start-up"); our run starts
from svZeroDSolver's finest state after them: a tenth of the one cycle in, or one period in.

Also checked here: the law itself on svZeroDSolver's discrete solution (its equations at
each step's generalised-alpha point, from its ``output_derivative`` values), the name map,
and the refusals.
"""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist.errors import NetlistError
from e2h_netlist.importers import import_svzerod
from e2h_netlist.importers.compare import norm, peak, refined_error_estimate, run_svzerod
from test_import_svzerod import RTOL, case, compare_live

svzerod = pytest.importorskip("svzerod")


def config(name):
    with open(case(name)) as fh:
        return json.load(fh)


def svzerod_state(imp, model, run, k):
    """svZeroDSolver's state at sample k of ``run`` as our ``y0``: each state from the result
    the name map makes it (a volume, the wall's radius, velocity and active stress), each
    capacitor to ground from its node's pressure."""
    y0 = {}
    for state in model.states:
        for n, e in imp.names.entries.items():
            if e.kind in ("X", "V") and e.terms == {state: 1.0} and e.offset == 0.0:
                y0[state] = run.values[n][k] / e.scale
        if state not in y0:
            a, b = imp.mapping["elements"][state]["nodes"]
            assert b == "ground"
            n = next(n for n, e in imp.names.entries.items()
                     if e.kind == "P" and e.terms == {a: 1.0})
            y0[state] = run.values[n][k] / imp.names.entries[n].scale
    return y0


@pytest.mark.parametrize("levels", [(1, 2, 4), (4, 8, 16)])
def test_svzerodsolvers_chamber_sphere(levels):
    """Its one cycle, from a tenth of it on (25 of its 499 steps, after its start-up)."""
    imp = import_svzerod(case("chamber_sphere"))
    runs = [run_svzerod(config("chamber_sphere"), imp, k) for k in levels]
    ref = runs[-1]
    k0 = 50
    model = e2h.compile(imp.netlist, backend="c")
    t = ref.t[k0:]
    res = model.simulate(t_end=t[-1], t0=t[0], y0=svzerod_state(imp, model, ref, k0),
                         t_eval=t, rtol=RTOL, atol=1e-12, method="CVODE")
    checked = 0
    for n in ref.values:
        a, b, c = (r.values[n][k0:] for r in runs)
        est = refined_error_estimate(a, b, c)
        err = norm(imp.names.values(res, n) - c)
        tol = 2.0 * est + 100 * RTOL * peak(c)
        assert err <= tol, (n, err, tol, est)
        checked += 1
    assert checked == 16  # every result but stress:ventricle (below) and valve_status


def test_exponential_material_and_a_given_wall_state():
    compare_live("chamber_sphere_exponential", (1, 2, 4), restart=1)


def test_the_law_holds_on_svzerodsolvers_discrete_solution():
    """svZeroDSolver's generalised-alpha solution satisfies its equations at each step's
    alpha point (y at t_n + alpha_f dt, y' at alpha_m) to its Newton tolerance: our law
    evaluated there on its outputs is zero to the same tolerance, for both materials (our
    sphere_chamber's right-hand side and flow, compiled from the import)."""
    for name in ("chamber_sphere", "chamber_sphere_exponential"):
        cfg = config(name)
        sp = cfg["simulation_parameters"]
        sp.update(output_derivative=True, output_all_cycles=True, output_variable_based=True)
        solver = svzerod.Solver(cfg)
        solver.run()
        df = solver.get_full_result()
        imp = import_svzerod(case(name))
        model = e2h.compile(imp.netlist)
        _, c = model.resolve()

        def series(n):
            d = df[df["name"] == n]
            return d["time"].to_numpy(), d["y"].to_numpy(), d["ydot"].to_numpy()

        rho = 0.5
        am, af = 0.5 * (3 - rho) / (1 + rho), 1 / (1 + rho)
        y, yd = [], []
        for st in model.states:  # the chamber's states by their names, a capacitor's too
            svz = next((n for n, e in imp.names.entries.items()
                        if e.kind in ("X", "V") and e.terms == {st: 1.0}), None)
            if svz is None:
                a = imp.mapping["elements"][st]["nodes"][0]
                svz = next(n for n, e in imp.names.entries.items()
                           if e.kind == "P" and e.terms == {a: 1.0})
            t, v, vd = series(svz)
            y.append(v[:-1] + af * np.diff(v))
            yd.append(vd[:-1] + am * np.diff(vd))
        ta = t[:-1] + af * np.diff(t)
        _, p, _ = series("pressure:inlet_valve:ventricle")
        pa = p[:-1] + af * np.diff(p)
        y, yd = np.array(y), np.array(yd)
        # our rates at its state, but at its chamber pressure: the wall's equations alone
        # (the rest of the circuit is compared above); the chamber's pressure enters only
        # the momentum equation, as lambda^2 P / (rho d0)
        ours = np.array([model.functions.rhs(tk, y[:, k], c.tolist()) for k, tk in
                         enumerate(ta)]).T
        outputs = dict(zip(model.runtime.output_names,
                           model.functions.outputs(ta, y, c.tolist())))
        p_ours = np.asarray(outputs["P[ventricle]"])
        i_v = model.states.index("ventricle:velo")
        f = {k: imp.mapping["parameters"][f"ventricle_{k}"] for k in ("rho", "thick0",
                                                                       "radius0")}
        lam = 1 + y[model.states.index("ventricle:radius")] / f["radius0"]
        ours[i_v] += lam ** 2 * (pa - p_ours) / (f["rho"] * f["thick0"])
        for i, st in enumerate(model.states):
            if not st.startswith("ventricle"):
                continue
            scale = np.max(np.abs(yd[i]))
            # measured: at most 1.4e-12 (the momentum equation of the exponential wall)
            assert np.max(np.abs(ours[i] - yd[i])) <= 1e-10 * scale, (name, st)


def test_names_and_refusals():
    imp = import_svzerod(case("chamber_sphere"))
    assert imp.names.to_netlist("radius:ventricle") == "X[ventricle:radius]"
    assert imp.names.to_netlist("volume:ventricle") == "V[ventricle]"
    with pytest.raises(KeyError, match="wall stress"):
        imp.names.entry("stress:ventricle")
    base = config("chamber_sphere")
    for mutate, expected in [
        (lambda c: c["chambers"][0]["values"].update(W1=1.0), "unknown or unsupported value 'W1'"),
        (lambda c: c["chambers"][0]["values"].pop("sigma_max"), "missing value 'sigma_max'"),
        (lambda c: c["chambers"][0].pop("material"), "its material must be an object"),
        (lambda c: c["chambers"][0]["material"].update(eta=1.0),
         "material 'mooney_rivlin': unknown value 'eta'"),
        (lambda c: c["chambers"][0]["material"].pop("W2"), "missing value 'W2'"),
        (lambda c: c["simulation_parameters"].update(steady_initial=True),
         "steady_initial .* is not supported with this block"),
    ]:
        cfg = copy.deepcopy(base)
        mutate(cfg)
        with pytest.raises(NetlistError, match=expected):
            import_svzerod(cfg)


def test_units_mmhg_converts_the_wall_and_maps_back():
    """--units mmHg: every value converted by its dimension (a density, lengths, a
    viscosity, stresses, a rate), the results mapped back to CGS: the same run."""
    t = np.linspace(0.0, 2.0, 81)
    out = []
    for units in (None, "mmHg"):
        imp = import_svzerod(case("chamber_sphere_exponential"), units=units)
        res = e2h.compile(imp.netlist, backend="c").simulate(
            t_end=2.0, t_eval=t, rtol=1e-10, atol=1e-14 if units else 1e-12)
        out.append({n: imp.names.values(res, n) for n in imp.names})
    for n, ref in out[0].items():  # measured: at most 8e-11
        assert np.max(np.abs(out[1][n] - ref)) <= 1e-8 * max(peak(ref), 1e-300), n


def tanh_valve_config(rmin):
    """FLOW (pulsatile, forward and back) -> vessel -> ValveTanh -> vessel -> RCR."""
    t = list(np.linspace(0.0, 1.0, 11))
    return {
        "simulation_parameters": {"number_of_cardiac_cycles": 3,
                                  "number_of_time_pts_per_cardiac_cycle": 201,
                                  "steady_initial": False},
        "initial_condition": {"pressure_all": 4000.0, "pressure_c:OUT": 4000.0},
        "boundary_conditions": [
            {"bc_name": "IN", "bc_type": "FLOW",
             "bc_values": {"t": t, "Q": [float(5 + 20 * np.sin(2 * np.pi * x)) for x in t]}},
            {"bc_name": "OUT", "bc_type": "RCR",
             "bc_values": {"Rp": 100.0, "C": 1e-3, "Rd": 1000.0, "Pd": 0.0}}],
        "vessels": [
            {"vessel_id": 0, "vessel_name": "v0", "boundary_conditions": {"inlet": "IN"},
             "zero_d_element_type": "BloodVessel",
             "zero_d_element_values": {"R_poiseuille": 50.0, "C": 1e-4}},
            {"vessel_id": 1, "vessel_name": "v1", "boundary_conditions": {"outlet": "OUT"},
             "zero_d_element_type": "BloodVessel",
             "zero_d_element_values": {"R_poiseuille": 50.0, "C": 1e-4}}],
        "valves": [{"type": "ValveTanh", "name": "valve",
                    "params": {"Rmin": rmin, "Rmax": 1e5, "Steepness": 0.005,
                               "upstream_block": "v0", "downstream_block": "v1"}}],
    }


def test_tanh_valve_with_rmin_zero_is_its_flow_law():
    """Rmin = 0: R = Rmax/(1 + exp(2 k dp)) reaches 0, so the valve is written as its flow
    dp (1 + exp(2 k dp))/Rmax, the same law; the run compared as every live case (its last
    cycle). With steady_initial it is refused by name."""
    cfg = tanh_valve_config(0.0)
    imp = import_svzerod(cfg)
    el = imp.mapping["elements"]["valve"]
    assert "R" not in el and el["Q"].startswith("(P(")
    runs = [run_svzerod(cfg, imp, k) for k in (1, 2, 4)]
    ref = runs[-1]
    model = e2h.compile(imp.netlist, backend="c")
    res = model.simulate(t_end=imp.t_end, t_eval=ref.t, rtol=RTOL, atol=1e-12, method="CVODE")
    last = ref.t >= imp.t_end - imp.period - 1e-9
    flows = 0
    for n in ref.values:
        a, b, c = (r.values[n][last] for r in runs)
        tol = 2.0 * refined_error_estimate(a, b, c) + 100 * RTOL * peak(c)
        assert norm(imp.names.values(res, n)[last] - c) <= tol, n
        flows += n.startswith("flow:valve")
    assert flows == 1
    # the valve passes backflow only through Rmax's limit, as svZeroDSolver's law says
    q = imp.names.values(res, "flow:valve:v1")
    assert q.min() < 0 < q.max()
    steady = tanh_valve_config(0.0)
    steady["simulation_parameters"]["steady_initial"] = True
    with pytest.raises(NetlistError, match="block 'valve' .*Rmin = 0 is not supported"):
        import_svzerod(steady)
