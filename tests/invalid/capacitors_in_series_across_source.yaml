# Two capacitors in series across a pressure source: only one storage element in a loop of
# pressure sources holds no state; with two, the pressure between them is not fixed.
# code: pressure-loop
# culprit: C2
name: series
elements:
  src: {type: pressure_source, nodes: [s, ground], P: 80}
  C1: {type: capacitor, nodes: [s, m], C: 1}
  C2: {type: capacitor, nodes: [m, ground], C: 1}  # <-
  Rd: {type: resistor, nodes: [s, ground], R: 1}
