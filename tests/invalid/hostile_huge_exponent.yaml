# A huge exponent on a pressure would make sympy build an enormous expression.
# code: invalid-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "1 + P(p)**1000000000"}  # <-
