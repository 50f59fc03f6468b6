"""Which BDF orders stay stable on a circuit's lightly damped modes, and when order 2 pays.

BDF of orders 1 and 2 is A-stable; orders 3, 4 and 5 are only A(alpha)-stable (alpha =
86.0, 73.4 and 51.8 degrees): an eigenvalue of the Jacobian closer to the imaginary axis
than that (an oscillation damped by less than cos(alpha) of its frequency: 7 % for order 3)
makes them unstable over a whole band of steps. A vessel's L-C modes are such: svZeroDSolver's
patient model 0104_0001 rings at up to 8.8e3 rad/s damped at 17 /s (0.2 %), and orders 3-5
are unstable for every step from 2.3e-5, 4.1e-5 and 8.3e-5 s up to 1e-3 s and beyond (the
lower modes' bands reach 4e-2 s). CVODE's order selection looks at accuracy alone, so it
keeps the high orders and its error test holds the step at their stability limit, whatever
the tolerance: 174,000 steps at rtol 1e-4, 195,000 at 1e-8, and at 1e-4 the ringing, amplified
up to the error test's level, costs accuracy (1e-2 of the peaks) as well as time. Capped at
order 2 (A-stable) the same run takes 45,000 steps to 4.5e-4. CVODE's own stability limit
detection (``CVodeSetStabLimDet``) does not get there: it lowers the order one at a time,
to orders 4 and 3 that are unstable too, and the order climbs back; on the same model it
took 208,000-305,000 steps at rtol 1e-8 to 1e-4 and was less accurate at every tolerance
(2.3e-3 at 1e-5 where CVODE's own orders reach 6.6e-4 and order 2 1.1e-4).

Which cap wins depends on the tolerance and cannot be told from the circuit alone: at rtol
1e-8 order 2 needs 1.3 million steps for the accuracy asked, and the high orders at their
stability limit are the cheapest; a trial of order 2 over a phase of a period misjudges (a
period's phases differ: the systolic upstroke is not the diastole). Whole periods do compare,
so the default path chooses by them, in the driver (``choose_order`` in cvode_driver.c),
for a run of a netlist with a ``period``:

1. Only where order 2 can pay at all: some mode of the Jacobian at the start lies outside
   order 3's stable sector (:func:`order_two_may_pay`, found once per parameter set; a
   circuit of more than EIGEN_LIMIT states is taken as such), and the run spans at least
   five periods (``cvode.TRIAL_PERIODS``: a measured period, a trial, and periods after it
   to repay a lost trial). Elsewhere the run is CVODE's own, step for step; the beats of
   a periodic steady state, one period each, carry the choice from beat to beat instead
   (``cvode.BeatOrders``: order 2 first, CVODE's own tried against it on the next beat).
2. Period 0, at CVODE's own orders, records its cost (Newton iterations and LU
   factorisations) at 32 phase points, and a guess of the steps order 2 would take (its
   error test on the high orders' third derivative). Where that guess is below four times
   the steps taken, period 1 tries order 2 (a restart: CVODE keeps an order above a lowered
   cap). The guess errs high where the high orders ring at their limit (the ringing
   inflates the derivative: twelvefold on 0104_0001 at rtol 1e-4) and is close where they
   are held by accuracy (141,000 steps a period guessed at rtol 1e-8, 129,000 taken), so
   it skips only trials that are hopeless. Period 0 holds the start's transient: a
   reference it inflates is lenient, and the choice made on it is revisited (3).
3. The trial gives up, back to the high orders, as soon as it cannot win (its cost above
   0.9 of the measured period's) or is 3 % of a period behind at the same phase (7 % in
   its first eighth: order 2 first follows the ringing the high orders held at their
   error test's level, until it has decayed). A trial that holds on for the whole period
   and costs at most 0.9 of the measured one wins, and order 2 stays; the other cap is
   tried again four periods later (eight, sixteen ... after each lost trial).

Both caps meet the error test at every step, so the choice changes what a run costs, not
what it promises; order 2 is kept only where it took fewer steps for the same local error,
and the choice was at least as accurate as CVODE's own orders at every tolerance measured
(the patient model at rtol 1e-8 to 1e-3 against a finely resolved run; the L-C branch of
tests/test_max_order.py against its exact solution at 1e-8 to 1e-4). Order 2 throughout is
not: on that branch at rtol 1e-8 it errs by 1.7e-6 where the high orders err by 4.3e-7 (more
steps, each with its local error), and the choice does not take it there.
On 0104_0001 at rtol 1e-4 the run takes 58,000 steps (order 2 from period 1) against
176,000, at 4.3e-4 of the peaks against 1.05e-2; at rtol 1e-8 it is CVODE's own, step for
step (no trial: order 2 guessed 6.7 times as dear). A lost trial costs more than its own
steps where the high orders ring: back at them, the run first rebuilds the ringing that
order 2 damped (the L-C branch at rtol 1e-8: 84,000 steps against CVODE's own 68,000). ``result.stats`` counts the ``order_trials`` and the
``order_2_periods``; ``max_order=`` (``simulate``, ``periodic_steady_state``, ``e2h-simulate
--max-order``) fixes the cap instead. ``bench/bdf_orders.py`` measures the caps and the
choice side by side; :func:`unstable` gives the bands.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

MAX_ORDER = 5  # CVODE's BDF
# the A(alpha) angles of BDF orders 3, 4, 5 (Hairer & Wanner, Table V.2.3): an eigenvalue
# within this angle of the negative real axis leaves that order stable at every step
ANGLES = {3: math.radians(86.03), 4: math.radians(73.35), 5: math.radians(51.84)}
SLACK = 1e-9  # a root this far outside the unit circle still counts as on it
EIGEN_LIMIT = 300  # states: up to here the eigenvalues are found (dense, some 20 ms)


def _characteristic(q: int) -> np.ndarray:
    """Coefficients (highest power first) of sum_j (zeta - 1)^j zeta^(q - j) / j, the left
    side of BDF order q applied to y' = lambda y with y_n = zeta^n (the right side: z zeta^q,
    z = h lambda)."""
    c = np.zeros(q + 1)
    for j in range(1, q + 1):
        p = np.poly1d([1.0, -1.0]) ** j * np.poly1d([1.0] + [0.0] * (q - j))
        c += np.pad(p.coeffs, (q + 1 - len(p.coeffs), 0)) / j
    return c


def unstable(q: int, z: np.ndarray) -> np.ndarray:
    """For each z = h lambda: whether BDF order q amplifies that mode (a root of its
    characteristic polynomial outside the unit circle)."""
    z = np.asarray(z, dtype=complex).ravel()
    if q <= 2 or z.size == 0:
        return np.zeros(z.shape, dtype=bool)
    c = _characteristic(q).astype(complex)
    lead = c[0] - z  # zeta^q's coefficient, for each z
    companion = np.zeros((z.size, q, q), dtype=complex)
    companion[:, 0, :] = -c[None, 1:] / lead[:, None]
    companion[:, np.arange(1, q), np.arange(q - 1)] = 1.0
    return np.max(np.abs(np.linalg.eigvals(companion)), axis=1) > 1.0 + SLACK


def lightly_damped(eigenvalues: np.ndarray, q: int = 5) -> np.ndarray:
    """The decaying eigenvalues outside order q's stable sector (q = 5, the narrowest:
    those that make some order above 2 unstable at some step; q = 3: those that make every
    order above 2 unstable over a band of steps)."""
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    decaying = lam.real < 0.0
    angle = np.abs(np.angle(-lam))
    return lam[decaying & (angle > ANGLES[q])]


def order_two_may_pay(functions: Any, t: float, y: np.ndarray, c: np.ndarray) -> bool:
    """Whether capping CVODE at order 2 can pay on this circuit at all: some mode of its
    Jacobian at (t, y) lies outside order 3's stable sector, so that orders 3, 4 and 5 are
    all unstable over a band of steps (lower orders' own choice cannot escape it). Circuits
    of more than EIGEN_LIMIT states are not analysed (a dense eigen-decomposition would
    cost more than a period): for them, True."""
    if int(functions.n) == 0:
        return False
    if int(functions.n) > EIGEN_LIMIT:
        return True
    with np.errstate(all="ignore"):
        lam = eigenvalues(functions, t, y, c)
    if not np.all(np.isfinite(lam)):
        return True
    return bool(lightly_damped(lam, 3).size)



def eigenvalues(functions: Any, t: float, y: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The eigenvalues of a compiled circuit's Jacobian (its ``jac_values`` at the entries
    ``rows``, ``cols``) at (t, y) under the constants c, dense: for small circuits."""
    jac = np.zeros((functions.n, functions.n))
    jac[functions.rows, functions.cols] = functions.jac_values(t, y, list(c))
    return np.linalg.eigvals(jac)
