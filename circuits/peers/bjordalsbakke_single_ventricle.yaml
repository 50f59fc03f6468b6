# The Bjørdalsbakke single-ventricle closed loop as CirculatorySystemModels.jl tests it (its
# test set "Bjørdalsbakke"): a double-Hill elastance ventricle, two resistive diode valves,
# a systemic arterial compliance, a systemic resistance and a venous compliance.
#
# Sources, cited beside every value below:
#   [B]   Bjørdalsbakke, Sturdy, Hose & Hellevik (2022), "Parameter estimation for closed-loop
#         lumped parameter models of the systemic circulation using synthetic data",
#         Math. Biosci. 343:108731, table 1 (the peer's test takes its values from it).
#   [T]   CirculatorySystemModels.jl, test/runtests.jl (github.com/TS-CUBED/CirculatorySystemModels.jl,
#         commit 09df944f48011d8fbe6d9efaad2fc49020af13bc), test set "Bjørdalsbakke": the values
#         as it writes them, the circuit (its `connect` list) and the initial state `u0`.
#   [S]   the same repository, src/CirculatorySystemModels.jl (commit 068abce0...): the laws of
#         DHChamber (DHelastance), ResistorDiode, Resistor, Compliance, Elastance.
# The reference solution of [T] (test/BB.csv) is compared with this netlist in
# tests/test_peers.py (docs/peers.md).
#
# How the peer's blocks map onto this netlist's elements:
#   DHChamber (V0 = 0, p0 = 0)  p = V*E(t), dV/dt = q          -> chamber
#   ResistorDiode               q = dp/R while dp > 0, else 0   -> valve (ideal: no R_closed)
#   Compliance, Elastance       p = V/C (V0 = 0, p_rel = 0)     -> capacitor to ground
# [T] writes the ventricle and the arterial compliance in pressure (inP = true: their state is
# p, dp/dt = q*E + p*E'/E) and the venous one in volume; in exact arithmetic these are the
# same equations as the volume form used here.
name: bjordalsbakke_single_ventricle
description: >
  Bjørdalsbakke et al. (2022) single-ventricle closed-loop systemic circulation with a
  double-Hill elastance, as in the test suite of CirculatorySystemModels.jl.
period: tau

parameters:
  tau: 0.85           # s; cycle time [T], [B] table 1
  Emin: 0.03          # mmHg/ml; minimum elastance [T], [B]
  Emax: 1.5           # mmHg/ml; maximum elastance [T], [B]
  n1: 1.32            # rise exponent of the double Hill [T] (n1LV), [B]
  n2: 21.9            # fall exponent [T] (n2LV), [B]
  tau1: 0.303*tau     # s; rise time [T] (Tau1fLV = 0.303*τ), [B]
  tau2: 0.508*tau     # s; fall time [T] (Tau2fLV = 0.508*τ), [B]
  # k normalises the double Hill to a maximum of 1. [T] computes it as
  # kLV = 1/maximum(h(t)) over t = LinRange(0, τ, 1000), h the product of the two Hill
  # factors; that is this number (the true maximum of h gives 1.67217922, 5e-8 away).
  # tests/test_peers.py recomputes it the same way and checks it.
  kLV: 1.6721792928965973
  R_s: 1.11           # mmHg*s/ml; systemic resistance [T], [B]
  C_sa: 1.13          # ml/mmHg; systemic arterial compliance [T], [B]
  C_sv: 11.0          # ml/mmHg; systemic venous compliance [T], [B] ([T] as an Elastance E = 1/C_sv)
  Zao: 0.033          # mmHg*s/ml; aortic valve resistance [T], [B]
  Rmv: 0.006          # mmHg*s/ml; mitral valve resistance [T], [B]
  MCFP: 7.0           # mmHg; mean cardiac filling pressure, every initial pressure [T]
  # Initial ventricular volume. [T]'s u0 sets LV.p => MCFP and LV.V => 10 + (MCFP - 1)/Emin;
  # its ventricle is in pressure (inP = true), so p is the state and V = p/E(0) + V0 follows
  # from it: E(0) = Emin (the double Hill is 0 at t = 0), V = MCFP/Emin = 233.33 ml. The
  # reference itself bears this out: its blood volume at t = 19 s is 318.63 ml, against
  # 318.24 ml from V = MCFP/Emin and 294.91 ml from V = 10 + (MCFP - 1)/Emin (docs/peers.md).
  V_lv0: MCFP/Emin

signals:
  ti: "t % tau"       # [S] DHelastance: rem(t + (1 - Eshift)*τ, τ) with Eshift = 0 [T]
  h1: "(ti/tau1)**n1/(1 + (ti/tau1)**n1)"
  h2: "1/(1 + (ti/tau2)**n2)"
  E_lv: "(Emax - Emin)*kLV*h1*h2 + Emin"   # [S] DHelastance

elements:
  LV: {type: chamber, nodes: [lv, ground], E: E_lv, v0: V_lv0}            # DHChamber, V0 = 0 [T]
  AV: {type: valve, nodes: [lv, sa], R: Zao}                              # ResistorDiode [T]
  Csa: {type: capacitor, nodes: [sa, ground], C: C_sa, p0: MCFP}          # Compliance, ep.p = 0 [T]
  Rs: {type: resistor, nodes: [sa, sv], R: R_s}                           # Resistor [T]
  Csv: {type: capacitor, nodes: [sv, ground], C: C_sv, p0: MCFP}          # Elastance E = 1/C_sv [T]
  MV: {type: valve, nodes: [sv, lv], R: Rmv}                              # ResistorDiode [T]
