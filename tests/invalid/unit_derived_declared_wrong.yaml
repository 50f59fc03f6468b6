# A derived parameter declares a time but its expression is a frequency.
# code: wrong-dimension
# culprit: Tc
name: wk
units: {pressure: mmHg, volume: ml, time: s}
period: Tc
parameters:
  HR: {value: 75, unit: 1/min}
  Tc: {value: "HR / 60", unit: s}  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Cw: {type: capacitor, nodes: [in, ground], C: 1.5}
  Rd: {type: resistor, nodes: [in, ground], R: 1}
