# An element without nodes.
# code: missing-nodes
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, R: 1}  # <-
