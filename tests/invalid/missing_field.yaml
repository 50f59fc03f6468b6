# A capacitor without its capacitance.
# code: missing-field
# culprit: Cw
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], p0: 80}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: 1}
