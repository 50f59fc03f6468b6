"""The Eye2Heart circuit as this study uses it: where its netlist is, the metrics of
docs/eye2heart-model.md §6 by the netlist's names, and the reference values of its §7.

Sources: ``docs/eye2heart-model.md`` (the corrected specification of the paper).
"""
from __future__ import annotations

from ...metrics import UL_PER_MIN, MetricSet, Quantity, Ventricle
from ...packaged import circuit

NETLIST = circuit("eye2heart.yaml")  # circuits/eye2heart.yaml, shipped with the package

CRA, CRV = "R_cra1a", "R_crv2b"  # the elements whose flows are the CRA and CRV flows

# --- the metrics (docs/eye2heart-model.md §6) ------------------------------------------------

METRICS = MetricSet(
    ventricles=(Ventricle("", "LV", "mitral_valve", "aortic_valve"),
                Ventricle("RV_", "RV", "tricuspid_valve", "pulmonary_valve")),
    means={
        "P_ra": Quantity("P", "vc"),
        "CRA_mean": Quantity("Q", CRA, UL_PER_MIN),
        "CRV_mean": Quantity("Q", CRV, UL_PER_MIN),
        "P_cra1": Quantity("P", "cra1"),
        "P_art": Quantity("P", "art"),
        "P_ven": Quantity("P", "ven"),
        "P_crv2": Quantity("P", "crv2"),
        "P_aorta": Quantity("P", "aorta"),
    },
    maxima={"SP": Quantity("P", "aorta"), "CRA_peak": Quantity("Q", CRA, UL_PER_MIN)},
    minima={"DP": Quantity("P", "aorta"), "CRA_min": Quantity("Q", CRA, UL_PER_MIN)},
)

# docs/eye2heart-model.md §7: the baseline at the periodic steady state, from an independent
# implementation (E_es and E_a to 1 %, the rest to 0.5 %).
REFERENCE = {
    "SP": 126.51, "DP": 72.14, "EDV": 109.23, "ESV": 43.09, "SV": 66.15, "CO": 4.961,
    "EF": 60.56, "P_ra": 3.887, "CRA_mean": 34.78, "CRA_peak": 49.56, "CRA_min": 22.60,
    "P_cra1": 55.68, "P_art": 49.10, "P_ven": 38.43, "P_crv2": 36.86, "CRV_mean": 34.78,
    "RV_EDV": 113.75, "RV_ESV": 47.60, "RV_SV": 66.15, "E_es": 1.354, "E_a": 1.571,
}
REFERENCE_TOLERANCE = {"E_es": 0.01, "E_a": 0.01}  # the rest: 0.005

TOTAL_STRESSED_VOLUME = 967.19  # ml, docs/eye2heart-model.md §7

# What a scenario run keeps of its beat for the figures.
TRACE = {"P": ("lv", "rv", "aorta", "pv", "vc"), "Q": (CRA, CRV), "V": ("LV", "RV")}
