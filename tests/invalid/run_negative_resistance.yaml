# A pressure-dependent resistance that turns negative when the pressure falls below 60.
# code: not-positive
# culprit: Rp
# t-end: 5
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: "P(p) - 60"}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5, p0: 80}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
