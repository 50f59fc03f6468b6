# The Eye2Heart heart with four chambers: the heart of lib/heart.yaml (Avanzolini 1988
# ventricles, outflow resistances and valves), with left and right atria as time-varying
# elastance chambers between the venous returns and the atrioventricular valves, contracting
# just before ventricular systole. Atrial elastances, rest volumes and timing: Korakianitis &
# Shi (2006), "A concentrated parameter model for the human cardiovascular system including
# heart valve dynamics and atrioventricular interaction", Med. Eng. Phys. 28:613-628 (K&S).
# Ports as lib/heart.yaml: pv, aorta, vc, pa.

include: [heart.yaml]

subcircuits:
  heart4:
    ports: [pv, aorta, vc, pa]
    parameters:
      HR: 75                        # bpm; heart rate (as lib/heart.yaml; shared with the ventricles)
      Tc: 60 / HR                   # s; cardiac period (as lib/heart.yaml; shared with the ventricles)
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
      # Chosen for this model (no source gives them): an atrium cannot sit on C_pv or C_vc
      # itself (a loop of compliances alone), so a junction resistance joins them. 0.01 makes
      # the LA contribution to LV filling 21 % at rest (typically 20-30 %) with the baseline in
      # the clinical ranges of the validation tables; the Avanzolini valve value 3.751e-3 gives
      # 15 %, as the atrium then empties mostly back into the large C_pv; 0.02 drops SV to 65 ml.
      R_pv_la: 0.01                 # mmHg*s/ml; pulmonary vein - LA junction (this model, see above)
      R_vc_ra: 0.01                 # mmHg*s/ml; vena cava - RA junction (this model, as R_pv_la)
      # Initial atrial volumes (this model): the blood the atria add to the one-eye model's,
      # within the range they take over a beat at the periodic state (LA 51-76, RA 20-37 ml).
      v0_LA: 60.0                   # ml; LA initial volume
      v0_RA: 30.0                   # ml; RA initial volume
    signals:
      # Atrial activation (K&S 2006): a raised cosine from T_pwb*Tc to (T_pwb + T_pww)*Tc, which
      # runs 0.01*Tc into the next beat, so the atria contract just before ventricular systole.
      phi_a: "where((t - T_pwb*Tc) % Tc < T_pww*Tc, 0.5*(1 - cos(2*pi*((t - T_pwb*Tc) % Tc)/(T_pww*Tc))), 0)"
    elements:
      # the ventricles and valves of lib/heart.yaml, filled from the atria
      ventricles: {type: heart, prefix: "", nodes: [la, aorta, ra, pa]}
      LA: {type: chamber, nodes: [la, ground], E: "E_LA_min + (E_LA_max - E_LA_min)*phi_a", V0: V0_LA, v0: v0_LA}
      RA: {type: chamber, nodes: [ra, ground], E: "E_RA_min + (E_RA_max - E_RA_min)*phi_a", V0: V0_RA, v0: v0_RA}
      R_pv_la: {type: resistor, nodes: [pv, la], R: R_pv_la}
      R_vc_ra: {type: resistor, nodes: [vc, ra], R: R_vc_ra}
