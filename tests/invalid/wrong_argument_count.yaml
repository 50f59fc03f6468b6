# where() takes three arguments.
# code: invalid-expression
# culprit: inflow
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: "where(t < 0.3, 5)"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
