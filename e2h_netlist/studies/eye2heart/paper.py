"""The Eye2Heart paper as data: its validation tables with the clinical ranges it cites,
its scenario tables as printed, and why its numbers differ from this model's
(``docs/eye2heart-model.md`` §8).

Everything here is a value; :mod:`.report` lays it out. Sources: the Eye2Heart paper (Sala et
al., cited in ``docs/eye2heart-model.md``; tables "tab:Heart_Values", "tab:data:global",
"tab:res:A", "tab:res:B", "tab:res:C:*") and ``docs/eye2heart-model.md``.
"""
from __future__ import annotations

from dataclasses import dataclass

# --- why the paper's numbers differ (docs/eye2heart-model.md §8) ----------------------------

REASONS = {
    "transient": (
        "The paper's metrics include the start-up transient (docs/eye2heart-model.md §8): its "
        "LV EDV 112.76 is the initial LV volume, its SP/DP 128/69 of the scenario tables are "
        "the extremes of the first beats, and its LV and RV stroke volumes differ (70.18 and "
        "71.45 ml), which no periodic state allows. This model's values are over one beat at "
        "the periodic steady state."),
    "retina": (
        "With the printed venous-outflow resistances (R_crv2b = 22.09e3, R_crvout1 = R_crvout2 "
        "= 16331.607) the retina runs at about 35 µl/min and IOP barely changes the flow; the "
        "printed values are not consistent with the paper's own validation pressures "
        "(docs/eye2heart-model.md §8). The fitted variant H1 (R_crv2b = 1.35e3, R_crvout1 = "
        "R_crvout2 = 8165.8035) comes close to the paper's retinal numbers. The paper's CRA and "
        "CRV mean flows also differ from each other (46.56 and 43.47 µl/min), which at a "
        "periodic state they cannot: the transient is in them too."),
    "elastance": (
        "The paper does not say how it computed E_es and E_a. Here (docs/eye2heart-model.md §6) "
        "E_es is the elastance E_LD + E_LS*phi at the end of ejection (the last instant the "
        "outflow valve is open) and E_a the ventricular pressure there divided by SV. "
        "docs/eye2heart-model.md §8 gives no reason for the paper's values; they are not "
        "reproduced."),
    "pulsatility": (
        "Neither parameter set, nor the start-up transient, gives the paper's CRA peak systolic "
        "and end-diastolic flows (129.46 and 54.76 µl/min): the paper's CRA pulse (peak minus "
        "minimum, 74.7 µl/min) is more than twice this model's under either set, from the "
        "first beat on. docs/eye2heart-model.md §8 gives no reason for it; it is not "
        "reproduced."),
}


# --- the paper's validation tables, with the clinical ranges it cites ------------------------

@dataclass(frozen=True)
class Indicator:
    key: str  # the metric's name in METRICS' results
    label: str
    unit: str
    paper: float  # "present work" in the paper
    clinical: str  # the clinical range as the paper cites it
    reason: str  # key into REASONS


CARDIO_LV = (
    Indicator("EDV", "End-diastolic volume (EDV)", "ml", 112.76,
              "142 (102, 183) Maceira 2006; 108 ± 27 Sandstede 2000; 109 ± 27 Maurer 2007",
              "transient"),
    Indicator("ESV", "End-systolic volume (ESV)", "ml", 42.59,
              "47 (27, 68) Maceira 2006; 35 ± 13 Sandstede 2000; 30 ± 12 Maurer 2007",
              "transient"),
    Indicator("SV", "Stroke volume (SV)", "ml/beat", 70.18,
              "95 (67, 123) Maceira 2006; 60-100 Chart; 81 ± 18 de Simone 1997; "
              "78 ± 20 Maurer 2007", "transient"),
    Indicator("CO", "Cardiac output (CO)", "l/min", 5.26,
              "4-8 Chart; 5.524 ± 1.488 de Simone 1997; 4.8 ± 1.3 Maurer 2007", "transient"),
    Indicator("EF", "Ejection fraction (EF)", "%", 62.32,
              "67 (58, 76) Maceira 2006; 72 ± 7 Maurer 2007", "transient"),
    Indicator("E_es", "End-systolic elastance (E_es)", "mmHg/ml", 1.03,
              "1.74 Redfield 2005", "elastance"),
    Indicator("E_a", "Arterial elastance (E_a)", "mmHg/ml", 1.65,
              "1.2 Redfield 2005", "elastance"),
)

CARDIO_RV = (
    Indicator("RV_EDV", "End-diastolic volume (EDV)", "ml", 115.25,
              "144 (98, 190) Maceira 2006; 115 ± 31 Sandstede 2000; 100-160 Chart",
              "transient"),
    Indicator("RV_ESV", "End-systolic volume (ESV)", "ml", 43.81,
              "50 (22, 78) Maceira 2006; 43 ± 19 Sandstede 2000; 50-100 Chart", "transient"),
    Indicator("RV_SV", "Stroke volume (SV)", "ml/beat", 71.45,
              "94 (64, 124) Maceira 2006; 60-100 Chart", "transient"),
    Indicator("RV_CO", "Cardiac output (CO)", "l/min", 5.36, "4-8 Chart", "transient"),
    Indicator("RV_EF", "Ejection fraction (EF)", "%", 61.99,
              "66 (54, 78) Maceira 2006; 40-60 Chart", "transient"),
    Indicator("RV_E_es", "End-systolic elastance (E_es)", "mmHg/ml", 0.32,
              "0.7 ± 0.2 Singh 2021", "elastance"),
    Indicator("RV_E_a", "Arterial elastance (E_a)", "mmHg/ml", 0.52,
              "0.5 ± 0.2 Singh 2021", "elastance"),
)

CARDIO_CENTRAL = (
    Indicator("SP", "Central systolic pressure (SP)", "mmHg", 125.7,
              "124.1 ± 11.1 Sesso 2000", "transient"),
    Indicator("DP", "Central diastolic pressure (DP)", "mmHg", 72.7,
              "77.5 ± 7.1 Sesso 2000", "transient"),
    Indicator("P_ra", "Right atrial pressure (P_ra)", "mmHg", 3.78,
              "3 ± 2 Lock 2006", "transient"),
)

OCULAR = (
    Indicator("CRA_mean", "CRA mean blood flow", "µl/min", 46.56,
              "40.91 Guidoboni 2014 (model); 38.1 ± 9.1 Dorner 2002; 33 ± 9.6 Riva 1979",
              "retina"),
    Indicator("CRA_peak", "CRA peak systolic blood flow", "µl/min", 129.46,
              "120.6* Harris 1996; 122.5* Julien 2023", "pulsatility"),
    Indicator("CRA_min", "CRA end-diastolic (minimum) blood flow", "µl/min", 54.76,
              "30.1* Harris 1996; 30* Julien 2023", "pulsatility"),
    Indicator("CRV_mean", "CRV mean blood flow", "µl/min", 43.47,
              "64.9 ± 12.8 Garcia 2002; 80 ± 12 (25-38 y), 73 ± 13 (54-58 y) Feke 1978",
              "retina"),
    Indicator("P_cra1", "CRA mean pressure (P_cra)", "mmHg", 44.55,
              "43.92 Guidoboni 2014 (model)", "retina"),
    Indicator("P_art", "Retinal arterioles mean pressure (P_art)", "mmHg", 35.71,
              "36.09 Guidoboni 2014 (model)", "retina"),
    Indicator("P_ven", "Retinal venules mean pressure (P_ven)", "mmHg", 20.47,
              "22.13 Guidoboni 2014 (model)", "retina"),
    Indicator("P_crv2", "CRV mean pressure (P_crv)", "mmHg", 17.4,
              "18.84 Guidoboni 2014 (model)", "retina"),
)
OCULAR_NOTE = "* assumes a CRA diameter of about 160 µm (Dorner 2002, Lee 2007), as the paper says"

VALIDATION_TABLES = (
    ("Cardiovascular indicators: left ventricle (paper table tab:Heart_Values)", CARDIO_LV),
    ("Cardiovascular indicators: right ventricle (paper table tab:Heart_Values)", CARDIO_RV),
    ("Cardiovascular indicators: central pressures (paper table tab:Heart_Values)",
     CARDIO_CENTRAL),
    ("Ocular indicators (paper table tab:data:global)", OCULAR),
)


# --- the paper's scenario tables (docs/eye2heart-model.md §9) -------------------------------

# The paper's scenario tables as printed: outputs -> one value per point, in the order of
# SCENARIOS[...]["points"]. "SP/DP" and "EDV/ESV" are pairs.
PAPER_A = {
    "SP/DP": ((128, 69), (127, 69), (127, 69), (127, 69)),
    "EDV/ESV": ((113, 43), (113, 43), (113, 43), (113, 43)),
    "CO": (5.26, 5.26, 5.26, 5.26),
    "CRA_mean": (46.6, 43.6, 36.3, 30.8),
    "CRV_mean": (43.5, 40.5, 29.1, 23.3),
}
PAPER_B = {
    "SP/DP": ((128, 69), (123, 69), (116, 67), (107, 61)),
    "EDV/ESV": ((113, 43), (113, 46), (114, 53), (119, 62)),
    "CO": (5.26, 5.03, 4.59, 4.24),
    "CRA_mean": (46.6, 45.6, 43.0, 38.1),
    "CRV_mean": (43.5, 43.3, 41.1, 35.2),
}
# Scenario C: rows are E_LS factors (E_LS_FACTORS order), columns IOP (IOP_VALUES order).
PAPER_C = {
    "SP/DP": (((128, 69), (127, 69), (127, 69), (127, 69)),
              ((123, 69),) * 4, ((116, 67),) * 4, ((107, 61),) * 4),
    "EDV/ESV": (((112.8, 42.6),) * 4,
                ((112.76, 45.7), (112.8, 45.7), (112.8, 45.7), (112.8, 45.7)),
                ((114.2, 52.9),) * 4, ((118.6, 62.1),) * 4),
    "CO": ((5.26,) * 4, (5.03,) * 4, (4.59,) * 4, (4.24,) * 4),
    "CRA_mean": ((46.6, 43.6, 36.3, 30.8), (45.6, 42.0, 35.0, 29.6),
                 (43.0, 38.3, 31.8, 26.8), (38.1, 33.6, 27.8, 23.1)),
    "CRV_mean": ((43.5, 40.5, 29.1, 23.3), (43.3, 38.8, 28.5, 23.1),
                 (41.1, 35.0, 27.4, 22.4), (35.2, 31.7, 26.2, 21.2)),
}

# How each scenario output is shown: (unit, metric keys, decimals), and why it differs.
SCENARIO_OUTPUTS = {
    "SP/DP": ("mmHg", ("SP", "DP"), 1, "transient"),
    "EDV/ESV": ("ml", ("EDV", "ESV"), 1, "transient"),
    "CO": ("l/min", ("CO",), 2, "transient"),
    "CRA_mean": ("µl/min", ("CRA_mean",), 1, "retina"),
    "CRV_mean": ("µl/min", ("CRV_mean",), 1, "retina"),
}
