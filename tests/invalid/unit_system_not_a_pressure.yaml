# The unit system's pressure unit is a volume.
# code: bad-unit
# culprit: -
name: wk
units: {pressure: ml, volume: ml, time: s}  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: 5}
  Cw: {type: capacitor, nodes: [in, ground], C: 1.5}
  Rd: {type: resistor, nodes: [in, ground], R: 1}
