"""The C runtime: a circuit's shared library built, loaded and called through ctypes.

The generator (:mod:`e2h_netlist.codegen.c_backend`) only prints C; this module is where the
text becomes running code: :mod:`e2h_netlist.cache` compiles it (or finds the library built
before), ``ctypes`` loads it, and :class:`CFunctions` offers the interface of the numpy
backend's :class:`~e2h_netlist.codegen.numpy_backend.NumpyFunctions` with every function a
call into the library. When no compiler is available the numpy backend runs instead, with
a :class:`CBackendWarning` that says why.

The library is described by a :class:`~e2h_netlist.runtime.Runtime` (names and sizes), not
by the sympy program: a cached compile loads it without sympy, and the generator and the
numpy backend are imported only when the source must be generated or C cannot run.
"""
from __future__ import annotations

import ctypes
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from . import cache
from .codegen.newton import ImplicitSolveError
from .results import notice
from .runtime import Runtime

if TYPE_CHECKING:  # annotations only
    from .codegen.numpy_backend import NumpyFunctions
    from .codegen.program import Program


class CBackendWarning(RuntimeWarning):
    """The C backend could not be used; the numpy backend runs instead."""


class _Buffers:
    """One thread's input and output arrays, at fixed addresses (a ctypes call takes ints)."""

    def __init__(self, n: int, n_jac: int):
        self.y, self.dydt, self.jac = np.zeros(n), np.zeros(n), np.zeros(max(n_jac, 1))
        self.y_at, self.dydt_at, self.jac_at = (a.ctypes.data for a in
                                                (self.y, self.dydt, self.jac))


class CFunctions:
    """The interface of :class:`NumpyFunctions`, every function a call into the library.

    The right-hand side and the Jacobian are called once per solver step: they copy the
    state into a per-thread buffer and pass addresses, the cheapest way through ctypes;
    the conversion of the run-time constants ``c`` is kept from one call to the next.
    """

    backend = "c"

    def __init__(self, rt: Runtime | Program, library: ctypes.CDLL, path: Path):
        if not isinstance(rt, Runtime):
            rt = _layout(rt)
        self.path = path
        self.library = library
        self.n = rt.n_states
        self.rows, self.cols = rt.jac_rows, rt.jac_cols
        self.n_parameters, self.n_constants = len(rt.parameters), rt.n_constants
        self.n_outputs = rt.n_outputs
        self.linear_solver = rt.linear_solver  # CVODE's, when chosen at compile time
        self.band_order = rt.band_order
        prefix = f"e2h_{rt.name}_"
        sizes = (ctypes.c_int * 5)()
        getattr(library, prefix + "layout")(sizes)
        expected = [self.n, self.n_parameters, self.n_constants, len(self.rows), self.n_outputs]
        if list(sizes) != expected:
            raise OSError(f"{path}: the library's layout {list(sizes)} is not the program's "
                          f"{expected}")
        vp, dbl, lng = ctypes.c_void_p, ctypes.c_double, ctypes.c_long

        def function(suffix: str, *argtypes: type) -> ctypes._CFuncPtr:
            f = getattr(library, prefix + suffix)
            f.argtypes, f.restype = argtypes, None
            return f

        self._constants = function("constants", vp, vp)
        self._initial = function("initial", vp, vp)
        self._rhs = function("rhs", dbl, vp, vp, vp)
        self._jac = function("jac", dbl, vp, vp, vp)
        self._outputs_n = function("outputs_n", lng, vp, vp, vp, vp)
        # the raw entry points, for a compiled integrator that calls them without Python
        self.rhs_pointer = ctypes.cast(self._rhs, ctypes.c_void_p).value
        self.jac_pointer = ctypes.cast(self._jac, ctypes.c_void_p).value
        self.outputs_pointer = ctypes.cast(function("outputs", dbl, vp, vp, vp),
                                           ctypes.c_void_p).value
        self._local = threading.local()
        self._c_seen = (None, None, 0)  # (the list, its array, the array's address)
        self.blocks = rt.n_blocks
        if rt.n_blocks:  # Newton's method runs inside the library; a failure is told here
            failure = getattr(library, prefix + "implicit_failure")
            failure.argtypes, failure.restype = (vp,), ctypes.c_int
            self._failure = failure
            self._forget = getattr(library, prefix + "forget")
            self._forget.argtypes, self._forget.restype = (), None
            self.rhs, self.jac_values = self._rhs_implicit, self._jac_implicit

    def forget(self) -> None:
        """Start the next solve of the implicit clusters afresh on this thread (the start of
        a run), so that a run's numbers depend on its own inputs alone."""
        if self.blocks:
            self._forget()

    @property
    def last_failure(self) -> tuple[int, float] | None:
        """(cluster, t) of this thread's last failed Newton iteration, if the last solve of
        the implicit clusters failed; None otherwise (and for an explicit circuit)."""
        if not self.blocks:
            return None
        t = ctypes.c_double()
        k = self._failure(ctypes.byref(t))
        return None if k < 0 else (k, t.value)

    def _raise_if_failed(self, values: np.ndarray) -> None:
        if values.size and values[0] != values[0]:  # NaN: was it the implicit solve?
            failed = self.last_failure
            if failed is not None:
                raise ImplicitSolveError(*failed)

    def _rhs_implicit(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        out = CFunctions.rhs(self, t, y, c)
        self._raise_if_failed(out)
        return out

    def _jac_implicit(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        out = CFunctions.jac_values(self, t, y, c)
        self._raise_if_failed(out)
        return out

    def _buffers(self) -> _Buffers:
        try:
            return self._local.buffers
        except AttributeError:
            self._local.buffers = _Buffers(self.n, len(self.rows))
            return self._local.buffers

    def _c_at(self, c: Sequence[float]) -> tuple[np.ndarray, int]:
        """``c`` as a float64 array and its address; the last list's conversion is kept."""
        seen, arr, at = self._c_seen  # one tuple, replaced whole: safe across threads
        if type(c) is list and c == seen:  # item identity makes this cheap
            return arr, at
        arr = np.array(c, dtype=float)
        if arr.shape != (self.n_constants,):
            raise ValueError(f"c must have {self.n_constants} values, got {arr.shape}")
        at = arr.ctypes.data
        if type(c) is list:
            self._c_seen = (list(c), arr, at)
        return arr, at

    def constants(self, p: Sequence[float]) -> np.ndarray:
        p = np.array(p, dtype=float)
        if p.shape != (self.n_parameters,):
            raise ValueError(f"p must have {self.n_parameters} values, got {p.shape}")
        out = np.zeros(max(self.n_constants, 1))
        self._constants(p.ctypes.data, out.ctypes.data)
        return out[:self.n_constants]

    def initial(self, c: Sequence[float]) -> np.ndarray:
        arr, at = self._c_at(c)
        out = np.zeros(max(self.n, 1))
        self._initial(at, out.ctypes.data)
        return out[:self.n]

    def rhs(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        b = self._buffers()
        b.y[:] = y
        self._rhs(t, b.y_at, self._c_at(c)[1], b.dydt_at)
        return b.dydt.copy()

    def jac_values(self, t: float, y: np.ndarray, c: Sequence[float]) -> np.ndarray:
        b = self._buffers()
        b.y[:] = y
        self._jac(t, b.y_at, self._c_at(c)[1], b.jac_at)
        return b.jac[:len(self.rows)].copy()

    def outputs(self, t: ArrayLike, y: ArrayLike, c: Sequence[float]) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        times = np.ascontiguousarray(t.reshape(-1))
        y = np.asarray(y, dtype=float)
        if y.size != self.n * times.size:
            raise ValueError(f"y must hold {self.n} states at {times.size} times, got {y.shape}")
        states = np.ascontiguousarray(y.reshape(self.n, times.size).T)
        out = np.zeros((times.size, self.n_outputs))
        arr, at = self._c_at(c)
        self._outputs_n(times.size, times.ctypes.data, states.ctypes.data, at, out.ctypes.data)
        return out.T.reshape((self.n_outputs,) + t.shape)


def _layout(prog: Program) -> Runtime:
    """The sizes and names of a program's functions (its :class:`Runtime`, events aside)."""
    from .freeze import runtime_of

    return runtime_of(prog, with_events=False)


def load(prog: Program | Runtime, source: str) -> CFunctions:
    """Build (or find in the cache) and load the library of ``source``, the C source of
    ``prog`` (a program, or its :class:`Runtime`).

    A cached library that the loader refuses is rebuilt once; every other failure raises
    :class:`cache.CompilerError` or ``OSError``.
    """
    if not isinstance(prog, Runtime):
        prog = _layout(prog)
    for rebuild in (False, True):
        path = cache.shared_library(source, rebuild=rebuild)
        try:
            return CFunctions(prog, ctypes.CDLL(str(path)), path)
        except OSError:
            if rebuild:
                raise
    raise AssertionError("unreachable")


def functions_or_fallback(program: Program | Callable[[], Program], key: str | None = None,
                          quiet: bool = False, rt: Runtime | None = None
                          ) -> CFunctions | NumpyFunctions:
    """The C functions of a program, or the numpy ones with a warning saying why not.

    ``program``: the program, or a function that gives it (called only when needed);
    ``rt``: its :class:`Runtime`, when known (else made from the program).

    ``key`` (:func:`cache.netlist_key`) lets the generated source come from the cache too;
    the program is then asked for only when the source is not there, or C cannot run.
    ``quiet``: the fallback is said as one line (:func:`results.notice`), not a warning:
    the default path, where no backend was asked for.
    """
    if not callable(program):
        given = program

        def program() -> Program:
            return given
    if rt is None:
        rt = _layout(program())

    def generate() -> str:
        from .codegen.c_backend import c_source

        return c_source(program())

    try:
        source = generate() if key is None else cache.text(key, "c-source", generate)
        return load(rt, source)
    except (cache.CompilerError, OSError) as exc:
        if quiet:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            notice(f"{rt.name}: no C backend ({first}); numpy backend and scipy's BDF")
        else:
            warnings.warn(f"{rt.name}: the C backend is not available ({exc}); using "
                          "the numpy backend instead", CBackendWarning, stacklevel=3)
        from .codegen.numpy_backend import NumpyFunctions

        return NumpyFunctions(program())
