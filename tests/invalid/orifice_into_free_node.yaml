# A flow law into a compliance-free node: the node's pressure decides the orifice's flow,
# which decides the node's pressure. Implicit algebra, not solved by this version.
# code: implicit-algebra
# culprit: O
name: o
elements:
  src: {type: pressure_source, nodes: [a, ground], P: 10}
  O: {type: orifice, nodes: [a, m], CQ: 1}  # <-
  R1: {type: resistor, nodes: [m, ground], R: 1}
  R2: {type: resistor, nodes: [m, ground], R: 2}
