# A comparison is only the first argument of where().
# code: invalid-expression
# culprit: inflow
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: "5 * (t < 0.3)"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
