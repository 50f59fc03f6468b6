"""The netlists shipped with e2h-netlist, installed as the package ``e2h_netlist.circuits``.

This folder holds no code: pyproject.toml maps it to that package so that the netlists are
package data, found by :func:`e2h_netlist.packaged.circuit` wherever the package is
installed (a wheel copies them, an editable install points at this folder).
"""
