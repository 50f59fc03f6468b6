# A comprehension.
# code: invalid-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "[x for x in (1, 2)]"}  # <-
