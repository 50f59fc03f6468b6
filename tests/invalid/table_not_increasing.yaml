# Table times must be strictly increasing.
# code: bad-table
# culprit: p_meas
name: wk
signals:
  p_meas:
    table: {t: [0.0, 0.4, 0.4, 0.8], value: [80, 120, 100, 80]}  # <-
elements:
  src: {type: pressure_source, nodes: [a, ground], P: p_meas}
  Rd: {type: resistor, nodes: [a, ground], R: 1}
