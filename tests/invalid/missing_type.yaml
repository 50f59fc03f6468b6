# An element without a type.
# code: missing-type
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {nodes: [p, ground], R: 1}  # <-
