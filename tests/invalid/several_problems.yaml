# Three independent problems in three elements: all three are reported at once.
# code: unknown-type not-positive unknown-name
# culprit: Cw Rp Rd
name: wk
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: -1}  # <-
  Cw: {type: capacitr, nodes: [p, ground], C: 1}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: Rz}  # <-
