"""Which BDF orders stay stable on a circuit's lightly damped modes at a given step.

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
order 2 (A-stable) the same run takes 45,000 steps to 4.5e-4.

Which order wins depends on the tolerance: at the default one (rtol 1e-8) order 2 needs
1.3 million steps for the accuracy asked, and the high orders at their stability limit are
the cheapest; the run cannot tell in advance (a trial at a period's start sees the systolic
upstroke, where order 2 needs the smaller steps, not the diastole where it wins 4-fold), so
the default path leaves the order to CVODE. ``Solver.start(max_order=...)`` caps it, and
``bench/bdf_orders.py`` measures both side by side; :func:`unstable` gives the bands.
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
