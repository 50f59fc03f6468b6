# 't' is time: it cannot be a parameter.
# code: reserved-name
# culprit: t
name: wk
parameters:
  t: 1.0  # <-
elements:
  Rp: {type: resistor, nodes: [p, ground], R: 1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
