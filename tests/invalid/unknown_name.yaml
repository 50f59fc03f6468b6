# A resistance that names a parameter nobody defined.
# code: unknown-name
# culprit: Rd
name: wk
parameters: {R_dist: 1.0}
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: R_distal}  # <-
