# Every netlist needs a name.
# code: missing-name
# culprit: -
parameters: {R: 1.0}  # <-
elements:
  Rp: {type: resistor, nodes: [p, ground], R: R}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
