# A pump draws 20 ml/s out of a chamber holding 10 ml: the chamber runs dry at
# t = ln(1.5) = 0.405 s, and its volume turns negative right after.
# code: negative-volume
# culprit: LV
# t-end: 2
name: heart
elements:
  LV: {type: chamber, nodes: [lv, ground], E: 1, v0: 10}  # <-
  Rd: {type: resistor, nodes: [lv, ground], R: 1}
  pump: {type: flow_source, nodes: [lv, ground], Q: 20}
