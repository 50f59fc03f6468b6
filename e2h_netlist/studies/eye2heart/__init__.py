"""The Eye2Heart study (Sala et al.): the heart-eye circuit of ``circuits/eye2heart.yaml``
against the paper's tables, its scenarios A, B, C, and the commands that report them.

- :mod:`.model`: where the netlist is, its metrics (docs/eye2heart-model.md §6) and the reference
  values of an independent implementation (docs/eye2heart-model.md §7);
- :mod:`.paper`: the paper's tables, the clinical ranges it cites, and why its numbers
  differ from this model's (docs/eye2heart-model.md §8);
- :mod:`.scenarios`: the scenarios of docs/eye2heart-model.md §9 and their runs;
- :mod:`.report`: the tables of the commands and docs/reproduction.md;
- :mod:`.figures`: the study's figures, drawn by the generic :mod:`e2h_netlist.plots`;
- :mod:`.cli`: ``e2h-validate``, ``e2h-scenarios`` and ``e2h-reproduction``.
"""
