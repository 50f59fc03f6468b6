"""Hand-written Eye2Heart model: the benchmark yardstick and an independent check.

This is the model of ``docs/eye2heart-model.md`` (23 ODEs: 15 capacitor pressures, 2
ventricular volumes, 6 inductor flows) written the way a modeller would write it by hand:
a plain right-hand side on Python floats, with no netlist and no symbolic step. It depends
on numpy and scipy only, so it can be imported by file path from a benchmark or a test.

Conventions (binding, from docs/eye2heart-model.md §2):

* a capacitor state is the pressure ACROSS it, P(a) - P(b).  C_cra1 and C_crv2 sit between
  their node and ``rltp`` (held at RLTp); C_art and C_ven between their node and ``iop``
  (held at IOP); all other capacitors go to ground.  So state ``C_art`` is P(art) - IOP.
* a chamber state is its volume, an inductor state its flow (from -> to).
* units: mmHg, ml, ml/s, s.

API: STATE_NAMES, IDX, CAPACITOR_NODES, default_params(), H1_OVERRIDES, REFERENCE,
resolve_params(), period(), initial_state(), make_rhs(), activation(), algebraic(),
stressed_volume(), run(), beat_starts(), beat_change(), integrate_beat(), metrics().
Run as a script for the 60-beat LSODA benchmark and a comparison with docs/eye2heart-model.md §7.
"""

import math
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

STATE_NAMES = (
    # capacitors: pressure across (mmHg)
    "C_aorta", "C_body", "C_vc", "C_pa", "C_lungs", "C_pv",
    "C_a2e", "C_eye", "C_crain", "C_cra1", "C_art", "C_ven", "C_crv2", "C_crvout", "C_e2v",
    # chambers: volume (ml)
    "LV", "RV",
    # inductors: flow (ml/s)
    "L_aorta", "L_body", "L_lungs", "L_pv", "L_a2e", "L_e2v",
)
IDX = {name: i for i, name in enumerate(STATE_NAMES)}

# Node each capacitor sits on, and the node it is referenced to.
CAPACITOR_NODES = {
    "C_aorta": ("aorta", "ground"), "C_body": ("body", "ground"), "C_vc": ("vc", "ground"),
    "C_pa": ("pa", "ground"), "C_lungs": ("lungs", "ground"), "C_pv": ("pv", "ground"),
    "C_a2e": ("a2e1", "ground"), "C_eye": ("eye", "ground"), "C_crain": ("crain", "ground"),
    "C_cra1": ("cra1", "rltp"), "C_art": ("art", "iop"), "C_ven": ("ven", "iop"),
    "C_crv2": ("crv2", "rltp"), "C_crvout": ("crvout", "ground"), "C_e2v": ("e2v2", "ground"),
}


def default_params():
    """Every parameter of the baseline model: paper Table 2 with the fixes of
    docs/eye2heart-model.md §4."""
    return {
        # Systemic and pulmonary circulation (Avanzolini 1988)
        "R_aorta1": 3.751e-3,   # aortic valve resistance
        "R_aorta2": 6.93e-2,    # docs/eye2heart-model.md §4: the paper's text mislabels it R_body
        "R_body": 1.0,
        "R_vc": 3.751e-3,       # tricuspid valve resistance
        "R_pa": 3.751e-3,       # pulmonary valve resistance
        "R_lungs1": 3.376e-2,
        "R_lungs2": 0.1013,
        "R_pv": 3.751e-3,       # mitral valve resistance
        "C_aorta": 0.22, "C_body": 1.46, "C_vc": 20.0,
        "C_pa": 9.0e-2, "C_lungs": 2.67, "C_pv": 46.7,
        "L_aorta": 8.25e-4, "L_body": 3.6e-3, "L_lungs": 7.5e-4, "L_pv": 3.08e-3,
        # Heart
        # docs/eye2heart-model.md §4: 8.0e-3 as printed, not Avanzolini's 8.0e-2
        "R_LV": 8.0e-3,
        "R_RV": 1.75e-2,
        "U_L0": 50.0, "E_LD": 0.1, "E_LS": 1.375,
        "U_R0": 24.0, "E_RD": 3.0e-2, "E_RS": 0.3288,
        "HR": 75.0,
        # Ocular circulation (Guidoboni 2014)
        "IOP": 15.0,
        "RLTp": 7.0,
        "P_LC": 7.0,            # lamina pressure; follows RLTp unless set (see resolve_params)
        "R_cra1a": 2.68e4, "R_cra1b": 4.3e3,
        "R_art1": 6.0e3, "R_art2": 6.0e3,
        "R_cap1": 5.68e3, "R_cap2": 5.68e3,
        "R_crv2a": 1.35e3, "R_crv2b": 22.09e3,
        # tube laws (docs/eye2heart-model.md §3); k0 is a conductance, ml/(mmHg s)
        "k0_cra2a": 0.005115, "k0_cra2b": 0.001023, "Kp_cra": 23.0894, "Kl_cra": 58.223,
        "k0_ven": 2.8025e-4, "Kp_ven": 0.0543, "Kl_ven": 1200.0,
        "k0_crv1a": 0.00324, "k0_crv1b": 0.0162, "Kp_crv": 0.358774, "Kl_crv": 1484.25,
        "C_cra1": 7.22e-7, "C_art": 7.53e-7, "C_ven": 1.67e-5, "C_crv2": 1.07e-5,
        # Cardiovascular-ocular connection (Eye2Heart)
        "R_a2e1": 55.062, "R_a2e2": 55.062,
        "R_crain1": 5254.828, "R_crain2": 5254.828,
        "R_crvout1": 16331.607, "R_crvout2": 16331.607,
        "R_e2v1": 4.599, "R_e2v2": 4.599,
        "R_eye1": 268.777, "R_eye2": 268.777,
        "C_a2e": 1.66125e-5, "C_crain": 1.72e-5, "C_eye": 3.6125e-6,
        "C_crvout": 1.6125e-4, "C_e2v": 6.58e-8,
        "L_a2e": 0.0343, "L_e2v": 0.0042,
    }


# docs/eye2heart-model.md §8: a fit of the venous-outflow resistances (same R_crvout total),
# not a source.
H1_OVERRIDES = {"R_crv2b": 1.35e3, "R_crvout1": 8165.8035, "R_crvout2": 8165.8035}

# Table 1 absolute values (V_LV, V_RV unrounded, docs/eye2heart-model.md §4).
_INITIAL_ABSOLUTE = {
    "C_aorta": 90.1, "C_body": 70.5, "C_vc": 3.32, "C_pa": 13.4, "C_lungs": 13.3, "C_pv": 11.2,
    "C_a2e": 80.25, "C_eye": 65.5, "C_crain": 70.2, "C_cra1": 43.5, "C_art": 35.5,
    "C_ven": 21.8, "C_crv2": 18.9, "C_crvout": 8.57, "C_e2v": 4.52,
    "LV": 112.76, "RV": 105.52,
    "L_aorta": 8.89, "L_body": 67.3, "L_lungs": 0.78, "L_pv": 23.8,
    "L_a2e": 0.15, "L_e2v": 0.15,
}

# docs/eye2heart-model.md §7 (baseline, periodic steady state).
REFERENCE = {
    "SP": 126.51, "DP": 72.14, "EDV": 109.23, "ESV": 43.09, "SV": 66.15, "CO": 4.961,
    "EF": 60.56, "P_ra": 3.887, "CRA_mean": 34.78, "CRA_peak": 49.56, "CRA_min": 22.60,
    "P_cra1": 55.68, "P_art": 49.10, "P_ven": 38.43, "P_crv2": 36.86,
    "CRV_mean": 34.78, "RV_EDV": 113.75, "RV_ESV": 47.60, "RV_SV": 66.15,
    "E_es": 1.354, "E_a": 1.571,
}


def resolve_params(params=None):
    """Full parameter dict: defaults updated with `params` (which may be partial).

    P_LC defaults to RLTp: if `params` sets RLTp but not P_LC (or sets P_LC to None), the
    lamina pressure follows RLTp, as docs/eye2heart-model.md §3 says.
    """
    p = default_params()
    if params:
        p.update(params)
        if params.get("P_LC") is None:
            p["P_LC"] = p["RLTp"]
    return p


def period(params):
    """(Tc, Ts): beat period and systole duration."""
    Tc = 60.0 / params["HR"]
    return Tc, 0.16 + 0.3 * Tc


def initial_state(params=None):
    """Table 1 initial state; capacitors on iop/rltp start at absolute value minus the source."""
    p = resolve_params(params)
    y0 = np.array([_INITIAL_ABSOLUTE[n] for n in STATE_NAMES], dtype=float)
    for name in ("C_cra1", "C_crv2"):
        y0[IDX[name]] -= p["RLTp"]
    for name in ("C_art", "C_ven"):
        y0[IDX[name]] -= p["IOP"]
    return y0


def make_rhs(params=None):
    """Return f(t, y) -> dy/dt for solve_ivp, with every constant folded in beforehand."""
    p = resolve_params(params)
    Tc, Ts = period(p)
    two_pi_over_Ts = 2.0 * math.pi / Ts
    IOP, RLTp, P_LC = p["IOP"], p["RLTp"], p["P_LC"]

    E_LD, E_LS, U_L0 = p["E_LD"], p["E_LS"], p["U_L0"]
    E_RD, E_RS, U_R0 = p["E_RD"], p["E_RS"], p["U_R0"]
    # ideal valves: series resistances of each open path
    R_mv = p["R_pv"]
    R_av = p["R_LV"] + p["R_aorta1"]
    R_tv = p["R_vc"]
    R_pvv = p["R_RV"] + p["R_pa"]

    iC = {k: 1.0 / p[k] for k in CAPACITOR_NODES}
    iC_aorta, iC_body, iC_vc, iC_pa, iC_lungs, iC_pv = (
        iC["C_aorta"], iC["C_body"], iC["C_vc"], iC["C_pa"], iC["C_lungs"], iC["C_pv"])
    iC_a2e, iC_eye, iC_crain, iC_cra1, iC_art, iC_ven, iC_crv2, iC_crvout, iC_e2v = (
        iC["C_a2e"], iC["C_eye"], iC["C_crain"], iC["C_cra1"], iC["C_art"], iC["C_ven"],
        iC["C_crv2"], iC["C_crvout"], iC["C_e2v"])
    iL_aorta, iL_body, iL_lungs, iL_pv, iL_a2e, iL_e2v = (
        1.0 / p["L_aorta"], 1.0 / p["L_body"], 1.0 / p["L_lungs"], 1.0 / p["L_pv"],
        1.0 / p["L_a2e"], 1.0 / p["L_e2v"])
    R_aorta2, R_body, R_lungs1, R_lungs2 = p["R_aorta2"], p["R_body"], p["R_lungs1"], p["R_lungs2"]
    R_a2e1, R_e2v2 = p["R_a2e1"], p["R_e2v2"]

    # compliance-free node a2e2 (from a2e1 via R_a2e2; to eye via R_eye1, to crain via R_crain1)
    G_a2e2, G_eye1, G_crain1 = 1.0 / p["R_a2e2"], 1.0 / p["R_eye1"], 1.0 / p["R_crain1"]
    iG_a2e2_node = 1.0 / (G_a2e2 + G_eye1 + G_crain1)
    # compliance-free node e2v1 (from eye via R_eye2, from crvout via R_crvout2; to e2v2 via R_e2v1)
    G_eye2, G_crvout2, G_e2v1 = 1.0 / p["R_eye2"], 1.0 / p["R_crvout2"], 1.0 / p["R_e2v1"]
    iG_e2v1_node = 1.0 / (G_eye2 + G_crvout2 + G_e2v1)

    # constant parts of the retinal series chains
    R_crain_cra1 = p["R_crain2"] + p["R_cra1a"]            # crain -> cra1
    R_cra1_art_0 = p["R_cra1b"] + p["R_art1"]              # cra1 -> art, + R_cra2a + R_cra2b
    R_art_ven_0 = p["R_art2"] + p["R_cap1"] + p["R_cap2"]  # art -> ven, + R_ven1
    R_ven_crv2_0 = p["R_crv2a"]                            # ven -> crv2, + R_ven2+R_crv1a+R_crv1b
    G_crv2_crvout = 1.0 / (p["R_crv2b"] + p["R_crvout1"])  # crv2 -> crvout

    # tube laws: R = (1/k0) * (1 + dp/(Kp*Kl))^-4, Starling veins (1 - dp/Kp)^(4/3) for dp < 0
    iK_cra = 1.0 / (p["Kp_cra"] * p["Kl_cra"])
    iK_ven, iKp_ven = 1.0 / (p["Kp_ven"] * p["Kl_ven"]), 1.0 / p["Kp_ven"]
    iK_crv, iKp_crv = 1.0 / (p["Kp_crv"] * p["Kl_crv"]), 1.0 / p["Kp_crv"]
    r_cra2a, r_cra2b = 1.0 / p["k0_cra2a"], 1.0 / p["k0_cra2b"]
    r_ven = 1.0 / p["k0_ven"]
    r_crv1a, r_crv1b = 1.0 / p["k0_crv1a"], 1.0 / p["k0_crv1b"]
    # transmural offsets: the state is P - reference, the law needs P - (IOP or P_LC)
    off_cra1_LC = RLTp - P_LC       # P(cra1) - P_LC  = x_cra1 + RLTp - P_LC
    off_crv2_IOP = RLTp - IOP       # P(crv2) - IOP   = x_crv2 + RLTp - IOP
    off_crv2_LC = RLTp - P_LC       # P(crv2) - P_LC  = x_crv2 + RLTp - P_LC
    # C_art and C_ven are referenced to iop, so their states are already P - IOP.

    cos = math.cos

    def rhs(t, y):
        (P_ao, P_body, P_vc, P_pa, P_lungs, P_pv, P_a2e1, P_eye, P_crain, x_cra1, x_art, x_ven,
         x_crv2, P_crvout, P_e2v2, V_lv, V_rv,
         Q_aorta, Q_body, Q_lungs, Q_pv, Q_a2e, Q_e2v) = y.tolist()

        tm = t % Tc
        phi = 0.5 * (1.0 - cos(two_pi_over_Ts * tm)) if tm < Ts else 0.0
        P_lv = (E_LD + E_LS * phi) * V_lv + U_L0 * phi
        P_rv = (E_RD + E_RS * phi) * V_rv + U_R0 * phi

        dp = P_pv - P_lv
        Q_mv = dp / R_mv if dp > 0.0 else 0.0
        dp = P_lv - P_ao
        Q_av = dp / R_av if dp > 0.0 else 0.0
        dp = P_vc - P_rv
        Q_tv = dp / R_tv if dp > 0.0 else 0.0
        dp = P_rv - P_pa
        Q_pvv = dp / R_pvv if dp > 0.0 else 0.0

        # absolute retinal pressures
        P_cra1 = x_cra1 + RLTp
        P_art = x_art + IOP
        P_ven = x_ven + IOP
        P_crv2 = x_crv2 + RLTp

        # algebraic nodes by KCL
        P_a2e2 = (G_a2e2 * P_a2e1 + G_eye1 * P_eye + G_crain1 * P_crain) * iG_a2e2_node
        P_e2v1 = (G_eye2 * P_eye + G_crvout2 * P_crvout + G_e2v1 * P_e2v2) * iG_e2v1_node

        # tube-law resistances
        u = 1.0 + (x_cra1 + off_cra1_LC) * iK_cra
        R_cra2a = r_cra2a / (u * u * u * u)
        u = 1.0 + x_art * iK_cra
        R_cra2b = r_cra2b / (u * u * u * u)
        if x_ven >= 0.0:
            u = 1.0 + x_ven * iK_ven
            R_v = r_ven / (u * u * u * u)
        else:
            R_v = r_ven * (1.0 - x_ven * iKp_ven) ** (4.0 / 3.0)
        dp = x_crv2 + off_crv2_IOP
        if dp >= 0.0:
            u = 1.0 + dp * iK_crv
            R_crv1a = r_crv1a / (u * u * u * u)
        else:
            R_crv1a = r_crv1a * (1.0 - dp * iKp_crv) ** (4.0 / 3.0)
        dp = x_crv2 + off_crv2_LC
        if dp >= 0.0:
            u = 1.0 + dp * iK_crv
            R_crv1b = r_crv1b / (u * u * u * u)
        else:
            R_crv1b = r_crv1b * (1.0 - dp * iKp_crv) ** (4.0 / 3.0)

        # flows along the eye branch
        Q_a2e2 = (P_a2e1 - P_a2e2) * G_a2e2
        Q_eye1 = (P_a2e2 - P_eye) * G_eye1
        Q_eye2 = (P_eye - P_e2v1) * G_eye2
        Q_crain1 = (P_a2e2 - P_crain) * G_crain1
        Q_cra = (P_crain - P_cra1) / R_crain_cra1
        Q_cra_art = (P_cra1 - P_art) / (R_cra1_art_0 + R_cra2a + R_cra2b)
        Q_art_ven = (P_art - P_ven) / (R_art_ven_0 + R_v)           # ... + R_ven1
        Q_ven_crv2 = (P_ven - P_crv2) / (R_v + R_crv1a + R_crv1b + R_ven_crv2_0)  # R_ven2 + ...
        Q_crv = (P_crv2 - P_crvout) * G_crv2_crvout
        Q_crvout2 = (P_crvout - P_e2v1) * G_crvout2
        Q_e2v1 = (P_e2v1 - P_e2v2) * G_e2v1

        return np.array((
            (Q_av - Q_aorta - Q_a2e) * iC_aorta,
            (Q_aorta - Q_body) * iC_body,
            (Q_body + Q_e2v - Q_tv) * iC_vc,
            (Q_pvv - Q_lungs) * iC_pa,
            (Q_lungs - Q_pv) * iC_lungs,
            (Q_pv - Q_mv) * iC_pv,
            (Q_a2e - Q_a2e2) * iC_a2e,
            (Q_eye1 - Q_eye2) * iC_eye,
            (Q_crain1 - Q_cra) * iC_crain,
            (Q_cra - Q_cra_art) * iC_cra1,
            (Q_cra_art - Q_art_ven) * iC_art,
            (Q_art_ven - Q_ven_crv2) * iC_ven,
            (Q_ven_crv2 - Q_crv) * iC_crv2,
            (Q_crv - Q_crvout2) * iC_crvout,
            (Q_e2v1 - Q_e2v) * iC_e2v,
            Q_mv - Q_av,
            Q_tv - Q_pvv,
            (P_ao - P_body - R_aorta2 * Q_aorta) * iL_aorta,
            (P_body - P_vc - R_body * Q_body) * iL_body,
            (P_pa - P_lungs - R_lungs1 * Q_lungs) * iL_lungs,
            (P_lungs - P_pv - R_lungs2 * Q_pv) * iL_pv,
            (P_ao - P_a2e1 - R_a2e1 * Q_a2e) * iL_a2e,
            (P_e2v2 - P_vc - R_e2v2 * Q_e2v) * iL_e2v,
        ))

    return rhs


# ---------------------------------------------------------------------------------------------
# Algebraic quantities (vectorised, independent of make_rhs so that the two check each other)

def activation(t, params):
    """phi(t): 0.5(1 - cos(2 pi tm/Ts)) during systole (tm = t mod Tc < Ts), else 0."""
    Tc, Ts = period(params)
    tm = np.mod(t, Tc)
    return np.where(tm < Ts, 0.5 * (1.0 - np.cos(2.0 * np.pi * tm / Ts)), 0.0)


def _laplace(k0, Kp, Kl, dp):
    return (1.0 / k0) * (1.0 + dp / (Kp * Kl)) ** -4


def _starling(k0, Kp, Kl, dp):
    # np.where evaluates both branches: clip so neither raises warnings on the unused side
    pos = (1.0 / k0) * (1.0 + np.maximum(dp, 0.0) / (Kp * Kl)) ** -4
    neg = (1.0 / k0) * (1.0 - np.minimum(dp, 0.0) / Kp) ** (4.0 / 3.0)
    return np.where(dp >= 0.0, pos, neg)


def algebraic(t, y, params=None):
    """Node pressures (``P_<node>``, absolute), element flows (``Q_<element>``), tube-law
    resistances, activation and elastances at time(s) t for state(s) y.

    y has shape (23,) or (23, N) with t scalar or shape (N,).  Flow of an element runs from
    its first node to its second as listed in docs/eye2heart-model.md §2; elements in series share
    one flow (e.g. Q_R_cra1a == Q_R_crain2).
    """
    p = resolve_params(params)
    y = np.asarray(y, dtype=float)
    t = np.asarray(t, dtype=float)
    s = {n: y[i] for i, n in enumerate(STATE_NAMES)}
    IOP, RLTp, P_LC = p["IOP"], p["RLTp"], p["P_LC"]

    phi = activation(t, p)
    E_L = p["E_LD"] + p["E_LS"] * phi
    E_R = p["E_RD"] + p["E_RS"] * phi
    P = {"ground": 0.0 * phi, "iop": IOP + 0.0 * phi, "rltp": RLTp + 0.0 * phi}
    P["lv"] = E_L * s["LV"] + p["U_L0"] * phi
    P["rv"] = E_R * s["RV"] + p["U_R0"] * phi
    for cap, (node, ref) in CAPACITOR_NODES.items():
        P[node] = s[cap] + P[ref]

    # compliance-free nodes by KCL
    g1, g2, g3 = 1 / p["R_a2e2"], 1 / p["R_eye1"], 1 / p["R_crain1"]
    P["a2e2"] = (g1 * P["a2e1"] + g2 * P["eye"] + g3 * P["crain"]) / (g1 + g2 + g3)
    g1, g2, g3 = 1 / p["R_eye2"], 1 / p["R_crvout2"], 1 / p["R_e2v1"]
    P["e2v1"] = (g1 * P["eye"] + g2 * P["crvout"] + g3 * P["e2v2"]) / (g1 + g2 + g3)

    R = {
        "R_cra2a": _laplace(p["k0_cra2a"], p["Kp_cra"], p["Kl_cra"], P["cra1"] - P_LC),
        "R_cra2b": _laplace(p["k0_cra2b"], p["Kp_cra"], p["Kl_cra"], P["art"] - IOP),
        "R_ven1": _starling(p["k0_ven"], p["Kp_ven"], p["Kl_ven"], P["ven"] - IOP),
        "R_crv1a": _starling(p["k0_crv1a"], p["Kp_crv"], p["Kl_crv"], P["crv2"] - IOP),
        "R_crv1b": _starling(p["k0_crv1b"], p["Kp_crv"], p["Kl_crv"], P["crv2"] - P_LC),
    }
    R["R_ven2"] = R["R_ven1"]

    def valve(up, down, r):
        dp = P[up] - P[down]
        return np.where(dp > 0.0, dp / r, 0.0)

    Q = {
        "mitral_valve": valve("pv", "lv", p["R_pv"]),
        "aortic_valve": valve("lv", "aorta", p["R_LV"] + p["R_aorta1"]),
        "tricuspid_valve": valve("vc", "rv", p["R_vc"]),
        "pulmonary_valve": valve("rv", "pa", p["R_RV"] + p["R_pa"]),
        "R_a2e2": (P["a2e1"] - P["a2e2"]) / p["R_a2e2"],
        "R_eye1": (P["a2e2"] - P["eye"]) / p["R_eye1"],
        "R_eye2": (P["eye"] - P["e2v1"]) / p["R_eye2"],
        "R_crain1": (P["a2e2"] - P["crain"]) / p["R_crain1"],
        "R_cra1a": (P["crain"] - P["cra1"]) / (p["R_crain2"] + p["R_cra1a"]),
        "R_cra1b": (P["cra1"] - P["art"])
        / (p["R_cra1b"] + R["R_cra2a"] + R["R_cra2b"] + p["R_art1"]),
        "R_art2": (P["art"] - P["ven"]) / (p["R_art2"] + p["R_cap1"] + p["R_cap2"] + R["R_ven1"]),
        "R_ven2": (P["ven"] - P["crv2"])
        / (R["R_ven2"] + R["R_crv1a"] + R["R_crv1b"] + p["R_crv2a"]),
        "R_crv2b": (P["crv2"] - P["crvout"]) / (p["R_crv2b"] + p["R_crvout1"]),
        "R_crvout2": (P["crvout"] - P["e2v1"]) / p["R_crvout2"],
        "R_e2v1": (P["e2v1"] - P["e2v2"]) / p["R_e2v1"],
    }
    Q["R_LV"] = Q["aortic_valve"]
    Q["R_RV"] = Q["pulmonary_valve"]
    Q["R_crain2"] = Q["R_cra1a"]
    for a, b in (("R_cra2a", "R_cra1b"), ("R_cra2b", "R_cra1b"), ("R_art1", "R_cra1b"),
                 ("R_cap1", "R_art2"), ("R_cap2", "R_art2"), ("R_ven1", "R_art2"),
                 ("R_crv1a", "R_ven2"), ("R_crv1b", "R_ven2"), ("R_crv2a", "R_ven2"),
                 ("R_crvout1", "R_crv2b")):
        Q[a] = Q[b]
    for ind, res in (("L_aorta", "R_aorta2"), ("L_body", "R_body"), ("L_lungs", "R_lungs1"),
                     ("L_pv", "R_lungs2"), ("L_a2e", "R_a2e1"), ("L_e2v", "R_e2v2")):
        Q[ind] = Q[res] = s[ind]

    out = {"phi": phi, "E_LV": E_L, "E_RV": E_R}
    out.update({"P_" + k: v for k, v in P.items()})
    out.update({"Q_" + k: v for k, v in Q.items()})
    out.update(R)
    return out


def stressed_volume(y, params=None):
    """Sum of C * (pressure across) + V_LV + V_RV: conserved by the closed loop."""
    p = resolve_params(params)
    y = np.asarray(y, dtype=float)
    total = y[IDX["LV"]] + y[IDX["RV"]]
    for cap in CAPACITOR_NODES:
        total = total + p[cap] * y[IDX[cap]]
    return total


# ---------------------------------------------------------------------------------------------
# Running

def run(params=None, beats=60, rtol=1e-8, atol=1e-8, method="LSODA", y0=None,
        dense_output=True, **solver_options):
    """Integrate `beats` beats from the initial state (or y0); returns the solve_ivp result."""
    p = resolve_params(params)
    Tc, _ = period(p)
    if y0 is None:
        y0 = initial_state(p)
    return solve_ivp(make_rhs(p), (0.0, beats * Tc), y0, method=method, rtol=rtol, atol=atol,
                     dense_output=dense_output, **solver_options)


def beat_starts(sol, params=None):
    """States at t = k*Tc, k = 0..n, from a dense solution; shape (n+1, 23)."""
    Tc, _ = period(resolve_params(params))
    n = int(math.floor(sol.t[-1] / Tc + 1e-9))
    return np.array([sol.sol(min(k * Tc, sol.t[-1])) for k in range(n + 1)])


def beat_change(y_prev, y_next):
    """Relative change of the state from one beat start to the next: the largest
    |y_next - y_prev| / |y_next| over the states (the slowest is C_crvout).

    Note: docs/eye2heart-model.md §6's figures (9e-4 after 20 beats, 1.6e-6 after 40) match the
    relative distance from the periodic state instead; this one-beat change is about 3.7x
    smaller (2.5e-4, 4.3e-7), the per-beat contraction being about 0.73.
    """
    y_prev, y_next = np.asarray(y_prev), np.asarray(y_next)
    return float(np.max(np.abs(y_next - y_prev) / np.abs(y_next)))


def _valve_events(p):
    """Event functions: pressure drop across each valve (positive = open)."""
    Tc, Ts = period(p)
    E_LD, E_LS, U_L0 = p["E_LD"], p["E_LS"], p["U_L0"]
    E_RD, E_RS, U_R0 = p["E_RD"], p["E_RS"], p["U_R0"]
    iao, ipv, ivc, ipa = IDX["C_aorta"], IDX["C_pv"], IDX["C_vc"], IDX["C_pa"]
    ilv, irv = IDX["LV"], IDX["RV"]

    def phi(t):
        tm = t % Tc
        return 0.5 * (1.0 - math.cos(2.0 * math.pi * tm / Ts)) if tm < Ts else 0.0

    def p_lv(t, y):
        f = phi(t)
        return (E_LD + E_LS * f) * y[ilv] + U_L0 * f

    def p_rv(t, y):
        f = phi(t)
        return (E_RD + E_RS * f) * y[irv] + U_R0 * f

    events = {
        "mitral_valve": lambda t, y: y[ipv] - p_lv(t, y),
        "aortic_valve": lambda t, y: p_lv(t, y) - y[iao],
        "tricuspid_valve": lambda t, y: y[ivc] - p_rv(t, y),
        "pulmonary_valve": lambda t, y: p_rv(t, y) - y[ipa],
    }
    return events


def _last_beat_start(sol, Tc):
    """State at the start of the last whole beat held by a solve_ivp result."""
    n = int(math.floor(sol.t[-1] / Tc + 1e-9))
    if n < 1:
        raise ValueError("the solution holds no whole beat")
    t0 = (n - 1) * Tc
    if sol.sol is not None:
        return sol.sol(t0)
    hit = np.flatnonzero(np.abs(sol.t - t0) <= 1e-9 * max(1.0, t0))
    if hit.size == 0:
        raise ValueError("need dense_output=True or t_eval containing the last beat start")
    return sol.y[:, hit[-1]]


def integrate_beat(y0, params=None, rtol=1e-10, atol=1e-10):
    """Integrate one beat [0, Tc] from the beat-start state y0, finely, for metrics.

    The 23 state integrals are appended (so means of anything linear in the state are
    exact), valve openings and closings are located as events, and Radau (stiff, with a
    dense output that behaves near the valve kinks) is held to a short max_step.
    Returns (solve_ivp result, event names in the order of result.t_events).
    """
    p = resolve_params(params)
    Tc, _ = period(p)
    f = make_rhs(p)
    n = len(STATE_NAMES)

    def rhs_aug(t, z):
        return np.concatenate((f(t, z[:n]), z[:n]))

    ev = _valve_events(p)
    funs = [lambda t, z, g=g: g(t, z[:n]) for g in ev.values()]
    z0 = np.concatenate((np.asarray(y0, dtype=float), np.zeros(n)))
    beat = solve_ivp(rhs_aug, (0.0, Tc), z0, method="Radau", rtol=rtol, atol=atol,
                     dense_output=True, events=funs, max_step=Tc / 200)
    if beat.status != 0:
        raise RuntimeError(beat.message)
    return beat, list(ev)


def metrics(sol_or_state, params=None, rtol=1e-10, atol=1e-10, sample_dt=1e-4):
    """docs/eye2heart-model.md §6 metrics over ONE beat.

    `sol_or_state` is either a solve_ivp result (its last whole beat is used; it needs
    dense_output or the beat start among its t_eval) or the state at a beat start.  Since
    the forcing is Tc-periodic with systole starting at t = 0, the beat is re-integrated on
    [0, Tc] (see integrate_beat).  Extremes come from samples every `sample_dt` plus the
    valve event instants, refined on the dense interpolant; means over [t0, t0 + Tc) are
    exact integrals.  Pressures are absolute, flows in ul/min, volumes ml, CO l/min.
    """
    p = resolve_params(params)
    Tc, _ = period(p)
    if hasattr(sol_or_state, "t"):
        y0 = _last_beat_start(sol_or_state, Tc)
    else:
        y0 = np.asarray(sol_or_state, dtype=float)
    n = len(STATE_NAMES)
    beat, names = integrate_beat(y0, p, rtol=rtol, atol=atol)
    ev = _valve_events(p)

    t_grid = np.union1d(np.arange(0.0, Tc, sample_dt), np.concatenate(beat.t_events))
    t_grid = t_grid[(t_grid >= 0.0) & (t_grid <= Tc)]
    Y = beat.sol(t_grid)[:n]
    A = algebraic(t_grid, Y, p)
    A.update({"V_" + k: Y[IDX[k]] for k in ("LV", "RV")})

    def at(t):
        a = algebraic(t, beat.sol(t)[:n], p)
        a.update({"V_" + k: beat.sol(t)[IDX[k]] for k in ("LV", "RV")})
        return a

    def extreme(key, kind):
        # best sample (event instants included: kinks sit there), then a bounded search
        # on the interpolant between the neighbouring samples for a smooth extremum
        values = A[key]
        i = int(np.argmax(values) if kind == "max" else np.argmin(values))
        lo, hi = t_grid[max(i - 1, 0)], t_grid[min(i + 1, len(t_grid) - 1)]
        sgn = -1.0 if kind == "max" else 1.0
        r = minimize_scalar(lambda t: sgn * float(at(t)[key]), bounds=(lo, hi),
                            method="bounded", options={"xatol": 1e-10})
        return float(max(values[i], -r.fun) if kind == "max" else min(values[i], r.fun))

    m = {}
    for side, vol, outflow in (("", "LV", "aortic_valve"), ("RV_", "RV", "pulmonary_valve")):
        edv, esv = extreme("V_" + vol, "max"), extreme("V_" + vol, "min")
        sv = edv - esv
        m.update({side + "EDV": edv, side + "ESV": esv, side + "SV": sv,
                  side + "CO": p["HR"] * sv / 1000.0, side + "EF": 100.0 * sv / edv})
        # end of ejection: the last closing of the outflow valve in the beat
        g = ev[outflow]
        closes = [tc for tc in beat.t_events[names.index(outflow)]
                  if g(tc - 1e-7, beat.sol(tc - 1e-7)[:n]) > 0.0]
        if closes:
            a = at(closes[-1])
            m[side + "t_ee"] = float(closes[-1])
            m[side + "E_es"] = float(a["E_" + vol])
            m[side + "E_a"] = float(a["P_" + vol.lower()]) / sv
        else:
            m[side + "t_ee"] = m[side + "E_es"] = m[side + "E_a"] = float("nan")

    m["SP"], m["DP"] = extreme("P_aorta", "max"), extreme("P_aorta", "min")
    m["CRA_peak"] = extreme("Q_R_cra1a", "max") * 60000.0
    m["CRA_min"] = extreme("Q_R_cra1a", "min") * 60000.0

    # Means: every quantity below is linear in the state (pressures, CRA and CRV flows), so
    # its mean is its value at the mean state (at t = 0, where phi = 0).
    mean = algebraic(0.0, beat.y[n:, -1] / Tc, p)
    m["P_ra"] = float(mean["P_vc"])
    m["CRA_mean"] = float(mean["Q_R_cra1a"]) * 60000.0
    m["CRV_mean"] = float(mean["Q_R_crv2b"]) * 60000.0
    for node in ("aorta", "cra1", "art", "ven", "crv2", "crvout"):
        m["P_" + node] = float(mean["P_" + node])
    m["stressed_volume"] = float(stressed_volume(y0, p))
    m["beat_change"] = beat_change(y0, beat.y[:n, -1])
    return m


def _main():
    p = default_params()
    Tc, _ = period(p)
    beats = 60
    t_starts = np.arange(beats + 1) * Tc
    t_starts[-1] = beats * Tc  # exactly the end of the span
    # Timed run: the benchmark yardstick (no dense output: beat starts come from t_eval)
    t0 = time.perf_counter()
    sol = run(p, beats=beats, rtol=1e-8, atol=1e-8, method="LSODA", dense_output=False,
              t_eval=t_starts)
    elapsed = time.perf_counter() - t0
    print(f"{beats} beats, LSODA rtol 1e-8 atol 1e-8: {elapsed:.3f} s "
          f"({sol.nfev} rhs calls, {sol.njev} Jacobians, status {sol.status})")

    starts = sol.y.T
    final = starts[-1]
    print("beat k: relative change k -> k+1 (max over states), "
          "relative distance from the beat-60 state (max over states)")
    for k in (10, 20, 30, 40, 50, beats - 1):
        c = beat_change(starts[k], starts[k + 1])
        d = float(np.max(np.abs(starts[k] - final) / np.abs(final)))
        worst = STATE_NAMES[int(np.argmax(np.abs(starts[k + 1] - starts[k])
                                          / np.abs(starts[k + 1])))]
        print(f"  {k:2d}: {c:.3e} ({worst:8s})  {d:.3e}")

    vol = stressed_volume(sol.y, p)
    print(f"stressed volume at beat starts: {vol.min():.6f} .. {vol.max():.6f} ml")

    m = metrics(sol, p)
    print(f"\nlast beat [{(beats - 1) * Tc:.2f}, {beats * Tc:.2f}) s:"
          f"  metric, this, docs/eye2heart-model.md §7, relative difference")
    for key, ref in REFERENCE.items():
        print(f"  {key:9s} {m[key]:10.4f} {ref:10.4f} {(m[key] - ref) / ref:+.2e}")
    print(f"  RV_E_es {m['RV_E_es']:.4f}, RV_E_a {m['RV_E_a']:.4f}, RV_CO {m['RV_CO']:.4f}, "
          f"RV_EF {m['RV_EF']:.3f}; end of ejection LV {m['t_ee']:.5f} s, "
          f"RV {m['RV_t_ee']:.5f} s into the beat")


if __name__ == "__main__":
    _main()
