# A flow source is a function of t, signals and parameters, not of pressures.
# code: dependency-not-allowed
# culprit: inflow
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: "5 - P(p)"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
