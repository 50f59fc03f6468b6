# The Korakianitis-Shi four-chamber closed loop as CirculatorySystemModels.jl tests it
# (its test set "Shi Model in V", and "Shi Model in P", the same model written in pressure):
# four double-cosine elastance chambers, four orifice valves Q = CQ*sqrt(dp) and the
# systemic and pulmonary loops of aortic sinus and artery (compliance, resistance,
# inertance), arteriole, capillary and vein (compliance, resistance).
#
# Sources, cited beside every value below:
#   [P]   CirculatorySystemModels.jl, test/ShiParam.jl (github.com/TS-CUBED/CirculatorySystemModels.jl,
#         commit ffd401ea850bccfe99f1cf8ddf99783334cc3145), the parameters of the test, which
#         its authors checked against the CellML model of Shi & Hose (2009) and against
#         Korakianitis & Shi (2006), J. Biomech. 39:1964-1982.
#   [S]   the same repository, src/CirculatorySystemModels.jl (commit 068abce0...): the laws of
#         ShiChamber / ShiAtrium (ShiElastance), OrificeValve, CRL, CR, Resistor, Compliance.
#   [T]   the same repository, test/runtests.jl (commit 09df944f...): the circuit (the
#         `connect` list) and the initial state `u0`.
# The reference solution of [T] (test/ShiSimple.csv) is compared with this netlist in
# tests/test_peers.py (docs/peers.md).
#
# How the peer's blocks map onto this netlist's elements:
#   ShiChamber / ShiAtrium  p = (V - V0)*E(t) + p0, dV/dt = q     -> chamber, U = p0 (part shi_chamber)
#   OrificeValve            q = CQ*sqrt(p_in - p_out) if p_in > p_out, else 0
#                                                                  -> resistor with a flow law Q
#   CRL                     compliance at its inlet, then R, then L -> part crl
#   CR                      compliance at its inlet, then R         -> part cr
#   Compliance (V0 = 0)     p = V/C, dV/dt = q                      -> capacitor to ground
name: shi_four_chamber
description: >
  Korakianitis-Shi four-chamber closed-loop circulation with orifice valves, as in the test
  suite of CirculatorySystemModels.jl (Shi Model in V / in P).
period: tau

parameters:
  tau: 1.0            # s; cardiac cycle [P] (τ)
  # left ventricle [P]
  v0_lv: 5.0          # ml; unstressed volume [P]
  p0_lv: 1.0          # mmHg; pressure offset [P]
  Emin_lv: 0.1        # mmHg/ml; diastolic elastance [P]
  Emax_lv: 2.5        # mmHg/ml; systolic elastance [P]
  tes_lv: 0.3         # s; end of the rising cosine [P] (τes_lv)
  ted_lv: 0.45        # s; end of the falling cosine [P] (τed_lv)
  # right ventricle [P]
  v0_rv: 10.0         # ml [P]
  p0_rv: 1.0          # mmHg [P]
  Emin_rv: 0.1        # mmHg/ml [P]
  Emax_rv: 1.15       # mmHg/ml [P]
  tes_rv: 0.3         # s [P]
  ted_rv: 0.45        # s [P]
  # left atrium [P]; [T] builds it as a ShiChamber with τes = τpww/2, τep = τpww, Eshift = τpwb
  v0_la: 4.0          # ml [P]
  p0_la: 1.0          # mmHg [P]
  Emin_la: 0.15       # mmHg/ml [P]
  Emax_la: 0.25       # mmHg/ml [P]
  tpwb_la: 0.92       # onset of the atrial pulse, a fraction of tau [P] (τpwb_la)
  tpww_la: 0.09       # length of the atrial pulse, s [P] (τpww_la)
  # right atrium [P]; [T] builds it as a ShiAtrium, which is the same elastance [S], with p0 = 1
  v0_ra: 4.0          # ml [P]
  p0_ra: 1.0          # mmHg [P]; [T] passes p₀ = 1 literally, the same value
  Emin_ra: 0.15       # mmHg/ml [P]
  Emax_ra: 0.25       # mmHg/ml [P]
  tpwb_ra: 0.92       # [P] (τpwb_ra)
  tpww_ra: 0.09       # s [P] (τpww_ra)
  # valves: flow coefficients [P]
  CQ_AV: 350.0        # ml/(s*mmHg^0.5) [P]
  CQ_MV: 400.0        # [P]
  CQ_TV: 400.0        # [P]
  CQ_PV: 350.0        # [P]
  # systemic aortic sinus [P]
  Csas: 0.08          # ml/mmHg [P]
  Rsas: 0.003         # mmHg*s/ml [P]
  Lsas: 6.2e-5        # mmHg*s^2/ml [P]
  pt0sas: 100.0       # mmHg; initial pressure [P], used by u0 [T]
  qt0sas: 0.0         # ml/s; initial flow [P], used by u0 [T]
  # systemic artery [P]
  Csat: 1.6           # [P]
  Rsat: 0.05          # [P]
  Lsat: 0.0017        # [P]
  pt0sat: 100.0       # [P]
  qt0sat: 0.0         # [P]
  Rsar: 0.5           # systemic arteriole [P]
  Rscp: 0.52          # systemic capillary [P]
  # systemic vein [P]
  Csvn: 20.5          # [P]
  Rsvn: 0.075         # [P]
  pt0svn: 0.0         # [P]
  # pulmonary aortic sinus [P]
  Cpas: 0.18          # [P]
  Rpas: 0.002         # [P]
  Lpas: 5.2e-5        # [P]
  pt0pas: 30.0        # [P]
  qt0pas: 0.0         # [P]
  # pulmonary artery [P]
  Cpat: 3.8           # [P]
  Rpat: 0.01          # [P]
  Lpat: 0.0017        # [P]
  pt0pat: 30.0        # [P]
  qt0pat: 0.0         # [P]
  Rpar: 0.05          # pulmonary arteriole [P]
  Rpcp: 0.25          # pulmonary capillary [P]
  # pulmonary vein [P]
  Cpvn: 20.5          # [P]
  Rpvn: 0.006         # [P] (its comment: the paper's value, kept)
  pt0pvn: 0.0         # [P]
  # initial chamber volumes [P] (LV_Vt0 ...), used by u0 [T]
  LV_Vt0: 500.0       # ml [P]
  RV_Vt0: 500.0       # ml [P]
  LA_Vt0: 20.0        # ml [P]
  RA_Vt0: 20.0        # ml [P]

subcircuits:
  shi_chamber:
    description: >
      ShiChamber [S]: p = (V - V0)*E(t) + p0 with Shi's double cosine,
      E = Emin + (Emax - Emin)*Ep(ti), ti = rem(t + (1 - Eshift)*tau, tau);
      Ep = (1 - cos(pi*ti/tes))/2 up to tes, (1 + cos(pi*(ti - tes)/(tep - tes)))/2 up to tep, 0 after.
    ports: [p]
    parameters: {V0: 0.0, p0: 0.0, Emin: 0.1, Emax: 1.0, tau: 1.0, tes: 0.3, tep: 0.45, Eshift: 0.0, v0: 100.0}
    signals:
      ti: "(t + (1 - Eshift)*tau) % tau"
      Ep: "where(ti <= tes, (1 - cos(ti/tes*pi))/2, where(ti <= tep, (1 + cos((ti - tes)/(tep - tes)*pi))/2, 0))"
    elements:
      V: {type: chamber, nodes: [p, ground], E: "Emin + (Emax - Emin)*Ep", V0: V0, U: p0, v0: v0}
  crl:
    description: CRL [S], a compliance at the inlet, then a resistance and an inertance in series.
    ports: [inlet, outlet]
    parameters: {C: 1.0, R: 1.0, L: 1.0, p0: 0.0, q0: 0.0}
    elements:
      C: {type: capacitor, nodes: [inlet, ground], C: C, p0: p0}
      R: {type: resistor, nodes: [inlet, rl], R: R}
      L: {type: inductor, nodes: [rl, outlet], L: L, q0: q0}
  cr:
    description: CR [S], a compliance at the inlet, then a resistance.
    ports: [inlet, outlet]
    parameters: {C: 1.0, R: 1.0, p0: 0.0}
    elements:
      C: {type: capacitor, nodes: [inlet, ground], C: C, p0: p0}
      R: {type: resistor, nodes: [inlet, outlet], R: R}

elements:
  # chambers [T]: LV, RV as ShiChamber (Eshift = 0); LA as ShiChamber with atrial timing;
  # RA as ShiAtrium (the same law [S])
  LV: {type: shi_chamber, nodes: [lv], parameters: {V0: v0_lv, p0: p0_lv, Emin: Emin_lv, Emax: Emax_lv, tau: tau, tes: tes_lv, tep: ted_lv, Eshift: 0, v0: LV_Vt0}}
  RV: {type: shi_chamber, nodes: [rv], parameters: {V0: v0_rv, p0: p0_rv, Emin: Emin_rv, Emax: Emax_rv, tau: tau, tes: tes_rv, tep: ted_rv, Eshift: 0, v0: RV_Vt0}}
  LA: {type: shi_chamber, nodes: [la], parameters: {V0: v0_la, p0: p0_la, Emin: Emin_la, Emax: Emax_la, tau: tau, tes: tpww_la/2, tep: tpww_la, Eshift: tpwb_la, v0: LA_Vt0}}
  RA: {type: shi_chamber, nodes: [ra], parameters: {V0: v0_ra, p0: p0_ra, Emin: Emin_ra, Emax: Emax_ra, tau: tau, tes: tpww_ra/2, tep: tpww_ra, Eshift: tpwb_ra, v0: RA_Vt0}}
  # orifice valves [S] (OrificeValve), in the order of [T]'s connect list
  AV: {type: resistor, nodes: [lv, sas], Q: "CQ_AV*sqrt(max(P(lv) - P(sas), 0))"}
  TV: {type: resistor, nodes: [ra, rv], Q: "CQ_TV*sqrt(max(P(ra) - P(rv), 0))"}
  PV: {type: resistor, nodes: [rv, pas], Q: "CQ_PV*sqrt(max(P(rv) - P(pas), 0))"}
  MV: {type: resistor, nodes: [la, lv], Q: "CQ_MV*sqrt(max(P(la) - P(lv), 0))"}
  # systemic loop [T]: SAS, SAT (CRL), SAR, SCP (resistors), SVN (CR)
  SAS: {type: crl, nodes: [sas, sat], parameters: {C: Csas, R: Rsas, L: Lsas, p0: pt0sas, q0: qt0sas}}
  SAT: {type: crl, nodes: [sat, sar], parameters: {C: Csat, R: Rsat, L: Lsat, p0: pt0sat, q0: qt0sat}}
  SAR: {type: resistor, nodes: [sar, scp], R: Rsar}
  SCP: {type: resistor, nodes: [scp, svn], R: Rscp}
  SVN: {type: cr, nodes: [svn, ra], parameters: {C: Csvn, R: Rsvn, p0: pt0svn}}
  # pulmonary loop [T]: PAS, PAT (CRL), PAR, PCP (resistors), PVN (CR)
  PAS: {type: crl, nodes: [pas, pat], parameters: {C: Cpas, R: Rpas, L: Lpas, p0: pt0pas, q0: qt0pas}}
  PAT: {type: crl, nodes: [pat, par], parameters: {C: Cpat, R: Rpat, L: Lpat, p0: pt0pat, q0: qt0pat}}
  PAR: {type: resistor, nodes: [par, pcp], R: Rpar}
  PCP: {type: resistor, nodes: [pcp, pvn], R: Rpcp}
  PVN: {type: cr, nodes: [pvn, la], parameters: {C: Cpvn, R: Rpvn, p0: pt0pvn}}
