"""The numpy backend: lambdify with common-subexpression elimination.

The right-hand side and its Jacobian are called once per solver step with scalars, so
they are printed for the ``math`` module (plain floats are several times faster than
0-d numpy arrays); the outputs are evaluated once per run on whole arrays, so they are
printed for numpy.

A big program (its straight line kept, :mod:`.program`) is printed by :mod:`.straight`
instead, as Python source with one statement a step: the same operations in the same
order as the C backend's, without lambdify's common-subexpression elimination.
"""
from __future__ import annotations

import math
import types
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike
import sympy as sp
from sympy.logic.boolalg import ITE

from . import straight
from .base import inlined_constants, table_slopes
from .newton import ImplicitSolveError, evaluate, newton, scale_of
from .program import Program


def table_function(ts: Sequence[float], vs: Sequence[float], periodic: bool,
                   vectorised: bool) -> Callable:
    ts = np.asarray(ts, dtype=float)
    vs = np.asarray(vs, dtype=float)
    t0, span = ts[0], ts[-1] - ts[0]
    tl, vl = ts.tolist(), vs.tolist()

    if vectorised:
        def table(x):
            x = np.asarray(x, dtype=float)
            if periodic:
                x = t0 + np.mod(x - t0, span)
            return np.interp(x, ts, vs)
        return table

    import bisect

    def table(x):  # scalar linear interpolation, end values held
        if periodic:
            x = t0 + (x - t0) % span
        if x != x:  # NaN, which a failing solver may try: no index for it
            return x
        if x <= tl[0]:
            return vl[0]
        if x >= tl[-1]:
            return vl[-1]
        i = bisect.bisect_right(tl, x) - 1
        w = (x - tl[i]) / (tl[i + 1] - tl[i])
        return vl[i] + w * (vl[i + 1] - vl[i])
    return table


def slope_function(ts: Sequence[float], vs: Sequence[float], periodic: bool,
                   vectorised: bool) -> Callable:
    """A table's slope (symbolic.TableSlope): that of the segment being entered at a knot,
    zero where the end values are held."""
    ts = np.asarray(ts, dtype=float)
    vs = np.asarray(vs, dtype=float)
    t0, span = ts[0], ts[-1] - ts[0]
    tl, vl = ts.tolist(), vs.tolist()
    slopes = [(vl[i + 1] - vl[i]) / (tl[i + 1] - tl[i]) for i in range(len(tl) - 1)]

    if vectorised:
        held = np.array([0.0, *slopes, 0.0])

        def slope(x):
            x = np.asarray(x, dtype=float)
            if periodic:
                x = t0 + np.mod(x - t0, span)
            return held[np.searchsorted(ts, x, side="right")]
        return slope

    import bisect

    def slope(x):
        if periodic:
            x = t0 + (x - t0) % span
        if x != x:
            return x
        i = bisect.bisect_right(tl, x) - 1
        return slopes[i] if 0 <= i < len(slopes) else 0.0
    return slope


def _plain_conditions(expr):
    """Rewrite ITE conditions (sympy makes them of a comparison with a Piecewise, as in
    ``max(P(a), 1, 2)``) into and/or: numpy's printer turns ITE(a, b, False) into a
    ``select`` of floats, which numpy then refuses as a condition."""
    return expr.replace(lambda e: isinstance(e, ITE), lambda e: e.to_nnf())


# the functions of the generated scalar code as numpy's: on numpy scalars they follow IEEE
# arithmetic (NaN, inf) where the math module raises
IEEE_FUNCTIONS = {name: getattr(np, name) for name in
                  ("sqrt", "exp", "log", "sin", "cos", "tan", "tanh", "sinh", "cosh", "arcsin",
                   "arccos", "arctan", "arctan2", "floor", "ceil", "copysign", "fmod", "hypot")}
IEEE_FUNCTIONS.update(asin=np.arcsin, acos=np.arccos, atan=np.arctan, atan2=np.arctan2,
                      fabs=np.fabs, pow=np.power)


# the ``math`` of the straight-line text with implicit clusters: numpy's functions (IEEE
# arithmetic on numpy scalars) where there are, the math module's otherwise
_IEEE_MATH = types.SimpleNamespace(**{**{k: v for k, v in vars(math).items()
                                         if not k.startswith("_")}, **IEEE_FUNCTIONS})


def _ieee(values: Sequence[float]) -> list:
    """Numpy scalars, on which the generated code follows IEEE arithmetic."""
    return list(np.asarray(values, dtype=float))


class NumpyFunctions:
    """Compiled callables for one circuit: constants(p), rhs(t, y, c), jac(t, y, c), outputs."""

    backend = "numpy"

    def __init__(self, prog: Program):
        eq = prog.eq
        scalar_tables = {f"table_{i}": table_function(*tab, vectorised=False)
                         for i, tab in enumerate(eq.tables)}
        vector_tables = {f"table_{i}": table_function(*tab, vectorised=True)
                         for i, tab in enumerate(eq.tables)}
        for i in table_slopes(prog):
            scalar_tables[f"table_slope_{i}"] = slope_function(*eq.tables[i], vectorised=False)
            vector_tables[f"table_slope_{i}"] = slope_function(*eq.tables[i], vectorised=True)
        self.rows, self.cols = prog.jac_rows, prog.jac_cols
        self.n = len(eq.x)
        self.nz = len(prog.z)
        self.blocks = []  # (step function, first unknown, number of unknowns)
        self.guesses = []  # each block's cold start
        self.last_failure: tuple[int, float] | None = None  # (cluster, t) of a failed solve
        if prog.blocks:  # Newton's method inside every evaluation at (t, y)
            self._z = [0.0] * self.nz  # the last solution: the next one starts there
            self._c_seen: tuple = (None, [])
            self.rhs, self.jac_values, self.outputs = (self._rhs_implicit, self._jac_implicit,
                                                       self._outputs_implicit)
        if prog.steps is not None:
            self._straight(prog, scalar_tables, vector_tables)
            return
        scalar = [scalar_tables, "math"]
        vector = [vector_tables, "numpy"]
        # constants may use earlier constants: inlined in order
        inlined = list(inlined_constants(prog).values())
        self._constants = sp.lambdify([list(eq.p)], inlined, modules=scalar,
                                      cse=True) if inlined else None
        args = [eq.t, list(eq.x), prog.c]
        if prog.blocks:  # the implicit clusters' unknowns are an input like the state
            args.append(list(prog.z))
            # IEEE arithmetic, as in C: Newton's trial points may leave a law's domain, and
            # common subexpressions of a branch not taken are computed too (sqrt(-x) when
            # x > 0); numpy scalars give NaN and inf there where Python floats would raise
            scalar = [scalar_tables, IEEE_FUNCTIONS, "math"]
            for (first, exprs), block, guess in zip(prog.blocks, eq.blocks, prog.guesses):
                self.blocks.append((sp.lambdify(args, exprs, modules=scalar, cse=True), first,
                                    len(block.z)))
                self.guesses.append(sp.lambdify(args, guess, modules=scalar, cse=True))
        self._rhs = sp.lambdify(args, prog.rhs, modules=scalar, cse=True)
        self._jac = sp.lambdify(args, prog.jac_values, modules=scalar, cse=True) \
            if prog.jac_values else None
        self._initial = sp.lambdify([prog.c], prog.initial, modules=scalar, cse=True)
        self._outputs = sp.lambdify(args, [_plain_conditions(e) for e in prog.outputs],
                                    modules=vector, cse=True)

    def _straight(self, prog: Program, scalar_tables: dict, vector_tables: dict) -> None:
        """The functions of a big program from the Python text of its straight line."""
        def define(source: str, name: str, namespace: dict) -> Callable:
            code = compile(source, f"<e2h {prog.eq.name} {name}>", "exec")
            exec(code, namespace)  # noqa: S102 - text printed by straight.py from sympy trees
            return namespace[name]

        scalar = {"math": math, **scalar_tables}
        vector = {"math": math, "numpy": np, **vector_tables}
        extra = straight.python_constants(prog)
        constants = define(extra, "constants", dict(scalar))
        self._constants = (lambda p: constants(p)[len(p):]) if prog.constants else None
        if prog.blocks:  # IEEE arithmetic at (t, y), as in C (see __init__): numpy's math
            scalar = {"math": _IEEE_MATH, **scalar_tables}
            clusters = [straight.python_function(prog, f"step_{k}", exprs, "python")
                        for k, (_, exprs) in enumerate(prog.blocks)]
            clusters += [straight.python_function(prog, f"guess_{k}", guess, "python")
                         for k, guess in enumerate(prog.guesses)]
            namespace = dict(scalar)
            code = compile("\n".join(clusters), f"<e2h {prog.eq.name} clusters>", "exec")
            exec(code, namespace)  # noqa: S102 - text printed by straight.py from sympy trees
            for k, ((first, _), block) in enumerate(zip(prog.blocks, prog.eq.blocks)):
                self.blocks.append((namespace[f"step_{k}"], first, len(block.z)))
                self.guesses.append(namespace[f"guess_{k}"])
        self._rhs = define(straight.python_function(prog, "rhs", prog.rhs, "python"), "rhs",
                           dict(scalar))
        self._jac = define(straight.python_function(prog, "jac", prog.jac_values, "python"),
                           "jac", dict(scalar)) if prog.jac_values else None
        initial = define(straight.python_function(prog, "initial", prog.initial, "python"),
                         "initial", dict(scalar))
        self._initial = (lambda c: initial(0.0, [], c, [])) if prog.z else \
            (lambda c: initial(0.0, [], c))
        self._outputs = define(straight.python_function(prog, "outputs", prog.outputs, "numpy"),
                               "outputs", dict(vector))

    def constants(self, p: np.ndarray) -> np.ndarray:
        extra = self._constants(list(p)) if self._constants else []
        return np.concatenate([np.asarray(p, dtype=float), np.asarray(extra, dtype=float)])

    def initial(self, c: Sequence[float]) -> np.ndarray:
        return np.array(self._initial(list(c)), dtype=float)

    def rhs(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        return np.array(self._rhs(t, y.tolist(), c), dtype=float)

    def jac_values(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        if self._jac is None:
            return np.zeros(0)
        return np.array(self._jac(t, y.tolist(), c), dtype=float)

    # --- with implicit clusters --------------------------------------------------------
    def forget(self) -> None:
        """Start the next solve of the implicit clusters afresh (the start of a run), as the
        C library's ``forget`` does: a run's numbers depend on its own inputs alone."""
        if self.nz and hasattr(self, "_z"):
            self._z = [0.0] * self.nz

    def solve(self, t: float, y: Sequence[float], c: Sequence[float]) -> list[float]:
        """The unknowns of every implicit cluster at (t, y), by Newton's method from the last
        solution; :class:`ImplicitSolveError` names the cluster that has none. ``y`` and ``c``
        are numpy scalars (:func:`_ieee`)."""
        z = list(self._z)
        scale = scale_of(z)
        for k, (step, first, n) in enumerate(self.blocks):
            if newton(step, t, y, c, z, first, n, scale):
                continue
            # the last solution was too far: from the known pressures around
            z[first:first + n] = evaluate(self.guesses[k], t, y, c, z) or [0.0] * n
            if not newton(step, t, y, c, z, first, n, scale):
                self.last_failure = (k, float(t))
                raise ImplicitSolveError(k, float(t))
        self._z = z
        self.last_failure = None
        return z

    def _c_ieee(self, c: Sequence[float]) -> list:
        seen, converted = self._c_seen
        if c is seen or (type(c) is list and c == seen):
            return converted
        converted = _ieee(c)
        self._c_seen = (c, converted)
        return converted

    def _rhs_implicit(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        yl, cl = _ieee(y), self._c_ieee(c)
        with np.errstate(all="ignore"):
            return np.array(self._rhs(t, yl, cl, _ieee(self.solve(t, yl, cl))), dtype=float)

    def _jac_implicit(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        if self._jac is None:
            return np.zeros(0)
        yl, cl = _ieee(y), self._c_ieee(c)
        with np.errstate(all="ignore"):
            return np.array(self._jac(t, yl, cl, _ieee(self.solve(t, yl, cl))), dtype=float)

    def _outputs_implicit(self, t: ArrayLike, y: ArrayLike, c: Sequence[float]) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        times = t.reshape(-1)
        states = np.asarray(y, dtype=float).reshape(self.n, times.size)
        z = np.full((self.nz, times.size), np.nan)
        cl = self._c_ieee(c)
        with np.errstate(all="ignore"):
            for k in range(times.size):  # in time order: each starts from the one before
                try:
                    z[:, k] = self.solve(float(times[k]), _ieee(states[:, k]), cl)
                except ImplicitSolveError:
                    pass  # NaN there: the checks of the run report it
        return self._outputs_at(t, y, c, [row.reshape(t.shape) for row in z])

    def outputs(self, t: ArrayLike, y: ArrayLike, c: Sequence[float]) -> np.ndarray:
        return self._outputs_at(t, y, c)

    def _outputs_at(self, t: ArrayLike, y: ArrayLike, c: Sequence[float],
                    z: list | None = None) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        # constants as arrays too, so that no condition of a select is a lone scalar
        c = [np.broadcast_to(np.float64(v), t.shape) for v in c]  # views: no copies
        with np.errstate(all="ignore"):  # numpy.select evaluates the branch not taken too
            values = self._outputs(t, y, c) if z is None else self._outputs(t, y, c, z)
        return np.array([np.broadcast_to(np.asarray(v, dtype=float), t.shape) for v in values])
