"""Models from another tool's test suite, written as netlists and compared with that tool's
stored reference solutions (docs/peers.md).

The other tool is CirculatorySystemModels.jl (Julia, ModelingToolkit). Its test suite stores
readable reference solutions (CSV) for two models that this package's elements express:

- the Korakianitis-Shi four-chamber heart with orifice valves (its "Shi Model in V" and
  "Shi Model in P", the same model; reference ``test/ShiSimple.csv``):
  ``circuits/peers/shi_four_chamber.yaml``;
- the Bjørdalsbakke single-ventricle loop (its "Bjørdalsbakke"; reference ``test/BB.csv``):
  ``circuits/peers/bjordalsbakke_single_ventricle.yaml``.

The references, copied byte for byte (MIT licence), are in ``tests/peers_reference/`` with
their provenance. Both were computed from t = 0 to 20 s and sampled at t = 19, 19.01, ..., 20.

The tolerance. The references were integrated with explicit Runge-Kutta pairs (Tsit5 for
Shi, Vern7 for Bjørdalsbakke) at rtol = 1e-6, abstol = 1e-9, so each is the exact solution
plus the error such a solver makes at such a tolerance. That error is measured here, not
assumed: the peer's equations, written by hand, are integrated by scipy's Runge-Kutta pairs
of the same kind (Dormand-Prince 5(4) and 8(5,3)) at rtol 0.9e-6, 1e-6 and 1.1e-6 (abstol
1e-9), and each run is compared with the exact solution (CVODE at rtol 1e-10, tied to a
hand-written DOP853 run) exactly as the reference is. The largest of those errors is the
tolerance: the reference must be no further from our solution than a solver of its class at
its tolerances is from the exact one (they spread from 8e-5 to 3e-4 of the peaks for Shi,
2e-5 to 1e-3 for Bjørdalsbakke: the valves switch, so the step sequence matters). Our own
default runs (CVODE at rtol 1e-8) are ten times closer to the exact solution than the
tolerance. A 1 % change of any of several Shi parameters moves the solution 3 to 16
times further than the Shi tolerance (``test_the_tolerance_sees_a_one_percent_change``), so
it does not hide a wrong model.

Run: ``python -m pytest -q tests/test_peers.py``.
"""
from __future__ import annotations

import importlib.util
import os

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

import e2h_netlist as e2h
from conftest import ROOT, circuit

_spec = importlib.util.spec_from_file_location(
    "peers_handwritten", os.path.join(ROOT, "bench", "peers_handwritten.py"))
hand = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(hand)
shi_rhs, SHI_Y0, SHI_SCALE, PressureForm = hand.shi_rhs, hand.SHI_Y0, hand.SHI_SCALE, hand.PressureForm

REFERENCE = os.path.join(ROOT, "tests", "peers_reference")
T_REF = np.round(np.arange(19.0, 20.0 + 1e-9, 0.01), 10)  # the peer's sol(19:0.01:20)
RTOL_REF, ATOL_REF = 1e-6, 1e-9   # the reference's reltol and abstol
# the solvers that stand in for the reference's (see the module docstring)
STAND_INS = [(method, rtol * RTOL_REF) for method in ("RK45", "DOP853") for rtol in (0.9, 1.0, 1.1)]

# ShiSimple.csv's columns and where this netlist has each quantity
SHI_COLUMNS = {
    "LV_V": ("V", "LV.V"), "RV_V": ("V", "RV.V"), "LA_V": ("V", "LA.V"), "RA_V": ("V", "RA.V"),
    "SAS_S_p": ("P", "sas"), "SAS_L_q": ("Q", "SAS.L"), "SAT_S_p": ("P", "sat"),
    "SAT_L_q": ("Q", "SAT.L"), "SVN_C_p": ("P", "svn"), "PAS_S_p": ("P", "pas"),
    "PAS_L_q": ("Q", "PAS.L"), "PAT_S_p": ("P", "pat"), "PAT_L_q": ("Q", "PAT.L"),
    "PVN_C_p": ("P", "pvn"),
}
BB_COLUMNS = {"LV_V": ("V", "LV"), "LV_p": ("P", "lv"), "Csa_p": ("P", "sa"),
              "Csv_p": ("P", "sv")}


def columns(res: e2h.Result, spec: dict[str, tuple[str, str]]) -> np.ndarray:
    return np.column_stack([getattr(res, kind)[name] for kind, name in spec.values()])


def deviation(ours: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per column: the largest difference, relative to the column's peak magnitude."""
    return np.abs(ours - ref).max(axis=0) / np.abs(ref).max(axis=0)


def peer_mean_relative_error(ours: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The peer's own acceptance check: sum((sol - bench) ./ bench) / length(sol), per column."""
    return ((ours - ref) / ref).mean(axis=0)


def stand_in_errors(rhs, y0, to_columns, compare) -> list[float]:
    """The errors of the stand-in solvers at the reference's tolerances: ``compare`` of
    each run's columns (``to_columns`` of solve_ivp's y) at the reference's points."""
    errors = []
    for method, rtol in STAND_INS:
        run = solve_ivp(rhs, (0, 20), y0, method=method, rtol=rtol, atol=ATOL_REF, t_eval=T_REF)
        assert run.success, (method, rtol)
        errors.append(compare(to_columns(run.y)))
    return errors


class Case:
    """One peer model: the compiled netlist, the peer's reference and the exact solution
    (CVODE at rtol 1e-10) at the reference's points, as columns of ``spec``."""

    def __init__(self, netlist: str, reference: str, spec: dict[str, tuple[str, str]]):
        self.model = e2h.compile(circuit(f"peers/{netlist}.yaml"))
        self.ref = pd.read_csv(os.path.join(REFERENCE, reference))
        self.exact = columns(self.model.simulate(t_end=20.0, t_eval=T_REF, rtol=1e-10,
                                                 atol=1e-10), spec)


@pytest.fixture(scope="module")
def shi_case():
    return Case("shi_four_chamber", "ShiSimple.csv", SHI_COLUMNS)


@pytest.fixture(scope="module")
def bb_case():
    return Case("bjordalsbakke_single_ventricle", "BB.csv", BB_COLUMNS)


@pytest.fixture(scope="module")
def shi(shi_case):
    return shi_case.model


@pytest.fixture(scope="module")
def shi_ref(shi_case):
    return shi_case.ref


@pytest.fixture(scope="module")
def shi_run(shi):
    res = shi.simulate(t_end=20.0, t_eval=T_REF)   # the default path
    assert res.stats["method"] == "CVODE"
    return res


@pytest.fixture(scope="module")
def shi_tol(shi_case):
    """The Shi tolerance: the largest error of the stand-in solvers (module docstring)."""
    errors = stand_in_errors(shi_rhs, SHI_Y0, lambda y: y.T / SHI_SCALE,
                             lambda cols: deviation(cols, shi_case.exact).max())
    assert min(errors) > 10 * RTOL_REF      # a solver at rtol 1e-6 errs by far more than 1e-6
    return max(errors)


# --- the Korakianitis-Shi four-chamber heart ---------------------------------------------

SHI_C = {"SAS_S_p": 0.08, "SAT_S_p": 1.6, "SVN_C_p": 20.5, "PAS_S_p": 0.18, "PAT_S_p": 3.8,
         "PVN_C_p": 20.5}  # compliances of ShiParam.jl (all unstressed volumes 0)


def shi_blood_volume(table: pd.DataFrame) -> np.ndarray:
    chambers = table[["LV_V", "RV_V", "LA_V", "RA_V"]].sum(axis=1)
    return (chambers + sum(c * table[col] for col, c in SHI_C.items())).to_numpy()


def test_the_shi_reference_conserves_its_blood_volume(shi_ref):
    """The peer's run starts with 500 + 500 + 20 + 20 ml in the chambers and C*p in the
    compliances (1327.4 ml); an explicit Runge-Kutta method keeps a linear invariant to
    rounding, so every row of the reference must hold it: this checks the copy too."""
    assert shi_ref.shape == (len(T_REF), len(SHI_COLUMNS))
    assert list(shi_ref.columns) == list(SHI_COLUMNS)
    v0 = 500 + 500 + 20 + 20 + 0.08 * 100 + 1.6 * 100 + 0.18 * 30 + 3.8 * 30
    np.testing.assert_allclose(shi_blood_volume(shi_ref), v0, rtol=1e-12)


def test_shi_netlist_matches_a_hand_written_ode(shi):
    """The first two beats (the transient from the peer's initial state, every valve opening
    and closing) against scipy's DOP853 on the hand-written equations."""
    t = np.linspace(0.0, 2.0, 201)
    hand = solve_ivp(shi_rhs, (0, 2), SHI_Y0, method="DOP853", rtol=1e-10, atol=1e-10, t_eval=t)
    assert hand.success
    res = shi.simulate(t_end=2.0, t_eval=t, rtol=1e-10, atol=1e-10)
    assert deviation(columns(res, SHI_COLUMNS), hand.y.T / SHI_SCALE).max() < 1e-6


def test_shi_four_chamber_matches_the_peers_reference(shi_run, shi_case, shi_tol):
    ours = columns(shi_run, SHI_COLUMNS)
    ref = shi_case.ref.to_numpy()
    assert deviation(ours, shi_case.exact).max() < shi_tol / 10   # our default run: near exact
    dev = deviation(ours, ref)
    assert dev.max() < shi_tol, (shi_tol, dict(zip(SHI_COLUMNS, dev)))
    # the peer's own assertions (atol 1e-3 "in V", 1.6e-3 "in P") on the four volumes
    assert np.abs(peer_mean_relative_error(ours[:, :4], ref[:, :4])).max() < 1e-3
    # the valves shut exactly, as the reference's: LV volume constant through isovolumic phases
    lv = shi_run.V["LV.V"]
    assert np.ptp(lv[:8]) < 1e-9 * lv[0] and np.ptp(ref[:8, 0]) == 0.0


def test_the_tolerance_sees_a_one_percent_change(shi, shi_ref, shi_tol):
    """A wrong parameter shows: 1 % on any of these moves the solution past the tolerance."""
    for name in ("Rpvn", "CQ_AV", "Csvn", "Lsas"):
        res = shi.simulate(t_end=20.0, t_eval=T_REF, params={name: 1.01 * shi.parameters[name]})
        assert deviation(columns(res, SHI_COLUMNS), shi_ref.to_numpy()).max() > 3 * shi_tol, name


# --- the Bjørdalsbakke single ventricle ----------------------------------------------------

def bb_blood_volume(cols: np.ndarray) -> np.ndarray:
    """V_lv + C_sa p_sa + C_sv p_sv of columns in the order of BB_COLUMNS (V0 = 0 everywhere)."""
    return cols[:, 0] + 1.13 * cols[:, 2] + 11.0 * cols[:, 3]


def at_volume_of(ours: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Ours scaled, point by point, to the other's blood volume (exact by homogeneity)."""
    return ours * (bb_blood_volume(other) / bb_blood_volume(ours))[:, None]


def test_bb_k_is_the_peers_grid_maximum(bb_case):
    """kLV is what the peer's test computes: 1/max of the double Hill on LinRange(0, τ, 1000)."""
    p = bb_case.model.parameters
    t = np.linspace(0.0, p["tau"], 1000)
    rise = (t / p["tau1"]) ** p["n1"]
    h = rise / (1 + rise) / (1 + (t / p["tau2"]) ** p["n2"])
    assert p["kLV"] == pytest.approx(1 / h.max(), rel=1e-15)


def test_bb_solution_scales_with_blood_volume(bb_case):
    """Every law of this circuit is positively homogeneous of degree one (no unstressed
    volume or pressure offset, diodes opening at zero drop), so the solution from s times
    an initial state is s times the solution. This is what lets the reference, which gained
    blood volume, be compared at its own volume below."""
    bb = bb_case.model
    y0 = bb.initial_state()
    t = np.linspace(0, 3, 61)
    base = bb.simulate(t_end=3.0, t_eval=t, rtol=1e-10, atol=1e-10)
    scaled = bb.simulate(t_end=3.0, t_eval=t, rtol=1e-10, atol=1e-10,
                         y0={k: 1.001 * v for k, v in y0.items()})
    for name in ("lv", "sa", "sv"):
        np.testing.assert_allclose(scaled.P[name], 1.001 * base.P[name], rtol=1e-7, atol=1e-7)


def test_bb_matches_the_peers_reference_at_its_blood_volume(bb_case):
    """The reference does not keep its blood volume: 318.24 ml at t = 0 (p_lv = MCFP, so
    V_lv = MCFP/Emin), 318.63 ml at t = 19 s, and it jumps again at the beat starting at
    19.55 s (the next test says why). Ours conserves volume. Scaled to the reference's volume
    at each of its points (exact, by the homogeneity above), the solutions agree within what
    solvers of the reference's kind at its tolerances make of the peer's own (pressure-form)
    equations, compared the same way; unscaled they differ by the volume ratio, and the
    peer's own assertion (mean relative error < 1.5e-3) holds."""
    bb, bb_ref, bb_exact = bb_case.model, bb_case.ref, bb_case.exact
    np.testing.assert_allclose(bb_ref["t"], T_REF, atol=1e-12)
    res = bb.simulate(t_end=20.0, t_eval=T_REF)             # the default path
    assert res.stats["method"] == "CVODE"
    ours = columns(res, BB_COLUMNS)
    ref = bb_ref[list(BB_COLUMNS)].to_numpy()
    p = bb.parameters
    v_start = p["MCFP"] / p["Emin"] + (p["C_sa"] + p["C_sv"]) * p["MCFP"]
    np.testing.assert_allclose(bb_blood_volume(ours), v_start, rtol=1e-9)
    assert (bb_blood_volume(ref) / v_start - 1).min() > 1e-3   # the reference's defect

    form = PressureForm(p)
    errors = stand_in_errors(form.rhs, form.y0(), lambda y: form.columns(T_REF, y),
                             lambda cols: deviation(at_volume_of(bb_exact, cols), cols).max())
    tol = max(errors)
    assert min(errors) > 10 * RTOL_REF
    assert deviation(at_volume_of(ours, bb_exact), bb_exact).max() < tol / 10
    dev = deviation(at_volume_of(ours, ref), ref)
    assert dev.max() < tol, (tol, dict(zip(BB_COLUMNS, dev)))
    assert deviation(ours, ref).max() > 10 * dev.max()       # unscaled: the volume defect shows
    assert np.abs(peer_mean_relative_error(ours, ref)).max() < 1.5e-3


def test_the_pressure_form_gains_volume_at_each_period_wrap(bb_case):
    """Why the reference gained volume: the peer's ventricle state is p with
    dp/dt = q E + p E'/E, which keeps V = p/E only while E is continuous. The double Hill does
    not return to 0 at t = τ, so E jumps down at every t = k τ by 2.4e-5 of Emin; p runs on
    through the jump, and V = p/E grows by that fraction. Run tight, the pressure form gains
    just that volume, while the volume form (the netlist) keeps it."""
    bb = bb_case.model
    p = bb.parameters
    form = PressureForm(p)
    sol = solve_ivp(form.rhs, (0, 19.0), form.y0(), method="DOP853", rtol=1e-10, atol=1e-10)
    gained = bb_blood_volume(form.columns(sol.t[-1:], sol.y[:, -1:]))[0]
    v_start = p["MCFP"] / p["Emin"] + (p["C_sa"] + p["C_sv"]) * p["MCFP"]
    jump = form.elastance(p["tau"] * (1 - 1e-15))[0] - p["Emin"]        # E(τ-) - E(0+)
    assert jump / p["Emin"] == pytest.approx(2.4e-5, rel=0.05)
    # each wrap multiplies V_lv by 1 + jump/Emin: the gain is the sum of V_lv at the wraps
    # (taken from the netlist's run) times jump/Emin
    wraps = p["tau"] * np.arange(1, int(19.0 // p["tau"]) + 1)
    at_wraps = bb.simulate(t_end=19.0, t_eval=wraps, rtol=1e-10, atol=1e-10)
    assert gained - v_start == pytest.approx(at_wraps.V["LV"].sum() * jump / p["Emin"], rel=0.05)
    kept = columns(bb.simulate(t_end=19.0, t_eval=[19.0], rtol=1e-10, atol=1e-10), BB_COLUMNS)
    assert bb_blood_volume(kept)[0] == pytest.approx(v_start, rel=1e-10)
