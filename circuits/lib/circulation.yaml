# The Eye2Heart systemic and pulmonary circulation (Avanzolini 1988): aorta, body and vena
# cava; pulmonary artery, lungs and pulmonary veins, each a compliance with resistances and
# inertances. Values as in circuits/eye2heart.yaml (Sala et al., Table 2, as corrected by
# docs/eye2heart-model.md). Ports: aorta, vc, pa, pv (the heart's).

subcircuits:
  circulation:
    ports: [aorta, vc, pa, pv]
    parameters:
      R_aorta2: 6.93e-2             # mmHg*s/ml; aortic resistance (Table 2, this work). Correction (docs/eye2heart-model.md §4): the
                                    #   paper's text says R_body was changed 6.75e-2 -> 6.93e-2; the value belongs to R_aorta2
      C_aorta: 0.22                 # ml/mmHg; aortic compliance (Table 2, Avanzolini 1988)
      L_aorta: 8.25e-4              # mmHg*s^2/ml; aortic inertance (Table 2, Avanzolini 1988)
      R_body: 1.0                   # mmHg*s/ml; body (peripheral) resistance (Table 2, Avanzolini 1988); stays 1.0 (docs/eye2heart-model.md §4)
      C_body: 1.46                  # ml/mmHg; body compliance (Table 2, Avanzolini 1988)
      L_body: 3.6e-3                # mmHg*s^2/ml; body inertance (Table 2, Avanzolini 1988)
      C_vc: 20.0                    # ml/mmHg; vena cava compliance (Table 2, Avanzolini 1988)
      C_pa: 9.0e-2                  # ml/mmHg; pulmonary artery compliance (Table 2, Avanzolini 1988)
      R_lungs1: 3.376e-2            # mmHg*s/ml; lungs resistance 1 (Table 2, Avanzolini 1988)
      L_lungs: 7.5e-4               # mmHg*s^2/ml; lungs inertance (Table 2, Avanzolini 1988)
      C_lungs: 2.67                 # ml/mmHg; lungs compliance (Table 2, Avanzolini 1988)
      R_lungs2: 0.1013              # mmHg*s/ml; lungs resistance 2 (Table 2, Avanzolini 1988)
      L_pv: 3.08e-3                 # mmHg*s^2/ml; pulmonary vein inertance (Table 2, Avanzolini 1988)
      C_pv: 46.7                    # ml/mmHg; pulmonary vein compliance (Table 2, Avanzolini 1988)
    elements:
      # systemic circulation
      C_aorta:  {type: capacitor, nodes: [aorta, ground], C: C_aorta, p0: 90.1}   # P_aorta(0), Table 1
      R_aorta2: {type: resistor, nodes: [aorta, aorta_L], R: R_aorta2}
      L_aorta:  {type: inductor, nodes: [aorta_L, body], L: L_aorta, q0: 8.89}    # Q_aorta(0), Table 1
      C_body:   {type: capacitor, nodes: [body, ground], C: C_body, p0: 70.5}     # P_body(0), Table 1
      R_body:   {type: resistor, nodes: [body, body_L], R: R_body}
      L_body:   {type: inductor, nodes: [body_L, vc], L: L_body, q0: 67.3}        # Q_body(0), Table 1
      C_vc:     {type: capacitor, nodes: [vc, ground], C: C_vc, p0: 3.32}         # P_VC(0), Table 1
      # pulmonary circulation
      C_pa:     {type: capacitor, nodes: [pa, ground], C: C_pa, p0: 13.4}         # P_PA(0), Table 1
      R_lungs1: {type: resistor, nodes: [pa, lungs_L], R: R_lungs1}
      L_lungs:  {type: inductor, nodes: [lungs_L, lungs], L: L_lungs, q0: 0.78}   # Q_lungs(0), Table 1
      C_lungs:  {type: capacitor, nodes: [lungs, ground], C: C_lungs, p0: 13.3}   # P_lungs(0), Table 1
      R_lungs2: {type: resistor, nodes: [lungs, pv_L], R: R_lungs2}
      L_pv:     {type: inductor, nodes: [pv_L, pv], L: L_pv, q0: 23.8}            # Q_PV(0), Table 1
      C_pv:     {type: capacitor, nodes: [pv, ground], C: C_pv, p0: 11.2}         # P_PV(0), Table 1
