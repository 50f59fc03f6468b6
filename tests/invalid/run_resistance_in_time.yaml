# A resistance that falls linearly and passes zero at t = 1.
# code: not-positive
# culprit: Rd
# t-end: 2
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 80}
  Rd: {type: resistor, nodes: [p, ground], R: "1 - t"}  # <-
