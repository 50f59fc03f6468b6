"""The netlists shipped with the package, found where the installation put them.

pyproject.toml ships the checkout's ``circuits/`` folder (the one users edit) as the package
data ``e2h_netlist.circuits``: a wheel copies it into the installed package, an editable
install maps it to the checkout's folder. A study therefore finds its netlist through the
installed package, from whatever directory it runs in. Only a checkout imported in place
without being installed (``python -m ...`` from its root, with another copy or none
installed) has no such package; there the ``circuits/`` folder of that checkout is the
shipped one.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import NetlistError

PACKAGE = "e2h_netlist.circuits"


def circuit(name: str) -> Path:
    """The shipped netlist ``name`` (e.g. ``"eye2heart.yaml"``), as a file path."""
    try:
        entry = resources.files(PACKAGE).joinpath(name)
    except ModuleNotFoundError:  # a checkout run in place, not installed
        entry = Path(__file__).resolve().parent.parent / "circuits" / name
    path = Path(str(entry))  # a file on disk: the package is installed unzipped
    if not path.is_file():
        raise NetlistError(f"no shipped netlist {name!r} ({path} is not a file)")
    return path
