"""Non-smooth circuits: e2h-netlist beside svZeroDSolver at matched accuracy, in one run.

Three kinds of circuits, each with inputs or laws that are not smooth:

- ``rcr``: svZeroDSolver's test case ``pulsatileFlow_R_RCR``, a resistor and an RCR outlet
  fed by a 101-sample periodic inflow table, 10 cycles (a kink at every sample);
- ``tree63``, ``tree255``, ``tree1023``: binary vessel trees (bench/vessel_tree.py) with a
  101-sample inflow table and RCR outlets, 4 cycles, 401 output times a cycle (1601);
- ``closed_loop``: svZeroDSolver's ``closed_loop_two_hill`` (Regazzoni et al. 2022: four
  linear-elastance chambers with two-hill activation, four valves, CRL vessels),
  3 cycles: leaky valves open and close, the activation wraps around every beat.

Both start from the same initial state (not svZeroDSolver's steady initialisation). Accuracy
is measured as each program's own error: svZeroDSolver (fixed-step generalised alpha)
against itself at ten times the time points, ours against itself at rtol 1e-11; the
largest difference over the probes in the last cycle, relative to each probe's largest
magnitude there. Ours runs through the default path (``simulate`` without a method:
the compiled C backend with CVODE) at a ladder of tolerances; the fastest of those whose
error is no larger than svZeroDSolver's is the matched one, and the ratio printed is our
time there over svZeroDSolver's (below 1: we are faster). The run with ``simulate``'s own
default tolerances (what a user gets who sets none) is printed beside it: its time, error
and ratio. svZeroDSolver's time is ``Solver(config)``
and ``run()``; ours a whole ``simulate`` call, outputs included. The two fine runs are
compared too (the same circuit, written twice: they must agree).

    python bench/bench_events.py                       # every case
    python bench/bench_events.py --cases rcr,tree255   # some
    python bench/bench_events.py --quick               # rcr, tree63, closed_loop
    python bench/bench_events.py --memory 1023         # peak memory of the big run

svZeroDSolver is not a dependency of the package: ``pip install svzerod`` to run this.
"""
from __future__ import annotations

import argparse
import math
import os
import resource
import sys
import time
from dataclasses import dataclass, field

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vessel_tree as vt  # noqa: E402
from bench_tree import best_time, solved_svzerod  # noqa: E402

import e2h_netlist as e2h  # noqa: E402

RTOLS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7, 1e-8)
FINE_RTOL = 1e-11
FINE_POINTS = 10  # svZeroDSolver's fine run: this many times the points


@dataclass
class Case:
    name: str
    netlist: str
    config: dict  # svZeroDSolver's
    cycles: int
    period: float
    points: int  # svZeroDSolver's time points a cycle
    # (label, our (kind, name), svZeroD's (name, column) or its variable name)
    probes: list = field(default_factory=list)
    atol_scale: float = 1.0  # atol = rtol * this (the states' scale)


# --- the cases ---------------------------------------------------------------------------
RCR_T = [i / 100 for i in range(101)]
RCR_Q = [2.2 + 2.5 * math.sin(2 * math.pi * t) for t in RCR_T]


def rcr_case() -> Case:
    """svZeroDSolver's pulsatileFlow_R_RCR: Q(t) tabulated at 101 points of one second."""
    table = ", ".join(repr(round(t, 12)) for t in RCR_T)
    values = ", ".join(repr(q) for q in RCR_Q)
    netlist = f"""name: pulsatile_r_rcr
period: 1.0
parameters: {{R: 100.0, Rp: 1000.0, C: 0.0001, Rd: 1000.0}}
signals:
  q_in:
    table: {{t: [{table}], value: [{values}]}}
    periodic: true
elements:
  inflow: {{type: flow_source, nodes: [ground, inlet], Q: q_in}}
  R0: {{type: resistor, nodes: [inlet, outlet], R: R}}
  Rp: {{type: resistor, nodes: [outlet, p], R: Rp}}
  Cw: {{type: capacitor, nodes: [p, ground], C: C, p0: 0}}
  Rd: {{type: resistor, nodes: [p, ground], R: Rd}}
"""
    config = {
        "boundary_conditions": [
            {"bc_name": "INFLOW", "bc_type": "FLOW", "bc_values": {"Q": RCR_Q, "t": RCR_T}},
            {"bc_name": "OUT", "bc_type": "RCR",
             "bc_values": {"C": 0.0001, "Pd": 0.0, "Rd": 1000.0, "Rp": 1000.0}}],
        "junctions": [],
        "simulation_parameters": {"number_of_cardiac_cycles": 10,
                                  "number_of_time_pts_per_cardiac_cycle": 201,
                                  "output_all_cycles": True,
                                  "steady_initial": False},  # from rest, as ours
        "vessels": [{"boundary_conditions": {"inlet": "INFLOW", "outlet": "OUT"},
                     "vessel_id": 0, "vessel_length": 10.0, "vessel_name": "branch0_seg0",
                     "zero_d_element_type": "BloodVessel",
                     "zero_d_element_values": {"R_poiseuille": 100.0}}]}
    probes = [("P inlet", ("P", "inlet"), ("branch0_seg0", "pressure_in")),
              ("P outlet", ("P", "outlet"), ("branch0_seg0", "pressure_out"))]
    return Case("rcr", netlist, config, 10, 1.0, 201, probes, atol_scale=100.0)


def tree_case(n: int) -> Case:
    tree = vt.make_tree(n)
    cycles, points = 4, 401
    config = vt.tree_svzerod(tree, cycles, points)
    config["simulation_parameters"]["output_all_cycles"] = True
    leaves = [o.k for o in tree.outlets]
    probes = [("P inlet", ("P", "inlet"), ("V1", "pressure_in")),
              ("Q root", ("Q", "L1"), ("V1", "flow_out"))]
    for k in sorted({leaves[0], leaves[len(leaves) // 2], leaves[-1]}):
        probes += [(f"P outlet {k}", ("P", vt.vessel_out(k)), (f"V{k}", "pressure_out")),
                   (f"Q outlet {k}", ("Q", f"L{k}"), (f"V{k}", "flow_out"))]
    return Case(f"tree{n}", vt.tree_netlist(tree), config, cycles, tree.period, points,
                probes, atol_scale=1.0)


# svZeroDSolver's closed_loop_two_hill (SI units: m^3, Pa, s)
TWO_HILL = {
    "period": 0.689655,
    "vessels": {"AR_SYS": (6.93626e-9, 9.0219259e7, 6.66611e5),  # C, R, L
                "VEN_SYS": (4.5004e-7, 8.506913e6, 6.66611e4),
                "AR_PUL": (7.5006e-8, 4.266316e6, 6.66611e4),
                "VEN_PUL": (1.2001e-7, 4.666283e6, 6.66611e4)},
    "atria": {"t_shift": 0.025, "tau_1": 0.07586206896551724, "tau_2": 0.12413793103448276,
              "m1": 1.32, "m2": 13.1},
    "ventricles": {"t_shift": 0.207, "tau_1": 0.18551724137931036,
                   "tau_2": 0.31172413793103454, "m1": 1.32, "m2": 27.4},
    "chambers": {"LA": (2.666e7, 2.0449931e7, 4.0e-6, "atria"),  # Emax, Epass, Vrest
                 "LV": (3.33878537e8, 1.2605372e7, 1.9763060505362944e-6, "ventricles"),
                 "RA": (7.999343e6, 4.932281e6, 4.0e-6, "atria"),
                 "RV": (6.5719659e7, 5.406837e6, 54.31634509432495e-6, "ventricles")},
    "valves": {"MV": ("LA", "LV"), "AV": ("LV", "AR_SYS"), "TV": ("RA", "RV"),
               "PV": ("RV", "AR_PUL")},
    "R_valve": 6.666e5, "R_closed": 6.666e9,  # leaky: svZeroDSolver's PiecewiseValve
    "initial": {"LA": 5.624441188959639e-5, "LV": 8.142759737438905e-5,
                "RA": 8.913584459023032e-5, "RV": 1.1868964658139649e-4,
                "p_AR_SYS": 9926.0311597251620697, "p_VEN_SYS": 1358.6946929956583,
                "p_AR_PUL": 2075.0626413038780811, "p_VEN_PUL": 1744.2583185734633844,
                "q_AR_SYS": 96.12211741415929e-6, "q_VEN_SYS": 110.34140583655498e-6,
                "q_AR_PUL": 79.3375172471186e-6, "q_VEN_PUL": 46.21258343525287e-6},
}


def two_hill_peak(a, period):
    """1 / the largest value of the two-hill function over a period (its normalisation)."""
    t = np.arange(0.0, period, 1e-5)  # as svZeroDSolver samples it
    g1, g2 = (t / a["tau_1"]) ** a["m1"], (t / a["tau_2"]) ** a["m2"]
    return 1.0 / float(np.max(g1 / (1 + g1) / (1 + g2)))


def closed_loop_netlist() -> str:
    """closed_loop_two_hill as a netlist: LA -> MV -> LV -> AV -> AR_SYS -> VEN_SYS -> RA ->
    TV -> RV -> PV -> AR_PUL -> VEN_PUL -> LA. A CRL vessel is a compliance at its inlet,
    then its resistance and inertance in series; a valve's resistance is R_valve open and
    R_closed (leaking) closed."""
    d, T = TWO_HILL, TWO_HILL["period"]
    lines = ["name: closed_loop_two_hill", "period: T", "parameters:", f"  T: {T!r}",
             f"  R_valve: {d['R_valve']!r}", f"  R_closed: {d['R_closed']!r}"]
    signals = ["signals:"]
    for group in ("atria", "ventricles"):
        a = d[group]
        for key, value in a.items():
            lines.append(f"  {group}_{key}: {value!r}")
        lines.append(f"  {group}_norm: {two_hill_peak(a, T)!r}")
        s = f"(((t % T) - {group}_t_shift) % T)"
        signals.append(f"  act_{group}: \"{group}_norm * ((({s} / {group}_tau_1) ** "
                       f"{group}_m1) / (1 + ({s} / {group}_tau_1) ** {group}_m1)) / "
                       f"(1 + ({s} / {group}_tau_2) ** {group}_m2)\"")
    elements = ["elements:"]
    node = {"LA": "la", "LV": "lv", "RA": "ra", "RV": "rv", "AR_SYS": "a_sys",
            "VEN_SYS": "v_sys", "AR_PUL": "a_pul", "VEN_PUL": "v_pul"}
    for name, (emax, epass, vrest, group) in d["chambers"].items():
        lines += [f"  Emax_{name}: {emax!r}", f"  Epass_{name}: {epass!r}",
                  f"  Vrest_{name}: {vrest!r}"]
        elements.append(f"  {name}: {{type: chamber, nodes: [{node[name]}, ground], "
                        f"E: Epass_{name} + Emax_{name} * act_{group}, V0: Vrest_{name}, "
                        f"v0: {d['initial'][name]!r}}}")
    for name, (a, b) in d["valves"].items():
        elements.append(f"  {name}: {{type: valve, nodes: [{node[a]}, {node[b]}], R: R_valve, "
                        "R_closed: R_closed}")
    downstream = {"AR_SYS": "v_sys", "VEN_SYS": "ra", "AR_PUL": "v_pul", "VEN_PUL": "la"}
    for name, (C, R, L) in d["vessels"].items():
        lines += [f"  C_{name}: {C!r}", f"  R_{name}: {R!r}", f"  L_{name}: {L!r}"]
        a, m, b = node[name], f"m_{name.lower()}", downstream[name]
        elements += [
            f"  C_{name}: {{type: capacitor, nodes: [{a}, ground], C: C_{name}, "
            f"p0: {d['initial']['p_' + name]!r}}}",
            f"  R_{name}: {{type: resistor, nodes: [{a}, {m}], R: R_{name}}}",
            f"  L_{name}: {{type: inductor, nodes: [{m}, {b}], L: L_{name}, "
            f"q0: {d['initial']['q_' + name]!r}}}"]
    return "\n".join(lines + signals + elements) + "\n"


def closed_loop_config(cycles: int, points: int) -> dict:
    d = TWO_HILL
    act = {g: {"type": "two_hill", **d[g]} for g in ("atria", "ventricles")}
    chambers = [{"type": "LinearElastanceChamber", "name": n,
                 "values": {"Emax": e, "Epass": p, "Vrest": v},
                 "activation_function": act[g]} for n, (e, p, v, g) in d["chambers"].items()]
    vessels = [{"vessel_name": n, "vessel_id": i + 1, "vessel_length": 10.0,
                "zero_d_element_type": "BloodVesselCRL",
                "zero_d_element_values": {"C": C, "R_poiseuille": R, "L": L}}
               for i, (n, (C, R, L)) in enumerate(d["vessels"].items())]
    junctions = [{"inlet_blocks": [a], "junction_name": f"J{i}",
                  "junction_type": "NORMAL_JUNCTION", "outlet_blocks": [b]}
                 for i, (a, b) in enumerate([("AR_SYS", "VEN_SYS"), ("VEN_SYS", "RA"),
                                             ("AR_PUL", "VEN_PUL"), ("VEN_PUL", "LA")])]
    valves = [{"type": "PiecewiseValve", "name": n,
               "params": {"Rmin": d["R_valve"], "Rmax": d["R_closed"], "upstream_block": a,
                          "downstream_block": b}}
              for n, (a, b) in d["valves"].items()]
    ini = d["initial"]
    initial = {f"Vc:{n}": ini[n] for n in d["chambers"]}
    for n in d["vessels"]:
        up = {"AR_SYS": "AV", "VEN_SYS": "J0", "AR_PUL": "PV", "VEN_PUL": "J2"}[n]
        down = {"AR_SYS": "J0", "VEN_SYS": "J1", "AR_PUL": "J2", "VEN_PUL": "J3"}[n]
        initial[f"pressure:{up}:{n}"] = ini["p_" + n]
        initial[f"flow:{n}:{down}"] = ini["q_" + n]
    return {"simulation_parameters": {"number_of_cardiac_cycles": cycles,
                                      "number_of_time_pts_per_cardiac_cycle": points,
                                      "output_variable_based": True,
                                      "output_all_cycles": True, "steady_initial": False,
                                      "cardiac_period": d["period"]},
            "vessels": vessels, "junctions": junctions, "boundary_conditions": [],
            "chambers": chambers, "valves": valves, "initial_condition": initial}


def closed_loop_case() -> Case:
    cycles, points = 3, 689
    probes = [(f"Q {v}", ("Q", v), f"flow:{a}:{v}") for v, (a, _) in TWO_HILL["valves"].items()]
    probes += [(f"V {c}", ("V", c), f"Vc:{c}") for c in TWO_HILL["chambers"]]
    return Case("closed_loop", closed_loop_netlist(), closed_loop_config(cycles, points), cycles,
                TWO_HILL["period"], points, probes, atol_scale=1e-9)


CASES = {"rcr": rcr_case, "tree63": lambda: tree_case(63), "tree255": lambda: tree_case(255),
         "tree1023": lambda: tree_case(1023), "closed_loop": closed_loop_case}


# --- the runs ----------------------------------------------------------------------------
def run_svzerod(case: Case, points: int, repeat: int):
    import svzerod

    config = dict(case.config)
    config["simulation_parameters"] = dict(config["simulation_parameters"],
                                           number_of_time_pts_per_cardiac_cycle=points)

    seconds, solver = solved_svzerod(svzerod, config, repeat)
    frame = solver.get_full_result()
    signals = {}
    if "variable_based" in str(config["simulation_parameters"]) and \
            config["simulation_parameters"].get("output_variable_based"):
        by = {name: part.sort_values("time") for name, part in frame.groupby("name")}
        times = by[case.probes[0][2]]["time"].to_numpy()
        for label, _, var in case.probes:
            signals[label] = by[var]["y"].to_numpy()
    else:
        by = {name: part.sort_values("time") for name, part in frame.groupby("name")}
        times = by[case.probes[0][2][0]]["time"].to_numpy()
        for label, _, (vessel, column) in case.probes:
            signals[label] = by[vessel][column].to_numpy()
    return seconds, times, signals


def run_ours(model, case: Case, times, rtol, repeat, method=None):
    t_end = case.cycles * case.period
    t_eval = np.clip(times, 0.0, t_end)
    options = {} if method is None else {"method": method}

    if rtol is not None:  # None: simulate's own defaults, as a user gets them
        options.update(rtol=rtol, atol=rtol * case.atol_scale)

    def solve():
        return model.simulate(t_end=t_end, t_eval=t_eval, **options)

    seconds, res = best_time(solve, repeat)
    signals = {label: getattr(res, kind)[name] for label, (kind, name), _ in case.probes}
    return seconds, signals, res.stats


LAST = {"cycle": None}  # the mask of the last cycle's times, set per case


def error(signals, reference):
    """The largest difference over the probes in the last cycle (the start-up from rest,
    where the two programs start from differently consistent states, left out), relative
    to each probe's largest magnitude there."""
    last = LAST["cycle"]
    return max(float(np.max(np.abs(signals[k][last] - reference[k][last])) /
                     max(np.max(np.abs(reference[k][last])), 1e-300)) for k in reference)


def bench(case: Case, repeat: int, rtols=RTOLS):
    print(f"\n== {case.name}: {case.cycles} cycles of {case.period:g} s, svZeroDSolver at "
          f"{case.points} points a cycle")
    t0 = time.perf_counter()
    model = e2h.compile(case.netlist)  # the default path
    print(f"compile: {time.perf_counter() - t0:.2f} s ({model.backend} backend; "
          f"{len(model.states)} states)")
    sv_s, times, sv = run_svzerod(case, case.points, repeat)
    LAST["cycle"] = times >= (case.cycles - 1) * case.period - 1e-9
    _, fine_times, sv_fine = run_svzerod(case, FINE_POINTS * (case.points - 1) + 1, 1)
    stride = FINE_POINTS
    sv_fine = {k: v[::stride] for k, v in sv_fine.items()}
    assert np.allclose(fine_times[::stride], times)
    sv_err = error(sv, sv_fine)
    _, fine, _ = run_ours(model, case, times, FINE_RTOL, 1)
    print(f"fine runs: ours (rtol {FINE_RTOL:g}) and svZeroDSolver ({FINE_POINTS}x points) "
          f"differ by {error(fine, sv_fine):.1e}")
    print(f"{'solver':22s} {'seconds':>9s} {'ratio':>7s} {'own error':>10s}  steps")
    print(f"{'svZeroDSolver':22s} {sv_s:9.4f} {1.0:7.2f} {sv_err:10.1e}  "
          f"{case.cycles * (case.points - 1)} fixed")
    runs = []
    for rtol in rtols:
        seconds, signals, stats = run_ours(model, case, times, rtol, repeat)
        err = error(signals, fine)
        runs.append((rtol, seconds, err))
        print(f"{'ours, rtol ' + format(rtol, 'g'):22s} {seconds:9.4f} {seconds / sv_s:7.2f} "
              f"{err:10.1e}  {stats['message']}")
    seconds, signals, stats = run_ours(model, case, times, None, repeat)
    default = (seconds, error(signals, fine))
    print(f"{'ours, defaults':22s} {seconds:9.4f} {seconds / sv_s:7.2f} {default[1]:10.1e}  "
          f"{stats['message']}")
    # matched: the fastest of our runs at svZeroDSolver's accuracy or better
    good = [r for r in runs if r[2] <= sv_err]
    matched = min(good, key=lambda r: r[1]) if good else None
    if matched is None:
        print("no tolerance reached svZeroDSolver's accuracy")
        return case.name, sv_s, sv_err, None, default
    rtol, seconds, err = matched
    print(f"at matched accuracy (rtol {rtol:g}): ours {seconds:.4f} s, svZeroDSolver "
          f"{sv_s:.4f} s, ratio {seconds / sv_s:.2f}")
    return case.name, sv_s, sv_err, matched, default


MEMORY_SCRIPT = """
import resource, sys, time
import numpy as np
sys.path.insert(0, {bench!r})
import vessel_tree as vt
import e2h_netlist as e2h

def peak():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

tree = vt.make_tree({n})
model = e2h.compile(vt.tree_netlist(tree))
before = peak()
t = np.linspace(0.0, 4 * tree.period, 1601)
started = time.perf_counter()
res = model.simulate(t_end=4 * tree.period, t_eval=t, rtol={rtol!r}, atol={rtol!r})
print(f"{{before:.0f}} {{peak():.0f}} {{time.perf_counter() - started:.2f}} "
      f"{{len(res.P) + len(res.Q) + len(res.V)}} {{res.stats['method']}}")
"""


def memory(n: int, rtol: float) -> None:
    """The peak memory of a run of the n-vessel tree with 1601 output times, in a process
    of its own (the compile is cached: it is not what is measured)."""
    import subprocess

    e2h.compile(vt.tree_netlist(vt.make_tree(n)))  # into the cache
    script = MEMORY_SCRIPT.format(bench=os.path.dirname(os.path.abspath(__file__)), n=n,
                                  rtol=rtol)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(run.stderr)
    before, after, seconds, outputs, method = run.stdout.split()
    print(f"\nmemory, tree of {n} vessels, 4 cycles, 1601 output times, rtol {rtol:g} "
          f"({method}, {outputs} outputs, {float(seconds):.2f} s): peak {float(after):.0f} MB "
          f"in a process of its own ({float(before):.0f} MB after loading the compiled model)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--quick", action="store_true", help="rcr, tree63 and closed_loop only")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    ap.add_argument("--memory", type=int, metavar="VESSELS",
                    help="only measure the peak memory of a run of this tree (e.g. 1023)")
    ap.add_argument("--memory-rtol", type=float, default=3e-4)
    args = ap.parse_args(argv)
    try:
        import svzerod  # noqa: F401
    except ImportError:
        sys.exit("bench_events.py compares with svZeroDSolver: pip install svzerod")
    if args.memory:
        memory(args.memory, args.memory_rtol)
        return
    names = ["rcr", "tree63", "closed_loop"] if args.quick else \
        [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        sys.exit(f"unknown case {unknown[0]!r} (one of: {', '.join(CASES)})")
    rows = [bench(CASES[name](), args.repeat) for name in names]
    print(f"\n{'case':12s} {'svZeroD s':>10s} {'its error':>10s} {'ours s':>9s} {'our error':>10s} "
          f"{'rtol':>6s} {'ratio':>6s}   {'defaults s':>10s} {'error':>8s} {'ratio':>6s}")
    for name, sv_s, sv_err, matched, (d_s, d_err) in rows:
        tail = f"   {d_s:10.4f} {d_err:8.1e} {d_s / sv_s:6.2f}"
        if matched is None:
            print(f"{name:12s} {sv_s:10.4f} {sv_err:10.1e} {'-':>9s} {'':>10s} {'':>6s} "
                  f"{'':>6s}{tail}")
            continue
        rtol, seconds, err = matched
        print(f"{name:12s} {sv_s:10.4f} {sv_err:10.1e} {seconds:9.4f} {err:10.1e} {rtol:6.0e} "
              f"{seconds / sv_s:6.2f}{tail}")
    print(f"peak memory of this process: "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
