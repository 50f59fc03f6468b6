# An inflow 1/(1 - t) that becomes infinite at t = 1: the solver cannot pass it.
# code: solver-failed
# culprit: inflow
# t-end: 2
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: "1 / (1 - t)"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
