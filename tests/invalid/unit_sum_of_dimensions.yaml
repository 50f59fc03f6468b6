# A time added to a resistance.
# code: inconsistent-dimensions
# culprit: Rx
name: wk
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  R1: {value: 0.05, unit: mmHg*s/ml}
  T1: {value: 800, unit: ms}
  Rx: R1 + T1  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: Rx}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
