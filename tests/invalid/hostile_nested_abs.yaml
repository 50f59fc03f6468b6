# Non-smooth functions nested inside one another: sympy would spell out every case of
# every comparison and solve its inequalities, for minutes. Refused at once.
# code: invalid-expression
# culprit: Rd
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 1}
  Rd: {type: resistor, nodes: [p, ground], R: "1 + abs(abs(abs(abs(abs(abs(P(p) - 1) - 2) - 3) - 4) - 5) - 6)"}  # <-
