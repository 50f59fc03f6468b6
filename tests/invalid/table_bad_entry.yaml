# A table entry that is not a number.
# code: bad-table
# culprit: p_meas
name: wk
signals:
  p_meas:
    table:
      t: [0.0, 0.4, 0.8]
      value: [80, high, 80]  # <-
elements:
  src: {type: pressure_source, nodes: [a, ground], P: p_meas}
  Rd: {type: resistor, nodes: [a, ground], R: 1}
