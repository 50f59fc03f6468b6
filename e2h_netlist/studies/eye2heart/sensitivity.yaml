# Global sensitivity of Eye2Heart's retinal and cardiovascular outputs (Sobol', Saltelli design).
#
# Ten inputs: the ocular pressures, the heart, and the resistances and compliances of the
# retinal arteries, arterioles, venules and central retinal vein. Ranges:
# - IOP 10-30 mmHg: the normal range (about 10-21) up to the highest value of the paper's
#   scenario A (30 mmHg, ocular hypertension).
# - RLTp 4-10 mmHg around the model's 7 (Guidoboni 2014's value of the retrolaminar pressure).
# - HR 60-100 bpm: a resting adult's clinical range.
# - E_LS_factor 0.5-1.1: scenario B's reduction of LV contractility (x 0.5) up to 10 % above
#   the baseline.
# - R_crv2b log-uniform between the variant H1 (1.35e3) and the printed value (22.09e3), the
#   range over which the paper's own retinal numbers are reached.
# - the other retinal resistances and compliances: log-uniform over a factor of two either
#   way of the netlist's value (Table 2 of the paper; Guidoboni 2014 gives no spread).
study: eye2heart_sensitivity
description: >-
  Sobol' indices of CRA and CRV mean flow, central systolic and diastolic pressure, cardiac
  output and ejection fraction to ten ocular and cardiovascular inputs of Eye2Heart.
netlist: {shipped: eye2heart.yaml}     # circuits/eye2heart.yaml, shipped with the package
parameters:
  IOP: {uniform: [10, 30]}
  RLTp: {uniform: [4, 10]}
  HR: {uniform: [60, 100]}
  E_LS_factor: {uniform: [0.5, 1.1]}
  R_cra1a: {loguniform: [1.34e+4, 5.36e+4]}
  R_art1: {loguniform: [3.0e+3, 1.2e+4]}
  C_art: {loguniform: [3.765e-7, 1.506e-6]}
  C_ven: {loguniform: [8.35e-6, 3.34e-5]}
  R_crv2b: {loguniform: [1.35e+3, 22.09e+3]}
  C_crv2: {loguniform: [5.35e-6, 2.14e-5]}
outputs:
  CRA_mean: {mean: "Q[R_cra1a]", scale: 6e4}   # µl/min
  CRV_mean: {mean: "Q[R_crv2b]", scale: 6e4}   # µl/min
  SP: {max: "P[aorta]"}                        # mmHg
  DP: {min: "P[aorta]"}                        # mmHg
  CO: {cardiac_output: LV}                     # l/min
  EF: {ejection_fraction: LV}                  # %
method: {sobol: {N: 1024, second_order: false, seed: 1}}
# every run to its own periodic steady state: the beat-start state changes by less than
# 1e-5 (relative) from one beat to the next; outputs then agree with a 1e-9 reference to
# about 1e-5, far below the spread the indices measure
solver: {tol: 1e-5, rtol: 1e-7}
