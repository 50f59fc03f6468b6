# A valid netlist run with an override that makes its resistance negative.
# code: not-positive
# culprit: Rd
# set: R=-2
# t-end: 1
name: wk
parameters:
  R: 1.0
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 80}
  Rd: {type: resistor, nodes: [p, ground], R: R}  # <-
