# Two elements that are joined to each other but to nothing with a path to ground.
# code: floating-part
# culprit: Cx
name: wk
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
  Rx: {type: resistor, nodes: [x, y], R: 1}
  Cx: {type: capacitor, nodes: [x, y], C: 1}  # <-
