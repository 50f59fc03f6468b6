# Two ideal valves in series through a node without compliance.
# code: ideal-valves-in-series
# culprit: MV
name: v
elements:
  src: {type: pressure_source, nodes: [a, ground], P: 10}
  MV: {type: valve, nodes: [a, m], R: 1}  # <-
  AV: {type: valve, nodes: [m, b], R: 1}
  Cb: {type: capacitor, nodes: [b, ground], C: 1}
  Rb: {type: resistor, nodes: [b, ground], R: 1}
