# Parameters that are defined through each other.
# code: dependency-cycle
# culprit: HR
name: wk
parameters:
  HR: 60 / Tc  # <-
  Tc: 60 / HR
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: Tc}
