# A flow mapping that is never closed.
# code: yaml-syntax
# culprit: -
name: wk
elements:
  Rp: {type: resistor, nodes: [in, ground], R: 1
  Cw: {type: capacitor, nodes: [in, ground], C: 1}  # <-
