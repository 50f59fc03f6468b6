# Personalise Eye2Heart's heart and systemic parameters to a patient: systolic and diastolic
# aortic pressure, heart rate, cardiac output and CRA mean flow. The patient is SYNTHETIC,
# generated with known parameters so that the recovery can be checked:
#   HR = 68, E_LS = 1.6, R_body = 1.15, C_body = 1.2, R_cra1a = 3.0e4
# (the targets below are the model's outputs there, at the periodic steady state to 1e-10;
# tests/test_calibration_eye2heart.py regenerates them). The fit starts from the netlist's
# own values (HR 75, E_LS 1.375, R_body 1.0, C_body 1.46, R_cra1a 2.68e4). The sds are
# those of a clinical measurement: 2 mmHg, 1 bpm, 0.2 l/min, 2 µl/min; the intervals show
# what such data determine.
#   e2h-calibrate e2h_netlist/studies/eye2heart/personalise.yaml -o out/personalise
calibration: personalise
description: "Heart and systemic parameters from SP, DP, HR, CO and CRA mean flow"
netlist: {shipped: eye2heart.yaml}     # circuits/eye2heart.yaml, shipped with the package
free:                                  # no start: the netlist's value
  HR: {bounds: [40, 150]}                              # bpm
  E_LS: {bounds: [0.3, 5], log: true}                  # mmHg/ml, LV systolic elastance
  R_body: {bounds: [0.3, 3], log: true}                # mmHg*s/ml, peripheral resistance
  C_body: {bounds: [0.3, 5], log: true}                # ml/mmHg, body compliance
  R_cra1a: {bounds: [5.0e+3, 2.0e+5], log: true}       # mmHg*s/ml, CRA resistance 1a
targets:
  - {name: SP, output: {max: "P[aorta]"}, value: 132.0958171, sd: 2}          # mmHg
  - {name: DP, output: {min: "P[aorta]"}, value: 74.50107924, sd: 2}          # mmHg
  - {name: HR, parameter: HR, value: 68, sd: 1}                               # bpm
  - {name: CO, output: {cardiac_output: LV}, value: 4.618338239, sd: 0.2}     # l/min
  - {name: CRA_mean, output: {mean: "Q[R_cra1a]", scale: 6e4}, value: 36.01700743, sd: 2}
