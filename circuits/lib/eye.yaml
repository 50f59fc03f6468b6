# The Eye2Heart eye: the CRA inlet, the retinal network of Guidoboni et al. 2014 with its
# IOP- and RLTp-dependent Laplace/Starling tube laws, and the CRV outlet (Sala et al., Table 2,
# as corrected by docs/eye2heart-model.md). Ports: inlet (the ophthalmic branch's a2e2), outlet (its e2v1).

subcircuits:
  eye:
    ports: [inlet, outlet]
    parameters:
      IOP: 15                       # mmHg; intraocular pressure (Table 2, no citation given; docs/eye2heart-model.md §3)
      RLTp: 7                       # mmHg; retrolaminar tissue pressure (not in Table 2; docs/eye2heart-model.md §3, Guidoboni 2014)
      P_LC: RLTp                    # mmHg; lamina pressure on the translaminar segments (derived, defaults to RLTp; docs/eye2heart-model.md §3)
      R_crain1: 5254.828            # mmHg*s/ml; pre-laminar CRA resistance 1, R_cra,in,1 (Table 2, this work)
      C_crain: 1.72e-5              # ml/mmHg; pre-laminar CRA compliance, C_cra,in (Table 2, this work)
      R_crain2: 5254.828            # mmHg*s/ml; pre-laminar CRA resistance 2, R_cra,in,2 (Table 2, this work)
      R_crvout1: 16331.607          # mmHg*s/ml; CRV outflow resistance 1, R_crv,out,1 (Table 2, this work; as printed,
                                    #   docs/eye2heart-model.md §4; see variant H1)
      C_crvout: 1.6125e-4           # ml/mmHg; CRV outflow compliance, C_crv,out (Table 2, this work)
      R_crvout2: 16331.607          # mmHg*s/ml; CRV outflow resistance 2, R_crv,out,2 (Table 2, this work; as printed,
                                    #   docs/eye2heart-model.md §4; see variant H1)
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
      R_crv2b: 22.09e+3             # mmHg*s/ml; CRV resistance 2b (Table 2, Guidoboni 2014; as printed, docs/eye2heart-model.md §4;
                                    #   see variant H1)
      # Tube laws (docs/eye2heart-model.md §3). Table 2 lists Kp, Kl per segment (cra2a/cra2b, ven1/ven2, crv1a/crv1b)
      # with equal values; docs/eye2heart-model.md names one shared Kp, Kl per vessel. Table 2 labels k0 "[-]"; it is a
      # reference conductance in ml/(mmHg*s) (docs/eye2heart-model.md §3).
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
    elements:
      # External pressures: intraocular segments see IOP, retrobulbar ones RLTp.
      IOP:  {type: pressure_source, nodes: [iop, ground], P: IOP}
      RLTp: {type: pressure_source, nodes: [rltp, ground], P: RLTp}
      # CRA inlet
      R_crain1: {type: resistor, nodes: [inlet, crain], R: R_crain1}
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
      R_crvout2: {type: resistor, nodes: [crvout, outlet], R: R_crvout2}
