# A node name with a space.
# code: bad-name
# culprit: LV
name: wk
elements:
  LV: {type: capacitor, nodes: [left ventricle, ground], C: 1}  # <-
  Rd: {type: resistor, nodes: [lv, ground], R: 1}
