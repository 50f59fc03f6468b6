"""Simulations against analytic solutions and independent computations."""
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import e2h_netlist as e2h
from conftest import circuit, netlist

RTOL = 1e-10
ATOL = 1e-10


def rel_err(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_rc_decay(compile_text):
    m = compile_text("""
        name: rc
        parameters: {R: 2.0, C: 0.5}
        elements:
          R1: {type: resistor, nodes: [a, ground], R: R}
          C1: {type: capacitor, nodes: [a, ground], C: C, p0: 100}
    """)
    t = np.linspace(0, 3, 31)
    res = m.simulate(t_end=3, t_eval=t, rtol=RTOL, atol=ATOL)
    exact = 100 * np.exp(-t / (2.0 * 0.5))
    assert rel_err(res.P["a"], exact) < 1e-7
    assert rel_err(res.Q["R1"], exact / 2.0) < 1e-7
    # the capacitor's flow is the charge leaving it: Q(C1) = -Q(R1)
    np.testing.assert_allclose(res.Q["C1"], -res.Q["R1"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.V["C1"], 0.5 * res.P["a"], rtol=1e-12)


def test_series_rlc_underdamped(compile_text):
    R, L, C, v0 = 0.4, 0.01, 0.05, 10.0
    m = compile_text(f"""
        name: rlc
        parameters: {{R: {R}, L: {L}, C: {C}}}
        elements:
          C1: {{type: capacitor, nodes: [top, ground], C: C, p0: {v0}}}
          L1: {{type: inductor, nodes: [top, mid], L: L}}
          R1: {{type: resistor, nodes: [mid, ground], R: R}}
    """)
    t = np.linspace(0, 0.5, 201)
    res = m.simulate(t_end=0.5, t_eval=t, rtol=RTOL, atol=ATOL)
    alpha = R / (2 * L)
    wd = np.sqrt(1 / (L * C) - alpha**2)
    # i(0) = 0, v(0) = v0: i(t) = v0/(L wd) e^{-alpha t} sin(wd t)
    i_exact = v0 / (L * wd) * np.exp(-alpha * t) * np.sin(wd * t)
    v_exact = v0 * np.exp(-alpha * t) * (np.cos(wd * t) + alpha / wd * np.sin(wd * t))
    assert rel_err(res.Q["L1"], i_exact) < 1e-6
    assert rel_err(res.P["top"], v_exact) < 1e-6
    np.testing.assert_allclose(res.P["mid"], R * res.Q["L1"], rtol=1e-12, atol=1e-12)


def test_windkessel_sinusoidal_inflow_phasor(compile_text):
    Rp, Rd, C, Q0, w, p0 = 0.05, 1.0, 1.5, 100.0, 2 * np.pi * 1.25, 80.0
    m = compile_text(f"""
        name: wk3
        parameters: {{Rp: {Rp}, Rd: {Rd}, C: {C}, Q0: {Q0}, w: {w!r}}}
        signals:
          q: "Q0*sin(w*t)"
        elements:
          inflow: {{type: flow_source, nodes: [ground, in], Q: q}}
          Rp: {{type: resistor, nodes: [in, p], R: Rp}}
          Cw: {{type: capacitor, nodes: [p, ground], C: C, p0: {p0}}}
          Rd: {{type: resistor, nodes: [p, ground], R: Rd}}
    """)
    t = np.linspace(0, 6, 601)
    res = m.simulate(t_end=6, t_eval=t, rtol=RTOL, atol=ATOL)
    Zc = Rd / (1 + 1j * w * Rd * C)  # the parallel RC's impedance
    p_ss = np.imag(Zc * Q0 * np.exp(1j * w * t))  # the response to Q0 sin(wt)
    p_exact = p_ss + (p0 - p_ss[0]) * np.exp(-t / (Rd * C))
    q = Q0 * np.sin(w * t)
    assert rel_err(res.P["p"], p_exact) < 1e-6
    assert rel_err(res.P["in"], p_exact + Rp * q) < 1e-6
    np.testing.assert_allclose(res.Q["inflow"], q, rtol=1e-12, atol=1e-9)


def test_rc_ladder_matches_matrix_exponential():
    m = e2h.compile(circuit("rc_ladder.yaml"))
    R, C, R_out = 0.5, 2.0, 1.0
    G = np.zeros((4, 4))
    for i in range(3):  # resistors between consecutive nodes
        G[i, i] += 1 / R
        G[i + 1, i + 1] += 1 / R
        G[i, i + 1] -= 1 / R
        G[i + 1, i] -= 1 / R
    G[3, 3] += 1 / R_out
    A = -G / C
    p0 = np.array([100, 50, 20, 0.0])
    t = np.linspace(0, 10, 21)
    res = m.simulate(t_end=10, t_eval=t, rtol=RTOL, atol=ATOL)
    exact = np.array([scipy.linalg.expm(A * tk) @ p0 for tk in t]).T
    for i in range(4):
        assert rel_err(res.P[f"n{i + 1}"], exact[i]) < 1e-6


def test_half_wave_rectifier_against_independent_solver(compile_text):
    Rv, Rl, C, amp, w = 0.1, 5.0, 0.2, 100.0, 2 * np.pi
    m = compile_text(f"""
        name: rectifier
        parameters: {{Rv: {Rv}, Rl: {Rl}, C: {C}, amp: {amp}, w: {w!r}}}
        elements:
          source: {{type: pressure_source, nodes: [s, ground], P: "amp*sin(w*t)"}}
          diode: {{type: valve, nodes: [s, out], R: Rv}}
          load: {{type: resistor, nodes: [out, ground], R: Rl}}
          Cl: {{type: capacitor, nodes: [out, ground], C: C}}
    """)
    t = np.linspace(0, 3, 301)
    res = m.simulate(t_end=3, t_eval=t, rtol=RTOL, atol=ATOL, max_step=1e-3)

    def f(tt, y):
        vs = amp * np.sin(w * tt)
        return [(max(vs - y[0], 0.0) / Rv - y[0] / Rl) / C]

    ref = solve_ivp(f, (0, 3), [0.0], t_eval=t, rtol=1e-12, atol=1e-12, max_step=1e-3,
                    method="Radau")
    assert rel_err(res.P["out"], ref.y[0]) < 1e-5
    assert np.all(res.Q["diode"] >= 0)
    # a pressure source pushing blood into s reports a negative flow (a -> b is s -> ground)
    np.testing.assert_allclose(res.Q["source"], -res.Q["diode"], atol=1e-12)


def test_resistor_mesh_against_direct_linear_solve(compile_text):
    """A 3x3 mesh of compliance-free nodes driven by a pressure source and one compliance."""
    n = 3
    lines = []
    for i in range(n):
        for j in range(n):
            if j + 1 < n:
                lines.append(f"  Rh{i}{j}: {{type: resistor, nodes: [m{i}{j}, m{i}{j + 1}], "
                             f"R: {1 + i + 2 * j}}}")
            if i + 1 < n:
                lines.append(f"  Rv{i}{j}: {{type: resistor, nodes: [m{i}{j}, m{i + 1}{j}], "
                             f"R: {2 + j + i}}}")
    text = "\n".join([
        "name: mesh",
        "elements:",
        "  src: {type: pressure_source, nodes: [drive, ground], P: 100}",
        "  Rin: {type: resistor, nodes: [drive, m00], R: 0.5}",
        "  Rout: {type: resistor, nodes: [m22, ground], R: 0.7}",
        "  Ccorner: {type: capacitor, nodes: [m20, ground], C: 0.3, p0: 10}",
        *lines,
    ])
    m = e2h.compile(e2h.load(text))
    assert m.states == ["Ccorner"]
    res = m.simulate(t_end=0.5, t_eval=[0.0, 0.2, 0.5], rtol=RTOL, atol=ATOL)
    net = m.netlist
    nodes = [f"m{i}{j}" for i in range(n) for j in range(n) if (i, j) != (2, 0)]
    idx = {name: k for k, name in enumerate(nodes)}
    for k in range(3):
        pc = res.P["m20"][k]
        G = np.zeros((len(nodes), len(nodes)))
        b = np.zeros(len(nodes))
        known = {"drive": 100.0, "ground": 0.0, "m20": pc}
        for name, el in net.elements.items():
            if el.type != "resistor":
                continue
            g = 1 / float(el.fields["R"].tree.value)
            a, bnode = el.nodes
            for x, y in ((a, bnode), (bnode, a)):
                if x in idx:
                    G[idx[x], idx[x]] += g
                    if y in idx:
                        G[idx[x], idx[y]] -= g
                    else:
                        b[idx[x]] += g * known[y]
        direct = np.linalg.solve(G, b)
        for name, i in idx.items():
            assert abs(res.P[name][k] - direct[i]) < 1e-9 * 100


def test_closed_loop_conserves_volume():
    m = e2h.compile(circuit("closed_loop_heart.yaml"))
    res = m.simulate(t_end=10, rtol=1e-10, atol=1e-10)
    total = res.V["LV"] + res.V["C_art"] + res.V["C_ven"]
    # chamber volume V and the stressed capacitor volumes: all the blood of the loop
    assert np.max(np.abs(total - total[0])) / total[0] < 1e-9
    # valves never let blood back
    assert res.Q["aortic_valve"].min() >= 0 and res.Q["mitral_valve"].min() >= 0


def test_series_valve_through_compliance_free_node(compile_text):
    """R_LV then an ideal valve, through a node without compliance (as in Eye2Heart)."""
    text = """
        name: series_valve
        period: 1
        parameters: {R1: 0.02, Rv: 0.01, Ca: 1.0, Rs: 1.0}
        signals:
          elastance: "0.1 + 2*where(t % 1 < 0.4, sin(pi*(t % 1)/0.4), 0)"
        elements:
          LV: {type: chamber, nodes: [lv, ground], E: elastance, v0: 120}
          R_LV: {type: resistor, nodes: [lv, lv_out], R: R1}
          valve: {type: valve, nodes: [lv_out, art], R: Rv}
          C_art: {type: capacitor, nodes: [art, ground], C: Ca, p0: 70}
          R_sys: {type: resistor, nodes: [art, ven], R: Rs}
          C_ven: {type: capacitor, nodes: [ven, ground], C: 30, p0: 5}
          mitral: {type: valve, nodes: [ven, lv], R: 0.005}
    """
    m = compile_text(text)
    t = np.linspace(0, 3, 301)
    res = m.simulate(t_end=3, t_eval=t, rtol=RTOL, atol=ATOL, max_step=1e-3)

    def f(tt, y):
        v, pa, pv = y
        e = 0.1 + 2 * (np.sin(np.pi * (tt % 1) / 0.4) if tt % 1 < 0.4 else 0.0)
        plv = e * v
        q_out = max(plv - pa, 0.0) / (0.02 + 0.01)
        q_in = max(pv - plv, 0.0) / 0.005
        q_sys = (pa - pv) / 1.0
        return [q_in - q_out, (q_out - q_sys) / 1.0, (q_sys - q_in) / 30.0]

    ref = solve_ivp(f, (0, 3), [120, 70, 5], t_eval=t, rtol=1e-12, atol=1e-12, max_step=1e-3,
                    method="Radau")
    assert rel_err(res.V["LV"], ref.y[0]) < 1e-5
    assert rel_err(res.P["art"], ref.y[1]) < 1e-5
    q_out = res.Q["valve"]
    np.testing.assert_allclose(res.Q["R_LV"], q_out, atol=1e-12)
    # the internal node sits R_LV * Q below the ventricle, and at P(lv) when closed
    np.testing.assert_allclose(res.P["lv_out"], res.P["lv"] - 0.02 * q_out, atol=1e-9)


def test_leaky_valve_and_pressure_dependent_resistance(compile_text):
    text = """
        name: leaky
        parameters: {k0: 0.5, Kp: 2.0, Kl: 10.0}
        elements:
          src: {type: pressure_source, nodes: [s, ground], P: "20*sin(2*pi*t)"}
          valve: {type: valve, nodes: [s, a], R: 0.5, R_closed: 5.0}
          Ca: {type: capacitor, nodes: [a, ground], C: 0.1, p0: 1}
          tube: {type: resistor, nodes: [a, ground], R: "starling_tube(P(a) - 3, k0, Kp, Kl)"}
    """
    m = compile_text(text)
    t = np.linspace(0, 2, 201)
    res = m.simulate(t_end=2, t_eval=t, rtol=RTOL, atol=ATOL, max_step=1e-3)

    def tube(dp):
        if dp >= 0:
            return (1 / 0.5) * (1 + dp / (2.0 * 10.0)) ** -4
        return (1 / 0.5) * (1 - dp / 2.0) ** (4 / 3)

    def f(tt, y):
        ps = 20 * np.sin(2 * np.pi * tt)
        dp = ps - y[0]
        q_valve = dp / 0.5 if dp > 0 else dp / 5.0
        return [(q_valve - y[0] / tube(y[0] - 3)) / 0.1]

    ref = solve_ivp(f, (0, 2), [1.0], t_eval=t, rtol=1e-12, atol=1e-12, max_step=1e-3,
                    method="Radau")
    assert rel_err(res.P["a"], ref.y[0]) < 1e-5
    assert res.Q["valve"].min() < 0  # it leaks back


def test_capacitor_between_internal_nodes(compile_text):
    """A series RC: the capacitor's group has no ground and one unknown pressure."""
    m = compile_text("""
        name: series_rc
        parameters: {R1: 1.0, R2: 3.0, C: 0.25, Vs: 12}
        elements:
          src: {type: pressure_source, nodes: [s, ground], P: Vs}
          R1: {type: resistor, nodes: [s, a], R: R1}
          Cs: {type: capacitor, nodes: [a, b], C: C}
          R2: {type: resistor, nodes: [b, ground], R: R2}
    """)
    t = np.linspace(0, 3, 31)
    res = m.simulate(t_end=3, t_eval=t, rtol=RTOL, atol=ATOL)
    tau = (1.0 + 3.0) * 0.25
    vc = 12 * (1 - np.exp(-t / tau))
    i = 12 / 4.0 * np.exp(-t / tau)
    assert rel_err(res.P["a"] - res.P["b"], vc) < 1e-7
    assert rel_err(res.Q["R2"], i) < 1e-7
    np.testing.assert_allclose(res.P["b"], 3.0 * i, rtol=1e-6, atol=1e-9)


def test_node_between_valves_and_resistor_is_solved_exactly(compile_text):
    """A compliance-free node fed through two valves and drained by a resistor."""
    m = compile_text("""
        name: two_valves
        elements:
          s1: {type: pressure_source, nodes: [a, ground], P: "10*sin(2*pi*t)"}
          s2: {type: pressure_source, nodes: [b, ground], P: "10*cos(2*pi*t)"}
          v1: {type: valve, nodes: [a, n], R: 1.0}
          v2: {type: valve, nodes: [b, n], R: 2.0}
          Rn: {type: resistor, nodes: [n, c], R: 4.0}
          Cc: {type: capacitor, nodes: [c, ground], C: 0.5}
          Rc: {type: resistor, nodes: [c, ground], R: 3.0}
    """)
    t = np.linspace(0, 2, 401)
    res = m.simulate(t_end=2, t_eval=t, rtol=RTOL, atol=ATOL, max_step=1e-3)
    # at every sample, Kirchhoff's law at n holds with each valve in its true state
    pa, pb, pn, pc = (res.P[k] for k in "abnc")
    q1 = np.where(pa > pn, (pa - pn) / 1.0, 0.0)
    q2 = np.where(pb > pn, (pb - pn) / 2.0, 0.0)
    np.testing.assert_allclose(q1 + q2, (pn - pc) / 4.0, atol=1e-9)
    np.testing.assert_allclose(res.Q["v1"], q1, atol=1e-9)

    def node(ps1, ps2, p_c):  # independent: bisection on the monotone residual
        lo, hi = -50.0, 50.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            r = max(ps1 - mid, 0) / 1.0 + max(ps2 - mid, 0) / 2.0 - (mid - p_c) / 4.0
            lo, hi = (mid, hi) if r > 0 else (lo, mid)
        return 0.5 * (lo + hi)

    def f(tt, y):
        pn_ = node(10 * np.sin(2 * np.pi * tt), 10 * np.cos(2 * np.pi * tt), y[0])
        return [((pn_ - y[0]) / 4.0 - y[0] / 3.0) / 0.5]

    ref = solve_ivp(f, (0, 2), [0.0], t_eval=t, rtol=1e-11, atol=1e-11, max_step=1e-3)
    assert rel_err(pc, ref.y[0]) < 1e-5


def test_periodic_table_flow_source(compile_text):
    m = compile_text("""
        name: table_rc
        parameters: {R: 1.0, C: 0.5}
        signals:
          inflow:
            table: {t: [0.0, 0.2, 0.5, 1.0], value: [0, 50, 10, 0]}
            periodic: true
        elements:
          q: {type: flow_source, nodes: [ground, a], Q: inflow}
          R1: {type: resistor, nodes: [a, ground], R: R}
          C1: {type: capacitor, nodes: [a, ground], C: C, p0: 2}
    """)
    t = np.linspace(0, 3, 301)
    res = m.simulate(t_end=3, t_eval=t, rtol=RTOL, atol=ATOL, max_step=0.01)
    tt, vv = [0.0, 0.2, 0.5, 1.0], [0, 50, 10, 0]

    def f(time, y):
        return [(np.interp(time % 1.0, tt, vv) - y[0] / 1.0) / 0.5]

    ref = solve_ivp(f, (0, 3), [2.0], t_eval=t, rtol=1e-12, atol=1e-12, max_step=0.01)
    np.testing.assert_allclose(res.Q["q"], np.interp(t % 1.0, tt, vv), atol=1e-9)
    assert rel_err(res.P["a"], ref.y[0]) < 1e-5


def test_chamber_with_time_varying_unstressed_volume(compile_text):
    m = compile_text("""
        name: chamber_v0
        parameters: {E: 0.5, R: 2.0}
        elements:
          ch: {type: chamber, nodes: [c, ground], E: E, V0: "10 + 5*sin(t)", U: 1, v0: 50}
          R1: {type: resistor, nodes: [c, ground], R: R}
    """)
    t = np.linspace(0, 5, 51)
    res = m.simulate(t_end=5, t_eval=t, rtol=RTOL, atol=ATOL)

    def f(time, y):
        return [-(0.5 * (y[0] - 10 - 5 * np.sin(time)) + 1) / 2.0]

    ref = solve_ivp(f, (0, 5), [50.0], t_eval=t, rtol=1e-12, atol=1e-12)
    assert rel_err(res.V["ch"], ref.y[0]) < 1e-6
    np.testing.assert_allclose(res.P["c"], 0.5 * (res.V["ch"] - 10 - 5 * np.sin(t)) + 1,
                               rtol=1e-10)


def test_odd_names_in_every_namespace(compile_text):
    m = compile_text("""
        name: odd
        parameters: {I: 2.0, N: 0.5, S: 1, Q: 3, gamma: 4, lambda: 1.5, E: 0.25, class: 1}
        signals:
          int: "S*exp(-t)"
        elements:
          E: {type: capacitor, nodes: [in, ground], C: N, p0: Q}
          lambda: {type: resistor, nodes: [in, int], R: I}
          S: {type: resistor, nodes: [int, ground], R: gamma}
          Q: {type: flow_source, nodes: [ground, in], Q: int}
    """)
    assert m.states == ["E"]
    t = np.linspace(0, 2, 21)
    res = m.simulate(t_end=2, t_eval=t, rtol=RTOL, atol=ATOL)

    def f(time, y):
        return [(np.exp(-time) - y[0] / 6.0) / 0.5]

    ref = solve_ivp(f, (0, 2), [3.0], t_eval=t, rtol=1e-12, atol=1e-12)
    assert rel_err(res.P["in"], ref.y[0]) < 1e-7
    np.testing.assert_allclose(res.Q["Q"], np.exp(-t), rtol=1e-12)


def test_flow_source_reports_its_own_flow(compile_text):
    m = compile_text("""
        name: fs
        elements:
          q: {type: flow_source, nodes: [ground, a], Q: 5}
          R1: {type: resistor, nodes: [a, ground], R: 2}
          C1: {type: capacitor, nodes: [a, ground], C: 1}
    """)
    res = m.simulate(t_end=1.0)
    np.testing.assert_allclose(res.Q["q"], 5.0)
    np.testing.assert_allclose(res.P["ground"], 0.0)
