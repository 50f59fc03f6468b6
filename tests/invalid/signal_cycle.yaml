# Signals that are defined through each other.
# code: dependency-cycle
# culprit: a
name: wk
signals:
  a: "b + sin(t)"  # <-
  b: "2 * a"
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: a}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
