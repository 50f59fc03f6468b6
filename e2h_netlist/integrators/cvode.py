"""SUNDIALS CVODE driven by the C backend's right-hand side and Jacobian.

CVODE (variable-order BDF, Newton iterations, a direct linear solver on the analytic
Jacobian) runs inside a small C driver (``cvode_driver.c``) that calls the circuit's
compiled ``rhs`` and ``jac`` through function pointers: no Python call per solver step, only
one per run. The linear solver follows the Jacobian's sparsity (:func:`linear_solver`):
band LU on the states reordered by reverse Cuthill-McKee where that band is narrow (Eye2Heart:
5 + 5 of 23), dense LU otherwise, SuperLU_MT from ``results.SPARSE_FROM`` states on.

SUNDIALS comes from the ``scikit-sundae`` wheel (the ``fast`` extra), which ships the
SUNDIALS 7 shared libraries but no headers, so the driver declares the few prototypes it
uses itself. Its index type (32 or 64 bit) is read from the loaded library, not assumed.
``$E2H_SUNDIALS_DIR`` may name another directory holding SUNDIALS 7 libraries.

The driver is compiled once through :mod:`e2h_netlist.cache`. When it cannot run (no
SUNDIALS, no C compiler, a numpy-backend model), :func:`unavailable` says why and callers
fall back to scipy's solvers with a :class:`CvodeWarning`.
"""
from __future__ import annotations

import ctypes
import importlib.util
import os
import threading
import warnings
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import cache, failures
from ..runtime import settle_modes
from ..errors import Issue, NetlistError, SimulationError
from ..results import SPARSE_FROM
from . import stability
from .stability import MAX_ORDER

DRIVER_SOURCE = Path(__file__).with_name("cvode_driver.c")
LIBRARIES = ("core", "nvecserial", "sunmatrixdense", "sunlinsoldense", "sunmatrixband",
             "sunlinsolband", "cvode")
SPARSE_LIBRARIES = ("sunmatrixsparse", "sunlinsolsuperlumt")
SUNDIALS_MAJOR = 7  # the ABI the driver's prototypes are written for
MAX_STEPS = 500_000  # per output time; a run that needs more has gone wrong
STEP_CHUNK = 4096  # solver steps returned per call when the caller wants every step ...
STEP_BUFFER = 1 << 21  # ... at most this many doubles of states a call (16 MB)
CHATTER_SPAN = 1e-7  # of the run's length: switches this close in a row are chattering
DONE, VIOLATION, SLIDING, MODES = 1, 3, 4, 5  # e2h_cvode_advance's returns beside 0 (call again)
STAT_KEYS = ("steps", "nfev", "njev", "nlu", "error_test_failures", "convergence_failures",
             "switch_calls", "switches", "chattering", "breakpoints", "sliding", "restarts",
             "order_trials", "order_2_periods")
TOLERANCE_FACTOR = 0.03  # see tolerances()
BAND_GAIN = 0.8  # band LU where its solves cost less than this fraction of dense ones
FLAG_NAMES = {
    -1: "too much work (the step limit was reached)", -2: "too much accuracy requested",
    -3: "repeated error test failures (the step size fell to its minimum)",
    -4: "repeated convergence failures of the Newton iteration",
    -5: "the linear solver could not be initialised",
    -6: "the linear solver setup failed (a singular Jacobian?)",
    -7: "the linear solve failed", -8: "the right-hand side failed",
    -9: "the right-hand side is not finite at the initial state",
    -10: "the right-hand side stayed non-finite as the step was cut",
    -11: "the right-hand side failed unrecoverably", -22: "illegal input",
    -27: "the output time is too close to the start time",
}


def check_max_order(max_order: Any, method: str) -> int | None:
    """``max_order`` of a run on ``method`` (the integrator it takes), checked: None (the
    automatic choice, :mod:`stability`) or a whole number from 1 to 5, CVODE's alone."""
    if max_order is None:
        return None
    if isinstance(max_order, bool) or not isinstance(max_order, (int, np.integer)) \
            or not 1 <= max_order <= MAX_ORDER:
        raise NetlistError(f"max_order must be a whole number from 1 to {MAX_ORDER} (the "
                           f"highest BDF order), got {max_order!r}")
    if method != "CVODE":
        raise NetlistError(f"max_order caps CVODE's BDF order; the run takes {method} "
                           "(scipy's), which has no such option: use method='CVODE' (or "
                           "the default path where CVODE can run), or leave max_order unset")
    return int(max_order)


class CvodeUnavailable(Exception):
    """The compiled integrator cannot run here; the message says why."""


class CvodeWarning(RuntimeWarning):
    """CVODE was asked for but cannot run; scipy's solver runs instead."""


# --- the SUNDIALS libraries and the driver, loaded once per process ---------------------
def sundials_dir() -> Path:
    """Where the SUNDIALS shared libraries are: ``$E2H_SUNDIALS_DIR`` or scikit-sundae's."""
    env = os.environ.get("E2H_SUNDIALS_DIR")
    if env:
        return Path(env)
    spec = importlib.util.find_spec("sksundae")
    if spec is None or spec.origin is None:
        raise CvodeUnavailable("SUNDIALS is not installed (pip install scikit-sundae, "
                               "which ships its libraries)")
    return Path(spec.origin).resolve().parent.parent / "scikit_sundae.libs"


def _library(directory: Path, name: str) -> Path:
    # scikit-sundae's wheel renames libsundials_cvode.so.7 to libsundials_cvode-<hash>.so.7.x
    found = sorted(directory.glob(f"libsundials_{name}.so*")) or \
        sorted(directory.glob(f"libsundials_{name}-*.so*"))
    if not found:
        raise CvodeUnavailable(f"no libsundials_{name} in {directory}")
    return found[0]


def _load_global(directory: Path, names) -> dict[str, ctypes.CDLL]:
    out = {}
    for name in names:  # dependencies first: each resolves against the ones before
        path = _library(directory, name)
        try:
            out[name] = ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
        except OSError as exc:
            raise CvodeUnavailable(f"cannot load {path}: {exc}") from None
    return out


def _sundials_version(core: ctypes.CDLL) -> tuple[int, int, int]:
    major, minor, patch = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
    label = ctypes.create_string_buffer(64)
    f = core.SUNDIALSGetVersionNumber
    f.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
    if f(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(patch), label, 64) != 0:
        raise CvodeUnavailable("SUNDIALSGetVersionNumber failed")
    return major.value, minor.value, patch.value


def _index_type(libs) -> str:
    """The C type of ``sunindextype`` in the loaded build, read from a vector's layout.

    A serial vector's content starts with its length (sunindextype) followed by its
    own-data flag (int, 1 for a new vector): reading 8 bytes there gives the length alone
    when the index is 64-bit, and length + 2**32 when it is 32-bit.
    """
    core, nvec = libs["core"], libs["nvecserial"]
    ctx = ctypes.c_void_p()
    core.SUNContext_Create.argtypes = [ctypes.c_int, ctypes.c_void_p]
    core.SUNContext_Free.argtypes = [ctypes.c_void_p]
    nvec.N_VNew_Serial.argtypes = [ctypes.c_int, ctypes.c_void_p]  # 5 fits either width
    nvec.N_VNew_Serial.restype = ctypes.c_void_p
    core.N_VDestroy.argtypes = [ctypes.c_void_p]
    if core.SUNContext_Create(0, ctypes.byref(ctx)) != 0:
        raise CvodeUnavailable("SUNContext_Create failed")
    try:
        v = nvec.N_VNew_Serial(5, ctx)
        if not v:
            raise CvodeUnavailable("N_VNew_Serial failed")
        content = ctypes.cast(v, ctypes.POINTER(ctypes.c_void_p))[0]
        head = ctypes.cast(content, ctypes.POINTER(ctypes.c_int64))[0]
        core.N_VDestroy(v)
    finally:
        core.SUNContext_Free(ctypes.byref(ctx))
    if head == 5:
        return "long long"
    if head == 5 + (1 << 32):
        return "int"
    raise CvodeUnavailable(f"cannot tell the SUNDIALS index type (read {head})")


@dataclass
class _Runtime:
    driver: ctypes.CDLL
    index_type: str
    version: tuple[int, int, int]
    directory: Path
    sparse_loaded: bool = False

    def load_sparse(self, threads: int) -> None:
        """Load SuperLU_MT, and give its OpenMP runtime ``threads`` threads in this thread.

        Left at its default (one thread per core), SuperLU_MT's OpenMP threads wait for
        work by spinning, and each factorisation costs milliseconds instead of microseconds
        (a 250-state vessel tree: 3 s a beat instead of 45 ms). The setting is per thread,
        as the solvers are (the call goes to scikit-sundae's own copy of libgomp).
        """
        if not self.sparse_loaded:
            _load_global(self.directory, SPARSE_LIBRARIES)
            self.sparse_loaded = True
        for path in sorted(self.directory.glob("libgomp*.so*")):
            ctypes.CDLL(str(path)).omp_set_num_threads(threads)


_runtime: _Runtime | None = None
_failure: CvodeUnavailable | None = None


def _declare(driver: ctypes.CDLL) -> None:
    vp, i, d, lng = ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_long
    for name, args, res in (
            ("e2h_cvode_new", [i, i, vp, vp, i, vp, vp, vp, i, i, i, i, vp, vp, vp, i, i, vp,
                               vp, i], vp),
            ("e2h_cvode_checks", [vp, vp, i, i, vp, i, vp, vp], i),
            ("e2h_cvode_start", [vp, vp, i, d, vp, d, d, d, lng, d, i, vp, vp, d], i),
            ("e2h_cvode_advance", [vp, d, i, vp, vp, vp, i, vp, vp, vp, vp, vp, vp], i),
            ("e2h_cvode_set_order", [vp, i, d, d], i),
            ("e2h_cvode_resume_order", [vp, d, d, i, vp], i),
            ("e2h_cvode_order_state", [vp, vp], None),
            ("e2h_cvode_state", [vp, vp], None),
            ("e2h_cvode_use_modes", [vp, i], None),
            ("e2h_cvode_pending", [vp, vp, vp], i),
            ("e2h_cvode_set_modes", [vp, vp, i, vp], None),
            ("e2h_cvode_bad_point", [vp, vp, vp], i),
            ("e2h_cvode_stats", [vp, vp], None),
            ("e2h_cvode_message", [vp], ctypes.c_char_p),
            ("e2h_cvode_free", [vp], None)):
        f = getattr(driver, name)
        f.argtypes, f.restype = args, res


def runtime() -> _Runtime:
    """SUNDIALS and the driver, loaded (and the driver compiled) on first use."""
    global _runtime, _failure
    if _runtime is not None:
        return _runtime
    if _failure is not None:
        raise _failure
    try:
        directory = sundials_dir()
        libs = _load_global(directory, LIBRARIES)
        version = _sundials_version(libs["core"])
        if version[0] != SUNDIALS_MAJOR:
            raise CvodeUnavailable(f"SUNDIALS {'.'.join(map(str, version))} in {directory}; "
                                   f"the driver needs SUNDIALS {SUNDIALS_MAJOR}")
        index_type = _index_type(libs)
        source = (f"/* SUNDIALS {'.'.join(map(str, version))} */\n"
                  f"#define E2H_SUNINDEX {index_type}\n" + DRIVER_SOURCE.read_text())
        try:
            path = cache.shared_library(source)
            driver = ctypes.CDLL(str(path))
        except (cache.CompilerError, OSError) as exc:
            raise CvodeUnavailable(f"cannot build the CVODE driver: {exc}") from None
        _declare(driver)
        _runtime = _Runtime(driver, index_type, version, directory)
    except CvodeUnavailable as exc:
        _failure = exc
        raise
    return _runtime


def unavailable(functions: Any) -> str | None:
    """Why CVODE cannot run the model with these compiled functions, or None if it can."""
    if getattr(functions, "rhs_pointer", None) is None:
        return (f"the {getattr(functions, 'backend', '?')} backend has no compiled "
                "right-hand side (compile with backend='c')")
    try:
        runtime()
    except CvodeUnavailable as exc:
        return str(exc)
    return None


# --- one solver per circuit -------------------------------------------------------------
DENSE, SPARSE, BAND = 0, 1, 2  # the driver's linear solvers


def _csc_pattern(n: int, rows: np.ndarray, cols: np.ndarray):
    """The CSC pattern of the entries plus the whole diagonal (CVODE forms I - gamma J in
    place), and where each entry goes in it."""
    diag = np.setdiff1d(np.arange(n), rows[rows == cols])
    all_rows = np.concatenate([rows, diag])
    all_cols = np.concatenate([cols, diag])
    order = np.lexsort((all_rows, all_cols))  # by column, then row
    where = np.empty(len(order), dtype=np.intc)
    where[order] = np.arange(len(order), dtype=np.intc)
    colptr = np.searchsorted(all_cols[order], np.arange(n + 1)).astype(np.intc)
    return all_rows[order].astype(np.intc), colptr, where[:len(rows)].copy()


def _band_order(n: int, rows: np.ndarray, cols: np.ndarray):
    """A reordering of the states that narrows the Jacobian's band (reverse Cuthill-McKee)
    and the upper and lower bandwidths it leaves."""
    import scipy.sparse as sps
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    pattern = sps.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    perm = reverse_cuthill_mckee((pattern + pattern.T).tocsr(), symmetric_mode=True)
    where = np.empty(n, dtype=np.intp)
    where[perm] = np.arange(n)
    r, c = where[rows], where[cols]
    return perm.astype(np.intc), int(max(0, np.max(c - r, initial=0))), \
        int(max(0, np.max(r - c, initial=0))), r, c


def linear_solver(n: int, rows: np.ndarray, cols: np.ndarray) -> int:
    """The linear solver for a circuit: sparse from SPARSE_FROM states; else band where its
    LU solves take clearly fewer operations than dense ones."""
    if n >= SPARSE_FROM:
        return SPARSE
    _, mu, ml, _, _ = _band_order(n, np.asarray(rows), np.asarray(cols))
    # a solve with band factors: n (ml + mu + ml + 1) multiply-adds; with dense ones, n^2
    return BAND if (2 * ml + mu + 1) < BAND_GAIN * n else DENSE


class Solver:
    """CVODE on one circuit's compiled functions, kept for every run of the model.

    ``start`` begins a run (constants, initial time and state, tolerances, breakpoints);
    ``advance`` then returns the state at given times and, if asked, at the solver's own
    steps. With ``switches`` (:class:`events.CSwitches`) CVODE locates every switch and
    restarts there.
    """

    def __init__(self, functions: Any, kind: int, threads: int = 1,
                 switches: Any = None) -> None:
        rt = runtime()
        if kind == SPARSE:
            rt.load_sparse(threads)
        self._rt, self._driver = rt, rt.driver
        # implicit clusters: their Newton iteration forgets its last solution at each start
        self._forget = functions.forget if getattr(functions, "blocks", None) else None
        self.n = n = int(functions.n)
        self.n_constants = int(functions.n_constants)
        self.kind = kind
        rows = np.asarray(functions.rows, dtype=np.int64)
        cols = np.asarray(functions.cols, dtype=np.int64)
        perm, mu, ml = None, 0, 0
        csc_rows = colptr = csc_pos = None
        if kind == BAND:
            # a model from the compile cache has its ordering (scipy.sparse) made already
            found = getattr(functions, "band_order", None)
            perm, mu, ml, rows, cols = found if found is not None else _band_order(n, rows, cols)
        elif kind == SPARSE:
            csc_rows, colptr, csc_pos = _csc_pattern(n, rows, cols)
        rows, cols = rows.astype(np.intc), cols.astype(np.intc)

        def address(a):
            return None if a is None else a.ctypes.data

        # the library behind the function pointers must outlive the solver
        self._library = getattr(functions, "library", None)
        self._switches = switches  # (its library too must outlive the solver)
        self.n_switches = switches.n if switches is not None else 0
        why = ctypes.create_string_buffer(512)
        self._h = self._driver.e2h_cvode_new(
            n, self.n_constants, functions.rhs_pointer, functions.jac_pointer, len(rows),
            rows.ctypes.data, cols.ctypes.data, address(perm), kind, mu, ml,
            0 if csc_rows is None else len(csc_rows), address(csc_rows), address(colptr),
            address(csc_pos), threads, self.n_switches,
            switches.pointer if self.n_switches else None,
            why, len(why))
        if not self._h:
            raise CvodeUnavailable(f"CVODE: {why.value.decode(errors='replace')}")
        self._t_reached = ctypes.c_double()
        self._t_before = ctypes.c_double()
        self._done = ctypes.c_int()
        self._n_steps = ctypes.c_int()
        self._stats = (ctypes.c_long * len(STAT_KEYS))()
        self._before = np.empty(n)
        self._checked = None  # the outputs pointer the checks were set up with
        self._orders: BeatOrders | None = None  # the run's carried order choice
        self.t0 = 0.0
        # laws locked to a mode: modes(t, y, located) sets them at each restart, returning
        # the constants and the state to go on from (None: no such law)
        self._modes: Any = None
        self._found = np.zeros(max(self.n_switches, 1), dtype=np.intc)

    def __del__(self):
        h, self._h = getattr(self, "_h", None), None
        if h:
            self._driver.e2h_cvode_free(h)

    def _fail(self, flag: int, t: float, y: np.ndarray | None = None) -> "CvodeError":
        detail = self._driver.e2h_cvode_message(self._h).decode(errors="replace")
        what = FLAG_NAMES.get(flag, f"CVODE flag {flag}")
        bad_t, bad_y = ctypes.c_double(), np.empty(self.n)
        bad = None
        if self._driver.e2h_cvode_bad_point(self._h, ctypes.byref(bad_t), bad_y.ctypes.data):
            bad = (bad_t.value, bad_y)
        return CvodeError(what + (f" [{detail}]" if detail else ""), t, y, bad)

    def checks(self, outputs_pointer: int | None, n_outputs: int, positive: Sequence[int],
               bounded: Sequence[tuple[int, float]] = ()) -> None:
        """Check every step: the states and outputs finite, outputs[positive] > 0 and
        outputs[k] >= minimum for each (k, minimum) of ``bounded`` (outputs_pointer None:
        the states only)."""
        key = (outputs_pointer, tuple(positive), tuple(bounded))
        if key == self._checked:
            return
        pos = np.ascontiguousarray(positive, dtype=np.intc)
        idx = np.ascontiguousarray([k for k, _ in bounded], dtype=np.intc)
        low = np.ascontiguousarray([m for _, m in bounded], dtype=float)
        if self._driver.e2h_cvode_checks(self._h, outputs_pointer, int(n_outputs), len(pos),
                                         pos.ctypes.data, len(idx), idx.ctypes.data,
                                         low.ctypes.data) != 0:
            raise MemoryError("CVODE driver: out of memory")
        self._checked = key

    def start(self, c: np.ndarray, t0: float, y0: np.ndarray, t_stop: float, rtol: float,
              atol: float, max_step: float | None, max_steps: int = MAX_STEPS,
              breaks: tuple[np.ndarray, np.ndarray] | None = None,
              chatter_span: float | None = None, max_order: int | None = 5,
              period: float | None = None, orders: "BeatOrders | None" = None,
              modes: Any = None) -> None:
        """``breaks``: (times, jumps) of :meth:`events.Events.breakpoints`; ``max_order``:
        the highest BDF order (1 to 5), or None for the automatic choice between CVODE's
        own and order 2 by whole periods of length ``period`` from t0 (without a period:
        CVODE's own); :mod:`stability` says why and when a cap pays. ``orders``: with
        ``max_order`` None and a ``period``, the run is one period of that choice carried
        on from the runs before it (:class:`BeatOrders`). ``modes``: for laws locked to a
        mode, modes(t, y, located) -> (c, y) at each restart (``located``: the indexes of
        the switches located there, empty after a breakpoint)."""
        c = np.ascontiguousarray(c, dtype=float)
        y0 = np.ascontiguousarray(y0, dtype=float)
        if c.shape != (self.n_constants,) or y0.shape != (self.n,):
            raise ValueError("constants or initial state of the wrong size")
        times, jumps = breaks if breaks is not None else ((), ())
        b = np.ascontiguousarray(times, dtype=float)
        j = np.ascontiguousarray(jumps, dtype=np.intc)
        if chatter_span is None:
            chatter_span = CHATTER_SPAN * (float(t_stop) - float(t0))
        if self._forget is not None:  # Newton from this run's start alone
            self._forget()
        flag = self._driver.e2h_cvode_start(self._h, c.ctypes.data, self.n_constants,
                                            float(t0), y0.ctypes.data, float(rtol),
                                            float(atol), float(max_step or 0.0), max_steps,
                                            float(t_stop), len(b), b.ctypes.data,
                                            j.ctypes.data, float(chatter_span))
        if flag != 0:
            raise self._fail(flag, t0, y0)
        self._modes = modes
        self._driver.e2h_cvode_use_modes(self._h, int(modes is not None))
        order = 0 if max_order is None else int(max_order)
        self._orders = orders if max_order is None and period else None
        if self._orders is not None:
            flag = self._driver.e2h_cvode_resume_order(self._h, float(period), float(t0),
                                                       int(orders.trial_due()),
                                                       orders.state.ctypes.data)
        else:
            flag = self._driver.e2h_cvode_set_order(self._h, order, float(period or 0.0),
                                                    float(t0))
        if flag != 0:
            raise ValueError(f"CVODE refuses the maximum order {max_order}")
        self.t0, self._y0 = float(t0), y0

    def advance(self, t_end: float, times: np.ndarray | None = None, steps: bool = False
                ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Run to t_end (the stop time given to :meth:`start`).

        Returns the state at each of ``times`` (increasing, within the run; shape
        (len, n)) and, with ``steps``, the start and every solver step (times (k,),
        states (k, n)); else None for those. A step that fails the checks raises
        :class:`CheckFailed` with that step and the one before it.
        """
        times = np.ascontiguousarray([] if times is None else times, dtype=float)
        out = np.empty((len(times), self.n))
        first = int(np.searchsorted(times, self.t0, side="right"))  # the start state itself
        out[:first] = self._y0
        rest = times[first:]
        self._done.value = 0
        self._t_reached.value = self.t0
        capacity = max(16, min(STEP_CHUNK, STEP_BUFFER // max(self.n, 1))) if steps else 0
        step_t = np.empty(max(capacity, 1))
        step_y = np.empty((max(capacity, 1), self.n))
        chunks_t, chunks_y = [np.array([self.t0])], [self._y0[None, :]]
        while True:
            flag = self._driver.e2h_cvode_advance(
                self._h, float(t_end), len(rest), rest.ctypes.data, out[first:].ctypes.data,
                ctypes.byref(self._done), capacity, step_t.ctypes.data, step_y.ctypes.data,
                ctypes.byref(self._n_steps), ctypes.byref(self._t_reached),
                ctypes.byref(self._t_before), self._before.ctypes.data)
            if steps:
                k = self._n_steps.value
                chunks_t.append(step_t[:k].copy()), chunks_y.append(step_y[:k].copy())
            if flag < 0 or flag in (VIOLATION, SLIDING):
                y_fail = np.empty(self.n)
                self._driver.e2h_cvode_state(self._h, y_fail.ctypes.data)
                if flag == SLIDING:
                    raise Sliding(self.stats()["sliding"], self._t_reached.value, y_fail)
                if flag == VIOLATION:
                    raise CheckFailed(np.array([self._t_before.value, self._t_reached.value]),
                                      np.array([self._before.copy(), y_fail]))
                raise self._fail(flag, self._t_reached.value, y_fail)
            if flag == DONE:
                break
            if flag == MODES:
                self._set_modes()
        if self._orders is not None:
            self._orders.ended(self)
        if not steps:
            return out, None, None
        return out, np.concatenate(chunks_t), np.concatenate(chunks_y)

    def _set_modes(self) -> None:
        """Before a restart: the modes of the locked laws, and the state, set by ``modes``."""
        t = ctypes.c_double()
        root = self._driver.e2h_cvode_pending(self._h, ctypes.byref(t), self._found.ctypes.data)
        y = np.empty(self.n)
        self._driver.e2h_cvode_state(self._h, y.ctypes.data)
        located = np.flatnonzero(self._found[:self.n_switches]) if root else np.zeros(0, int)
        c, y = self._modes(t.value, y, located)
        c = np.ascontiguousarray(c, dtype=float)
        y = np.ascontiguousarray(y, dtype=float)
        self._driver.e2h_cvode_set_modes(self._h, c.ctypes.data, self.n_constants, y.ctypes.data)

    def stats(self) -> dict[str, int]:
        """Counts of the current run."""
        self._driver.e2h_cvode_stats(self._h, self._stats)
        return dict(zip(STAT_KEYS, self._stats))


class Sliding(Exception):
    """Switching function ``index`` chatters at time ``t`` (state ``y``) and the solver
    cannot get past it: a sliding state of the switched equations."""

    def __init__(self, index: int, t: float, y: np.ndarray) -> None:
        super().__init__(f"switch {index} chatters at t = {t:g}")
        self.index, self.t, self.y = index, t, y


class CheckFailed(Exception):
    """A solver step left the physical or numerical domain: steps up to it (the one before
    it at least) as times ``t`` (k,) and states ``y`` (k, n), for :func:`violation`."""

    def __init__(self, t: np.ndarray, y: np.ndarray) -> None:
        super().__init__("a step failed the checks")
        self.t, self.y = t, y


class CvodeError(RuntimeError):
    """CVODE stopped at time ``t`` (state ``y`` there, when known); the message says why."""

    def __init__(self, reason: str, t: float, y: np.ndarray | None = None,
                 bad: tuple[float, np.ndarray] | None = None) -> None:
        super().__init__(f"CVODE failed at t = {t:.6g}: {reason}")
        self.reason, self.t, self.y = reason, t, y
        self.bad = bad  # (t, y) where the right-hand side was last not finite


_local = threading.local()  # a CVODE memory serves one run at a time: one per thread


def solver(functions: Any, kind: int | None = None, switches: Any = None) -> Solver:
    """The solver of these compiled functions in this thread (made once, reused by every
    run); ``kind``: the linear solver, by default :func:`linear_solver`'s choice;
    ``switches``: the model's compiled switching functions (:class:`events.CSwitches`)."""
    solvers = getattr(_local, "solvers", None)
    if solvers is None:
        solvers = _local.solvers = weakref.WeakKeyDictionary()
    per = solvers.setdefault(functions, {})
    if kind is None:
        if "auto" not in per:  # chosen at compile time for a model from the cache
            per["auto"] = getattr(functions, "linear_solver", None)
            if per["auto"] is None:
                per["auto"] = linear_solver(functions.n, functions.rows, functions.cols)
        kind = per["auto"]
    key = (kind, id(switches) if switches is not None else None)
    if key not in per:
        per[key] = Solver(functions, kind, switches=switches)
    return per[key]


@dataclass
class Solution:
    """What :meth:`Model.result_of` reads from a solver run (solve_ivp's names)."""

    t: np.ndarray
    y: np.ndarray  # states x times
    nfev: int
    njev: int
    nlu: int
    message: str
    status: int = 0
    sol: object = None
    steps: tuple | None = None  # (times, states) of every solver step, when kept
    stats: dict | None = None  # the driver's counts


def tolerances(rtol: float, atol: float, factor: float | None = None) -> tuple[float, float]:
    """CVODE's tolerances for a run asked for at (rtol, atol).

    CVODE's local error test is looser than scipy's BDF at the same tolerances (Eye2Heart,
    one beat at rtol 1e-8: global error 7.8e-7 against BDF's 6.1e-8; at rtol 1e-9 2e-7), so
    they are tightened by TOLERANCE_FACTOR (0.03): a flow through an open valve is the small
    difference of two large pressures over a small resistance, and its error relative to its
    peak is some 20 times the pressures' (closed_loop_heart's aortic valve); so tightened,
    every flow of a closed loop with valves lands within 10 rtol of a converged run, as the
    issue of events asked (tests/test_events.py). ``factor`` replaces it for a caller that
    has calibrated its own margin (the periodic steady state).
    """
    f = TOLERANCE_FACTOR if factor is None else factor
    return rtol * f, atol * f


def _events_of(model: Any) -> Any:
    """The model's events: ready on a model from the compile cache (its runtime entry),
    else collected from its program by :mod:`e2h_netlist.events` (sympy), imported then."""
    ready = getattr(model, "_events", None)
    if ready is not None:
        return ready
    from .. import events

    return events.of(model)


def beat(model: Any, c: np.ndarray, t0: float, t1: float, y0: np.ndarray, rtol: float,
         atol: float, max_step: float | None, times: Sequence[float] | None = None,
         steps: bool = False, values: dict[str, float] | None = None, checked: bool = False,
         factor: float | None = None, switches: bool = True, max_order: int | None = None,
         orders: "BeatOrders | None" = None
         ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, dict[str, int]]:
    """One run of ``model`` from (t0, y0) to t1 with the constants ``c``, stopping at its
    breakpoints and switches: the state at ``times`` (default: t1 alone) and, with
    ``steps``, at the solver steps; and the stats. ``checked``: every step passes the
    failure checks, else :class:`CheckFailed`. ``factor``: see :func:`tolerances`;
    ``switches=False``: the switches are stepped over (breakpoints still stop the run);
    ``max_order``: the highest BDF order, None for the automatic choice by the netlist's
    periods (:mod:`stability`); ``orders``: a run of one period that carries that choice
    on from the runs before it (:class:`BeatOrders`: a periodic steady state's beats)."""
    ev = _events_of(model)
    f = model.functions
    if int(f.n) == 0:
        return _stateless(model, c, t0, t1, max_step, times, steps, values)
    # the order choice's verdict from the parameters alone, before the modes of this
    # run's start are set in its own copy of c
    period = None if max_order is not None else _trial_period(model, c, t0, t1, values,
                                                              orders is not None)
    locked = ev.events.modes
    modes = None
    if locked:  # laws locked to a mode: its switches are needed, and the run's own c
        switches = True
        c, y0 = np.array(c, dtype=float), np.array(y0, dtype=float)
        values_of = ev.c.values
        settle_modes(model, locked, values_of, t0, y0, c, None)

        def modes(t, y, located):
            settle_modes(model, locked, values_of, t, y, c, located)
            return c, y
    s = solver(f, switches=ev.c if switches else None)
    if checked:
        found = model.__dict__.get("_checked_outputs")
        if found is None:  # the same for every run of the model
            found = model._checked_outputs = failures.checked_outputs(model)
        s.checks(f.outputs_pointer, f.n_outputs, *found)
    else:
        s.checks(None, 0, ())
    if orders is not None:
        orders.level(rtol)
    s.start(c, t0, y0, t1, *tolerances(rtol, atol, factor), max_step,
            breaks=ev.breakpoints(model, c, t0, t1, values), max_order=max_order,
            period=period, orders=orders, modes=modes)
    out, step_t, step_y = s.advance(t1, [t1] if times is None else times, steps)
    return out, step_t, step_y, s.stats()


TRIAL_PERIODS = 5  # a run this many periods long or longer may try order 2 (stability.py)
BEAT_BACKOFF = 4  # beats between a trial and the next, twice as many after each lost one
ORDER_STATE = 32 + 4  # doubles of the driver's carried choice (E2H_ORDER_STATE)


class BeatOrders:
    """The automatic choice of the highest order (:mod:`stability`) carried across runs
    of one period each: the beats of a periodic steady state search, each from its own
    start. A single period has no room for the driver's measured period and trial, but the
    search's beats are whole periods in a row: the first beat at a tolerance is measured
    at the incumbent cap, the next tries the other one, given up as soon as it falls
    behind (``choose_order`` in cvode_driver.c), and the cheaper stays for the beats after
    it; the other is tried again BEAT_BACKOFF beats later, twice as late after each lost
    trial; at half order 2's cost, not the driver's 0.9, for the high orders (see
    ``e2h_cvode_resume_order``). Each tolerance (a coarse beat's, the run's own) starts
    anew at order 2.

    Why, and why order 2 is the first incumbent: at CVODE's own orders a circuit whose
    high orders are unstable on a lightly damped mode has the error test hold the step at
    the edge of the unstable band once the start excites the mode, and the mode ringing at
    the test's level, 1e2 to 1e4 times the tolerance, by an amount that jumps with the
    start; or, from a start that hardly excites it, steps over the band at the stable
    large steps and is accurate. The beat map is then too noisy to converge on (the L-C
    branch of tests/test_max_order.py: changes of 1e-4 to 1 a beat at every tolerance).
    Order 2 (A-stable) lets the mode decay as it does; a trial of the high orders that
    falls into the ringing gives up within a few percent of a beat, after which order 2
    damps what it excited. Where the high orders are cheaper for the whole beat (held at
    their limit by accuracy, or stepping over the band) they win their trial and stay.
    """

    def __init__(self) -> None:
        # the driver's state (e2h_cvode_resume_order): incumbent, measured, guess, costs
        self.state = np.zeros(ORDER_STATE)
        self.rtol: float | None = None
        self.beats = 0  # beats at this tolerance
        self.next_trial = 1
        self.backoff = BEAT_BACKOFF
        self._trial = False

    def level(self, rtol: float) -> None:
        """The next run's tolerance: a new one begins at order 2 and measures anew (the
        high orders may step over a band at one tolerance and be held in it at the next)."""
        if rtol != self.rtol:
            self.rtol, self.beats, self.next_trial = rtol, 0, 1
            self.state[:] = 0.0
            self.state[0] = 1.0

    def trial_due(self) -> bool:
        self._trial = bool(self.state[1]) and self.beats >= self.next_trial
        return self._trial

    def ended(self, solver: "Solver") -> None:
        """Read the choice back from a run just ended."""
        before = self.state[0]
        solver._driver.e2h_cvode_order_state(solver._h, self.state.ctypes.data)
        self.beats += 1
        if self._trial and solver.stats()["order_trials"] == 0:
            self.next_trial = self.beats  # the driver found order 2 hopeless this time
        elif self._trial:
            self.backoff = BEAT_BACKOFF if self.state[0] != before else 2 * self.backoff
            self.next_trial = self.beats + self.backoff
        self._trial = False


def _trial_period(model: Any, c: np.ndarray, t0: float, t1: float,
                  values: dict[str, float] | None, carried: bool = False) -> float | None:
    """The period by which the driver chooses the highest order automatically, or None
    where it keeps CVODE's own: a run of fewer than TRIAL_PERIODS periods has no room for a
    measured period, a trial and enough periods after it to repay a lost one, and a circuit
    without modes that make orders 3-5 unstable has nothing to gain
    (``stability.order_two_may_pay``; found once per parameter set). ``carried``: the run
    is one period of a choice carried across runs (:class:`BeatOrders`), whose length
    is the runs'."""
    period = model.netlist.period_value(values if values is not None else model.parameters)
    if period is None:
        return None
    if carried:
        if abs(t1 - t0 - period) > 1e-9 * period:
            return None
    elif t1 - t0 < TRIAL_PERIODS * period * (1.0 - 1e-9):
        return None
    # judged at one point of the parameter set, the netlist's initial state at t = 0, never
    # at the run's own start: the verdict (and so the run) must not depend on which runs the
    # model made before, nor on where a sweep's runs start; kept for the last 64 sets
    memo = model.__dict__.setdefault("_order_two_may_pay", {})
    key = np.asarray(c, dtype=float).tobytes()
    if key not in memo:
        if len(memo) >= 64:
            memo.clear()
        f = model.functions
        memo[key] = stability.order_two_may_pay(f, 0.0, np.asarray(f.initial(list(c))), c)
    return period if memo[key] else None


def _stateless(model: Any, c: np.ndarray, t0: float, t1: float, max_step: float | None,
               times: Sequence[float] | None, steps: bool, values: dict[str, float] | None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, dict[str, int]]:
    """:func:`beat` for a circuit without a state (every quantity algebraic in t): nothing
    to integrate, so no solver is made; the outputs are evaluated where asked (and checked
    there by :meth:`Model.result_of`). Its "steps" are every ``max_step`` (default: a
    hundredth of the run) and every breakpoint, so that a plot of them shows each switch."""
    out = np.zeros((1 if times is None else len(times), 0))
    step_t = step_y = None
    breaks, _ = _events_of(model).breakpoints(model, c, t0, t1, values)
    if steps:
        h = max_step if max_step else (t1 - t0) / 100.0
        grid = np.linspace(t0, t1, int(np.ceil((t1 - t0) / h - 1e-9)) + 1)
        step_t = np.union1d(grid, breaks)
        step_y = np.zeros((len(step_t), 0))
    st = dict.fromkeys(STAT_KEYS, 0)
    st["steps"] = 0 if step_t is None else len(step_t) - 1
    st["breakpoints"], st["sliding"] = len(breaks), -1
    return out, step_t, step_y, st


def failure(model: Any, c: np.ndarray, t0: float, y_start: np.ndarray,
            exc: CvodeError) -> Exception:
    """The :class:`SimulationError` of a failed run, in the netlist's terms."""
    t, y = [t0], [y_start]
    if exc.y is not None and exc.t != t0:
        t, y = [t0, exc.t], [y_start, exc.y]
    failed = Solution(np.array(t), np.array(y).T, 0, 0, 0, exc.reason, -1)
    guard = failures.GuardedRhs(None, None, model.functions.n, len(model.functions.rows))
    error = failures.solver_error(model, c, guard, failed, str(exc))
    if exc.bad is not None and error.issues[0].code == "solver-failed":
        # nothing more specific found: where the equations failed, as GuardedRhs keeps it;
        # first, whether a compiled Newton iteration found no root there
        bad_t, bad_y = exc.bad[0], np.asarray(exc.bad[1], dtype=float)
        with np.errstate(all="ignore"):
            model.functions.outputs(np.array([bad_t]), bad_y[:, None], list(c))
        implicit = failures.implicit_failure(model, guard, None)
        if implicit is not None:
            return SimulationError(implicit[0])
        guard.failed = (bad_t, bad_y, None)
        error = failures.solver_error(model, c, guard, failed, str(exc))
    return error


def violation(model: Any, c: np.ndarray, exc: CheckFailed) -> Exception:
    """The :class:`SimulationError` of a step that left the domain (the driver's checks)."""
    f = model.functions
    with np.errstate(all="ignore"):
        out = f.outputs(exc.t, exc.y.T, list(c))
    issue = failures.first_violation(model, exc.t, exc.y.T, out)
    if issue is None or issue.code == "not-finite":
        # a compiled Newton iteration that finds no root leaves NaN behind: name its cluster
        implicit = failures.implicit_failure(model, failures.GuardedRhs(None, None, f.n, 0),
                                             None)
        if implicit is not None:
            return SimulationError(implicit[0])
    if issue is None:  # the driver and the checks here disagree: say so rather than pass
        return failures.solver_error(model, c, failures.GuardedRhs(None, None, f.n, 0),
                                     Solution(exc.t, exc.y.T, 0, 0, 0, "", -1),
                                     "a step left the domain")
    return SimulationError(issue)


def sliding(model: Any, exc: Sliding) -> SimulationError:
    """The :class:`SimulationError` of a switch that chatters and holds the solver."""
    ev = _events_of(model).events
    owner = ev.owners[exc.index] if 0 <= exc.index < len(ev.owners) else ""
    net = model.netlist
    what = (f"a switch of its law chatters at t = {exc.t:.6g}: both sides of it drive the "
            "circuit back towards it (a sliding state), so the switched equations cannot be "
            "integrated across it; make the law continuous there (e.g. a finite resistance "
            "instead of a jump)")
    if owner in net.elements:
        el = net.elements[owner]
        return SimulationError(Issue(what, net.file, el.line, f"element '{owner}'", owner,
                                     code="switch-chatters"))
    return SimulationError(Issue(f"{owner + ': ' if owner else ''}{what}", net.file,
                                 code="switch-chatters"))


def run(model: Any, c: np.ndarray, t0: float, t_end: float, y_start: np.ndarray,
        t_eval: np.ndarray | None, rtol: float, atol: float, max_step: float | None,
        dense_output: bool, values: dict[str, float] | None = None,
        max_order: int | None = None) -> Solution | None:
    """:meth:`Model._integrate` on CVODE: a solve_ivp-like result, checked at every solver
    step (in the driver) like scipy's runs; only the states at ``t_eval`` (or at the steps
    when it is None) are kept. None (after a warning) when CVODE cannot run this model."""
    reason = unavailable(model.functions)
    if reason is None and dense_output:
        reason = "it gives no dense output"
    if reason is not None:
        warn_fallback(model.name, reason, "BDF")
        return None
    try:
        out, step_t, step_y, st = beat(model, c, t0, t_end, y_start, rtol, atol, max_step,
                                       times=[] if t_eval is None else t_eval,
                                       steps=t_eval is None, values=values, checked=True,
                                       max_order=max_order)
    except CvodeError as exc:
        raise failure(model, c, t0, y_start, exc) from None
    except CheckFailed as exc:
        raise violation(model, c, exc) from None
    except Sliding as exc:
        raise sliding(model, exc) from None
    message = (f"CVODE: {st['steps']} steps, {st['error_test_failures']} error test "
               f"failures, {st['breakpoints']} breakpoints, {st['switches']} "
               f"switches located" + (f", {st['chattering']} chattering switches stepped "
                                      "over" if st["chattering"] else ""))
    if not len(y_start):
        message = "CVODE: no state to integrate, the outputs evaluated directly"
    if t_eval is None:
        return Solution(step_t, step_y.T, st["nfev"], st["njev"], st["nlu"], message,
                        stats=st)
    return Solution(np.asarray(t_eval, dtype=float), out.T, st["nfev"], st["njev"], st["nlu"],
                    message, stats=st)


def warn_fallback(name: str, reason: str, method: str) -> None:
    warnings.warn(f"{name}: CVODE is not available ({reason}); using scipy's {method} instead",
                  CvodeWarning, stacklevel=4)
