# Attribute access, the first step of every Python sandbox escape.
# code: invalid-expression
# culprit: Rd
name: wk
parameters: {R: 1}
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "R.__class__.__mro__"}  # <-
