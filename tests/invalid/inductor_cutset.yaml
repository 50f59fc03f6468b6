# Node m is reached only through two inductors: their flows are not free.
# code: flow-cut-set
# culprit: L1
name: rl
elements:
  L1: {type: inductor, nodes: [ground, m], L: 1}  # <-
  L2: {type: inductor, nodes: [m, p], L: 1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
