# Signals are functions of time and parameters: the pressures are the unknowns.
# code: dependency-not-allowed
# culprit: drive
name: wk
signals:
  drive: "5 + 0.1 * P(p)"  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: drive}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
