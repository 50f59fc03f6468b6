# A YAML tag that would run a command if the file were loaded with an unsafe loader.
# code: yaml-tag
# culprit: -
name: wk
parameters:
  R: !!python/object/apply:os.system ["touch e2h_pwned_by_tag"]  # <-
elements:
  Rp: {type: resistor, nodes: [p, ground], R: 1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
