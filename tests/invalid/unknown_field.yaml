# A field that a resistor does not have.
# code: unknown-field
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1, C: 2}  # <-
