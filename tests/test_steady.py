"""The periodic steady state: Anderson-accelerated beats against the exact periodic solution
of a linear circuit, against brute force (plain beat after beat, to a far tighter tolerance),
and against the conservation of blood volume in a closed loop."""
import numpy as np
import pytest
from scipy.integrate import quad

import e2h_netlist as e2h
from e2h_netlist import NetlistError, SimulationError, metrics, steady
from e2h_netlist.integrators import cvode
from e2h_netlist.steady import relative_change
from conftest import circuit

TOL = 1e-6


def needs_cvode(model):
    reason = cvode.unavailable(model.functions)
    if reason is not None:
        pytest.skip(f"CVODE is not available: {reason}")


@pytest.fixture(scope="module")
def eye():
    model = e2h.compile(circuit("eye2heart.yaml"), backend="c")
    needs_cvode(model)
    return model


def reference_state(model, params=None):
    """Brute force far past tol (its rtol follows tol down): the periodic state to ~1e-9."""
    beat = model.periodic_steady_state(params=params, tol=1e-9, accelerate=False,
                                       max_beats=400)
    return beat.y[:, 0]


# --- a linear circuit: the exact periodic state ------------------------------------------

def windkessel_exact(p):
    """C dP/dt = Q_in(t) - P/Rd: P(0) of the periodic solution, and P(t) over the beat."""
    tau, T, C = p["Rd"] * p["C"], 60.0 / p["HR"], p["C"]

    def q(s):
        return p["Qmax"] * np.sin(np.pi * s / p["Tej"]) if s < p["Tej"] else 0.0

    def forced(t):  # the response over [0, t] from P(0) = 0
        return quad(lambda s: np.exp(-(t - s) / tau) * q(s), 0.0, t, points=[p["Tej"]],
                    epsabs=0, epsrel=1e-13, limit=200)[0] / C

    p0 = forced(T) / (1.0 - np.exp(-T / tau))
    return p0, lambda t: p0 * np.exp(-t / tau) + forced(t)


@pytest.mark.parametrize("backend, method", [("numpy", "BDF"), ("c", "CVODE")])
def test_windkessel_reaches_the_exact_periodic_state(backend, method):
    model = e2h.compile(circuit("windkessel3.yaml"), backend=backend)
    if method == "CVODE":
        needs_cvode(model)
    beat = model.periodic_steady_state(tol=1e-9, method=method)
    assert beat.method == method
    p0, exact = windkessel_exact(model.parameters)
    assert beat.P["p"][0] == pytest.approx(p0, rel=1e-8)
    tm = beat.t - beat.t[0]
    for k in range(0, len(tm), 250):  # the whole beat, not only its start
        assert beat.P["p"][k] == pytest.approx(exact(tm[k]), rel=1e-7)
    assert beat.beats <= 8  # brute force needs 24 beats here


# --- Eye2Heart ------------------------------------------------------------------------------

@pytest.mark.parametrize("params", [None, {"IOP": 30.0}])  # IOP 30: collapsing venules
def test_eye2heart_state_is_the_brute_force_state_in_far_fewer_beats(eye, params):
    beat = eye.periodic_steady_state(params=params, tol=TOL)
    assert beat.method == "CVODE" and beat.accelerated
    assert relative_change(reference_state(eye, params), beat.y[:, 0]) < TOL
    brute = eye.periodic_steady_state(params=params, tol=TOL, accelerate=False)
    assert brute.beats >= 35
    assert beat.beats <= brute.beats / 2


def test_the_returned_beat_is_periodic_and_conserves_blood_volume(eye):
    beat = eye.periodic_steady_state(tol=TOL)
    # the change reported is the returned beat's own, start to end
    assert beat.change < TOL
    assert relative_change(beat.y[:, 0], beat.y[:, -1]) == pytest.approx(beat.change, rel=1e-6)
    assert beat.t[-1] - beat.t[0] == pytest.approx(beat.period)
    # extrapolated starts are combinations of beat ends: the loop keeps its volume
    total = metrics.total_volume(beat)
    initial = metrics.total_volume(eye.simulate(t_end=1e-3, method="CVODE"))[0]
    assert np.max(np.abs(total - initial)) < 1e-7 * initial
    assert initial == pytest.approx(967.19, abs=0.005)  # docs/eye2heart-model.md §7


def test_every_beat_integrated_is_counted(eye, monkeypatch):
    calls = []
    real = cvode.beat
    monkeypatch.setattr(cvode, "beat", lambda *a, **k: calls.append(1) or real(*a, **k))
    seen = []
    beat = eye.periodic_steady_state(tol=TOL, progress=lambda k, change: seen.append(k))
    assert beat.beats == len(calls) == len(seen)
    assert seen == list(range(1, beat.beats + 1))


def test_starting_at_the_periodic_state_takes_a_beat_or_two(eye):
    start = dict(zip(eye.states, reference_state(eye)))
    beat = eye.periodic_steady_state(tol=TOL, y0=start)
    assert beat.beats <= 2


# --- scipy's path, and the errors -------------------------------------------------------------

def test_scipy_path_finds_the_same_state():
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="numpy")
    beat = model.periodic_steady_state(tol=1e-7)
    assert beat.method == "BDF"  # "auto" without compiled functions
    assert beat.change < 1e-7
    counted = []
    real = model.integrate
    model.integrate = lambda *a: counted.append(1) or real(*a)
    brute = model.periodic_steady_state(tol=1e-7, accelerate=False)
    del model.integrate
    assert brute.beats == len(counted)
    assert relative_change(brute.y[:, 0], beat.y[:, 0]) < 1e-6
    assert beat.beats < brute.beats


def test_no_periodic_state_within_max_beats_is_an_error(eye):
    with pytest.raises(SimulationError, match="within 3 beats"):
        eye.periodic_steady_state(tol=TOL, max_beats=3)


def test_a_netlist_without_a_period_has_no_periodic_state():
    model = e2h.compile(circuit("rc_ladder.yaml"))
    with pytest.raises(NetlistError, match="period"):
        model.periodic_steady_state()


# --- quasi-Newton shooting from a given monodromy -------------------------------------------

def test_monodromy_of_a_windkessel_is_its_decay_over_a_beat():
    """One state, C dP/dt = Q_in(t) - P / Rd: the beat map is affine with slope
    exp(-T / (Rd C)), whatever the inflow."""
    model = e2h.compile(circuit("windkessel3.yaml"), backend="c")
    needs_cvode(model)
    p = model.parameters
    beat = model.periodic_steady_state(tol=1e-9)
    jac = steady.monodromy(model, beat.y[:, 0])
    assert jac.shape == (1, 1)
    assert jac[0, 0] == pytest.approx(np.exp(-60.0 / p["HR"] / (p["Rd"] * p["C"])), rel=1e-6)
    # given its monodromy, the search is Newton's on an affine map, exact but for the
    # integration error: a coarse beat, one at the run's tolerance to correct its error,
    # the converged beat, and that beat again with its samples
    newton = model.periodic_steady_state(tol=1e-9, monodromy=jac)
    p0, _ = windkessel_exact(p)
    assert newton.P["p"][0] == pytest.approx(p0, rel=1e-8)
    assert newton.beats <= 4 < model.periodic_steady_state(tol=1e-9).beats


@pytest.mark.parametrize("params", [{"IOP": 30.0, "HR": 90.0}, {"R_crv2b": 2.0e3, "C_ven": 2.5e-5}])
def test_eye2heart_newton_from_the_nominal_monodromy_finds_the_periodic_state(eye, params):
    """A study's run: from the nominal periodic state (moved onto the run's own blood
    volume), steered by the nominal monodromy, to a point elsewhere (collapsing venules and
    another heart rate; another venous compliance): the state found is the brute-force
    one, the loop keeps the cold start's blood volume, and it takes fewer beats than
    Anderson's search from the same start."""
    from e2h_netlist.study.warmstart import conserve

    nominal = eye.periodic_steady_state(tol=1e-8)
    jac = steady.monodromy(eye, nominal.y[:, 0])
    start = conserve(eye, params, nominal.y[:, 0])
    beat = eye.periodic_steady_state(params=params, tol=TOL, monodromy=jac, y0=start)
    assert relative_change(reference_state(eye, params), beat.y[:, 0]) < TOL
    assert beat.change < TOL
    total = metrics.total_volume(beat)
    initial = metrics.total_volume(eye.simulate(t_end=1e-3, method="CVODE", params=params))[0]
    assert np.max(np.abs(total - initial)) < 1e-7 * initial
    anderson = eye.periodic_steady_state(params=params, tol=TOL, y0=start)
    assert beat.beats < anderson.beats


def test_a_step_beyond_the_model_backtracks_instead_of_starting_over(eye, monkeypatch):
    """Collapsing venules (IOP 30) with the low venous outlet resistance of variant H1,
    steered by the nominal monodromy from the nominal state: the first Newton steps go
    beyond where the beat map is near linear, and their beats change more than the one
    they came from. The search backtracks in its trust region (with the rejected step's
    secant) rather than handing over to Anderson's search, finds the brute-force state,
    and takes fewer beats than Anderson's search from the same start."""
    from e2h_netlist.study.warmstart import conserve

    params = {"R_crv2b": 1.35e3, "IOP": 30.0}
    nominal = eye.periodic_steady_state(tol=1e-8)
    jac = steady.monodromy(eye, nominal.y[:, 0])
    start = conserve(eye, params, nominal.y[:, 0])
    anderson = eye.periodic_steady_state(params=params, tol=TOL, y0=start)
    changes = []
    monkeypatch.setattr(steady, "_accelerated", lambda *a, **k: pytest.fail("handed over"))
    beat = eye.periodic_steady_state(params=params, tol=TOL, monodromy=jac, y0=start,
                                     progress=lambda beats, change: changes.append(change))
    assert any(b >= a for a, b in zip(changes, changes[1:]))  # a step was rejected
    assert relative_change(reference_state(eye, params), beat.y[:, 0]) < TOL
    assert beat.change < TOL and beat.beats < anderson.beats


def test_a_misleading_monodromy_still_finds_the_periodic_state(eye):
    """A model of the beat map with no contracting periodic state (every mode growing),
    and one that is merely wrong (every mode neutral but one): the search falls back on
    Anderson's and finds the brute-force state."""
    n = len(eye.states)
    for jac in (2.0 * np.eye(n), np.eye(n) * 0.999):
        beat = eye.periodic_steady_state(tol=TOL, monodromy=jac)
        assert relative_change(reference_state(eye), beat.y[:, 0]) < TOL


def test_a_monodromy_of_the_wrong_shape_is_refused(eye):
    with pytest.raises(NetlistError, match="monodromy must be a 23 x 23"):
        eye.periodic_steady_state(tol=TOL, monodromy=np.eye(3))


def test_invariants_are_the_circuits_conserved_quantities_from_the_same_samples():
    """steady.invariants draws its random states and times once per state count: the same
    numbers as the generator gives sample by sample (recomputed here that way, with the
    SVD on them), and the invariants are conserved (w . f = 0 at a state and time not
    among the samples)."""
    model = e2h.compile(circuit("closed_loop_heart.yaml"), backend="numpy")
    values, c = model.resolve({})
    period = model.netlist.period_value(values)
    y = model.start_vector(None, c)
    W = steady.invariants(model, c, y, period)
    n = len(y)
    scale = np.maximum(np.abs(y), 1e-3 * np.max(np.abs(y)) + 1e-12)
    rng = np.random.default_rng(0)
    columns = []
    for _ in range(2 * n + 4):
        ys = y + steady.SPREAD * scale * rng.standard_normal(n)
        f = np.asarray(model.functions.rhs(float(rng.uniform(0, period)), ys, c.tolist()))
        if np.all(np.isfinite(f)):
            columns.append(f / scale)
    U, s, _ = np.linalg.svd(np.column_stack(columns), full_matrices=True)
    s_full = np.zeros(n)
    s_full[:len(s)] = s
    ref = U[:, s_full <= steady.INVARIANT_RCOND * s[0]] / scale[:, None]
    assert W.shape[1] >= 1  # a closed loop conserves its blood volume
    np.testing.assert_array_equal(W, ref)
    other = y * (1.0 + 0.03 * np.random.default_rng(7).standard_normal(n))
    f = np.asarray(model.functions.rhs(0.37 * period, other, c.tolist()))
    assert np.max(np.abs(W.T @ f)) <= 1e-9 * np.max(np.abs(W)) * np.max(np.abs(f))
