# 9**9**9 has 370 million digits: refused at once, not computed.
# code: invalid-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "9**9**9"}  # <-
