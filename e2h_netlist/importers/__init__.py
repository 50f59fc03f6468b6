"""Importers: models written for other 0D tools, translated into netlists
(docs/netlist-format.md).

Each importer reads the other tool's own input format, translates every block it supports
into netlist elements whose laws are the block's laws, and refuses, by name, what it cannot
translate exactly. The result is an ordinary netlist (a mapping, or YAML text) plus what is
needed to compare with the other tool: how it names its results, and its run settings.
"""
from .svzerod import NameMap, SvZeroDImport, import_svzerod

__all__ = ["import_svzerod", "SvZeroDImport", "NameMap"]
