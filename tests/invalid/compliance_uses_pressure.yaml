# A compliance depends on parameters only.
# code: dependency-not-allowed
# culprit: Cw
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: "1 + 0.01 * P(p)"}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: 1}
