# Node m is reached only through an inductor and a flow source: their flows are not free.
# code: flow-cut-set
# culprit: Lx
name: rl
elements:
  inflow: {type: flow_source, nodes: [ground, m], Q: 5}
  Lx: {type: inductor, nodes: [m, p], L: 1}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
