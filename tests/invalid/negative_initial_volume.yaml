# A chamber cannot start with a negative volume.
# code: negative-initial-volume
# culprit: LV
name: heart
elements:
  LV: {type: chamber, nodes: [lv, ground], E: 2, v0: -20}  # <-
  Rd: {type: resistor, nodes: [lv, ground], R: 1}
