# t - t is 0: this resistance is the constant -1, refused by compile, not run.
# code: not-positive
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 10}
  Rd: {type: resistor, nodes: [p, ground], R: "-1 + t - t"}  # <-
