# A compliance of zero.
# code: not-positive
# culprit: Cw
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 0, p0: 80}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: 1}
