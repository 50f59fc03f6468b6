"""The stenosis: svZeroDSolver's vessel loss, a linear (Poiseuille) and a quadratic
(Bernoulli, expansion) part, P(a) - P(b) = (R + S |Q|) Q.

Its law gives the pressure drop of the flow; the derivation needs the flow of the pressures
(``Role.FLOW_LAW``), so the kind solves the quadratic here, on the branch that passes
through Q = 0 with the sign of the drop::

    Q = 2 dp / (R + sqrt(R^2 + 4 S |dp|))

which has no cancellation for any R >= 0 and S of either sign, holds R = 0 (then
Q = sign(dp) sqrt(|dp| / S)) and S = 0 (Q = dp / R). At R = 0 and dp = 0 the fraction is
0/0 with the limit 0, which it is given there (:class:`StenosisFlow`). On this branch R + S |Q| = (R + sqrt(R^2 + 4 S |dp|)) / 2 > 0; with
S < 0 the branch ends at |dp| = R^2 / (4 |S|), where R + 2 S |Q| (the slope of the drop in
the flow) reaches 0: a larger drop has no flow at all, and the run stops there with the
bound ``stenosis-no-flow``. A stenosis between two known pressures is explicit; at a
compliance-free node its flow joins the implicit algebra, solved by Newton's method
(``equations.py``).
"""
from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .base import RESISTANCE, Bound, ElementKind, Field, FieldProblem, Role, Values

if TYPE_CHECKING:  # annotations only: the laws build sympy, the module needs none
    import sympy as sp


def __getattr__(name: str) -> Any:  # PEP 562: the sympy function is made when first asked for
    if name == "StenosisFlow":
        return _stenosis_flow()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@functools.cache
def _stenosis_flow() -> type:
    """The class ``StenosisFlow`` (a sympy ``Function``), defined when a law first needs it;
    pickled by its name in this module, like a class defined at its top level."""
    import sympy as sp

    class StenosisFlow(sp.Function):
        """Q(dp, R, S) = 2 dp / (R + sqrt(R^2 + 4 S |dp|)), 0 where that is 0/0 (R = 0, dp = 0).

        One function rather than its formula in sympy: its slope is short, dQ/ddp =
        1/sqrt(R^2 + 4 S |dp|) (= 1 / (R + 2 S |Q|), the law differentiated), where the formula's
        own derivative is long, and so are the Piecewise conditions sympy builds for |dp|. It
        prints as the formula, guarded where the denominator is 0 (NaN beyond the end of the
        branch stays NaN). R and S are parameters: no derivative in them is ever asked for.
        """

        nargs = 3

        @classmethod
        def eval(cls, dp, r, s):
            if dp.is_zero:
                return sp.Integer(0)
            return None

        def fdiff(self, argindex=1):
            if argindex != 1:
                raise NotImplementedError("R and S of a stenosis depend on parameters only")
            dp, r, s = self.args
            return 1 / sp.sqrt(r ** 2 + 4 * s * sp.Abs(dp))

        def _parts(self, printer):
            dp, r, s = self.args
            return printer._print(dp), printer._print(r + sp.sqrt(r ** 2 + 4 * s * sp.Abs(dp)))

        def _pythoncode(self, printer):
            dp, den = self._parts(printer)
            return f"((2*({dp})/({den})) if ({den}) != 0 else 0.0)"

        def _numpycode(self, printer):
            dp, den = self._parts(printer)
            where = printer._module_format("numpy.where")
            return f"{where}(({den}) != 0, 2*({dp})/({den}), 0.0*({dp}))"

        def _ccode(self, printer):
            dp, den = self._parts(printer)
            return f"((({den}) != 0) ? (2*({dp})/({den})) : 0.0)"

    StenosisFlow.__module__, StenosisFlow.__qualname__ = __name__, "StenosisFlow"
    return StenosisFlow


class Stenosis(ElementKind):
    """P(a) - P(b) = (R + S |Q|) Q, with R >= 0 and S of either sign."""

    type = "stenosis"
    role = Role.FLOW_LAW
    fields = {"R": Field(dimension=RESISTANCE), "S": Field(dimension="pressure*time**2/volume**2")}
    bounds = (Bound("D", 0.0, "stenosis-no-flow",
                    "the pressure drop across it has no flow under its law (R + S|Q|)Q with "
                    "S < 0: R^2 + 4 S |dp| = {value:.6g} at t = {t:.6g} (R + 2 S |Q| reached 0, "
                    "beyond it R + S|Q| would reach 0)"),)
    example = "ST: {type: stenosis, nodes: [a, b], R: 0.0, S: 2.5e-4}"

    def value_problems(self, values: Mapping[str, float]) -> list[FieldProblem]:
        r, s = values.get("R"), values.get("S")
        if r is not None and r < 0:
            return [FieldProblem("R", "negative-resistance",
                                 f"R must not be negative, got {r:g}")]
        if r == 0 and s is not None and not s > 0:
            return [FieldProblem("S", "stenosis-without-resistance",
                                 f"with R = 0, S must be positive (R + S|Q| > 0), got {s:g}")]
        return []

    def discriminant(self, f: Values, across: sp.Expr) -> sp.Expr:
        """R^2 + 4 S |dp|: where it is negative, no flow satisfies the law."""
        import sympy as sp

        return f["R"] ** 2 + 4 * f["S"] * sp.Abs(across)

    def flow_of_pressures(self, f: Values, across: sp.Expr) -> sp.Expr:
        return _stenosis_flow()(across, f["R"], f["S"])

    def bound_outputs(self, f: Values, flow: sp.Expr, across: sp.Expr) -> dict[str, sp.Expr]:
        return {"D": self.discriminant(f, across)}
