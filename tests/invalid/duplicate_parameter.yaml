# A parameter given twice.
# code: duplicate-name
# culprit: C
name: wk
parameters:
  R: 1.0
  C: 1.5
  C: 2.5  # <-
elements:
  Rp: {type: resistor, nodes: [p, ground], R: R}
  Cw: {type: capacitor, nodes: [p, ground], C: C}
