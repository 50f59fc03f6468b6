# A resistor to a node that nothing else touches carries no flow.
# code: dangling-node
# culprit: Rv
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: 5}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
  Rv: {type: resistor, nodes: [p, vein], R: 1}  # <-
