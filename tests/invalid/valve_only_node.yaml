# A node without compliance between an ideal valve and a flow source: when the valve
# closes, nothing decides its pressure.
# code: valve-only-node
# culprit: AV
name: v
elements:
  src: {type: pressure_source, nodes: [a, ground], P: 10}
  AV: {type: valve, nodes: [a, m], R: 1}  # <-
  pump: {type: flow_source, nodes: [m, ground], Q: 1}
