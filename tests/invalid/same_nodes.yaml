# An element from a node to itself.
# code: same-nodes
# culprit: Rx
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
  Rx: {type: resistor, nodes: [p, p], R: 1}  # <-
