# A parameter is a number for the whole run: it cannot depend on t.
# code: dependency-not-allowed
# culprit: R
name: wk
parameters:
  R: "1 + t"  # <-
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: R}
