"""Studies built on the generic compiler, one package each.

A study is what a paper adds to a circuit: its netlist (shipped in ``circuits/``), the
numbers it reports, its scenarios, its commands and its figures. The generic core
(``e2h_netlist`` outside this package) names no study's nodes or elements; a study calls
it with its own names.
"""
