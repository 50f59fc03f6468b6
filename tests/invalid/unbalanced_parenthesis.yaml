# An expression that never closes its parenthesis.
# code: invalid-expression
# culprit: Rd
name: wk
parameters: {R: 1}
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "2 * (R + 1"}  # <-
