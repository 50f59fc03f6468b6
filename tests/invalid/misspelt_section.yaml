# A misspelt section: two problems, both reported (the unknown key, the missing elements).
# code: unknown-key missing-section
# culprit: - -
name: wk  # <-
elemnts:  # <-
  Rp: {type: resistor, nodes: [p, ground], R: 1}
  Cw: {type: capacitor, nodes: [p, ground], C: 1}
