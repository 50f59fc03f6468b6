# A pressure-dependent resistance that reads the pressure of a node that does not exist.
# code: unknown-node
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 10}
  Rd: {type: resistor, nodes: [p, ground], R: "1 + 0.01 * P(aorta)"}  # <-
