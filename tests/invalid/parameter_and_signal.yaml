# One name for a parameter and a signal: which one would 'q' mean?
# code: name-clash
# culprit: q
name: wk
parameters:
  q: 5
signals:
  q: "5 * sin(t)"  # <-
elements:
  inflow: {type: flow_source, nodes: [ground, p], Q: q}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
