# Node m is reached only through two flow sources: their flows are not free.
# code: flow-cut-set
# culprit: F1
name: sources
elements:
  F1: {type: flow_source, nodes: [ground, m], Q: 5}  # <-
  F2: {type: flow_source, nodes: [m, p], Q: 4}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
