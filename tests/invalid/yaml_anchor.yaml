# Anchors and aliases are refused (they hide what a value is, and can explode in size).
# code: yaml-anchor
# culprit: -
name: wk
parameters:
  R: &r 1.0  # <-
  C: *r
elements:
  Rp: {type: resistor, nodes: [p, ground], R: R}
  Cw: {type: capacitor, nodes: [p, ground], C: C}
