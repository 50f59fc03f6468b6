# A resistance given in a unit of compliance: R needs pressure*time/volume.
# code: wrong-dimension
# culprit: Rp
name: wk
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  R1: {value: 0.05, unit: ml/mmHg}
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: R1}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
