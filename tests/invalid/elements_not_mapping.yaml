# The elements are a mapping name -> element, not a list.
# code: not-a-mapping
# culprit: -
name: wk
elements:
  - {type: resistor, nodes: [p, ground], R: 1}  # <-
  - {type: capacitor, nodes: [p, ground], C: 1}
