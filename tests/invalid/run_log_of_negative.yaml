# An inflow log(1 - t): no value at all after t = 1.
# code: not-finite
# culprit: inflow
# t-end: 2
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: "log(1 - t)"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
