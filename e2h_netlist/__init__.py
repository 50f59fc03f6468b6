"""e2h-netlist: a netlist-driven compiler for lumped-parameter (0D) cardiovascular models.

    import e2h_netlist as e2h
    net = e2h.load("circuits/windkessel3.yaml")
    model = e2h.compile(net)
    res = model.simulate(t_end=8.0)

The names below are imported when first used (PEP 562), not with the package: the command
line tools import ``e2h_netlist.cli`` through this package, and ``e2h-simulate --help``
should not wait for sympy, scipy and the compiler (bench/bench_startup.py measures it).
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .errors import Issue, NetlistError, SimulationError
from .version import __version__

if TYPE_CHECKING:  # what the lazy names are, for readers and type checkers
    from .compiler import compile  # noqa: A004
    from .compiler import load
    from .importers import import_svzerod
    from .netlist import Netlist
    from .results import Result
    from .solve import Model
    from .calibration import calibrate
    from .study.run import run_study

_LAZY = {"load": "compiler", "Netlist": "netlist", "compile": "compiler", "Model": "solve",
         "Result": "results", "import_svzerod": "importers", "run_study": "study.run",
         "calibrate": "calibration"}

__all__ = ["load", "compile", "Netlist", "Model", "Result", "NetlistError", "SimulationError",
           "Issue", "__version__", "import_svzerod", "run_study", "calibrate"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
