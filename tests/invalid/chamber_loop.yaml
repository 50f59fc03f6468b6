# Two chambers in a loop with a capacitor.
# code: pressure-loop
# culprit: Cp
name: heart
elements:
  LV: {type: chamber, nodes: [lv, ground], E: 2, v0: 100}
  RV: {type: chamber, nodes: [rv, ground], E: 1, v0: 100}
  Cp: {type: capacitor, nodes: [rv, lv], C: 2}  # <-
  R1: {type: resistor, nodes: [lv, ground], R: 1}
