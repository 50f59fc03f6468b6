# A leaky valve whose closed resistance is below its open one is no valve.
# code: valve-closed-below-open
# culprit: AV
name: v
elements:
  src: {type: pressure_source, nodes: [a, ground], P: 10}
  AV: {type: valve, nodes: [a, b], R: 2, R_closed: 0.5}  # <-
  Cb: {type: capacitor, nodes: [b, ground], C: 1}
  Rb: {type: resistor, nodes: [b, ground], R: 1}
