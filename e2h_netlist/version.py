"""The package version, in a module of its own so that every module can import it.

The generated files and the cache keys carry it; importing it from the package itself
would make each of those modules depend on ``e2h_netlist/__init__.py``, which imports the
whole compiler: a cycle.
"""
__version__ = "0.1.0"
