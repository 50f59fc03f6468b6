# A pressure source across a capacitor fixes its pressure twice.
# code: pressure-loop
# culprit: Cw
name: wk
elements:
  src: {type: pressure_source, nodes: [p, ground], P: 80}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}  # <-
  Rd: {type: resistor, nodes: [p, ground], R: 1}
