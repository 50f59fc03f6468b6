# The period is a frequency.
# code: wrong-dimension
# culprit: -
name: wk
units: {pressure: mmHg, volume: ml, time: s}
period: HR  # <-
parameters:
  HR: {value: 75, unit: 1/min}
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Cw: {type: capacitor, nodes: [in, ground], C: 1.5}
  Rd: {type: resistor, nodes: [in, ground], R: 1}
