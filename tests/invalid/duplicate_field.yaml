# One field of an element given twice.
# code: duplicate-field
# culprit: Rp
name: wk
elements:
  Rp:
    type: resistor
    nodes: [p, ground]
    R: 1.0
    R: 2.0  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
