# Unilateral glaucoma in the two-eye Eye2Heart (circuits/eye2heart_bilateral.yaml): scenario A
# of docs/eye2heart-model.md §9 (IOP raised from 15 to 30 mmHg) in the left eye alone, the right eye
# held at 15 mmHg. A study file, as e2h-study reads it.
#
# Expected (tests/test_subcircuits.py checks it on the model directly): the left CRA and CRV
# flows fall as the one-eye model's do in scenario A (by about 2 % from 15 to 30 mmHg with the
# printed venous resistances); the right eye's flows change only as much as the shared systemic
# pressures do (parts per million).
study: unilateral_glaucoma
netlist: {shipped: eye2heart_bilateral.yaml}         # the installed package's circuits/
set: {IOP_right: 15}                                    # the untreated eye
parameters:
  IOP_left: {values: [15, 20, 25, 30]}                  # mmHg, scenario A's steps
outputs:                                                # over one beat at the periodic state
  CRA_left: {mean: "Q[left_eye.R_cra1a]", scale: 6e4}   # µl/min
  CRV_left: {mean: "Q[left_eye.R_crv2b]", scale: 6e4}
  CRA_right: {mean: "Q[right_eye.R_cra1a]", scale: 6e4}
  CRV_right: {mean: "Q[right_eye.R_crv2b]", scale: 6e4}
  MAP: {mean: "P[aorta]"}                               # mmHg
  SP: {max: "P[aorta]"}
  DP: {min: "P[aorta]"}
  SV: {stroke_volume: LV}                               # ml
  CO: {cardiac_output: LV}
method: {grid: {}}
