"""Simulation: a compiled model, scipy's stiff solvers, and the results by name.

A model runs on its :class:`~e2h_netlist.runtime.Runtime` (names, sizes, checks by index)
and its compiled functions; the sympy program and equations behind them are loaded when
first asked for (:attr:`Model.program`), and scipy's solvers when a run takes their path:
a cached compile and a CVODE run import neither sympy nor scipy.integrate.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from . import expressions as ex
from . import failures, steady
from .errors import NetlistError
from .integrators import cvode
from .results import AUTO, METHODS, SPARSE_FROM, Result, notice
from .runtime import ReadyEvents, Runtime

if TYPE_CHECKING:  # annotations only: nothing is imported at run time
    from .codegen.program import Program
    from .equations import Equations
    from .netlist import Netlist

OUTPUT_CHUNK = 1 << 22  # output values computed and checked at once (32 MB)

__all__ = ["Model", "Result", "METHODS", "SPARSE_FROM", "parse_assignment"]


class Model:
    """A compiled circuit. Parameters are run-time inputs: simulating never recompiles."""

    def __init__(self, netlist: Netlist, runtime: Runtime, functions: Any,
                 program: Program | Callable[[], Program]) -> None:
        """``program``: the program, or a function that gives it when first asked for."""
        self.netlist = netlist
        self.runtime = runtime
        self._program = program
        self.functions = functions
        self.backend = functions.backend
        self._ready_events: ReadyEvents | None = None
        # the capacitors, inductors and chambers that hold a state; an element driven by
        # sources (a capacitor across pressure sources, an inductor in series with flow
        # sources) holds none
        self.states = list(runtime.states)
        self.parameters = netlist.resolve_parameters()
        self._resolved: tuple | None = None  # (key, values, c) of the last set that passed
        self._output_keys: list[tuple[str, str]] | None = None  # see _split_names
        self.resolve()  # the defaults must make a usable circuit: refused here, not at a run

    @property
    def program(self) -> Program:
        """The derived program (sympy), loaded from the compile cache when first asked for."""
        if callable(self._program):
            self._program = self._program()
        return self._program

    @property
    def equations(self) -> Equations:
        return self.program.eq

    @property
    def _events(self) -> Any:
        """The model's events (:func:`events.of`): ready from the runtime entry when its
        breakpoints are data there, else None until :mod:`events` collects them."""
        if self._ready_events is None and self.runtime.breaks is not None:
            self._ready_events = ReadyEvents(
                self.runtime, getattr(self.functions, "rhs_pointer", None) is not None,
                self._python_switches)
        return self._ready_events

    @_events.setter
    def _events(self, value: Any) -> None:
        self._ready_events = value

    def _python_switches(self) -> Any:
        from . import events  # scipy's path: the switching functions from the program

        return events.numpy_switches(self.program, events.collect(self.program).switches)

    @property
    def name(self) -> str:
        return self.netlist.name

    @property
    def period(self) -> float | None:
        return self.netlist.period_value(self.parameters)

    # --- inputs ---------------------------------------------------------------------
    def resolve(self, params: dict[str, float] | None = None
                ) -> tuple[dict[str, float], np.ndarray]:
        """Parameter values for a run, derived ones following the overrides, checked.

        The last parameter set that passed is remembered: a run resolves its set more than
        once (a warm start moved onto the set's invariants, then the run itself), and the
        checks' verdict and the values depend on the set alone. A set that fails is
        resolved, and refused, every time."""
        key = _key(params)
        last = self._resolved
        if key is not None and last is not None and last[0] == key:
            return dict(last[1]), last[2].copy()
        values = self.netlist.resolve_parameters(params)
        if params:
            self.netlist.check_values(values, params)
        p = np.array([values[n] for n in self.runtime.parameters], dtype=float)
        try:
            with np.errstate(all="ignore"):
                c = self.functions.constants(p)
            finite = bool(np.all(np.isfinite(c)))
        except (ArithmeticError, ValueError):  # the math module raises where numpy gives inf
            finite = False
        if not finite:
            raise failures.parameter_error(self.netlist, values, params)
        failures.check_constant_fields(self, c, params)
        if key is not None:
            self._resolved = (key, dict(values), c.copy())
        return values, c

    def initial_state(self, params: dict[str, float] | None = None) -> dict[str, float]:
        """The netlist's initial state under ``params``, by state name."""
        _, c = self.resolve(params)
        return dict(zip(self.states, self.functions.initial(c.tolist())))

    def start_vector(self, y0: dict[str, float] | np.ndarray | None, c: np.ndarray
                     ) -> np.ndarray:
        """The start state as an array in the order of :attr:`states`: the netlist's initial
        state under the constants ``c``, with ``y0`` (a dict by name, or a full array) over it."""
        base = self.functions.initial(c.tolist())
        if y0 is None:
            return base
        if isinstance(y0, dict):
            unknown = sorted(set(y0) - set(self.states))
            if unknown:
                raise NetlistError(f"y0 names no state {unknown[0]!r} (states: "
                                   f"{', '.join(self.states)})")
            out = base.copy()
            for i, name in enumerate(self.states):
                if name in y0:
                    out[i] = float(y0[name])
            return out
        arr = np.asarray(y0, dtype=float)
        if arr.shape != base.shape:
            raise NetlistError(f"y0 must have {len(base)} values (one per state), got {arr.shape}")
        return arr.copy()

    # --- the run ----------------------------------------------------------------------
    def simulate(self, t_end: float | None = None, params: dict[str, float] | None = None,
                 t_eval: np.ndarray | None = None, rtol: float = 1e-8, atol: float = 1e-8,
                 t0: float = 0.0, y0: dict[str, float] | np.ndarray | None = None,
                 method: str | None = None, max_step: float | None = None,
                 dense_output: bool = False, outputs: list[str] | None = None,
                 max_order: int | None = None) -> Result:
        """Integrate from ``t0`` to ``t_end``; see the README's Python API.

        ``method``: None / ``"auto"``, the fastest accurate path available (CVODE on the C
        backend; scipy's BDF where CVODE cannot run, said in one line on stderr), or one of
        :data:`METHODS` (scipy's stay the reference path). ``outputs``: the quantities to
        return, by their names ``"P[node]"``, ``"Q[element]"``, ``"V[element]"`` (default:
        every one); for big circuits, where every output at every time is much memory.
        ``max_order``: CVODE's highest BDF order, 1 to 5; None (the default) lets the run
        choose between CVODE's own choice and order 2 by whole periods
        (:mod:`e2h_netlist.integrators.stability`)."""
        method = self.method_for(method, dense_output)
        max_order = cvode.check_max_order(max_order, method)
        values, c = self.resolve(params)
        if t_end is None:
            period = self.netlist.period_value(values)
            if period is None:
                raise NetlistError("t_end is needed: the netlist has no period")
            t_end = t0 + 10 * period
        if not t_end > t0:
            raise NetlistError(f"t_end ({t_end:g}) must be after t0 ({t0:g})")
        y_start = self.start_vector(y0, c)
        sol = self.integrate(c, t0, t_end, y_start, t_eval, rtol, atol, method, max_step,
                              dense_output, values, max_order=max_order)
        res = self.result_of(sol, c, values, outputs)
        res.stats["method"] = sol.message.partition(":")[0]
        return res

    def method_for(self, method: str | None, dense_output: bool = False) -> str:
        """The integrator a run asked for with ``method`` uses (see :meth:`simulate`)."""
        if method is None or method == AUTO:
            reason = cvode.unavailable(self.functions)
            if reason is None and not dense_output:
                return "CVODE"
            if reason is None:
                reason = "CVODE gives no dense output"
            if self.backend == "c" or "numpy backend" not in reason:
                notice(f"{self.name}: scipy's BDF instead of CVODE ({reason})")
            return "BDF"
        if method not in METHODS:
            raise NetlistError(f"unknown method {method!r} (one of: {', '.join(METHODS)}, "
                               f"{AUTO})")
        return method

    def periodic_steady_state(self, params: dict[str, float] | None = None,
                              tol: float = 1e-6, **options) -> steady.Beat:
        """One whole cycle at the periodic steady state; see :mod:`e2h_netlist.steady`."""
        beat = steady.periodic_steady_state(self, params=params, tol=tol, **options)
        beat.model = self  # the summaries find the chambers and valves through it
        return beat

    def _default_max_step(self, values, t0, t_end):
        period = self.netlist.period_value(values)
        span = period if period is not None else (t_end - t0)
        return span / 100.0

    def integrate(self, c: np.ndarray, t0: float, t_end: float, y_start: np.ndarray,
                  t_eval: np.ndarray | None, rtol: float, atol: float, method: str,
                  max_step: float | None, dense_output: bool, values: dict[str, float],
                  max_order: int | None = None) -> Any:
        """One run under the constants ``c`` (:meth:`resolve`'s) from ``y_start``: the
        solver's solution (solve_ivp's fields ``t``, ``y``, ``sol``, ``nfev`` ...), checked at
        every solver step; :meth:`result_of` turns it into a :class:`Result`. ``max_order``
        (CVODE's alone, see :meth:`simulate`): None, the automatic choice."""
        f = self.functions
        cl = c.tolist()
        n = len(y_start)
        rows, cols = f.rows, f.cols
        sparse = n >= SPARSE_FROM and method != "LSODA"

        guard = failures.GuardedRhs(lambda t, y: f.rhs(t, y, cl),
                                    lambda t, y: f.jac_values(t, y, cl), n, len(rows))
        fun = guard.rhs

        if sparse:
            import scipy.sparse as sps

            def jac(t, y):
                return sps.csc_matrix((guard.jac_values(t, y), (rows, cols)), shape=(n, n))
        else:
            dense = np.zeros((n, n))

            def jac(t, y):  # (rows, cols) are unique: plain assignment fills the matrix
                dense[rows, cols] = guard.jac_values(t, y)
                return dense.copy()

        if max_step is None:
            max_step = self._default_max_step(values, t0, t_end)
        if t_eval is not None:
            t_eval = np.asarray(t_eval, dtype=float)
            if t_eval.ndim != 1 or not np.isfinite(t_eval).all() or (t_eval.size and (
                    t_eval[0] < t0 or t_eval[-1] > t_end or np.any(np.diff(t_eval) < 0))):
                raise NetlistError(f"t_eval must be increasing times from t0 = {t0:g} to "
                                   f"t_end = {t_end:g}")
        if method == "CVODE":
            sol = cvode.run(self, c, t0, t_end, y_start, t_eval, rtol, atol, max_step,
                            dense_output, max_order=max_order)
            if sol is not None:
                return sol
            method = "BDF"  # cvode.run warned why
        cvode.check_max_order(max_order, method)
        # the run is checked at the solver's own steps, so that nothing that happens
        # between the requested times goes unseen; piece by piece between the breakpoints,
        # each switch located (integrators/scipy_path.py)
        from .integrators import scipy_path

        try:
            with np.errstate(all="ignore"):
                return scipy_path.run(self, c, t0, t_end, y_start, t_eval, rtol, atol, method,
                                      max_step, dense_output, fun, jac, values, live=cl)
        except (ValueError, ArithmeticError) as exc:  # e.g. NaN at the very first point
            raise failures.solver_error(self, c, guard, None, str(exc)) from None
        except scipy_path.StepFailed as exc:
            raise failures.solver_error(self, c, guard, exc.sol, str(exc)) from None
        except cvode.CheckFailed as exc:
            raise cvode.violation(self, c, exc) from None
        except cvode.Sliding as exc:
            raise cvode.sliding(self, exc) from None

    def result_of(self, sol: Any, c: np.ndarray, values: dict[str, float],
                  outputs: list[str] | None = None) -> Result:
        """The :class:`Result` of a solver run (:meth:`integrate`'s), checked, every quantity
        (or those named in ``outputs``) by name. The outputs are computed and checked a
        chunk of times at a time, and only those asked for are kept."""
        names = self.runtime.output_names
        keep = self._selected(outputs)
        t, y = np.asarray(sol.t), np.asarray(sol.y)
        cl = c.tolist()
        step = max(1, OUTPUT_CHUNK // max(len(names), 1))
        if len(t) <= step and len(keep) == len(names):  # one chunk, all of it: no copy
            kept = self.functions.outputs(t, y, cl)
            self._check(t, y, kept, names)
        else:
            kept = np.empty((len(keep), len(t)))
            for a in range(0, max(len(t), 1), step):
                b = min(a + step, len(t))
                out = self.functions.outputs(t[a:b], y[:, a:b], cl)
                self._check(t[a:b], y[:, a:b], out, names)
                kept[:, a:b] = out[keep]
        P, Q, V = {}, {}, {}
        by_kind = {"P": P, "Q": Q, "V": V}
        split = self._split_names()
        for i, row in zip(keep, kept):
            kind, key = split[i]
            if kind in by_kind:
                by_kind[kind][key] = row
        stats = {"nfev": sol.nfev, "njev": sol.njev, "nlu": sol.nlu, "message": sol.message}
        stats.update(getattr(sol, "stats", None) or {})  # CVODE's steps, switches, ...
        res = Result(sol.t, sol.y, self.states, P, Q, V, values, stats, model=self)
        if getattr(sol, "sol", None) is not None:
            res.dense = sol.sol
        return res

    def _split_names(self) -> list[tuple[str, str]]:
        """Each output's name as (kind, element or node): ``"P[a]"`` -> ``("P", "a")``
        (split once: every run's result is keyed by them)."""
        split = self._output_keys
        if split is None:
            split = self._output_keys = [(kind, rest[:-1]) for kind, _, rest in
                                         (n.partition("[") for n in self.runtime.output_names)]
        return split

    def _selected(self, outputs: list[str] | None) -> list[int]:
        """The indices of the outputs asked for (every one for None), in the program's order."""
        names = self.runtime.output_names
        if outputs is None:
            return list(range(len(names)))
        if isinstance(outputs, str):
            outputs = [outputs]
        index = {n: i for i, n in enumerate(names)}
        unknown = [o for o in outputs if o not in index]
        if unknown:
            shown = ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
            raise NetlistError(f"outputs: no quantity {unknown[0]!r} in {self.name} (names "
                               f"like {shown})")
        return sorted({index[o] for o in outputs})

    def _check(self, t, y, out, names):
        """No result is returned that has left the physical or numerical domain."""
        failures.check_run(self, t, y, out)


def _key(params: dict[str, float] | None) -> tuple | None:
    """A parameter set as a key that tells every two sets apart whose resolution may differ
    (0.0 from -0.0, 1 from 1.0 from True, by value and type); None: no key (an override
    that is not a number, resolved and refused as usual)."""
    if not params:
        return ()
    try:
        return tuple((name, type(v), float(v).hex()) for name, v in params.items())
    except (TypeError, ValueError):
        return None


def parse_assignment(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` from the command line; VALUE is a number or a constant expression."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise NetlistError(f"--set expects NAME=VALUE, got {text!r}")
    try:
        expr = ex.parse(value.strip())
        number = ex.evaluate(expr, {})
    except (ex.ExpressionError, KeyError):
        raise NetlistError(f"--set {name}: expected a number, got {value.strip()!r}") from None
    return name, number
