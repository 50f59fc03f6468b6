# Names may not start with an underscore.
# code: bad-name
# culprit: _Rp
name: wk
elements:
  _Rp: {type: resistor, nodes: [p, ground], R: 1}  # <-
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
  Rd: {type: resistor, nodes: [p, ground], R: 1}
