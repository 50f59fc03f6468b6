# sin() of a time: a function needs a dimensionless argument.
# code: inconsistent-dimensions
# culprit: q_in
name: wk
units: {pressure: mmHg, volume: ml, time: s}
parameters:
  Qmax: {value: 400, unit: ml/s}
signals:
  q_in: "Qmax*sin(t)"  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, in], Q: q_in}
  Cw: {type: capacitor, nodes: [in, ground], C: 1.5}
  Rd: {type: resistor, nodes: [in, ground], R: 1}
