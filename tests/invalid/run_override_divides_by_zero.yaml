# A valid netlist run with an override for which a derived resistance divides by zero.
# code: cannot-evaluate
# culprit: Rd
# set: k=2
# t-end: 1
name: wk
parameters:
  k: 3
signals:
  drive: "k * sin(t)"
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: drive}
  Cw: {type: capacitor, nodes: [p, ground], C: 1, p0: 10}
  Rd: {type: resistor, nodes: [p, ground], R: "1 + 1 / (k - 2) + 0 * drive"}  # <-
