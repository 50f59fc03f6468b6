"""Non-smooth circuits: breakpoints and located switches, against exact solutions.

A table-fed RCR outlet has an exact solution piece by piece (the inflow is linear between
knots, the capacitor pressure an exponential plus a line there); a circuit with valves is
compared with a converged run; the breakpoints of a netlist are the times its expressions
say; a chattering switch ends; a long run's memory is what it returns.
"""
import math
import time
import tracemalloc

import numpy as np
import pytest

import e2h_netlist as e2h
from e2h_netlist import SimulationError, events
from conftest import circuit

pytest.importorskip("sksundae", reason="SUNDIALS comes with scikit-sundae (the 'fast' extra)")

# a periodic inflow table with unevenly spaced knots and a jump-free wrap
KNOTS = [0.0, 0.03, 0.07, 0.1, 0.16, 0.2, 0.26, 0.3, 0.37, 0.45, 0.6, 0.75, 0.9, 1.0]
FLOWS = [5.0, 60.0, 180.0, 320.0, 400.0, 380.0, 300.0, 150.0, 20.0, -10.0, 3.0, 8.0, 6.0, 5.0]
RP, C, RD, P0 = 0.05, 1.3, 1.0, 40.0


def rcr_netlist(knots=KNOTS, flows=FLOWS):
    return f"""name: rcr_table
period: 1.0
parameters: {{Rp: {RP}, C: {C}, Rd: {RD}}}
signals:
  q_in:
    table: {{t: {knots}, value: {flows}}}
    periodic: true
elements:
  inflow: {{type: flow_source, nodes: [ground, inlet], Q: q_in}}
  Rp: {{type: resistor, nodes: [inlet, p], R: Rp}}
  Cw: {{type: capacitor, nodes: [p, ground], C: C, p0: {P0}}}
  Rd: {{type: resistor, nodes: [p, ground], R: Rd}}
"""


def rcr_exact(times, cycles):
    """C dp/dt = q(t) - p / Rd with q linear on each piece: p = line + exponential there."""
    tau = RD * C
    ts = np.concatenate([np.array(KNOTS[:-1]) + k for k in range(cycles)] + [[float(cycles)]])
    qs = np.concatenate([FLOWS[:-1]] * cycles + [[FLOWS[-1]]])
    p_knot = [P0]
    for i in range(len(ts) - 1):
        h, s = ts[i + 1] - ts[i], (qs[i + 1] - qs[i]) / (ts[i + 1] - ts[i])

        def line(dt, i=i, s=s):  # the particular solution on this piece
            return RD * (qs[i] + s * dt) - RD * tau * s
        p_knot.append(line(h) + (p_knot[-1] - line(0.0)) * math.exp(-h / tau))
    out = []
    for t in times:
        i = min(int(np.searchsorted(ts, t, side="right")) - 1, len(ts) - 2)
        dt, s = t - ts[i], (qs[i + 1] - qs[i]) / (ts[i + 1] - ts[i])
        line0, line_t = RD * qs[i] - RD * tau * s, RD * (qs[i] + s * dt) - RD * tau * s
        out.append(line_t + (p_knot[i] - line0) * math.exp(-dt / tau))
    return np.array(out)


@pytest.fixture(scope="module")
def rcr():
    return e2h.compile(rcr_netlist(), backend="c")


def test_table_fed_rcr_matches_its_piecewise_exact_solution(rcr):
    cycles = 5
    t = np.linspace(0.0, cycles, 2001)
    exact = rcr_exact(t, cycles)
    res = rcr.simulate(t_end=cycles, t_eval=t, rtol=1e-8, atol=1e-8, method="CVODE")
    err = np.max(np.abs(res.P["p"] - exact)) / np.max(np.abs(exact))
    assert err < 1e-7, err
    # and the knots are stops of the run: each one of the 13 a cycle, the period ends too
    assert res.stats["breakpoints"] == cycles * (len(KNOTS) - 1) - 1


def test_table_knots_cost_few_steps():
    # svZeroDSolver's pulsatileFlow_R_RCR table: 100 pieces a cycle, a kink at every knot.
    # Stepped over blindly, CVODE spent about 45 steps a knot here (100 in a vessel tree);
    # stopping at each, it needs a handful
    ts = [i / 100 for i in range(101)]
    qs = [2.2 + 2.5 * math.sin(2 * math.pi * t) for t in ts]
    model = e2h.compile(rcr_netlist(ts, qs), backend="c")
    cycles = 10
    res = model.simulate(t_end=cycles, t_eval=[cycles], rtol=1e-6, atol=1e-6, method="CVODE")
    knots = cycles * 100
    # every knot is a stop but those at t = 0.5 and the wrap, where the sine's samples lie
    # on one line (no kink); and the period ends are stops too
    assert res.stats["breakpoints"] == cycles * 98 + cycles - 1
    assert res.stats["steps"] <= 20 * knots, res.stats


def test_breakpoints_follow_the_parameters():
    model = e2h.compile(circuit("windkessel3.yaml"), backend="numpy")
    ev = events.collect(model.program)
    assert not ev.switches  # `t % Tc < Tej` is on time alone: breakpoints, not roots
    for hr in (75.0, 90.0):
        values, c = model.resolve({"HR": hr})
        tc, tej = 60.0 / hr, values["Tej"]
        times, jumps = ev.breakpoints(dict(zip(model.program.c, c)), 0.0, 3.0, tc)
        expected = sorted({k * tc for k in range(1, 10) if k * tc < 3.0} |
                          {k * tc + tej for k in range(0, 10) if k * tc + tej < 3.0})
        assert np.allclose(times, expected, rtol=0, atol=1e-12)
        assert jumps.all()  # where() switches: the right-hand side jumps


def test_valve_switches_are_state_events():
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="numpy")
    ev = events.collect(model.program)
    # one switching function per valve, each the pressure across it (up to its sign)
    assert len(ev.switches) == 2
    for g in ev.switches:
        assert g.free_symbols & set(model.equations.x)


def closed_loop_flows(model, rtol, t):
    res = model.simulate(t_end=t[-1], t_eval=t, rtol=rtol, atol=rtol, method="CVODE")
    return res, res.Q


def test_closed_loop_with_valves_converges_at_every_flow():
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="c")
    t = np.linspace(0.0, 5.0, 5001)
    ref_res, ref = closed_loop_flows(model, 1e-12, t)
    rtol = 1e-8
    res, flows = closed_loop_flows(model, rtol, t)
    assert res.stats["switches"] >= 2 * 5  # each valve opens and closes every beat
    for name, q in ref.items():
        err = np.max(np.abs(flows[name] - q)) / np.max(np.abs(q))
        assert err < 10 * rtol, (name, err)


CHATTER = """name: chatter
parameters: {C: 1.0}
elements:
  up: {type: pressure_source, nodes: [hi, ground], P: 10}
  down: {type: pressure_source, nodes: [ground, lo], P: 10}
  Ra: {type: resistor, nodes: [hi, n], R: "where(P(n) > 0, 1e6, 1)"}
  Rb: {type: resistor, nodes: [n, lo], R: "where(P(n) > 0, 1, 1e6)"}
  Cn: {type: capacitor, nodes: [n, ground], C: C, p0: 3}
"""


def test_a_chattering_switch_is_detected_and_told_not_crawled_over():
    # P(n) is pushed down above 0 and up below it: a sliding state at 0, where an
    # integrator locating every switch stops again and again without end, and one
    # stepping over it crawls on with ever smaller steps
    model = e2h.compile(CHATTER, backend="c")
    started = time.perf_counter()
    with pytest.raises(SimulationError, match="chatters at t = 0.262") as info:
        model.simulate(t_end=5.0, t_eval=np.linspace(0, 5, 51), rtol=1e-8, atol=1e-8,
                       method="CVODE")
    assert time.perf_counter() - started < 10
    assert info.value.issues[0].element in ("Ra", "Rb")
    # the switch itself: ln(13 / 10) s after the start, P(n) falling from 3 towards -10
    assert abs(float(str(info.value).split("t = ")[1].split(":")[0]) - math.log(1.3)) < 1e-4


def ladder_netlist(n):
    lines = ["name: ladder_memory", "period: 1.0", "signals:", "  q_in:",
             f"    table: {{t: {KNOTS}, value: {FLOWS}}}", "    periodic: true",
             "elements:", "  inflow: {type: flow_source, nodes: [ground, n0], Q: q_in}"]
    for i in range(n):
        lines += [f"  C{i}: {{type: capacitor, nodes: [n{i}, ground], C: 0.01}}",
                  f"  R{i}: {{type: resistor, nodes: [n{i}, n{i + 1}], R: 0.002}}"]
    lines.append(f"  R_out: {{type: resistor, nodes: [n{n}, ground], R: 1.0}}")
    return "\n".join(lines) + "\n"


def test_a_long_run_keeps_only_what_it_returns():
    model = e2h.compile(ladder_netlist(40), backend="c")
    n_out = model.functions.n_outputs
    t = np.linspace(0.0, 200.0, 11)
    model.simulate(t_end=2.0, t_eval=t[t <= 2.0], method="CVODE")  # warm: the solver exists
    tracemalloc.start()
    try:
        res = model.simulate(t_end=200.0, t_eval=t, rtol=1e-8, atol=1e-8, method="CVODE")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    every_step = res.stats["steps"] * (n_out + len(model.states)) * 8
    assert every_step > 50e6  # what keeping the outputs at every step would have cost
    assert peak < 20e6, (peak, every_step)


# --- the default path, and the periodic steady state that cannot be reached --------------

def test_the_default_path_is_c_and_cvode(rcr):
    model = e2h.compile(rcr_netlist())
    assert model.backend == "c"
    res = model.simulate(t_end=1.0)
    assert res.stats["method"] == "CVODE"
    # the numpy backend, asked for, runs scipy's BDF without a word
    assert e2h.compile(rcr_netlist(), backend="numpy").simulate(t_end=0.1).stats["method"] \
        == "BDF"


def test_a_table_whose_period_does_not_divide_the_netlists_fails_fast():
    text = rcr_netlist([0.0, 0.3, 0.7], [0.0, 100.0, 0.0])  # repeats every 0.7 s; period 1 s
    model = e2h.compile(text, backend="c")
    started = time.perf_counter()
    with pytest.raises(e2h.NetlistError, match="does not divide the netlist's period") as info:
        model.periodic_steady_state()
    assert time.perf_counter() - started < 1.0
    assert info.value.issues[0].code == "period-mismatch"
    assert info.value.issues[0].element == "q_in"


DRIFT = """name: drift
period: 1.0
signals:
  q_in: "where(t % 1 < 0.3, 100, 0)"
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: q_in}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5, p0: 80}
  R: {type: resistor, nodes: [p, ground], R: 1e9}
"""


def test_a_periodic_steady_state_that_is_not_converging_says_so_early():
    # inflow and (almost) no outflow: the pressure grows by the same amount every beat
    model = e2h.compile(DRIFT, backend="c")
    beats = []
    with pytest.raises(SimulationError, match="not converging") as info:
        model.periodic_steady_state(progress=lambda k, change: beats.append(k))
    assert info.value.issues[0].code == "not-converging"
    assert len(beats) <= 20  # not the 500 of max_beats


def test_max_beats_is_an_option_of_the_cli(tmp_path, capsys):
    from e2h_netlist.cli import simulate_main

    code = simulate_main([str(circuit("windkessel3.yaml")), "--periodic", "--max-beats", "2",
                          "-o", str(tmp_path / "beat.csv")])
    err = capsys.readouterr().err
    assert code != 0 and "within 2 beats" in err and "Traceback" not in err
    code = simulate_main([str(circuit("windkessel3.yaml")), "--periodic", "--max-beats", "60",
                          "-o", str(tmp_path / "beat.csv")])
    err = capsys.readouterr().err
    assert code == 0 and "c backend, CVODE)" in err  # the path taken, said with the result


def test_outputs_restricts_what_is_returned(rcr):
    t = np.linspace(0.0, 2.0, 101)
    full = rcr.simulate(t_end=2.0, t_eval=t)
    some = rcr.simulate(t_end=2.0, t_eval=t, outputs=["P[p]", "Q[Rd]"])
    assert set(some.P) == {"p"} and set(some.Q) == {"Rd"} and not some.V
    assert np.array_equal(some.P["p"], full.P["p"]) and np.array_equal(some.Q["Rd"],
                                                                         full.Q["Rd"])
    with pytest.raises(e2h.NetlistError, match="no quantity 'P\\[nowhere\\]'"):
        rcr.simulate(t_end=2.0, outputs=["P[nowhere]"])


def test_no_dense_interpolant_unless_asked(rcr):
    for method in ("CVODE", "BDF"):
        res = rcr.simulate(t_end=1.0, t_eval=np.linspace(0, 1, 11), method=method)
        assert not hasattr(res, "dense")
    res = rcr.simulate(t_end=1.0, method="BDF", dense_output=True)
    exact = rcr_exact([0.55], 1)[0]
    assert abs(res.dense(0.55)[0] - exact) < 1e-5 * abs(exact)


def test_scipys_path_locates_the_valve_switches_too():
    # a switch stepped over leaves an error floor (the issue measured 3.8e-3 of the peak
    # mitral flow with BDF at rtol 1e-8); located, the error shrinks with rtol, as scipy's
    # BDF does on smooth parts (its global error about 100 rtol)
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="c")
    t = np.linspace(0.0, 2.0, 2001)
    ref = model.simulate(t_end=2.0, t_eval=t, rtol=1e-12, atol=1e-12, method="CVODE")
    errors = {}
    for rtol in (1e-6, 1e-10):
        res = model.simulate(t_end=2.0, t_eval=t, rtol=rtol, atol=rtol, method="BDF")
        assert res.stats["method"] == "BDF"
        errors[rtol] = max(np.max(np.abs(res.Q[k] - q)) / np.max(np.abs(q))
                           for k, q in ref.Q.items())
    assert errors[1e-10] < 1e-7 and errors[1e-6] / errors[1e-10] > 1000, errors


SHIFTED_SAW = """name: shifted_saw
parameters: {T: 1.0, s: 0.3}
signals:
  w: "((t % T) - s) % T"
  pulse: "where(((t % T) - s) % T < 0.25, 1, 0)"
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: w}
  Cw: {type: capacitor, nodes: [p, ground], C: 2.0, p0: 1.0}
  pin: {type: flow_source, nodes: [ground, q], Q: pulse}
  Cq: {type: capacitor, nodes: [q, ground], C: 1.0}
"""


def test_a_wrap_of_a_wrapped_time_is_a_breakpoint():
    """``((t % T) - s) % T`` (a shifted activation written as svZeroDSolver's two-hill
    computes it) wraps at k T + s, besides the inner wrap at k T; the pulse compared with
    it switches on at k T + s and off 0.25 later. CVODE stops and restarts at each, and
    lands on the exact integrals: the capacitor fed the sawtooth holds its integral, the
    other one 0.25 a period."""
    model = e2h.compile(SHIFTED_SAW, backend="c")
    ev = events.collect(model.program)
    assert not ev.switches  # all on time alone
    for s in (0.3, 0.8):
        values, c = model.resolve({"s": s})
        times, jumps = ev.breakpoints(dict(zip(model.program.c, c)), 0.0, 3.0)
        expected = sorted({float(k) for k in (1, 2)} | {k + s for k in range(3)} |
                          {k + (s + 0.25) % 1.0 for k in range(3)})
        assert np.allclose(times, expected, rtol=0, atol=1e-12)
        assert jumps.all()
    t = np.linspace(0, 3, 31)
    x = t % 1.0
    s = 0.3
    integral = np.floor(t) * 0.5 + np.where(
        x < s, x ** 2 / 2 + (1 - s) * x, s ** 2 / 2 + (1 - s) * s + (x ** 2 - s ** 2) / 2
        - s * (x - s))
    on = np.clip(x - s, 0, 0.25)
    rtol = 1e-8
    res = model.simulate(t_end=3.0, t_eval=t, rtol=rtol, atol=rtol, method="CVODE")
    assert res.stats["restarts"] == 8  # a restart at each jump of the inflows
    assert np.max(np.abs(res.P["p"] - (1.0 + integral / 2.0))) < 10 * rtol
    assert np.max(np.abs(res.P["q"] - (np.floor(t) * 0.25 + on))) < 10 * rtol
