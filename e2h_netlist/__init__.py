"""e2h-netlist: a netlist-driven compiler for lumped-parameter (0D) cardiovascular models.

    import e2h_netlist as e2h
    net = e2h.load("circuits/windkessel3.yaml")
    model = e2h.compile(net)
    res = model.simulate(t_end=8.0)
"""
from .compiler import compile  # noqa: A004
from .errors import Issue, NetlistError, SimulationError
from .netlist import Netlist, load
from .results import Result
from .solve import Model
from .importers import import_svzerod
from .version import __version__

__all__ = ["load", "compile", "Netlist", "Model", "Result", "NetlistError", "SimulationError",
           "Issue", "__version__", "import_svzerod"]
