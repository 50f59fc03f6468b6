# The Eye2Heart heart with four chambers: the ventricles, outflow resistances and valves of
# lib/heart.yaml (Avanzolini 1988), and left and right atria as time-varying elastance
# chambers between the venous returns and the atrioventricular valves, contracting just before
# ventricular systole. Atrial elastances, rest volumes and timing: Korakianitis & Shi (2006),
# "A concentrated parameter model for the human cardiovascular system including heart valve
# dynamics and atrioventricular interaction", Med. Eng. Phys. 28:613-628 (K&S below).
# Ports as lib/heart.yaml: pv, aorta, vc, pa.

subcircuits:
  heart4:
    ports: [pv, aorta, vc, pa]
    parameters:
      HR: 75                        # bpm; heart rate (Avanzolini 1988, MODEL.md section 1)
      Tc: 60 / HR                   # s; cardiac period, 0.8 s at 75 bpm (derived)
      Ts: 0.16 + 0.3 * Tc           # s; systole duration, 0.4 s at 75 bpm (derived; Avanzolini 1988)
      R_LV: 8.0e-3                  # mmHg*s/ml; LV outflow resistance (Table 2, Avanzolini 1988). Kept as printed:
                                    #   other Avanzolini implementations use 8.0e-2, but 8.0e-3 reproduces the paper (MODEL.md 4)
      R_RV: 1.75e-2                 # mmHg*s/ml; RV outflow resistance (Table 2, Avanzolini 1988)
      U_L0: 50.0                    # mmHg; LV isovolumic pressure (Table 2, Avanzolini 1988)
      E_LD: 0.1                     # mmHg/ml; LV diastolic elastance (Table 2, Avanzolini 1988)
      E_LS: 1.375                   # mmHg/ml; LV systolic elastance (Table 2, Avanzolini 1988)
      E_LS_factor: 1                # [-]; scenario B multiplier of E_LS (this netlist): the chamber uses
                                    #   E_LS*E_LS_factor; "LV compliance reduced by x %" = 1 - x (MODEL.md 8)
      U_R0: 24.0                    # mmHg; RV isovolumic pressure (Table 2, Avanzolini 1988)
      E_RD: 3.0e-2                  # mmHg/ml; RV diastolic elastance (Table 2, Avanzolini 1988)
      E_RS: 0.3288                  # mmHg/ml; RV systolic elastance (Table 2, Avanzolini 1988)
      # valve resistances (Table 2, listed there with the circulation)
      R_aorta1: 3.751e-3            # mmHg*s/ml; aortic valve resistance (Table 2, Avanzolini 1988)
      R_vc: 3.751e-3                # mmHg*s/ml; tricuspid valve (vena cava) resistance (Table 2, Avanzolini 1988)
      R_pa: 3.751e-3                # mmHg*s/ml; pulmonary valve resistance (Table 2, Avanzolini 1988)
      R_pv: 3.751e-3                # mmHg*s/ml; mitral valve (pulmonary vein) resistance (Table 2, Avanzolini 1988)
      # atria (K&S 2006: E = E_min + (E_max - E_min)/2 * (1 - cos(2 pi (t - T_pwb T)/(T_pww T)))
      # during the atrial pulse, E_min otherwise; no isovolumic pressure, U = 0)
      E_LA_min: 0.15                # mmHg/ml; LA minimum (diastolic) elastance (K&S 2006)
      E_LA_max: 0.25                # mmHg/ml; LA maximum (systolic) elastance (K&S 2006)
      V0_LA: 4.0                    # ml; LA unstressed volume (K&S 2006)
      E_RA_min: 0.15                # mmHg/ml; RA minimum (diastolic) elastance (K&S 2006)
      E_RA_max: 0.25                # mmHg/ml; RA maximum (systolic) elastance (K&S 2006)
      V0_RA: 4.0                    # ml; RA unstressed volume (K&S 2006)
      T_pwb: 0.92                   # [-]; onset of the atrial pulse, a fraction of the period (K&S 2006)
      T_pww: 0.09                   # [-]; duration of the atrial pulse, a fraction of the period (K&S 2006)
      R_pv_la: 3.751e-3             # mmHg*s/ml; pulmonary vein - LA junction (this netlist: the Avanzolini valve value;
                                    #   the atrium cannot sit on C_pv itself, a loop of compliances alone)
      R_vc_ra: 3.751e-3             # mmHg*s/ml; vena cava - RA junction (this netlist, as R_pv_la)
      v0_LA: 60.0                   # ml; LA initial volume (this netlist; sets the added blood volume)
      v0_RA: 30.0                   # ml; RA initial volume (this netlist; sets the added blood volume)
    signals:
      # Ventricular activation shared by LV and RV, systole starting at t = 0 of each beat (MODEL.md 1):
      # tm = t mod Tc; phi = 0.5*(1 - cos(2*pi*tm/Ts)) for tm < Ts, else 0.
      phi: "where(t % Tc < Ts, 0.5*(1 - cos(2*pi*(t % Tc)/Ts)), 0)"
      # Atrial activation (K&S 2006): a raised cosine from T_pwb*Tc to (T_pwb + T_pww)*Tc, which
      # runs 0.01*Tc into the next beat, so the atria contract just before ventricular systole.
      phi_a: "where((t - T_pwb*Tc) % Tc < T_pww*Tc, 0.5*(1 - cos(2*pi*((t - T_pwb*Tc) % Tc)/(T_pww*Tc))), 0)"
    elements:
      LV: {type: chamber, nodes: [lv, ground], E: "E_LD + E_LS*E_LS_factor*phi", U: "U_L0*phi", V0: 0, v0: 112.76}
      RV: {type: chamber, nodes: [rv, ground], E: "E_RD + E_RS*phi", U: "U_R0*phi", V0: 0, v0: 105.52}
      LA: {type: chamber, nodes: [la, ground], E: "E_LA_min + (E_LA_max - E_LA_min)*phi_a", V0: V0_LA, v0: v0_LA}
      RA: {type: chamber, nodes: [ra, ground], E: "E_RA_min + (E_RA_max - E_RA_min)*phi_a", V0: V0_RA, v0: v0_RA}
      R_pv_la:         {type: resistor, nodes: [pv, la], R: R_pv_la}
      R_vc_ra:         {type: resistor, nodes: [vc, ra], R: R_vc_ra}
      # Ideal valves (R_closed = infinity by default).
      mitral_valve:    {type: valve, nodes: [la, lv], R: R_pv}
      R_LV:            {type: resistor, nodes: [lv, lv_out], R: R_LV}
      aortic_valve:    {type: valve, nodes: [lv_out, aorta], R: R_aorta1}
      tricuspid_valve: {type: valve, nodes: [ra, rv], R: R_vc}
      R_RV:            {type: resistor, nodes: [rv, rv_out], R: R_RV}
      pulmonary_valve: {type: valve, nodes: [rv_out, pa], R: R_pa}
