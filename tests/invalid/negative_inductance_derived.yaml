# An inertance that a derived parameter makes negative.
# code: not-positive
# culprit: Lx
name: rl
parameters:
  L0: 1.5
  L: L0 - 2
elements:
  src: {type: pressure_source, nodes: [a, ground], P: 10}
  Lx: {type: inductor, nodes: [a, b], L: L}  # <-
  Rx: {type: resistor, nodes: [b, ground], R: 1}
