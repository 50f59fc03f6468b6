# Python that would create a file if it were ever evaluated.
# code: invalid-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "__import__('os').system('touch e2h_pwned')"}  # <-
