# A resistance equal to the pressure of ground, which is 0 by definition.
# code: not-positive
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "P(ground)"}  # <-
