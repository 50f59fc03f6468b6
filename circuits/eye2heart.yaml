# Eye2Heart: closed-loop lumped-parameter model of the cardiovascular system (Avanzolini 1988)
# coupled to one eye (aorta-to-eye / eye-to-vena-cava branches, a non-retinal "eye" branch and the
# retinal network of Guidoboni et al. 2014).
#
# Sources: Sala et al., "Eye2Heart: a validated lumped-parameter model bridging cardiovascular
# and ocular dynamics" (Table 1 "tab:variables_summary" = initial state, Table 2
# "tab:parameters_summary" = parameters), as corrected by docs/eye2heart-model.md, which
# stands where the two differ.
#
# Units: pressure mmHg, volume ml, flow ml/s, time s, R mmHg*s/ml, C ml/mmHg, L mmHg*s^2/ml,
# E mmHg/ml. States: 15 capacitors + 2 chambers + 6 inductors = 23, as in the paper.
#
# Numbers are written with a decimal point and a signed exponent (2.68e+4, not 2.68e4) so that
# YAML 1.1 loaders such as PyYAML read them as floats rather than strings.

name: eye2heart
description: >-
  Eye2Heart closed loop: Avanzolini 1988 heart and systemic/pulmonary circulation, an
  aorta-to-eye / eye-to-vena-cava coupling with a non-retinal eye branch, and the Guidoboni 2014
  retinal network with IOP- and RLTp-dependent Laplace/Starling tube laws (Sala et al., as
  corrected by docs/eye2heart-model.md).
ground: ground
period: Tc

parameters:
  # ---------------------------------------------------------------- timing (docs/eye2heart-model.md section 1)
  HR: 75                        # bpm; heart rate (Avanzolini 1988, docs/eye2heart-model.md section 1)
  Tc: 60 / HR                   # s; cardiac period, 0.8 s at 75 bpm (derived)
  Ts: 0.16 + 0.3 * Tc           # s; systole duration, 0.4 s at 75 bpm (derived; Avanzolini 1988)

  # ---------------------------------------------------------------- heart (Table 2, "Heart system")
  R_LV: 8.0e-3                  # mmHg*s/ml; LV outflow resistance (Table 2, Avanzolini 1988). Kept as printed:
                                #   other Avanzolini implementations use 8.0e-2, but 8.0e-3 reproduces the paper (docs/eye2heart-model.md section 4)
  R_RV: 1.75e-2                 # mmHg*s/ml; RV outflow resistance (Table 2, Avanzolini 1988)
  U_L0: 50.0                    # mmHg; LV isovolumic pressure (Table 2, Avanzolini 1988)
  E_LD: 0.1                     # mmHg/ml; LV diastolic elastance (Table 2, Avanzolini 1988)
  E_LS: 1.375                   # mmHg/ml; LV systolic elastance (Table 2, Avanzolini 1988)
  E_LS_factor: 1                # [-]; scenario B multiplier of E_LS (this netlist): the chamber uses
                                #   E_LS*E_LS_factor; "LV compliance reduced by x %" = 1 - x (docs/eye2heart-model.md section 8)
  U_R0: 24.0                    # mmHg; RV isovolumic pressure (Table 2, Avanzolini 1988)
  E_RD: 3.0e-2                  # mmHg/ml; RV diastolic elastance (Table 2, Avanzolini 1988)
  E_RS: 0.3288                  # mmHg/ml; RV systolic elastance (Table 2, Avanzolini 1988)

  # ---------------------------------------------------------------- systemic (Table 2, "Cardiovascular system")
  R_aorta1: 3.751e-3            # mmHg*s/ml; aortic valve resistance (Table 2, Avanzolini 1988)
  R_aorta2: 6.93e-2             # mmHg*s/ml; aortic resistance (Table 2, this work). Correction (docs/eye2heart-model.md section 4): the
                                #   paper's text says R_body was changed 6.75e-2 -> 6.93e-2; the value belongs to R_aorta2
  C_aorta: 0.22                 # ml/mmHg; aortic compliance (Table 2, Avanzolini 1988)
  L_aorta: 8.25e-4              # mmHg*s^2/ml; aortic inertance (Table 2, Avanzolini 1988)
  R_body: 1.0                   # mmHg*s/ml; body (peripheral) resistance (Table 2, Avanzolini 1988); stays 1.0 (docs/eye2heart-model.md section 4)
  C_body: 1.46                  # ml/mmHg; body compliance (Table 2, Avanzolini 1988)
  L_body: 3.6e-3                # mmHg*s^2/ml; body inertance (Table 2, Avanzolini 1988)
  R_vc: 3.751e-3                # mmHg*s/ml; tricuspid valve (vena cava) resistance (Table 2, Avanzolini 1988)
  C_vc: 20.0                    # ml/mmHg; vena cava compliance (Table 2, Avanzolini 1988)

  # ---------------------------------------------------------------- pulmonary (Table 2, "Cardiovascular system")
  R_pa: 3.751e-3                # mmHg*s/ml; pulmonary valve resistance (Table 2, Avanzolini 1988)
  C_pa: 9.0e-2                  # ml/mmHg; pulmonary artery compliance (Table 2, Avanzolini 1988)
  R_lungs1: 3.376e-2            # mmHg*s/ml; lungs resistance 1 (Table 2, Avanzolini 1988)
  L_lungs: 7.5e-4               # mmHg*s^2/ml; lungs inertance (Table 2, Avanzolini 1988)
  C_lungs: 2.67                 # ml/mmHg; lungs compliance (Table 2, Avanzolini 1988)
  R_lungs2: 0.1013              # mmHg*s/ml; lungs resistance 2 (Table 2, Avanzolini 1988)
  L_pv: 3.08e-3                 # mmHg*s^2/ml; pulmonary vein inertance (Table 2, Avanzolini 1988)
  C_pv: 46.7                    # ml/mmHg; pulmonary vein compliance (Table 2, Avanzolini 1988)
  R_pv: 3.751e-3                # mmHg*s/ml; mitral valve (pulmonary vein) resistance (Table 2, Avanzolini 1988)

  # ---------------------------------------------------------------- eye coupling (Table 2, "Cardiovascular - ocular connection", this work)
  R_a2e1: 55.062                # mmHg*s/ml; aorta-to-eye resistance 1, R_aorta2eye,1 (Table 2, this work)
  L_a2e: 0.0343                 # mmHg*s^2/ml; aorta-to-eye inertance, L_aorta2eye (Table 2, this work)
  C_a2e: 1.66125e-5             # ml/mmHg; aorta-to-eye compliance, C_aorta2eye (Table 2, this work)
  R_a2e2: 55.062                # mmHg*s/ml; aorta-to-eye resistance 2, R_aorta2eye,2 (Table 2, this work)
  R_eye1: 268.777               # mmHg*s/ml; eye branch resistance 1 (Table 2, this work)
  C_eye: 3.6125e-6              # ml/mmHg; eye branch compliance (Table 2, this work)
  R_eye2: 268.777               # mmHg*s/ml; eye branch resistance 2 (Table 2, this work)
  R_crain1: 5254.828            # mmHg*s/ml; pre-laminar CRA resistance 1, R_cra,in,1 (Table 2, this work)
  C_crain: 1.72e-5              # ml/mmHg; pre-laminar CRA compliance, C_cra,in (Table 2, this work)
  R_crain2: 5254.828            # mmHg*s/ml; pre-laminar CRA resistance 2, R_cra,in,2 (Table 2, this work)
  R_crvout1: 16331.607          # mmHg*s/ml; CRV outflow resistance 1, R_crv,out,1 (Table 2, this work; as printed,
                                #   docs/eye2heart-model.md section 4; see variant H1)
  C_crvout: 1.6125e-4           # ml/mmHg; CRV outflow compliance, C_crv,out (Table 2, this work)
  R_crvout2: 16331.607          # mmHg*s/ml; CRV outflow resistance 2, R_crv,out,2 (Table 2, this work; as printed,
                                #   docs/eye2heart-model.md section 4; see variant H1)
  R_e2v1: 4.599                 # mmHg*s/ml; eye-to-vena-cava resistance 1, R_eye2vc,1 (Table 2, this work)
  C_e2v: 6.58e-8                # ml/mmHg; eye-to-vena-cava compliance, C_eye2vc (Table 2, this work)
  R_e2v2: 4.599                 # mmHg*s/ml; eye-to-vena-cava resistance 2, R_eye2vc,2 (Table 2, this work)
  L_e2v: 0.0042                 # mmHg*s^2/ml; eye-to-vena-cava inertance, L_eye2vc (Table 2, this work)

  # ---------------------------------------------------------------- retina (Table 2, "Ocular hemodynamics", Guidoboni 2014)
  IOP: 15                       # mmHg; intraocular pressure (Table 2, no citation given; docs/eye2heart-model.md section 3)
  RLTp: 7                       # mmHg; retrolaminar tissue pressure (not in Table 2; docs/eye2heart-model.md section 3, Guidoboni 2014)
  P_LC: RLTp                    # mmHg; lamina pressure on the translaminar segments (derived, defaults to RLTp; docs/eye2heart-model.md section 3)
  R_cra1a: 2.68e+4              # mmHg*s/ml; CRA resistance 1a (Table 2, Guidoboni 2014)
  C_cra1: 7.22e-7               # ml/mmHg; CRA compliance, referenced to RLTp (Table 2, Guidoboni 2014)
  R_cra1b: 4.3e+3               # mmHg*s/ml; CRA resistance 1b (Table 2, Guidoboni 2014)
  R_art1: 6.0e+3                # mmHg*s/ml; arterioles resistance 1, constant: no autoregulation (Table 2, Guidoboni 2014)
  C_art: 7.53e-7                # ml/mmHg; arterioles compliance, referenced to IOP (Table 2, Guidoboni 2014)
  R_art2: 6.0e+3                # mmHg*s/ml; arterioles resistance 2, constant (Table 2, Guidoboni 2014)
  R_cap1: 5.68e+3               # mmHg*s/ml; capillaries resistance 1 (Table 2, Guidoboni 2014)
  R_cap2: 5.68e+3               # mmHg*s/ml; capillaries resistance 2 (Table 2, Guidoboni 2014)
  C_ven: 1.67e-5                # ml/mmHg; venules compliance, referenced to IOP (Table 2, Guidoboni 2014)
  R_crv2a: 1.35e+3              # mmHg*s/ml; CRV resistance 2a (Table 2, Guidoboni 2014)
  C_crv2: 1.07e-5               # ml/mmHg; CRV compliance, referenced to RLTp (Table 2, Guidoboni 2014)
  R_crv2b: 22.09e+3             # mmHg*s/ml; CRV resistance 2b (Table 2, Guidoboni 2014; as printed, docs/eye2heart-model.md section 4;
                                #   see variant H1)
  # Tube laws (docs/eye2heart-model.md section 3). Table 2 lists Kp, Kl per segment (cra2a/cra2b, ven1/ven2, crv1a/crv1b)
  # with equal values; docs/eye2heart-model.md names one shared Kp, Kl per vessel. Table 2 labels k0 "[-]"; it is a
  # reference conductance in ml/(mmHg*s) (docs/eye2heart-model.md section 3).
  k0_cra2a: 0.005115            # ml/(mmHg*s); translaminar CRA reference conductance (Table 2, Guidoboni 2014)
  k0_cra2b: 0.001023            # ml/(mmHg*s); intraocular CRA reference conductance (Table 2, Guidoboni 2014)
  Kp_cra: 23.0894               # mmHg; CRA tube-law stiffness, Kp_cra,2a = Kp_cra,2b (Table 2, Guidoboni 2014)
  Kl_cra: 58.223                # [-]; CRA tube-law parameter, Kl_cra,2a = Kl_cra,2b (Table 2, Guidoboni 2014)
  k0_ven: 2.8025e-4             # ml/(mmHg*s); venules reference conductance, k0_ven,1 = k0_ven,2 (Table 2, Guidoboni 2014)
  Kp_ven: 0.0543                # mmHg; venules tube-law stiffness, Kp_ven,1 = Kp_ven,2 (Table 2, Guidoboni 2014)
  Kl_ven: 1.2e+3                # [-]; venules tube-law parameter, Kl_ven,1 = Kl_ven,2 (Table 2, Guidoboni 2014)
  k0_crv1a: 0.00324             # ml/(mmHg*s); intraocular CRV reference conductance (Table 2, Guidoboni 2014)
  k0_crv1b: 0.0162              # ml/(mmHg*s); translaminar CRV reference conductance (Table 2, Guidoboni 2014)
  Kp_crv: 0.358774              # mmHg; CRV tube-law stiffness, Kp_crv,1a = Kp_crv,1b (Table 2, Guidoboni 2014)
  Kl_crv: 1.48425e+3            # [-]; CRV tube-law parameter, Kl_crv,1a = Kl_crv,1b (Table 2, Guidoboni 2014)

signals:
  # Ventricular activation shared by LV and RV, systole starting at t = 0 of each beat (docs/eye2heart-model.md section 1):
  # tm = t mod Tc; phi = 0.5*(1 - cos(2*pi*tm/Ts)) for tm < Ts, else 0.
  phi: "where(t % Tc < Ts, 0.5*(1 - cos(2*pi*(t % Tc)/Ts)), 0)"

elements:
  # ================================================================ heart (docs/eye2heart-model.md section 1-2)
  # Chambers: P = E*(V - V0) + U with V0 = 0. V(0) from docs/eye2heart-model.md section 4 (unrounded Avanzolini values;
  # Table 1 prints 112 and 105).
  LV: {type: chamber, nodes: [lv, ground], E: "E_LD + E_LS*E_LS_factor*phi", U: "U_L0*phi", V0: 0, v0: 112.76}
  RV: {type: chamber, nodes: [rv, ground], E: "E_RD + E_RS*phi", U: "U_R0*phi", V0: 0, v0: 105.52}
  # Ideal valves (R_closed = infinity by default).
  mitral_valve:    {type: valve, nodes: [pv, lv], R: R_pv}
  R_LV:            {type: resistor, nodes: [lv, lv_out], R: R_LV}
  aortic_valve:    {type: valve, nodes: [lv_out, aorta], R: R_aorta1}
  tricuspid_valve: {type: valve, nodes: [vc, rv], R: R_vc}
  R_RV:            {type: resistor, nodes: [rv, rv_out], R: R_RV}
  pulmonary_valve: {type: valve, nodes: [rv_out, pa], R: R_pa}

  # ================================================================ systemic circulation
  C_aorta:  {type: capacitor, nodes: [aorta, ground], C: C_aorta, p0: 90.1}   # P_aorta(0), Table 1
  R_aorta2: {type: resistor, nodes: [aorta, aorta_L], R: R_aorta2}
  L_aorta:  {type: inductor, nodes: [aorta_L, body], L: L_aorta, q0: 8.89}    # Q_aorta(0), Table 1
  C_body:   {type: capacitor, nodes: [body, ground], C: C_body, p0: 70.5}     # P_body(0), Table 1
  R_body:   {type: resistor, nodes: [body, body_L], R: R_body}
  L_body:   {type: inductor, nodes: [body_L, vc], L: L_body, q0: 67.3}        # Q_body(0), Table 1
  C_vc:     {type: capacitor, nodes: [vc, ground], C: C_vc, p0: 3.32}         # P_VC(0), Table 1

  # ================================================================ pulmonary circulation
  C_pa:     {type: capacitor, nodes: [pa, ground], C: C_pa, p0: 13.4}         # P_PA(0), Table 1
  R_lungs1: {type: resistor, nodes: [pa, lungs_L], R: R_lungs1}
  L_lungs:  {type: inductor, nodes: [lungs_L, lungs], L: L_lungs, q0: 0.78}   # Q_lungs(0), Table 1
  C_lungs:  {type: capacitor, nodes: [lungs, ground], C: C_lungs, p0: 13.3}   # P_lungs(0), Table 1
  R_lungs2: {type: resistor, nodes: [lungs, pv_L], R: R_lungs2}
  L_pv:     {type: inductor, nodes: [pv_L, pv], L: L_pv, q0: 23.8}            # Q_PV(0), Table 1
  C_pv:     {type: capacitor, nodes: [pv, ground], C: C_pv, p0: 11.2}         # P_PV(0), Table 1

  # ================================================================ eye coupling (aorta -> eye -> vena cava)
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

  # ================================================================ retina (Guidoboni 2014; docs/eye2heart-model.md section 2-3)
  # External pressures: intraocular segments see IOP, retrobulbar ones RLTp.
  IOP:  {type: pressure_source, nodes: [iop, ground], P: IOP}
  RLTp: {type: pressure_source, nodes: [rltp, ground], P: RLTp}
  # CRA inlet
  R_crain1: {type: resistor, nodes: [a2e2, crain], R: R_crain1}
  C_crain:  {type: capacitor, nodes: [crain, ground], C: C_crain, p0: 70.2}   # P_CRAin(0), Table 1
  R_crain2: {type: resistor, nodes: [crain, cra1a_in], R: R_crain2}
  R_cra1a:  {type: resistor, nodes: [cra1a_in, cra1], R: R_cra1a}             # its flow is the CRA flow
  # central retinal artery (p0: Table 1 absolute pressure minus the reference pressure)
  C_cra1:   {type: capacitor, nodes: [cra1, rltp], C: C_cra1, p0: "43.5 - RLTp"}   # P_CRA,1(0) = 43.5, Table 1
  R_cra1b:  {type: resistor, nodes: [cra1, cra2a_in], R: R_cra1b}
  R_cra2a:  {type: resistor, nodes: [cra2a_in, cra2b_in], R: "laplace_tube(P(cra1) - P_LC, k0_cra2a, Kp_cra, Kl_cra)"}  # translaminar
  R_cra2b:  {type: resistor, nodes: [cra2b_in, art1_in], R: "laplace_tube(P(art) - IOP, k0_cra2b, Kp_cra, Kl_cra)"}    # intraocular
  R_art1:   {type: resistor, nodes: [art1_in, art], R: R_art1}
  # arterioles, capillaries, venules
  C_art:    {type: capacitor, nodes: [art, iop], C: C_art, p0: "35.5 - IOP"}        # P_art(0) = 35.5, Table 1
  R_art2:   {type: resistor, nodes: [art, cap1_in], R: R_art2}
  R_cap1:   {type: resistor, nodes: [cap1_in, cap2_in], R: R_cap1}
  R_cap2:   {type: resistor, nodes: [cap2_in, ven1_in], R: R_cap2}
  R_ven1:   {type: resistor, nodes: [ven1_in, ven], R: "starling_tube(P(ven) - IOP, k0_ven, Kp_ven, Kl_ven)"}
  C_ven:    {type: capacitor, nodes: [ven, iop], C: C_ven, p0: "21.8 - IOP"}        # P_ven(0) = 21.8, Table 1
  R_ven2:   {type: resistor, nodes: [ven, crv1a_in], R: "starling_tube(P(ven) - IOP, k0_ven, Kp_ven, Kl_ven)"}
  # central retinal vein
  R_crv1a:  {type: resistor, nodes: [crv1a_in, crv1b_in], R: "starling_tube(P(crv2) - IOP, k0_crv1a, Kp_crv, Kl_crv)"}   # intraocular
  R_crv1b:  {type: resistor, nodes: [crv1b_in, crv2a_in], R: "starling_tube(P(crv2) - P_LC, k0_crv1b, Kp_crv, Kl_crv)"}  # translaminar
  R_crv2a:  {type: resistor, nodes: [crv2a_in, crv2], R: R_crv2a}
  C_crv2:   {type: capacitor, nodes: [crv2, rltp], C: C_crv2, p0: "18.9 - RLTp"}    # P_CRV,2(0) = 18.9, Table 1
  R_crv2b:  {type: resistor, nodes: [crv2, crvout1_in], R: R_crv2b}           # its flow is the CRV flow
  R_crvout1: {type: resistor, nodes: [crvout1_in, crvout], R: R_crvout1}
  # CRV outlet, back to the eye-to-vena-cava branch
  C_crvout: {type: capacitor, nodes: [crvout, ground], C: C_crvout, p0: 8.57} # P_CRVout(0), Table 1
  R_crvout2: {type: resistor, nodes: [crvout, e2v1], R: R_crvout2}

# An extension of the format (docs/netlist-format.md, "Variants"): named parameter sets that override the defaults.
variants:
  # H1 is a FIT, NOT A SOURCE (docs/eye2heart-model.md section 8): with the printed R_crv2b and R_crvout the retina runs at
  # about 35 ul/min and IOP barely changes the flow; H1 comes close to the paper's retinal numbers
  # (46.6 ul/min, strong fall with IOP). docs/eye2heart-model.md section 8 calls it "same total as printed", but H1's
  # R_crvout1 + R_crvout2 = 16331.607 is ONE printed segment: half the printed sum (2 x 16331.607).
  H1:
    description: >-
      Alternative venous-outflow resistances fitted to the paper's retinal results (docs/eye2heart-model.md
      section 8): R_crv2b = 1.35e3, R_crvout1 = R_crvout2 = 8165.8035. A fit, not a source.
    parameters: {R_crv2b: 1.35e+3, R_crvout1: 8165.8035, R_crvout2: 8165.8035}
