# A misspelt element type.
# code: unknown-type
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistr, nodes: [p, ground], R: 1}  # <-
