# Two elements with the same name: YAML would silently keep the last one.
# code: duplicate-name
# culprit: Rd
name: wk
parameters: {R: 1.0, C: 1.5}
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: R}
  Rd: {type: resistor, nodes: [p, ground], R: R}
  Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 80}
  Rd: {type: resistor, nodes: [in, ground], R: R}  # <-
