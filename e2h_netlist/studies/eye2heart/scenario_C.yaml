# The Eye2Heart scenario C of docs/eye2heart-model.md section 9 (the description below). e2h-scenarios
# runs this file through the study engine, and e2h-study runs it as any study;
# "LV compliance reduced by x %" is E_LS_factor = 1 - x.
study: eye2heart_scenario_C
description: "Scenario C: the 16 combinations of A and B"
netlist: {shipped: eye2heart.yaml}     # circuits/eye2heart.yaml, shipped with the package
parameters:
  IOP: {values: [15, 20, 25, 30]}                  # mmHg
  E_LS_factor: {values: [1.0, 0.9, 0.7, 0.5]}
outputs:                               # over one beat at each point's periodic steady state
  SP: {max: "P[aorta]"}                # mmHg
  DP: {min: "P[aorta]"}                # mmHg
  EDV: {end_diastolic_volume: LV}      # ml
  ESV: {end_systolic_volume: LV}       # ml
  CO: {cardiac_output: LV}             # l/min
  CRA_mean: {mean: "Q[R_cra1a]", scale: 6e4}   # µl/min
  CRV_mean: {mean: "Q[R_crv2b]", scale: 6e4}   # µl/min
method: {grid: {}}
solver: {tol: 1e-6}
