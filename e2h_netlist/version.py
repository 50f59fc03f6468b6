"""The package's version, in a module of its own that imports nothing.

Modules that stamp generated code or cache keys with the version import it from here, not
from the package's ``__init__`` (which imports the compiler, which imports them).
"""
__version__ = "0.1.0"
