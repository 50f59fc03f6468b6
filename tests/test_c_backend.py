"""The C backend against the numpy backend: the same numbers from two printers and two runtimes.

Both backends print the same common-subexpression program (sympy's C99 and Python printers),
so they agree to rounding; the contract asks for 1e-9 relative, which is what is asserted.
"""
import numpy as np
import pytest

import e2h_netlist as e2h
from conftest import circuit, netlist

RTOL = 1e-9
SHIPPED = ["windkessel3", "rc_ladder", "closed_loop_heart", "eye2heart"]

# valves (one leaky), a chamber, periodic and held tables, tube laws, where/min/max/abs/%,
# a pressure-dependent resistance in series with an ideal valve (an interior node)
MIXED = """
name: mixed
period: T
parameters:
  T: 0.9
  Emin: 0.05
  Emax: 2.2
  R_in: 0.01
  R_out: 0.02
  Rleak: 50
  C1: 1.2
  C2: 30
  L1: 0.002
  R_sys: 0.9
  k0: 0.01
  Kp: 2.0
  Kl: 30
signals:
  act: "where(t % T < 0.3, 0.5*(1 - cos(2*pi*(t % T)/0.3)), 0)"
  drive: {table: {t: [0.0, 0.2, 0.5, 0.9], value: [0, 3, 1, 0]}, periodic: true}
  ramp: {table: {t: [0.1, 0.4], value: [1, 2]}}
elements:
  LV: {type: chamber, nodes: [lv, ground], E: "Emin + (Emax - Emin)*act", U: drive, V0: 5, v0: 100}
  av: {type: valve, nodes: [lv, art], R: R_out, R_closed: Rleak}
  Cart: {type: capacitor, nodes: [art, ground], C: C1, p0: 80}
  Rt: {type: resistor, nodes: [art, mid], R: "R_sys*ramp + abs(P(art) - P(ven))*1e-4"}
  Lt: {type: inductor, nodes: [mid, ven], L: L1, q0: 5}
  Cven: {type: capacitor, nodes: [ven, ground], C: C2, p0: 8}
  tube: {type: resistor, nodes: [ven, ven2],
         R: "starling_tube(P(ven) - 7, k0, Kp, Kl) + laplace_tube(P(ven) - 3, k0, Kp, Kl)"}
  mv: {type: valve, nodes: [ven2, lv], R: "max(R_in, 0.005, min(R_in*2, 0.1))"}
"""

# every name a C keyword or a name sympy gives a meaning to
KEYWORDS = """
name: keywords
parameters:
  int: 1.0
  double: 2.0
  E: 0.5
  I: 3
  N: 1.5
  S: 0.1
  Q: 10
  gamma: 0.8
  return: 4
signals:
  static: "Q*(1 + 0.5*sin(2*pi*t))"
elements:
  in: {type: flow_source, nodes: [ground, for], Q: static}
  void: {type: resistor, nodes: [for, while], R: int}
  char: {type: capacitor, nodes: [while, ground], C: double, p0: 10}
  if: {type: resistor, nodes: [while, ground], R: "E + gamma*I + N"}
  else: {type: inductor, nodes: [while, goto], L: S, q0: 0}
  case: {type: resistor, nodes: [goto, ground], R: return}
"""

# a pressure source driven by a table, a flow source, a leaky valve into a compliance-free node
SOURCES = """
name: sources
period: 1.0
parameters: {Rs: 0.1, Rv: 0.05, Rl: 20, Rd: 1.5, C: 2.0}
signals:
  p_drive: {table: {t: [0.0, 0.3, 1.0], value: [10, 120, 10]}, periodic: true}
  q_extra: "2*max(0, sin(2*pi*t))"
elements:
  src: {type: pressure_source, nodes: [s, ground], P: p_drive}
  Rs: {type: resistor, nodes: [s, j], R: Rs}
  valve: {type: valve, nodes: [j, a], R: Rv, R_closed: Rl}
  extra: {type: flow_source, nodes: [ground, a], Q: q_extra}
  Ca: {type: capacitor, nodes: [a, ground], C: C, p0: 50}
  Rd: {type: resistor, nodes: [a, ground], R: Rd}
"""

# no state at all: every output is algebraic
NO_STATE = """
name: nostate
parameters: {R1: 2.0}
elements:
  src: {type: pressure_source, nodes: [a, ground], P: "10*sin(t)"}
  R1: {type: resistor, nodes: [a, ground], R: R1}
"""

WRITTEN = {"mixed": MIXED, "keywords": KEYWORDS, "sources": SOURCES, "nostate": NO_STATE}


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("E2H_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        yield


def _load(name):
    return e2h.load(circuit(f"{name}.yaml")) if name in SHIPPED else netlist(WRITTEN[name])


@pytest.fixture(scope="module")
def models():
    made = {}

    def get(name):
        if name not in made:
            net = _load(name)
            made[name] = (e2h.compile(net, backend="c"), e2h.compile(net, backend="numpy"))
            assert made[name][0].backend == "c"
        return made[name]
    return get


def assert_close(a, b, rtol=RTOL):
    """|a - b| <= rtol |b| elementwise, with the scale of the whole array as the floor."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    scale = np.max(np.abs(b), initial=0.0)
    assert np.all(np.abs(a - b) <= rtol * np.maximum(np.abs(b), 1e-3 * scale) + 1e-300), \
        np.max(np.abs(a - b))


@pytest.mark.parametrize("name", SHIPPED + list(WRITTEN))
def test_functions_agree_at_random_states(models, name):
    mc, mn = models(name)
    fc, fn = mc.functions, mn.functions
    _, c = mn.resolve()
    p = c[:len(mn.equations.parameters)]
    assert_close(fc.constants(p), fn.constants(p))
    cl = c.tolist()
    y0 = fn.initial(cl)
    assert_close(fc.initial(cl), y0)
    rng = np.random.default_rng(4)
    period = mn.period or 1.0
    ys, ts = [], []
    for _ in range(40):
        y = y0 * (1 + 0.3 * rng.standard_normal(y0.size)) + rng.standard_normal(y0.size)
        t = rng.uniform(-0.5, 3.5) * period
        ys.append(y), ts.append(t)
        assert_close(fc.rhs(t, y, cl), fn.rhs(t, y, cl))
        assert_close(fc.jac_values(t, y, cl), fn.jac_values(t, y, cl))
    ts, ys = np.array(ts), np.array(ys).T
    assert_close(fc.outputs(ts, ys, cl), fn.outputs(ts, ys, cl))
    assert fc.rows is fn.rows or np.array_equal(fc.rows, fn.rows)


@pytest.mark.parametrize("name", ["windkessel3", "closed_loop_heart", "eye2heart"] +
                         list(WRITTEN))
def test_simulations_agree(models, name):
    mc, mn = models(name)
    t_end = mn.period or 2.0
    t_eval = np.linspace(0.0, t_end, 201)
    rc = mc.simulate(t_end=t_end, t_eval=t_eval, method="BDF")  # one integrator, two backends
    rn = mn.simulate(t_end=t_end, t_eval=t_eval, method="BDF")
    assert_close(rc.y, rn.y)
    for kind in ("P", "Q", "V"):
        for key, values in getattr(rn, kind).items():
            assert_close(getattr(rc, kind)[key], values)


def test_parameter_overrides_reach_the_library(models):
    mc, mn = models("windkessel3")
    rc = mc.simulate(t_end=1.6, params={"HR": 90, "Rd": 1.3}, t_eval=[1.6], method="BDF")
    rn = mn.simulate(t_end=1.6, params={"HR": 90, "Rd": 1.3}, t_eval=[1.6], method="BDF")
    base = mc.simulate(t_end=1.6, t_eval=[1.6], method="BDF")
    assert_close(rc.y, rn.y)
    assert abs(rc.y[0, -1] - base.y[0, -1]) > 1.0  # the override changed the result


def test_rc_ladder_matches_the_matrix_exponential(models):
    """Independent of both backends: the linear circuit's exact solution."""
    from scipy.linalg import expm

    mc, _ = models("rc_ladder")
    R, C, R_out = 0.5, 2.0, 1.0
    g = np.array([1 / R, 1 / R, 1 / R, 1 / R_out])
    A = np.zeros((4, 4))
    for k in range(3):  # resistor k joins nodes k and k+1
        A[k, k] -= g[k]
        A[k, k + 1] += g[k]
        A[k + 1, k + 1] -= g[k]
        A[k + 1, k] += g[k]
    A[3, 3] -= g[3]
    A /= C
    y0 = np.array([100.0, 50.0, 20.0, 0.0])
    res = mc.simulate(t_end=3.0, t_eval=[3.0], rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(res.y[:, -1], expm(A * 3.0) @ y0, rtol=1e-7)
