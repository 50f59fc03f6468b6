"""The element kinds, one module each, found here by looking: a new kind is a new module.

Every module of this package that defines a concrete :class:`ElementKind` subclass with a
``type`` registers it by being here; nothing else lists the kinds.
"""
from __future__ import annotations

import importlib
import inspect
import pkgutil
from typing import Any

from .base import (DEPENDS_WORDS, MODE, PARAMETERS, RESISTANCE, STATE, TIME, Bound, ElementKind,
                   Field, FieldProblem, Role, infinity)


def _discover() -> dict[str, ElementKind]:
    found: dict[str, ElementKind] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name == "base":
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if (issubclass(cls, ElementKind) and cls.__module__ == module.__name__
                    and not inspect.isabstract(cls) and getattr(cls, "type", "")):
                if cls.type in found:
                    raise ImportError(f"two element kinds named {cls.type!r}")
                found[cls.type] = cls()
    return found


ELEMENT_KINDS: dict[str, ElementKind] = _discover()  # type name -> the kind, alphabetically

__all__ = ["DEPENDS_WORDS", "ELEMENT_KINDS", "INFINITY", "MODE", "PARAMETERS", "RESISTANCE",
           "STATE", "TIME", "Bound",
           "ElementKind", "Field", "FieldProblem", "Role"]


def __getattr__(name: str) -> Any:  # PEP 562: INFINITY is sympy's, imported when asked for
    if name == "INFINITY":
        return infinity()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
