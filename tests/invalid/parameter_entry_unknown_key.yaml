# A parameter mapping with a key other than value and unit.
# code: bad-parameter
# culprit: R1
name: wk
parameters:
  R1: {value: 0.05, units: mmHg*s/ml}  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: R1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
