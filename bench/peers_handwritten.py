"""The peer models of circuits/peers/ written by hand, as independent implementations for
tests/test_peers.py and bench/bench_peers.py (docs/peers.md).

Each follows the laws of CirculatorySystemModels.jl's src/CirculatorySystemModels.jl and the
values of its test suite directly, as plain Python right-hand sides for scipy's solve_ivp,
without this package: so that a netlist that says something else than the peer's model shows.
"""
from __future__ import annotations

import math

import numpy as np


# The Korakianitis-Shi four-chamber model (circuits/peers/shi_four_chamber.yaml): the laws of
# the peer's ShiElastance, OrificeValve, CRL and CR with the values of its test/ShiParam.jl;
# states in the order of the columns of its reference ShiSimple.csv, compliances as volumes.
def shi_elastance(t: float, emin: float, emax: float, tes: float, tep: float,
                  shift: float) -> float:
    ti = (t + (1.0 - shift)) % 1.0                     # tau = 1 s
    if ti <= tes:
        ep = (1 - math.cos(ti / tes * math.pi)) / 2
    elif ti <= tep:
        ep = (1 + math.cos((ti - tes) / (tep - tes) * math.pi)) / 2
    else:
        ep = 0.0
    return emin + (emax - emin) * ep


def orifice(cq: float, dp: float) -> float:
    return cq * math.sqrt(dp) if dp > 0 else 0.0


def shi_rhs(t: float, y: np.ndarray) -> list[float]:
    vlv, vrv, vla, vra, vsas, qsas, vsat, qsat, vsvn, vpas, qpas, vpat, qpat, vpvn = y
    plv = (vlv - 5) * shi_elastance(t, 0.1, 2.5, 0.3, 0.45, 0) + 1
    prv = (vrv - 10) * shi_elastance(t, 0.1, 1.15, 0.3, 0.45, 0) + 1
    pla = (vla - 4) * shi_elastance(t, 0.15, 0.25, 0.045, 0.09, 0.92) + 1
    pra = (vra - 4) * shi_elastance(t, 0.15, 0.25, 0.045, 0.09, 0.92) + 1
    psas, psat, psvn = vsas / 0.08, vsat / 1.6, vsvn / 20.5
    ppas, ppat, ppvn = vpas / 0.18, vpat / 3.8, vpvn / 20.5
    qav, qmv = orifice(350, plv - psas), orifice(400, pla - plv)
    qtv, qpv = orifice(400, pra - prv), orifice(350, prv - ppas)
    qsvn, qpvn = (psvn - pra) / 0.075, (ppvn - pla) / 0.006
    return [qmv - qav, qtv - qpv, qpvn - qmv, qsvn - qtv,
            qav - qsas, (psas - 0.003 * qsas - psat) / 6.2e-5,
            qsas - qsat, (psat - (0.05 + 0.5 + 0.52) * qsat - psvn) / 0.0017,
            qsat - qsvn,
            qpv - qpas, (ppas - 0.002 * qpas - ppat) / 5.2e-5,
            qpas - qpat, (ppat - (0.01 + 0.05 + 0.25) * qpat - ppvn) / 0.0017,
            qpat - qpvn]


SHI_Y0 = [500, 500, 20, 20, 0.08 * 100, 0, 1.6 * 100, 0, 0, 0.18 * 30, 0, 3.8 * 30, 0, 0]
SHI_SCALE = np.array([1, 1, 1, 1, 0.08, 1, 1.6, 1, 20.5, 0.18, 1, 3.8, 1, 20.5])  # V -> p


class PressureForm:
    """The peer's Bjørdalsbakke equations as its test writes them, by hand: the ventricle and
    arterial compliance in pressure (inP = true: dp/dt = q E + p E'/E for the ventricle), the
    venous compliance in volume. States p_lv, p_sa, V_sv."""

    def __init__(self, p: dict[str, float]):
        self.p = p

    def elastance(self, t: float) -> tuple[float, float]:
        p = self.p
        tau, n1, n2, t1, t2 = p["tau"], p["n1"], p["n2"], p["tau1"], p["tau2"]
        ti = t % tau
        a, b = (ti / t1) ** n1, (ti / t2) ** n2
        h1, h2 = a / (1 + a), 1 / (1 + b)
        dh1 = n1 * ti ** (n1 - 1) / t1 ** n1 / (1 + a) ** 2 if ti > 0 else 0.0
        dh2 = -n2 * ti ** (n2 - 1) / t2 ** n2 / (1 + b) ** 2
        amp = (p["Emax"] - p["Emin"]) * p["kLV"]
        return amp * h1 * h2 + p["Emin"], amp * (dh1 * h2 + h1 * dh2)

    def rhs(self, t: float, y: np.ndarray) -> list[float]:
        p = self.p
        plv, psa, vsv = y
        psv = vsv / p["C_sv"]
        e, de = self.elastance(t)
        qav = max(plv - psa, 0.0) / p["Zao"]
        qmv = max(psv - plv, 0.0) / p["Rmv"]
        qs = (psa - psv) / p["R_s"]
        return [(qmv - qav) * e + plv * de / e, (qav - qs) / p["C_sa"], qs - qmv]

    def y0(self) -> list[float]:
        mcfp = self.p["MCFP"]
        return [mcfp, mcfp, self.p["C_sv"] * mcfp]

    def columns(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        e = np.array([self.elastance(ti)[0] for ti in t])
        return np.column_stack([y[0] / e, y[0], y[1], y[2] / self.p["C_sv"]])
