# A chamber needs its initial volume.
# code: missing-field
# culprit: LV
name: heart
elements:
  LV: {type: chamber, nodes: [lv, ground], E: 2}  # <-
  Rd: {type: resistor, nodes: [lv, ground], R: 1}
