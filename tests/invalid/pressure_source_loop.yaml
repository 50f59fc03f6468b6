# Two pressure sources across one pair of nodes fix the same pressure twice.
# code: pressure-loop
# culprit: S2
name: sources
elements:
  S1: {type: pressure_source, nodes: [p, ground], P: 80}
  S2: {type: pressure_source, nodes: [p, ground], P: 90}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: 1}
