# A pressure raised to a power that is a parameter: the exponent must be a constant.
# code: inconsistent-dimensions
# culprit: Cw
name: wk
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  p_ref: {value: 10, unit: mmHg}
  n: 2
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Cw: {type: capacitor, nodes: [in, ground], C: 1.5, p0: "p_ref**n"}  # <-
  Rd: {type: resistor, nodes: [in, ground], R: 1}
