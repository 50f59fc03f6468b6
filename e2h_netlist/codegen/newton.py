"""Newton's method for the implicit clusters, run inside every right-hand-side evaluation.

Why Newton inside the right-hand side, and not a DAE integrator (SUNDIALS IDA): the circuit
stays an ODE in its states, so every integrator (scipy's BDF, Radau and LSODA, CVODE through
the compiled driver), the periodic steady state and the restarts work unchanged, and the
explicit circuits' code is not touched at all. The implicit part is small and local: one
unknown pressure per compliance-free junction of a vessel tree, each cluster solved on its
own, in dependency order, so the cost grows with the number of clusters, not with its
square; and the state Jacobian stays exact by the implicit-function theorem (the
derivation writes dz/dx = -G^-1 dg/dx per cluster, ``equations._jacobian``).

Each cluster k's generated *step* function returns its residuals g (the net outflow of each
of its groups) and the Newton step -G^-1 g at the unknowns z. :func:`newton` iterates it
from the last solution (a warm start: the solver's next evaluation is close by):

- one unknown: a step that rounds away (below the spacing of the floats at the unknown, as
  at a large pressure whose flows are tiny, where the residual cannot be balanced to a
  fraction of those flows) goes to the next float instead, so that the sign change within
  rounding ends the iteration rather than the iteration limit;
  the step is safeguarded by bisection once two iterates bracket the root
  (residuals of opposite signs): a step that leaves the bracket, or one after which the
  residual did not halve, is replaced by the bisection, so a law with an unbounded or
  vanishing slope (a root at its kink, where Newton's method oscillates) cannot stall it,
  and a step to where the residual is not finite (beyond the end of a law's branch) is
  halved back towards the last iterate, the point beyond bounding the search on its side;
  where the step is not finite and nothing brackets the root yet (a slope of 0 at a kink,
  a stenosis without linear loss at no flow), a probe steps against the residual's sign,
  growing four-fold until the residual changes sign (outflows grow with the pressure);
- several unknowns: the step is halved until the largest residual falls by a fraction
  lambda/2 of itself for the step fraction lambda (a full step must halve it, which keeps
  Newton's method from oscillating about a kink; a full step below the tolerance is taken
  as it is).

A cluster whose iteration fails from the last solution (which may lie beyond the end of a
law's branch at the new state) is started once more from the known pressures around it
(``Block.guess``: every law is defined at no pressure drop).

It stops when a step is below ``RTOL`` of the pressures (Newton's quadratic convergence
leaves the error at rounding after such a step; with bisection the error is below the
step) and every residual is balanced, or (one unknown) when residuals of both signs lie
within rounding of each other (a root where the law's slope is unbounded, sqrt at its kink,
cannot be balanced better than the floats around it allow), below ``BALANCE`` of the sum of its terms'
magnitudes (a vanishing step alone may be a fold of a law, where the slope is unbounded
and no root is near); at most ``MAX_ITERATIONS`` iterations. The C backend runs the same loop
(``c_templates.C_NEWTON``), line for line, so both backends agree to rounding.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

RTOL = 1e-12  # a step below this fraction of the pressures ends the iteration
MAX_ITERATIONS = 100
MAX_HALVINGS = 40
BALANCE = 1e-8  # a solution's residuals are below this fraction of their terms' magnitudes
PROBE = 1e-6  # without a finite step and no bracket: first probe, relative to the pressures
NARROWEST = 4 * 2.220446049250313e-16  # a bracket this narrow (relative) holds the root


class ImplicitSolveError(ArithmeticError):
    """Newton's method found no solution of cluster ``block`` at time ``t``."""

    def __init__(self, block: int, t: float) -> None:
        super().__init__(f"the implicit algebra of cluster {block} has no solution found at "
                         f"t = {t:.6g}")
        self.block, self.t = block, t


def evaluate(step: Callable, t: float, y: Sequence[float], c: Sequence[float],
              z: list[float]) -> list[float] | None:
    try:
        return step(t, y, c, z)
    except (ArithmeticError, ValueError):  # math's domain errors: as C's NaN
        return None


def balanced(out: list[float] | None, n: int) -> bool:
    """Every residual below BALANCE of the magnitudes of its terms (``out[2n:3n]``)."""
    if out is None:
        return False
    for i in range(n):
        if not abs(out[i]) <= BALANCE * out[2 * n + i]:
            return False
    return True


def _norm(out: list[float] | None, n: int) -> float:
    if out is None:
        return math.inf
    m = 0.0
    for i in range(n):
        a = abs(out[i])
        if not a <= m:  # NaN too
            m = a if a == a else math.inf
    return m


def newton(step: Callable, t: float, y: Sequence[float], c: Sequence[float], z: list[float],
           first: int, n: int, scale: float) -> bool:
    """Solve cluster ``step`` for z[first:first + n] in place; False if it cannot.

    ``scale`` is a pressure scale of the circuit (the largest unknown of the last solution),
    so that an unknown near 0 ends on an absolute step too.
    """
    out = evaluate(step, t, y, c, z)
    norm = _norm(out, n)
    lo = hi = math.nan  # one unknown: iterates with negative and with positive residual
    lo_finite = hi_finite = False  # ... which were finite there (not a domain's end)
    previous = math.inf  # one unknown: the residual before the last step
    probe = PROBE * max(abs(z[first]), scale, 1.0)  # one unknown: a step where none is
    for _ in range(MAX_ITERATIONS):
        if not norm < math.inf:
            return False
        if norm == 0.0:
            return True
        if n == 1:
            u, g, dz = z[first], out[0], out[1]
            if g < 0.0:
                lo, lo_finite = u, True
            else:
                hi, hi_finite = u, True
            if lo_finite and hi_finite and abs(hi - lo) <= NARROWEST * max(abs(lo), abs(hi)):
                return True  # a sign change within rounding: as close as floats allow
            new = u + dz
            if abs(dz) <= RTOL * max(abs(u), scale) and balanced(out, n):
                z[first] = new
                return True
            if new == u:  # a step below the floats' spacing: to the next float, which
                new = math.nextafter(u, math.copysign(math.inf, dz))  # brackets or moves on
            if lo == lo and hi == hi and (not (min(lo, hi) < new < max(lo, hi))
                                          or norm > 0.5 * previous):
                new = 0.5 * (lo + hi)  # outside the bracket, not finite, or slow: bisect
            elif not new - new == 0.0:  # no slope to go by (0 at a kink): probe downhill
                new = u - math.copysign(probe, g)
                probe *= 4.0
            previous = norm
            z[first] = new
            out = evaluate(step, t, y, c, z)
            norm = _norm(out, n)
            for _ in range(MAX_HALVINGS):  # beyond a law's domain: back towards u
                if norm < math.inf:
                    break
                if g < 0.0:  # and the domain's end bounds the search on that side
                    hi, hi_finite = new, False
                else:
                    lo, lo_finite = new, False
                new = 0.5 * (u + new)
                z[first] = new
                out = evaluate(step, t, y, c, z)
                norm = _norm(out, n)
            if abs(z[first] - u) <= RTOL * max(abs(z[first]), scale) and balanced(out, n):
                return True
            continue
        start = z[first:first + n]
        dz = out[n:2 * n]
        small = True
        for i in range(n):
            if not dz[i] - dz[i] == 0.0:
                return False
            if abs(dz[i]) > RTOL * max(abs(start[i]), scale):
                small = False
        if small and balanced(out, n):
            for i in range(n):
                z[first + i] = start[i] + dz[i]
            return True
        lam = 1.0
        for _ in range(MAX_HALVINGS):
            for i in range(n):
                z[first + i] = start[i] + lam * dz[i]
            trial = evaluate(step, t, y, c, z)
            trial_norm = _norm(trial, n)
            if trial_norm <= (1.0 - 0.5 * lam) * norm:  # a full step must halve it
                break
            lam *= 0.5
        else:
            z[first:first + n] = start
            return False
        out, norm = trial, trial_norm
    return False


def scale_of(z: Sequence[float]) -> float:
    """The pressure scale of :func:`newton`: the largest unknown's magnitude."""
    m = 0.0
    for v in z:
        a = abs(v)
        if a > m:
            m = a
    return m
