# A constant part of an expression that divides by zero.
# code: invalid-expression
# culprit: Cw
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: "1 / (2 - 2)"}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: 1}
