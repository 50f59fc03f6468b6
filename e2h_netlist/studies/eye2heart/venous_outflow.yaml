# Recover Eye2Heart's venous-outflow resistances from the paper's scenario A: the CRA mean
# flow at IOP 15, 20, 25 and 30 mmHg (paper table tab:res:A, paper.PAPER_A["CRA_mean"]),
# the data the hand-made variant H1 was chosen to match. Two free parameters: R_crv2b, and
# R_crvout given to both halves of the CRV outflow resistance (R_crvout1 = R_crvout2, as in
# H1). The sd is half a unit of the last printed digit plus the paper's own CRA/CRV
# mismatch at IOP 15 (46.56 against 43.47 µl/min, which no periodic state allows): 1.5
# µl/min. Compare the fit with H1 (R_crv2b = 1.35e3, R_crvout1 = R_crvout2 = 8165.8035):
#   e2h-calibrate e2h_netlist/studies/eye2heart/venous_outflow.yaml -o out/venous_outflow
calibration: venous_outflow
description: "The CRV resistances from the paper's CRA flows at IOP 15, 20, 25, 30 mmHg"
netlist: {shipped: eye2heart.yaml}     # circuits/eye2heart.yaml, shipped with the package
free:
  R_crv2b: {start: 4.0e+3, bounds: [1.0e+2, 1.0e+5], log: true}    # mmHg*s/ml
  R_crvout: {start: 1.6e+4, bounds: [1.0e+2, 1.0e+5], log: true,   # mmHg*s/ml, each half
             sets: [R_crvout1, R_crvout2]}
outputs:
  CRA_mean: {mean: "Q[R_cra1a]", scale: 6e4}   # µl/min
targets:
  - {name: CRA_IOP15, output: CRA_mean, value: 46.6, sd: 1.5, set: {IOP: 15}}
  - {name: CRA_IOP20, output: CRA_mean, value: 43.6, sd: 1.5, set: {IOP: 20}}
  - {name: CRA_IOP25, output: CRA_mean, value: 36.3, sd: 1.5, set: {IOP: 25}}
  - {name: CRA_IOP30, output: CRA_mean, value: 30.8, sd: 1.5, set: {IOP: 30}}
