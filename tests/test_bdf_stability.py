"""BDF's instability on lightly damped modes, and CVODE capped at order 2 where it pays.

The patient model 0104_0001 (svZeroDSolver's Vascular Model Repository case) rings at up to
8.8e3 rad/s damped at 17 /s; BDF orders 3-5 are unstable there over bands of steps
(e2h_netlist/integrators/stability.py), which holds CVODE's step at their stability limits
whatever the tolerance. Checked here: the bands against fixed-step BDF itself and the
orders' A(alpha) angles from the literature; and on the model, that CVODE capped at order 2
takes far fewer steps than at its own choice at a loose tolerance and is more accurate.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from e2h_netlist.integrators import stability

CASE = Path(__file__).parent / "svzerod_cases" / "vmr_0104_0001.json"
MODE = -17.4 + 8790j  # the model's fastest L-C mode (rad/s)


def bdf_radius(q: int, z: complex, steps: int = 4000) -> float:
    """How much fixed-step BDF order q on y' = lambda y (z = h lambda) multiplies its
    solution per step in the long run, measured by running it (a power iteration on the
    recurrence, from random start values, rescaled as it goes): > 1 where the order
    amplifies the mode."""
    coef = stability._characteristic(q)  # sum_j (zeta - 1)^j zeta^(q - j) / j
    # coef[0] y_{n+1} + coef[1] y_n + ... + coef[q] y_{n+1-q} = z y_{n+1}
    rng = np.random.default_rng(1)
    y = list(rng.standard_normal(q) + 1j * rng.standard_normal(q))
    log_size = 0.0
    for n in range(steps):
        rest = sum(coef[i] * y[-i] for i in range(1, q + 1))
        y = (y + [-rest / (coef[0] - z)])[-q:]
        if n == steps // 2:
            log_half = log_size + math.log(max(abs(v) for v in y))
        size = max(abs(v) for v in y)
        y = [v / size for v in y]
        log_size += math.log(size)
    return math.exp((log_size - log_half) / (steps - steps // 2 - 1))


@pytest.mark.parametrize("q", [3, 4, 5])
def test_bands_match_fixed_step_bdf(q):
    for h in (1e-6, 3e-5, 2e-4, 5e-4, 3e-3, 1e-2):
        z = h * MODE
        radius = bdf_radius(q, z)
        assert abs(radius - 1.0) > 1e-6, (q, h)  # clearly one side: the test can tell
        assert bool(stability.unstable(q, np.array([z]))[0]) == (radius > 1.0), (q, h)


@pytest.mark.parametrize("q", [3, 4, 5])
def test_angles_of_a_alpha_stability(q):
    alpha = stability.ANGLES[q]
    steps = np.logspace(-3, 3, 600)
    inside = np.exp(1j * (math.pi - alpha + 0.01))  # within the sector: stable at every h
    outside = np.exp(1j * (math.pi - alpha - 0.01))  # just outside: unstable at some h
    assert not stability.unstable(q, steps * inside).any()
    assert stability.unstable(q, steps * outside).any()


def test_order_two_cap_on_patient_model():
    import e2h_netlist as e2h
    from e2h_netlist import events
    from e2h_netlist.importers import import_svzerod
    from e2h_netlist.integrators import cvode

    imp = import_svzerod(str(CASE))
    model = e2h.compile(imp.netlist)
    values, c = model.resolve()
    y0 = model.start_vector(None, c)
    f = model.functions
    lam = stability.lightly_damped(stability.eigenvalues(f, 0.0, y0, c))
    assert np.min(np.abs(lam - MODE)) < 50.0  # the mode named above is the model's
    t1 = 2 * imp.period
    times = np.linspace(imp.period, t1, 200)
    breaks = events.of(model).breakpoints(model, c, 0.0, t1, values)
    s = cvode.solver(f)
    s.checks(None, 0, ())

    def run(rtol, order):
        s.start(c, 0.0, y0, t1, rtol, rtol, imp.period / 100.0, breaks=breaks,
                max_order=order)
        out, _, _ = s.advance(t1, times)
        return out, s.stats()["steps"]

    ref, _ = run(1e-12, 5)
    scale = np.max(np.abs(ref), axis=0)
    loose = 3e-6  # what the default path gives CVODE for rtol 1e-4
    (y5, n5), (y2, n2) = run(loose, 5), run(loose, 2)
    err5 = np.max(np.abs(y5 - ref) / scale)
    err2 = np.max(np.abs(y2 - ref) / scale)
    assert n2 < 0.5 * n5  # order 5 held at its stability limit, order 2 not
    assert err2 < err5
    (_, m5) = run(loose * 100, 5)  # 100 times looser: order 5's steps hardly fall
    assert m5 > 0.7 * n5
    again, n5_again = run(loose, 5)  # a later run is not left capped: as the first one
    assert abs(n5_again - n5) < 0.01 * n5
    assert np.max(np.abs(again - y5) / scale) < 1e-6


def test_jacobian_matches_finite_differences_along_the_run():
    """The step is held by stability, not by a wrong Jacobian: the analytic one (the
    implicit-function theorem through the junctions' Newton solves) agrees with central
    differences of the right-hand side at states along a period."""
    import e2h_netlist as e2h
    from e2h_netlist.importers import import_svzerod

    imp = import_svzerod(str(CASE))
    model = e2h.compile(imp.netlist)
    res = model.simulate(t_end=imp.period, t_eval=np.linspace(0.1, imp.period, 6))
    f, (_, c) = model.functions, model.resolve()
    cl = c.tolist()
    for t, y in zip(res.t, res.y.T):
        jac = np.zeros((f.n, f.n))
        jac[f.rows, f.cols] = f.jac_values(t, y, cl)
        d = 1e-7 * y * np.cos(np.arange(f.n))
        central = (np.asarray(f.rhs(t, y + d, cl)) - np.asarray(f.rhs(t, y - d, cl))) / 2
        assert np.max(np.abs(central - jac @ d)) < 1e-5 * np.max(np.abs(jac @ d)), t


def test_default_path_chooses_order_two_on_patient_model():
    """The automatic choice (stability.py): at rtol 1e-4 the run tries order 2 in its second
    period, keeps it, and lands closer to a finely resolved run than CVODE's own orders, in
    a fraction of their steps; at rtol 1e-8, where order 2 needs far more steps (as its
    steps guessed from the high orders' history say), no trial is run and the run is CVODE's
    own, step for step."""
    import e2h_netlist as e2h
    from e2h_netlist.importers import import_svzerod

    imp = import_svzerod(str(CASE))
    model = e2h.compile(imp.netlist)
    t1 = 6 * imp.period
    times = np.linspace(imp.period, t1, 500)
    ref = model.simulate(t_end=t1, t_eval=times, rtol=1e-10, atol=1e-10, max_order=5)

    def error(res):
        return max(np.max(np.abs(res.P[n] - ref.P[n])) / np.max(np.abs(ref.P[n]))
                   for n in ref.P if np.max(np.abs(ref.P[n])) > 0)

    auto = model.simulate(t_end=t1, t_eval=times, rtol=1e-4, atol=1e-4)
    high = model.simulate(t_end=t1, t_eval=times, rtol=1e-4, atol=1e-4, max_order=5)
    assert auto.stats["order_2_periods"] >= 3
    assert auto.stats["steps"] < 0.7 * high.stats["steps"]
    assert error(auto) < error(high)
    tight = model.simulate(t_end=t1, t_eval=times, rtol=1e-8, atol=1e-8)
    own = model.simulate(t_end=t1, t_eval=times, rtol=1e-8, atol=1e-8, max_order=5)
    assert tight.stats["order_trials"] == 0 and tight.stats["order_2_periods"] == 0
    assert tight.stats["steps"] == own.stats["steps"]
    np.testing.assert_array_equal(tight.y, own.y)
