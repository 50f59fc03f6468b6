"""The pipeline in one call: netlist -> verdict -> equations -> program -> code -> model.

The analyser's verdict is where a circuit that cannot be solved stops (``equations.derive``
raises its issues); everything after it works on a valid structure.

A compile found in the cache is a run-time matter only: the model is made from the
program's :class:`~e2h_netlist.runtime.Runtime` entry and the cached library, and the
analyser (networkx), the derivation and the program (sympy) are imported and loaded only
when something asks for them (:attr:`Model.program`, the numpy backend). So they are
imported here where they are used, not with the module.
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING

from . import c_runtime, cache
from .errors import NetlistError
from .errors import Issue
from .netlist import Netlist, in_line_order, parse, source_text
from .results import AUTO
from .solve import Model

if TYPE_CHECKING:  # annotations only
    from .codegen.program import Program
    from .runtime import Runtime

BACKENDS = ("numpy", "c", AUTO)


def load(source: str | os.PathLike, *, file: str | None = None,
         files: set[str] | None = None) -> Netlist:
    """Load a netlist (``e2h.load``): a path or YAML text; raises :class:`NetlistError` with
    every problem of the file at once, in line order, the analyser's structural ones
    (``analysis.py``) included when the elements loaded whole beside other problems (a
    netlist without other problems is analysed when it is compiled). ``files``, when
    given, gets the real path of every file it includes."""
    net, issues, sound = parse(source, file=file, files=files)
    if issues:
        found: list[Issue] = list(issues)
        if sound and net is not None:
            from . import analysis

            found += analysis.analyse(net).issues
        raise NetlistError(in_line_order(found))
    return net


def read(source: str | os.PathLike) -> Netlist:
    """The netlist of a path or YAML text, as :func:`load` reads it; from the compile cache
    when read before. Every netlist is kept once read and checked: checking even a small one
    builds sympy (``expressions.undefined_part``), which a cached compile and run otherwise
    does without, and a thousand-vessel tree takes a second to check where loading the entry
    takes a twentieth of it. A refused netlist is never kept; the files a netlist includes
    (found by the reader itself, however the YAML spells its ``include`` key) are kept with
    their sha256, and the netlist is read again once one of them changes (cache.parsed)."""
    text, file = source_text(source)
    files: set[str] = set()
    return cache.parsed(text, file, lambda: load(text, file=file, files=files), files)


def program(net: Netlist, key: str | None = None) -> Program:
    """Verdict, equations and their split into a program; from the cache when done before."""
    def derive() -> Program:
        from . import analysis, equations
        from .codegen import program as programs

        return programs.build(equations.derive(analysis.analyse(net)))

    return cache.derived(key or cache.netlist_key(net), derive)


def compile(net: Netlist | str | os.PathLike, backend: str | None = None) -> Model:  # noqa: A001 - the contract's name
    """Compile a netlist (a :class:`Netlist`, a path or YAML text) into a :class:`Model`.

    ``backend``: ``"c"`` (generated C, the fastest, and what CVODE runs on), ``"numpy"``, or
    None / ``"auto"``: C where a compiler is found, else numpy, the fallback said in one
    line on stderr (:func:`results.notice`)."""
    backend = AUTO if backend is None else backend
    if not isinstance(net, Netlist):
        net = read(net)
    if backend not in BACKENDS:
        raise NetlistError(f"unknown backend {backend!r} (one of: {', '.join(BACKENDS)})")
    key = cache.netlist_key(net)
    made: list[Program] = []

    def load_program() -> Program:  # derived (or unpickled) once, when first needed
        if not made:
            made.append(program(net, key))
        return made[0]

    def freeze() -> Runtime:
        from .freeze import runtime_of

        return runtime_of(load_program())

    rt = cache.runtime(key, freeze)
    net.check_values(net.resolve_parameters())
    if backend in ("c", AUTO):
        functions = c_runtime.functions_or_fallback(load_program, key, quiet=backend == AUTO,
                                                    rt=rt)
    else:
        from .codegen.numpy_backend import NumpyFunctions

        functions = NumpyFunctions(load_program())
    return Model(net, rt, functions, load_program)
