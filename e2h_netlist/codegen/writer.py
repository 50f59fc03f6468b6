"""``e2h-compile``: the generated solver of a netlist, written out as files.

Into ``codegen/<name>/`` (or the directory given): ``<name>.c`` and ``<name>.h`` (the C
backend's source, exactly as it is compiled), ``<name>_numpy.py`` (a module that runs
without the netlist, sympy or this package) and ``equations.md`` (the derived equations by
element name; a circuit with implicit algebra gets the library's Newton iteration in its
standalone module too, :mod:`.standalone`). The files depend on the netlist only, byte for byte, so committed copies
are reviewable diffs. The backend chosen is then checked on what was written: the C
source is built into a library and loaded, the numpy module imported and run once.
"""
from __future__ import annotations

import importlib.util
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from .. import c_runtime, cache
from ..compiler import BACKENDS, program
from ..errors import NetlistError
from ..netlist import Netlist
from . import c_backend, sheet, standalone
from .program import Program


@dataclass
class Written:
    directory: Path
    states: list[str]
    files: list[Path]


def generated_files(net: Netlist, prog: Program) -> dict[str, str]:
    """File name -> text, for everything ``e2h-compile`` writes."""
    name = net.name
    derived = {n: " ".join(p.expr.text.split()) for n, p in net.parameters.items()
               if not p.expr.is_number}
    files = {
        f"{name}.c": c_backend.c_source(prog),
        f"{name}.h": c_backend.c_header(prog, net.resolve_parameters(), derived),
    }
    files[f"{name}_numpy.py"] = standalone.module_source(net, prog)
    files["equations.md"] = sheet.equations_sheet(net, prog)
    return files


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
    os.replace(tmp, path)


def write_codegen(net: Netlist, outdir: str | os.PathLike | None = None,
                  backend: str = "c") -> Written:
    """Write the generated files of ``net`` and check them with ``backend`` ("c" or "numpy")."""
    if backend not in BACKENDS:
        raise NetlistError(f"unknown backend {backend!r} (one of: {', '.join(BACKENDS)})")
    prog = program(net)
    net.check_values(net.resolve_parameters())
    directory = Path(outdir) if outdir is not None else Path("codegen") / net.name
    directory.mkdir(parents=True, exist_ok=True)
    files = []
    texts = generated_files(net, prog)
    for fname, text in texts.items():
        path = directory / fname
        _write(path, text)
        files.append(path)
    if backend == "c":
        _check_c(prog, texts[f"{net.name}.c"])
    else:
        _check_numpy(directory / f"{net.name}_numpy.py", net.name)
    return Written(directory, list(prog.eq.states), files)


def _check_c(prog: Program, source: str) -> None:
    """Build and load the library of the source just written (a cached one if built before)."""
    try:
        c_runtime.load(prog, source)
    except (cache.CompilerError, OSError) as exc:
        warnings.warn(f"{prog.eq.name}: the C source was written but not built ({exc})",
                      c_runtime.CBackendWarning, stacklevel=3)


def import_module(path: Path, name: str) -> ModuleType:
    """Import a generated module from its file, under a private module name."""
    spec = importlib.util.spec_from_file_location(f"_e2h_generated_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_numpy(path: Path, name: str) -> None:
    """Import the module just written and evaluate its right-hand side at the initial state."""
    module = import_module(path, name)
    c = module.constants(module.parameters())
    y = module.initial(c)
    with np.errstate(all="ignore"):
        dydt = module.rhs(0.0, y, c)
    if dydt.shape != (len(module.STATES),):
        raise AssertionError(f"{path}: rhs returned shape {dydt.shape}")
