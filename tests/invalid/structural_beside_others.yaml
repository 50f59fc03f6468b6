# Three problems of three kinds in one file: an unknown name, a negative parameter and a
# dangling node (structural, found by the analyser): all three at once, in line order.
# code: unknown-name not-positive dangling-node
# culprit: Rp Rd Rx
name: wk
parameters:
  R_d: -3
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: Rq}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: R_d}  # <-
  Rx: {type: resistor, nodes: [p, dangling], R: 1}  # <-
