# t - t is zero whatever t is: this flow is undefined at every time.
# code: undefined-expression
# culprit: inflow
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: "1 / (t - t)"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
