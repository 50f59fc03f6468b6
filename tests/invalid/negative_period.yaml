# A period is a positive time.
# code: not-positive
# culprit: -
name: wk
period: -0.8  # <-
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
