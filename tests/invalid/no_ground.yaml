# No element touches the ground node, so no pressure is known: the first floating element is named.
# code: no-ground
# culprit: Cw
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, q], C: 1}  # <-
  Rd: {type: resistor, nodes: [p, q], R: 1}
