# A unit text that would make pint compute 10**10**10: refused before pint sees it.
# code: bad-unit
# culprit: R1
name: wk
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  R1: {value: 1, unit: "mmHg*10**10**10"}  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Rp: {type: resistor, nodes: [in, p], R: R1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1.5}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
