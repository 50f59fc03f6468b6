# The Eye2Heart heart (Avanzolini 1988): left and right ventricles as time-varying elastance
# chambers driven by one activation signal, with their outflow resistances and four ideal
# valves. Values as in circuits/eye2heart.yaml (Sala et al., Table 2, as corrected by docs/eye2heart-model.md).
# Ports: pv (pulmonary veins, into the mitral valve), aorta, vc (vena cava, into the tricuspid
# valve), pa (pulmonary artery).

subcircuits:
  heart:
    ports: [pv, aorta, vc, pa]
    parameters:
      HR: 75                        # bpm; heart rate (Avanzolini 1988, docs/eye2heart-model.md §1)
      Tc: 60 / HR                   # s; cardiac period, 0.8 s at 75 bpm (derived)
      Ts: 0.16 + 0.3 * Tc           # s; systole duration, 0.4 s at 75 bpm (derived; Avanzolini 1988)
      R_LV: 8.0e-3                  # mmHg*s/ml; LV outflow resistance (Table 2, Avanzolini 1988). Kept as printed:
                                    #   other Avanzolini implementations use 8.0e-2, but 8.0e-3 reproduces the paper (docs/eye2heart-model.md §4)
      R_RV: 1.75e-2                 # mmHg*s/ml; RV outflow resistance (Table 2, Avanzolini 1988)
      U_L0: 50.0                    # mmHg; LV isovolumic pressure (Table 2, Avanzolini 1988)
      E_LD: 0.1                     # mmHg/ml; LV diastolic elastance (Table 2, Avanzolini 1988)
      E_LS: 1.375                   # mmHg/ml; LV systolic elastance (Table 2, Avanzolini 1988)
      E_LS_factor: 1                # [-]; scenario B multiplier of E_LS (this netlist): the chamber uses
                                    #   E_LS*E_LS_factor; "LV compliance reduced by x %" = 1 - x (docs/eye2heart-model.md §8)
      U_R0: 24.0                    # mmHg; RV isovolumic pressure (Table 2, Avanzolini 1988)
      E_RD: 3.0e-2                  # mmHg/ml; RV diastolic elastance (Table 2, Avanzolini 1988)
      E_RS: 0.3288                  # mmHg/ml; RV systolic elastance (Table 2, Avanzolini 1988)
      # valve resistances (Table 2, listed there with the circulation)
      R_aorta1: 3.751e-3            # mmHg*s/ml; aortic valve resistance (Table 2, Avanzolini 1988)
      R_vc: 3.751e-3                # mmHg*s/ml; tricuspid valve (vena cava) resistance (Table 2, Avanzolini 1988)
      R_pa: 3.751e-3                # mmHg*s/ml; pulmonary valve resistance (Table 2, Avanzolini 1988)
      R_pv: 3.751e-3                # mmHg*s/ml; mitral valve (pulmonary vein) resistance (Table 2, Avanzolini 1988)
    signals:
      # Ventricular activation shared by LV and RV, systole starting at t = 0 of each beat (docs/eye2heart-model.md §1):
      # tm = t mod Tc; phi = 0.5*(1 - cos(2*pi*tm/Ts)) for tm < Ts, else 0.
      phi: "where(t % Tc < Ts, 0.5*(1 - cos(2*pi*(t % Tc)/Ts)), 0)"
    elements:
      LV: {type: chamber, nodes: [lv, ground], E: "E_LD + E_LS*E_LS_factor*phi", U: "U_L0*phi", V0: 0, v0: 112.76}
      RV: {type: chamber, nodes: [rv, ground], E: "E_RD + E_RS*phi", U: "U_R0*phi", V0: 0, v0: 105.52}
      # Ideal valves (R_closed = infinity by default).
      mitral_valve:    {type: valve, nodes: [pv, lv], R: R_pv}
      R_LV:            {type: resistor, nodes: [lv, lv_out], R: R_LV}
      aortic_valve:    {type: valve, nodes: [lv_out, aorta], R: R_aorta1}
      tricuspid_valve: {type: valve, nodes: [vc, rv], R: R_vc}
      R_RV:            {type: resistor, nodes: [rv, rv_out], R: R_RV}
      pulmonary_valve: {type: valve, nodes: [rv_out, pa], R: R_pa}
