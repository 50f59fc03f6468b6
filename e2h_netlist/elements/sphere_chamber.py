"""The spherical chamber: a heart chamber whose wall moves, svZeroDSolver's ChamberSphere.

A time-varying elastance prescribes the chamber's pressure; this chamber instead has a thin
spherical wall of mass, elasticity, viscosity and active stress that the blood pressure
pushes outwards (Caruel et al. 2013 for the mechanics of the sphere, Pfaller et al. 2019
for the active stress). The blood flow into it is the rate of its volume, which the wall's
radial velocity fixes, so the kind is flow-fixing (``Role.FLOW``, like an inductor): the
pressure at its node is whatever the circuit around it gives, and it drives the wall.

Its law needs four states, more than one, so the kind declares ``internal_states``: the
volume V (the element's own state, as a chamber's) and the wall's radius displacement r
(from the reference radius r0), its radial velocity v and the active stress tau. With the
stretch lambda = 1 + r/r0 (the right Cauchy-Green tensor's tangential component is lambda^2)::

    Q = dV/dt = 4 pi r0^2 lambda^2 v
    dr/dt = v
    rho d0 dv/dt = lambda^2 (P(a) - P(b)) - (d0/r0) lambda S
    S = tau + S_el(lambda) + 2 eta v (lambda^12 + 2)/(r0 lambda^11)
    dtau/dt = -|A| tau + sigma_max max(A, 0)

with the wall's elastic stress the sum of a Mooney-Rivlin and an exponential part (either
may be zero: their constants default to 0)::

    S_el = 4 (1 - lambda^-6)(W1 + W2 lambda^2)
         + 8 C0 C1 (lambda^6 - 1) B exp(C1 B^2 / lambda^8) / lambda^10
         + 4 C2 C3 (lambda^2 - 1) exp(C3 (lambda^2 - 1)^2),   B = 1 - 3 lambda^4 + 2 lambda^6

and A(t) the activation rate (svZeroDSolver's alpha_max f(t) + alpha_min (1 - f(t))).
docs/netlist-format.md has the fields and an example; docs/svzerod-import.md shows that
this is svZeroDSolver 3.2's law, checked on its own discrete solution.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from .base import TIME, ElementKind, Field, FieldProblem, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp

LENGTH = "volume**(1/3)"


def stretch(f: Values, radius: sp.Expr) -> sp.Expr:
    """lambda = 1 + r/r0, the wall's tangential stretch."""
    return 1 + radius / f["radius0"]


def elastic_stress(f: Values, lam: sp.Expr) -> sp.Expr:
    """S_el(lambda): the Mooney-Rivlin part plus the exponential part."""
    import sympy as sp

    b = 1 - 3 * lam ** 4 + 2 * lam ** 6
    mooney_rivlin = 4 * (1 - lam ** -6) * (f["W1"] + f["W2"] * lam ** 2)
    fibres = 8 * f["C0"] * f["C1"] * (lam ** 6 - 1) * b * sp.exp(f["C1"] * b ** 2 / lam ** 8) \
        / lam ** 10
    sheets = 4 * f["C2"] * f["C3"] * (lam ** 2 - 1) * sp.exp(f["C3"] * (lam ** 2 - 1) ** 2)
    return mooney_rivlin + fibres + sheets


def wall_stress(f: Values, x: Mapping[str, sp.Expr]) -> sp.Expr:
    """S: the active stress, the elastic stress and the viscous stress of the wall."""
    lam = stretch(f, x["radius"])
    viscous = 2 * f["eta"] * x["velo"] * (lam ** 12 + 2) / (f["radius0"] * lam ** 11)
    return x["tau"] + elastic_stress(f, lam) + viscous


class SphereChamber(ElementKind):
    """Spherical chamber with a moving wall: Q = dV/dt = 4 pi r0^2 lambda^2 v, dr/dt = v,
    rho d0 dv/dt = lambda^2 (P(a) - P(b)) - (d0/r0) lambda S, S = tau + S_el(lambda) +
    2 eta v (lambda^12 + 2)/(r0 lambda^11), dtau/dt = -|A| tau + sigma_max max(A, 0),
    lambda = 1 + r/r0. The states are V, r, v and tau."""

    type = "sphere_chamber"
    role = Role.FLOW
    state = "volume"
    fields = {
        "rho": Field(positive=True, dimension="pressure*time**2/volume**(2/3)"),
        "thick0": Field(positive=True, dimension=LENGTH),
        "radius0": Field(positive=True, dimension=LENGTH),
        "eta": Field(required=False, default=0.0, dimension="pressure*time"),
        "sigma_max": Field(required=False, default=0.0, dimension="pressure"),
        "A": Field(required=False, default=0.0, depends=TIME, dimension="1/time"),
        "W1": Field(required=False, default=0.0, dimension="pressure"),
        "W2": Field(required=False, default=0.0, dimension="pressure"),
        "C0": Field(required=False, default=0.0, dimension="pressure"),
        "C1": Field(required=False, default=0.0, dimension="1"),
        "C2": Field(required=False, default=0.0, dimension="pressure"),
        "C3": Field(required=False, default=0.0, dimension="1"),
        "v0": Field(required=False, default=0.0, dimension="volume"),
        "radius_init": Field(required=False, default=0.0, dimension=LENGTH),
        "velo_init": Field(required=False, default=0.0, dimension=LENGTH + "/time"),
        "tau_init": Field(required=False, default=0.0, dimension="pressure"),
    }
    initial_field = "v0"
    internal_states = {"radius": "radius_init", "velo": "velo_init", "tau": "tau_init"}
    example = ("sac: {type: sphere_chamber, nodes: [ventricle, ground], rho: 1e3, thick0: 0.01, "
               "radius0: 0.05, eta: 10, W1: 1e4, W2: 40, sigma_max: 1.85e5, A: act}")

    def value_problems(self, values: Mapping[str, float]) -> list[FieldProblem]:
        if values.get("eta", 0.0) < 0:
            return [FieldProblem("eta", "negative-viscosity",
                                 f"eta (the wall's viscosity) must not be negative, got "
                                 f"{values['eta']:g}")]
        r, r0 = values.get("radius_init", 0.0), values.get("radius0")
        if r0 is not None and not r > -r0:
            return [FieldProblem("radius_init", "wall-inverted",
                                 f"radius_init must exceed -radius0 (a positive radius), got "
                                 f"{r:g} with radius0 = {r0:g}")]
        return []

    def flow(self, f: Values, x: Mapping[str, sp.Expr] | None) -> sp.Expr:
        import sympy as sp

        lam = stretch(f, x["radius"])
        return 4 * sp.pi * f["radius0"] ** 2 * lam ** 2 * x["velo"]

    def derivative(self, f: Values, x: Mapping[str, sp.Expr], flow: sp.Expr,
                   across: sp.Expr) -> dict[str, sp.Expr]:
        import sympy as sp

        from .. import symbolic

        lam = stretch(f, x["radius"])
        momentum = lam ** 2 * across - f["thick0"] / f["radius0"] * lam * wall_stress(f, x)
        a = f["A"]
        return {"volume": flow, "radius": x["velo"],
                "velo": momentum / (f["rho"] * f["thick0"]),
                "tau": -sp.Abs(a) * x["tau"] + f["sigma_max"] * symbolic.maximum(a, sp.Integer(0))}

    def volume(self, f: Values, x: Mapping[str, sp.Expr] | None) -> sp.Expr:
        return x["volume"]
