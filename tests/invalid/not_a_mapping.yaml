# A netlist is a mapping, not a list.
# code: not-a-mapping
# culprit: -
- name: wk  # <-
- elements: {}
