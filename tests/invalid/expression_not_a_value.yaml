# A field is a number or an expression, not a list.
# code: not-an-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: [1, 2]}  # <-
