"""The package's shape, read from its source with ``ast`` (nothing is imported):

- the import graph (every ``import``, at module level, in functions, under ``if``) has no
  cycle, not even one dodged by importing inside a function;
- no module outside ``e2h_netlist/studies/`` names a node or an element of a study's
  netlist (the names are read from circuits/eye2heart.yaml itself);
- the public functions of the modules listed below are annotated;
- pyproject.toml lists every package of the source tree.

``E2H_STRUCTURE_ROOT`` points these tests at another copy of the package directory (e.g.
``E2H_STRUCTURE_ROOT=/other/checkout/e2h_netlist``); its netlists are then read from the
``circuits/`` folder beside it.
"""
from __future__ import annotations

import ast
import os
import re
from pathlib import Path

import networkx as nx
import pytest

from e2h_netlist.netlist import load

from conftest import ROOT

PACKAGE = "e2h_netlist"
PACKAGE_DIR = Path(os.environ.get("E2H_STRUCTURE_ROOT", Path(ROOT) / PACKAGE)).resolve()
CIRCUITS = PACKAGE_DIR.parent / "circuits"
STUDIES = f"{PACKAGE}.studies"

# Names of a study's netlist that are also plain words a generic module may use in prose
# or in its own code (a Python "body", the circuit's "ground", the anatomy of a docstring).
GENERIC_WORDS = {"ground", "body", "aorta", "eye", "lungs", "art", "ven"}

# Imports and names that other pieces of work in progress remove; each entry must still be
# needed (test_every_pending_exception_is_still_needed), so that it goes when they land.
PENDING_EDGES: dict = {}
PENDING_NAMES: dict = {}

# The modules whose public functions must be annotated (this part of the package).
ANNOTATED = ("results", "solve", "steady", "metrics", "plots", "runs", "packaged", "cli",
             "integrators.cvode", "studies.eye2heart.model", "studies.eye2heart.paper",
             "studies.eye2heart.scenarios", "studies.eye2heart.report",
             "studies.eye2heart.figures", "studies.eye2heart.cli")


# --- reading the source -----------------------------------------------------------------

def modules(root: Path = PACKAGE_DIR) -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its ``__init__.py``)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = [PACKAGE, *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def imported(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The package's modules that module ``name`` imports, wherever in it the import is."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = name if path.name == "__init__.py" else name.rpartition(".")[0]
    wanted = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            wanted.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[:len(here.split(".")) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:  # "from . import x": x may be a module or a name
                sub = f"{source}.{alias.name}"
                wanted.add(sub if sub in known else source)
    targets = set()
    for target in wanted:
        while target and target not in known:  # a name inside a module: the module
            target = target.rpartition(".")[0]
        if target and target != name:
            targets.add(target)
    return targets


def import_graph(root: Path = PACKAGE_DIR) -> nx.DiGraph:
    known = modules(root)
    graph = nx.DiGraph()
    for name, path in known.items():
        graph.add_node(name)
        graph.add_edges_from((name, target) for target in imported(name, path, known))
    return graph


def netlist_names(path: Path) -> set[str]:
    """Every element and node name of a netlist file, its subcircuits flattened."""
    net = load(path)
    return set(net.elements) | set(net.nodes)


def study_names_in(path: Path, names: set[str]) -> set[str]:
    """The names of ``names`` that the file contains as a whole word, in code or text."""
    words = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", path.read_text(encoding="utf-8")))
    return words & names


def eye2heart_names() -> set[str]:
    return netlist_names(CIRCUITS / "eye2heart.yaml") - GENERIC_WORDS


def _cycles(graph: nx.DiGraph) -> list[list[str]]:
    return [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]


# --- the checks -------------------------------------------------------------------------

def test_the_reader_sees_function_level_imports_and_cycles(tmp_path):
    """The reader itself: an import inside a function is an edge, and a cycle made of one
    is found (the shape of solve -> steady -> integrators.cvode -> solve)."""
    pkg = tmp_path / PACKAGE
    (pkg / "inner").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "inner" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("from .inner.c import f\n")
    (pkg / "inner" / "c.py").write_text("def f():\n    from ..a import g\n    return g\n")
    graph = import_graph(pkg)
    assert set(graph.edges) == {(f"{PACKAGE}.a", f"{PACKAGE}.b"),
                                (f"{PACKAGE}.b", f"{PACKAGE}.inner.c"),
                                (f"{PACKAGE}.inner.c", f"{PACKAGE}.a")}
    assert _cycles(graph) == [[f"{PACKAGE}.a", f"{PACKAGE}.b", f"{PACKAGE}.inner.c"]]


def test_the_import_graph_has_no_cycle():
    graph = import_graph()
    graph.remove_edges_from(e for e in PENDING_EDGES if graph.has_edge(*e))
    cycles = _cycles(graph)
    shown = [" -> ".join(c + [c[0]]) for c in nx.simple_cycles(graph)][:5]
    assert not cycles, "import cycles among " + "; ".join(map(str, cycles)) + \
        "\nfor example:\n  " + "\n  ".join(shown)


def test_the_name_list_is_the_netlists():
    """The names checked below are Eye2Heart's own, read from its netlist."""
    names = eye2heart_names()
    assert {"R_cra1a", "R_crv2b", "aortic_valve", "crvout", "IOP", "lv", "LV"} <= names
    assert len(names) > 90 and not names & GENERIC_WORDS


def test_no_eye2heart_name_outside_the_study_package():
    names = eye2heart_names()
    found = {}
    for module, path in modules().items():
        if module == STUDIES or module.startswith(STUDIES + ".") or module in PENDING_NAMES:
            continue
        hits = study_names_in(path, names)
        if hits:
            found[str(path.relative_to(PACKAGE_DIR))] = sorted(hits)
    assert not found, f"Eye2Heart names in the generic core: {found}"


def test_every_pending_exception_is_still_needed():
    """An exception above that is no longer needed is taken out of this file."""
    graph = import_graph()
    names = eye2heart_names()
    known = modules()
    for edge, why in PENDING_EDGES.items():
        assert graph.has_edge(*edge), f"{edge} is gone: remove it from PENDING_EDGES ({why})"
    for module, why in PENDING_NAMES.items():
        assert module in known and study_names_in(known[module], names), \
            f"{module} names no Eye2Heart name any more: remove it from PENDING_NAMES ({why})"


def _public_functions(tree: ast.Module):
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and \
                        (item.name == "__init__" or not item.name.startswith("_")):
                    yield f"{node.name}.{item.name}", item


@pytest.mark.parametrize("module", ANNOTATED)
def test_public_functions_are_annotated(module):
    path = modules()[f"{PACKAGE}.{module}"]
    missing = []
    for name, fn in _public_functions(ast.parse(path.read_text(encoding="utf-8"))):
        if name.rpartition(".")[2].startswith("_") and not name.endswith("__init__"):
            continue
        args = fn.args.posonlyargs + fn.args.args + fn.args.kwonlyargs
        unannotated = [a.arg for a in args if a.annotation is None and a.arg not in
                       ("self", "cls")]
        if fn.returns is None or unannotated:
            missing.append(f"{name}({', '.join(unannotated)})" if unannotated else name)
    assert not missing, f"{module}: not annotated: {', '.join(missing)}"


def test_pyproject_lists_every_package():
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((PACKAGE_DIR.parent / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(config["tool"]["setuptools"]["packages"])
    mapped = config["tool"]["setuptools"].get("package-dir", {})
    in_tree = {name for name, path in modules().items() if path.name == "__init__.py"}
    in_tree |= {name for name, folder in mapped.items()
                if (PACKAGE_DIR.parent / folder / "__init__.py").is_file()}
    assert listed == in_tree
