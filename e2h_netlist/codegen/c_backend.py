"""The C backend: the program printed as C99, built by the system compiler, called by ctypes.

One C source per circuit (``c_source``) holds every run-time function: the constants from
the parameters, the initial state, the right-hand side, the sparse Jacobian values (in the
order of ``Program.jac_rows/jac_cols``) and the outputs. Each function is a straight line of
common subexpressions (``sympy.cse``) printed by sympy's C99 printer, the inputs named
``t``, ``y[i]`` and ``c[i]`` whatever the user called them. The same text is compiled
(through :mod:`e2h_netlist.cache`) and written by ``e2h-compile``.

No -ffast-math and no contraction of multiply-adds: the results must equal the numpy
backend's to rounding, not merely to a tolerance.
"""
from __future__ import annotations

import ctypes
import re
import threading
import warnings

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter, get_math_macros

from .. import __version__, cache
from .numpy_backend import NumpyFunctions
from .program import Program
from .templates import (C_HEADER, C_PRELUDE, C_TABLE, C_TABLE_PERIODIC, c_number_list,
                        c_string_list, input_names, is_boolean, straight_line)


class CBackendWarning(RuntimeWarning):
    """The C backend could not be used; the numpy backend runs instead."""


class _Printer(C99CodePrinter):
    """sympy's C99 printer with our names for every symbol and a one-line Piecewise."""

    def __init__(self, names: dict):
        super().__init__({"allow_unknown_functions": False})
        self.names = names
        self._not_supported, self._number_symbols = set(), set()  # doprint() would set these

    def _print_Symbol(self, expr):
        return self.names[expr]

    _print_Dummy = _print_Symbol

    def _print_Pow(self, expr):
        # as Python's printer does (cbrt and x*x round differently from pow): see module doc
        base, exp = expr.base, expr.exp
        if exp == sp.S.Half:
            return f"sqrt({self._print(base)})"
        if exp == -sp.S.Half:
            return f"(1.0/sqrt({self._print(base)}))"
        if exp == -1:
            return f"(1.0/{self.parenthesize(base, 50)})"
        return f"pow({self._print(base)}, {self._print(exp)})"

    def _print_Piecewise(self, expr):
        *branches, (last, cond) = expr.args
        text = self._print(last) if cond == sp.true else "NAN"
        if cond != sp.true:
            branches.append((last, cond))
        for value, condition in reversed(branches):
            text = f"(({self._print(condition)}) ? ({self._print(value)}) : ({text}))"
        return text

    def line(self, expr) -> str:
        text = self._print(expr)
        if self._not_supported or self._number_symbols:
            missing = self._not_supported | {n for n, _ in self._number_symbols}
            raise AssertionError(f"not printable as C: {sorted(map(str, missing))}")
        return text


def _function(signature: str, arguments: list[str], body: list[str]) -> str:
    """A C function; the ``arguments`` its body does not use are marked as such."""
    text = "\n".join(body)
    unused = [a for a in arguments if not re.search(rf"\b{a}\b", text)]
    lines = [signature, "{"] + [f"    (void){u};" for u in unused] + [f"    {b}" for b in body]
    return "\n".join(lines + ["}", ""])


def _assignments(prog: Program, exprs, target, comments) -> list[str]:
    """``target(k) = exprs[k];`` after the common subexpressions, one statement a line."""
    names = input_names(prog)
    block, reduced = straight_line(exprs, names)
    printer = _Printer(names)
    body = []
    for temp, expr in block:
        ctype = "int" if is_boolean(expr) else "double"
        body.append(f"const {ctype} {temp} = {printer.line(expr)};")
    for k, (expr, comment) in enumerate(zip(reduced, comments)):
        body.append(f"{target(k)} = {printer.line(expr)};  /* {comment} */")
    return body


def _math_macros() -> str:
    values = {}
    for expr, macro in get_math_macros().items():  # several spellings of one constant
        values.setdefault(macro, expr)
    return "\n".join(f"#ifndef {macro}\n#define {macro} {sp.N(expr, 21)}\n#endif"
                     for macro, expr in sorted(values.items()))


def _tables(prog: Program) -> list[str]:
    out = []
    for k, (ts, vs, periodic) in enumerate(prog.eq.tables):
        last = len(ts) - 1
        out.append(C_TABLE.format(
            index=k, n=len(ts), last=last, ts=c_number_list(ts), vs=c_number_list(vs),
            ends="repeated with period t[-1] - t[0]" if periodic else "end values held",
            periodic=C_TABLE_PERIODIC.format(last=last) if periodic else ""))
    return out


def _comment(prog: Program) -> str:
    eq = prog.eq
    constants = list(eq.parameters) + [sym.name for sym, _ in prog.constants]
    states = ", ".join(f"y[{i}] {s}" for i, s in enumerate(eq.states)) or "none"
    return (f"/* {eq.name}.c: the generated solver functions of the netlist \"{eq.name}\"; "
            f"see {eq.name}.h.\n"
            f"   Generated by e2h-netlist {__version__}; do not edit (regenerate with "
            f"e2h-compile).\n\n"
            f"   states: {states}\n"
            f"   run-time constants: "
            f"{', '.join(f'c[{i}] {n}' for i, n in enumerate(constants)) or 'none'}\n*/\n")


def _arrays(prog: Program) -> list[str]:
    eq, name = prog.eq, prog.eq.name

    def ints(values):
        return "{" + (", ".join(map(str, values)) or "0") + "}"

    return [f"const char *const e2h_{name}_state_names[] = {c_string_list(eq.states)};",
            f"const char *const e2h_{name}_parameter_names[] = {c_string_list(eq.parameters)};",
            f"const char *const e2h_{name}_output_names[] = {c_string_list(prog.output_names)};",
            f"const int e2h_{name}_jac_rows[] = {ints(prog.jac_rows.tolist())};",
            f"const int e2h_{name}_jac_cols[] = {ints(prog.jac_cols.tolist())};", ""]


def _constants_body(prog: Program) -> list[str]:
    """c = parameters, then the constants inlined into the parameters as one straight line,
    as the numpy backend computes them: the same operations in the same order round alike."""
    n = len(prog.eq.p)
    inlined: dict[sp.Symbol, sp.Expr] = {}
    for sym, expr in prog.constants:
        inlined[sym] = expr.xreplace(inlined)
    return [f"for (int i = 0; i < {n}; ++i) c[i] = p[i];"] + _assignments(
        prog, list(inlined.values()), lambda k: f"c[{n + k}]", [s.name for s in inlined])


def c_source(prog: Program) -> str:
    """The whole C source of one circuit; deterministic (same program, same bytes)."""
    eq, name = prog.eq, prog.eq.name
    ns, no = len(eq.x), len(prog.outputs)
    sizes = [ns, len(eq.p), len(prog.c), len(prog.jac_values), no]
    jac_comments = [f"d {eq.states[i]}' / d {eq.states[j]}"
                    for i, j in zip(prog.jac_rows.tolist(), prog.jac_cols.tolist())]
    at_time = "(double t, const double *y, const double *c, double *{})"
    functions = [
        ("layout(int *sizes)", ["sizes"],
         ["; ".join(f"sizes[{i}] = {v}" for i, v in enumerate(sizes)) + ";"]),
        ("constants(const double *p, double *c)", ["p", "c"], _constants_body(prog)),
        ("initial(const double *c, double *y0)", ["c", "y0"],
         _assignments(prog, prog.initial, "y0[{}]".format, eq.states)),
        ("rhs" + at_time.format("dydt"), ["t", "y", "c", "dydt"],
         _assignments(prog, prog.rhs, "dydt[{}]".format, eq.states)),
        ("jac" + at_time.format("values"), ["t", "y", "c", "values"],
         _assignments(prog, prog.jac_values, "values[{}]".format, jac_comments)),
        ("outputs" + at_time.format("out"), ["t", "y", "c", "out"],
         _assignments(prog, prog.outputs, "out[{}]".format, prog.output_names)),
        ("outputs_n(long n, const double *t, const double *y, const double *c, double *out)",
         ["n", "t", "y", "c", "out"],
         [f"for (long k = 0; k < n; ++k) e2h_{name}_outputs(t[k], y + k * {ns}, c, "
          f"out + k * {no});"]),
    ]
    parts = [_comment(prog), C_PRELUDE.format(math_macros=_math_macros()), *_tables(prog),
             *_arrays(prog)]
    parts += [_function(f"void e2h_{name}_{signature}", args, body)
              for signature, args, body in functions]
    return "\n".join(parts)


def c_header(prog: Program, defaults: dict[str, float] | None = None,
             derived: dict[str, str] | None = None) -> str:
    """The header of :func:`c_source`, with the default parameter values when given."""
    eq = prog.eq
    block = ""
    if defaults is not None and eq.parameters:
        rows = []
        for i, pname in enumerate(eq.parameters):
            note = f" = {derived[pname]}, derived" if derived and pname in derived else ""
            rows.append(f"    {defaults[pname]!r},  /* p[{i}] {pname}{note} */")
        block = (f"\n/* Default parameter values. A derived one is an expression of others: "
                 f"recompute it\n   when you change what it depends on. */\n"
                 f"static const double e2h_{eq.name}_default_parameters[] = {{\n"
                 + "\n".join(rows) + "\n};\n")
    return C_HEADER.format(name=eq.name, NAME=eq.name.upper(), version=__version__,
                           n_states=len(eq.x), n_parameters=len(eq.p), n_constants=len(prog.c),
                           n_jac=len(prog.jac_values), n_outputs=len(prog.outputs),
                           defaults=block)


# --- the compiled functions ---------------------------------------------------------------
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


class _Buffers:
    """One thread's input and output arrays, at fixed addresses (a ctypes call takes ints)."""

    def __init__(self, n, n_jac):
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

    def __init__(self, prog: Program, library: ctypes.CDLL, path):
        eq = prog.eq
        self.path = path
        self.library = library
        self.n = len(eq.x)
        self.rows, self.cols = prog.jac_rows, prog.jac_cols
        self.n_parameters, self.n_constants = len(eq.p), len(prog.c)
        self.n_outputs = len(prog.outputs)
        prefix = f"e2h_{eq.name}_"
        sizes = (ctypes.c_int * 5)()
        getattr(library, prefix + "layout")(sizes)
        expected = [self.n, self.n_parameters, self.n_constants, len(self.rows), self.n_outputs]
        if list(sizes) != expected:
            raise OSError(f"{path}: the library's layout {list(sizes)} is not the program's "
                          f"{expected}")
        vp, dbl, lng = ctypes.c_void_p, ctypes.c_double, ctypes.c_long

        def function(suffix, *argtypes):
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

    def _buffers(self) -> _Buffers:
        try:
            return self._local.buffers
        except AttributeError:
            self._local.buffers = _Buffers(self.n, len(self.rows))
            return self._local.buffers

    def _c_at(self, c) -> tuple[np.ndarray, int]:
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

    def constants(self, p) -> np.ndarray:
        p = np.array(p, dtype=float)
        if p.shape != (self.n_parameters,):
            raise ValueError(f"p must have {self.n_parameters} values, got {p.shape}")
        out = np.zeros(max(self.n_constants, 1))
        self._constants(p.ctypes.data, out.ctypes.data)
        return out[:self.n_constants]

    def initial(self, c) -> np.ndarray:
        arr, at = self._c_at(c)
        out = np.zeros(max(self.n, 1))
        self._initial(at, out.ctypes.data)
        return out[:self.n]

    def rhs(self, t, y, c):
        b = self._buffers()
        b.y[:] = y
        self._rhs(t, b.y_at, self._c_at(c)[1], b.dydt_at)
        return b.dydt.copy()

    def jac_values(self, t, y, c):
        b = self._buffers()
        b.y[:] = y
        self._jac(t, b.y_at, self._c_at(c)[1], b.jac_at)
        return b.jac[:len(self.rows)].copy()

    def outputs(self, t, y, c) -> np.ndarray:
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


def load(prog: Program, source: str) -> CFunctions:
    """Build (or find in the cache) and load the library of ``source``.

    A cached library that the loader refuses is rebuilt once; every other failure raises
    :class:`cache.CompilerError` or ``OSError``.
    """
    for rebuild in (False, True):
        path = cache.shared_library(source, rebuild=rebuild)
        try:
            return CFunctions(prog, ctypes.CDLL(str(path)), path)
        except OSError:
            if rebuild:
                raise
    raise AssertionError("unreachable")


def functions_or_fallback(prog: Program, key: str | None = None):
    """The C functions of ``prog``, or the numpy ones with a warning saying why not.

    ``key`` (:func:`cache.netlist_key`) lets the generated source come from the cache too.
    """
    try:
        if key is None:
            source = c_source(prog)
        else:
            source = cache.text(key, "c-source", lambda: c_source(prog))
        return load(prog, source)
    except (cache.CompilerError, OSError) as exc:
        warnings.warn(f"{prog.eq.name}: the C backend is not available ({exc}); using the "
                      "numpy backend instead", CBackendWarning, stacklevel=3)
        return NumpyFunctions(prog)
