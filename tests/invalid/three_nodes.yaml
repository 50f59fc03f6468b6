# Every element joins exactly two nodes.
# code: bad-nodes
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, q, ground], R: 1}  # <-
