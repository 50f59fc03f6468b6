# A netlist name must be a name: it names the generated code.
# code: bad-name
# culprit: -
name: 3-element windkessel  # <-
elements:
  Rp: {type: resistor, nodes: [p, ground], R: 1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
