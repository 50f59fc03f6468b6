# The example of the issue: a resistance of -3.
# code: not-positive
# culprit: Rd
name: wk
parameters:
  R_d: -3
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: R_d}  # <-
