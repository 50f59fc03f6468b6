# A unit pint does not know.
# code: bad-unit
# culprit: R1
name: wk
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  R1:
    value: 0.05
    unit: mmHg*s/mml  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: R1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
