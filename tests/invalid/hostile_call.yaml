# A call of something that is not a listed function.
# code: invalid-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "open(1, 2)"}  # <-
