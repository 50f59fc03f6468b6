# A derived parameter that overflows.
# code: cannot-evaluate
# culprit: big2
name: wk
parameters:
  big: 1e200
  big2: big ** 2  # <-
elements:
  Cw: {type: capacitor, nodes: [p, ground], C: big2}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
