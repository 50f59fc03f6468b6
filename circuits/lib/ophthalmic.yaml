# The Eye2Heart aorta-to-eye branch (Sala et al., Table 2, "Cardiovascular - ocular
# connection"): aorta -> a2e2, a non-retinal eye branch a2e2 -> e2v1, and the return
# e2v1 -> vena cava. An eye (lib/eye.yaml) attaches between a2e2 and e2v1.
# Ports: aorta, vc, a2e2 (the eye's inlet), e2v1 (the eye's outlet).

subcircuits:
  ophthalmic_branch:
    ports: [aorta, vc, a2e2, e2v1]
    parameters:
      R_a2e1: 55.062                # mmHg*s/ml; aorta-to-eye resistance 1, R_aorta2eye,1 (Table 2, this work)
      L_a2e: 0.0343                 # mmHg*s^2/ml; aorta-to-eye inertance, L_aorta2eye (Table 2, this work)
      C_a2e: 1.66125e-5             # ml/mmHg; aorta-to-eye compliance, C_aorta2eye (Table 2, this work)
      R_a2e2: 55.062                # mmHg*s/ml; aorta-to-eye resistance 2, R_aorta2eye,2 (Table 2, this work)
      R_eye1: 268.777               # mmHg*s/ml; eye branch resistance 1 (Table 2, this work)
      C_eye: 3.6125e-6              # ml/mmHg; eye branch compliance (Table 2, this work)
      R_eye2: 268.777               # mmHg*s/ml; eye branch resistance 2 (Table 2, this work)
      R_e2v1: 4.599                 # mmHg*s/ml; eye-to-vena-cava resistance 1, R_eye2vc,1 (Table 2, this work)
      C_e2v: 6.58e-8                # ml/mmHg; eye-to-vena-cava compliance, C_eye2vc (Table 2, this work)
      R_e2v2: 4.599                 # mmHg*s/ml; eye-to-vena-cava resistance 2, R_eye2vc,2 (Table 2, this work)
      L_e2v: 0.0042                 # mmHg*s^2/ml; eye-to-vena-cava inertance, L_eye2vc (Table 2, this work)
    elements:
      R_a2e1:   {type: resistor, nodes: [aorta, a2e_L], R: R_a2e1}
      L_a2e:    {type: inductor, nodes: [a2e_L, a2e1], L: L_a2e, q0: 0.15}        # Q_aorta2eye(0), Table 1
      C_a2e:    {type: capacitor, nodes: [a2e1, ground], C: C_a2e, p0: 80.25}     # P_aorta2eye,1(0), Table 1
      R_a2e2:   {type: resistor, nodes: [a2e1, a2e2], R: R_a2e2}                  # a2e2: no compliance
      # non-retinal eye branch
      R_eye1:   {type: resistor, nodes: [a2e2, eye], R: R_eye1}
      C_eye:    {type: capacitor, nodes: [eye, ground], C: C_eye, p0: 65.5}       # P_eye(0), Table 1
      R_eye2:   {type: resistor, nodes: [eye, e2v1], R: R_eye2}                   # e2v1: no compliance
      # return to the vena cava
      R_e2v1:   {type: resistor, nodes: [e2v1, e2v2], R: R_e2v1}
      C_e2v:    {type: capacitor, nodes: [e2v2, ground], C: C_e2v, p0: 4.52}      # P_eye2vc,2(0), Table 1
      R_e2v2:   {type: resistor, nodes: [e2v2, e2v_L], R: R_e2v2}
      L_e2v:    {type: inductor, nodes: [e2v_L, vc], L: L_e2v, q0: 0.15}          # Q_eye2vc(0), Table 1
