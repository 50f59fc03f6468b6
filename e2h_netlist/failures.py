"""A run that fails or leaves the physical domain, told in the netlist's terms.

Every failure becomes a :class:`SimulationError` naming the time, the quantity and the
element (with its line in the netlist): a field its kind declares positive that stops being
positive (a resistance, a compliance), an output that leaves a bound its kind declares (a
chamber's volume turning negative: ``ElementKind.bounds``), a pressure, flow or state that is
no longer a finite number, an implicit cluster whose Newton iteration finds no solution, or
a solver that cannot get past a time. Each carries a stable code: ``not-positive``, the
bound's own code, ``not-finite``, ``implicit-not-converged``, ``cannot-evaluate``,
``solver-failed``.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from . import expressions as ex
from .codegen.newton import ImplicitSolveError
from .errors import Issue, NetlistError, SimulationError
from .netlist import Netlist

# the order in which simultaneous problems are told: the cause before its consequences
_FIELD, _BOUND, _FLOW, _PRESSURE, _VOLUME, _STATE = range(6)
_STATE_WORDS = {"pressure": "pressure across", "flow": "flow", "volume": "volume"}


class GuardedRhs:
    """The right-hand side and Jacobian handed to the solver, remembering where they failed.

    A math error at a point (a square root or logarithm of a negative number, an overflow,
    a division by zero) becomes NaN there. The stiff solvers answer NaN like a failed
    Newton iteration, with a smaller step, so a trial point outside the domain does no harm;
    if the run cannot get past it, :func:`solver_error` explains the last such point.
    """

    def __init__(self, rhs: Callable | None, jac_values: Callable | None, n: int,
                 n_jac: int) -> None:
        self._rhs, self._jac, self.n, self.n_jac = rhs, jac_values, n, n_jac
        self.failed = None  # (t, y, exception or None) of the last failure

    def _record(self, t, y, exc):
        # a point that is already not finite is a consequence, not the place of a failure
        if np.isfinite(t) and np.isfinite(y).all():
            self.failed = (float(t), np.array(y, dtype=float), exc)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        try:
            dy = self._rhs(t, y)
        except (ArithmeticError, ValueError) as exc:
            self._record(t, y, exc)
            return np.full(self.n, np.nan)
        if not math.isfinite(dy.dot(dy)):  # cheaper than isfinite().all(); overflow is news too
            self._record(t, y, None)
        return dy

    def jac_values(self, t: float, y: np.ndarray) -> np.ndarray:
        try:
            values = self._jac(t, y)
        except (ArithmeticError, ValueError) as exc:
            self._record(t, y, exc)
            return np.full(self.n_jac, np.nan)
        if not math.isfinite(values.dot(values)):  # e.g. a slope without bound at a fold
            self._record(t, y, None)
        return values


def _element_issue(net, name, message, field=None, *, code):
    el = net.elements[name]
    line = el.field_lines.get(field, el.line) if field else el.line
    return Issue(message, net.file, line, f"element '{name}'", name, field, code)


def _bounded(model) -> list[tuple[str, object, int]]:
    """(element, bound, output index) of every bound the elements' kinds declare (the
    model's own: found once, at its first check)."""
    found = model.__dict__.get("_bounded_outputs")
    if found is None:
        index_of = {name: i for i, name in enumerate(model.runtime.output_names)}
        found = model._bounded_outputs = [
            (name, bound, index_of[f"{bound.output}[{name}]"])
            for name, el in model.netlist.elements.items() for bound in el.kind.bounds
            if f"{bound.output}[{name}]" in index_of]
    return found


def _limits(model, bounded) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(checked outputs, bounded outputs, their minima) as index and value arrays, for
    :func:`_all_well`'s whole-array tests (the model's own: made once)."""
    found = model.__dict__.get("_output_limits")
    if found is None:
        found = model._output_limits = (
            np.array([idx for _, _, idx in model.runtime.checks], dtype=np.intp),
            np.array([idx for _, _, idx in bounded], dtype=np.intp),
            np.array([float(bound.minimum) for _, bound, _ in bounded], dtype=float))
    return found


def checked_outputs(model) -> tuple[list[int], list[tuple[int, float]]]:
    """The outputs that must stay positive (the checked fields) and the bounded ones with
    their minimum: what :func:`first_violation` looks at besides finiteness, for a checker
    that runs elsewhere (the CVODE driver, at every step)."""
    checked = [idx for _, _, idx in model.runtime.checks]
    return checked, [(idx, float(bound.minimum)) for _, bound, idx in _bounded(model)]


def _pressures_used(net, ename, fname, out_at, index_of):
    """' (P(a) = 59.8)': the pressures a field depends on, at the failing time."""
    nodes = sorted(net.elements[ename].fields[fname].nodes)[:3]
    shown = [f"P({n}) = {out_at[index_of[f'P[{n}]']]:.6g}" for n in nodes
             if f"P[{n}]" in index_of]
    return f" ({', '.join(shown)})" if shown else ""


def _all_well(model, y, out, bounded) -> bool:
    """True when nothing below would be found: every value finite, every checked field
    positive, every bounded output within its bound."""
    checked, low, minimum = _limits(model, bounded)
    out = np.asarray(out)
    minimum = minimum.reshape((-1,) + (1,) * (out.ndim - 1))  # each bound along its row
    return bool(np.isfinite(y).all() and np.isfinite(out).all()
                and (out[checked] > 0).all() and (out[low] >= minimum).all())


def first_violation(model: Any, t: Any, y: np.ndarray, out: np.ndarray) -> Issue | None:
    """The earliest problem of a trajectory (times ``t``, states ``y``, outputs ``out``)."""
    net = model.netlist
    names = model.runtime.output_names
    bounded = _bounded(model)
    if _all_well(model, y, out, bounded):  # the common case, in a few whole-array operations
        return None
    index_of = {name: i for i, name in enumerate(names)}
    t = np.atleast_1d(np.asarray(t, dtype=float))
    found = []  # (time index, order, make the issue)

    def first(bad):
        return int(np.argmax(bad)) if bad.any() else None

    for ename, fname, idx in model.runtime.checks:
        k = first(~(out[idx] > 0))  # NaN counts too
        if k is not None:
            def issue(k=k, ename=ename, fname=fname, idx=idx):
                v = out[idx][k]
                what = (f"must stay positive, but is {v:.6g}" if np.isfinite(v)
                        else f"is {v} (not a finite number)")
                used = _pressures_used(net, ename, fname, out[:, k], index_of)
                code = "not-positive" if np.isfinite(v) else "not-finite"
                return _element_issue(net, ename, f"{fname} {what} at t = {t[k]:.6g}{used}",
                                      fname, code=code)
            found.append((k, _FIELD, issue))
    for name, bound, idx in bounded:
        row = out[idx]
        k = first(row < bound.minimum)
        if k is not None:
            found.append((k, _BOUND, lambda k=k, name=name, row=row, bound=bound: _element_issue(
                net, name, bound.message.format(value=row[k], t=t[k]), code=bound.code)))
    for i, state in enumerate(model.states):
        name, _, sub = state.partition(":")  # an element's further state: element:sub
        el = net.elements[name]
        k = first(~np.isfinite(y[i]))
        if k is not None:
            what = sub or _STATE_WORDS.get(el.kind.state, "state")
            found.append((k, _STATE, lambda k=k, name=name, i=i, what=what: _element_issue(
                net, name, f"its {what} became {y[i][k]} at t = {t[k]:.6g}",
                code="not-finite")))
    for idx, name in enumerate(names):
        kind, _, rest = name.partition("[")
        if kind not in ("P", "Q", "V"):
            continue
        k = first(~np.isfinite(out[idx]))
        if k is None:
            continue
        subject = rest[:-1]
        if kind == "P":  # a node: told by the first element that touches it
            element = next((e for e, el in net.elements.items() if subject in el.nodes), None)
            if element is None:
                continue
            found.append((k, _PRESSURE, lambda k=k, idx=idx, element=element, subject=subject:
                          _element_issue(net, element, f"the pressure of its node {subject!r} "
                                         f"became {out[idx][k]} at t = {t[k]:.6g}",
                                         code="not-finite")))
        else:
            order = _FLOW if kind == "Q" else _VOLUME
            word = "flow" if kind == "Q" else "volume"
            found.append((k, order, lambda k=k, idx=idx, subject=subject, word=word:
                          _element_issue(net, subject, f"its {word} became {out[idx][k]} at "
                                         f"t = {t[k]:.6g}", code="not-finite")))
    if not found:
        return None
    _, _, make = min(found, key=lambda f: (f[0], f[1]))
    return make()


def check_run(model: Any, t: Any, y: np.ndarray, out: np.ndarray) -> None:
    """No result is returned that has left the physical or numerical domain."""
    issue = first_violation(model, t, y, out)
    if issue is not None:
        raise SimulationError(issue)


def parameter_error(net: Netlist, values: dict[str, float],
                    overrides: dict[str, float]) -> NetlistError:
    """Parameter values for which a part of the circuit fixed by the parameters alone is
    undefined or infinite: the element (or signal) and the field where that happens."""
    ground = {net.ground: 0.0}
    owners = [("element", el.name, fname, expr, el.field_lines.get(fname, el.line))
              for el in net.elements.values() for fname, expr in el.fields.items()]
    owners += [("signal", s.name, None, s.expr, s.line) for s in net.signals.values()
               if s.expr is not None]
    with_overrides = f" with {', '.join(f'{k} = {v:g}' for k, v in overrides.items())}" \
        if overrides else ""
    for kind, name, fname, expr, line in owners:
        try:
            ex.check_constant_parts(expr, values, ground)
        except ex.ExpressionError as exc:
            label = f"{fname} " if fname else ""
            return NetlistError(Issue(f"{label}cannot be evaluated{with_overrides}: {exc}",
                                      net.file, line, f"{kind} '{name}'", name, fname,
                                      "cannot-evaluate"))
    return NetlistError(Issue(f"the parameters{with_overrides} make a derived constant of the "
                              "circuit undefined or infinite", net.file, code="cannot-evaluate"))


def _cause(net: Netlist, ename: str, fname: str, overrides: dict[str, float] | None) -> str:
    """" (from the override R = -2)": the overrides a field's value depends on (through
    derived parameters too), or all of them when the field depends on none by name."""
    overrides = overrides or {}
    expr = net.elements[ename].fields.get(fname)
    behind = net.parameters_behind(expr.names, overrides) if expr is not None else []
    named = [k for k in behind if k in overrides] or list(overrides)
    if not named:
        return ""
    word = "override" if len(named) == 1 else "overrides"
    return f" (from the {word} {', '.join(f'{k} = {overrides[k]:g}' for k in named)})"


def check_constant_fields(model: Any, c: Any, overrides: dict[str, float] | None) -> None:
    """R, C and L that the parameters fix must be positive (``Program.constant_checks``:
    most are one of the run-time constants ``c`` or a number, read from ``Runtime``; the
    others a small expression of them, evaluated on the program)."""
    issues = []
    index = None  # the program's constants by symbol, for the first check that needs it
    for k, (ename, fname, at, number) in enumerate(model.runtime.constant_checks):
        if at is not None:
            value = c[at]
        elif number is not None:
            value = number
        else:
            expr = model.program.constant_checks[k][2]
            if index is None:
                index = {sym: i for i, sym in enumerate(model.program.c)}
            try:
                value = float(expr.xreplace({s: c[index[s]] for s in expr.free_symbols}))
            except (TypeError, ValueError, ArithmeticError):  # e.g. sympy's zoo, 1/0
                raise parameter_error(model.netlist, model.netlist.resolve_parameters(overrides),
                                      overrides or {}) from None
        if not value > 0:
            cause = _cause(model.netlist, ename, fname, overrides)
            issues.append(_element_issue(model.netlist, ename, f"{fname} must be positive, got "
                                         f"{value:g}{cause}", fname, code="not-positive"))
    if issues:
        raise NetlistError(issues)


def _outputs_at(model, c, t, y):
    return model.functions.outputs(np.asarray(t, dtype=float), np.asarray(y, dtype=float), c)


def implicit_failure(model: Any, guard: GuardedRhs, sol: Any) -> tuple[Issue, float] | None:
    """The implicit cluster whose Newton iteration failed where the run stopped, if that is
    why: the guard's last failure, or the backend's (a compiled integrator calls no Python),
    when no solve has succeeded since and it is not before the last step the solver kept:
    the issue and its time."""
    failed = guard.failed
    if failed is not None and isinstance(failed[2], ImplicitSolveError):
        k, t = failed[2].block, failed[2].t
    else:
        last = getattr(model.functions, "last_failure", None)
        if last is None:
            return None
        k, t = last
        if sol is not None and len(sol.t) and t < sol.t[-1]:
            return None
    block = model.equations.blocks[k]
    nodes = ", ".join(repr(n) for n in block.nodes)
    shown = block.elements[:6]
    more = f" and {len(block.elements) - len(shown)} more" if len(block.elements) > 6 else ""
    issue = _element_issue(
        model.netlist, block.elements[0],
        f"Newton's method finds no solution of the implicit algebra at compliance-free "
        f"node(s) {nodes} at t = {t:.6g}: the laws of {', '.join(shown)}{more} have no "
        "pressure there that balances the flows (a stenosis with S < 0 beyond its largest "
        "flow, a flow law with no root)", code="implicit-not-converged")
    return issue, t


def solver_error(model: Any, c: Any, guard: GuardedRhs, sol: Any,
                 reason: str) -> SimulationError:
    """Why a run failed: a violation on the way while the state was still finite, the
    implicit algebra that has no solution, the point where the equations failed, or else
    where it stopped and the largest flow there."""
    net = model.netlist
    c = list(c)
    implicit = implicit_failure(model, guard, sol)  # before any output solves again
    with np.errstate(all="ignore"):
        if implicit is None and sol is not None and len(sol.t) and model.runtime.n_blocks:
            # where the run stopped: do the implicit clusters have a solution there?
            _outputs_at(model, c, sol.t[-1:], sol.y[:, -1:])
            implicit = implicit_failure(model, guard, sol)
        if sol is not None and len(sol.t):
            finite = np.isfinite(sol.y).all(axis=0)
            n = int(np.argmin(finite)) if not finite.all() else len(sol.t)
            if implicit is not None:  # a violation before it is its cause
                n = min(n, int(np.searchsorted(sol.t, implicit[1], side="left")))
            t, y = sol.t[:n], sol.y[:, :n]
            issue = first_violation(model, t, y, _outputs_at(model, c, t, y)) if n else None
            if issue is not None:
                return SimulationError(issue)
        if implicit is not None:
            return SimulationError(implicit[0])
        if guard.failed is not None:
            t, y, exc = guard.failed
            issue = first_violation(model, [t], y[:, None], _outputs_at(model, c, [t], y[:, None]))
            if issue is not None:
                return SimulationError(Issue(
                    f"the run cannot go on: {issue.message}", issue.file, issue.line,
                    issue.subject, issue.element, issue.field, issue.code))
            if exc is not None:
                return SimulationError(Issue(f"the equations cannot be evaluated at t = {t:.6g}: "
                                             f"{exc}", net.file, code="cannot-evaluate"))
        if sol is None or not len(sol.t):
            return SimulationError(Issue(f"the solver stopped at the start: {reason}", net.file,
                                         code="solver-failed"))
        if not np.isfinite(sol.y).all():
            return SimulationError(first_violation(
                model, sol.t, sol.y, _outputs_at(model, c, sol.t, sol.y)))
        t, y = sol.t[-1], sol.y[:, -1]
        out = _outputs_at(model, c, [t], y[:, None])[:, 0]
    names = model.runtime.output_names
    flows = [(abs(out[i]), name[2:-1]) for i, name in enumerate(names) if name.startswith("Q[")]
    if not flows:
        return SimulationError(Issue(f"the solver failed at t = {t:.6g}: {reason}", net.file,
                                     code="solver-failed"))
    size, element = max(flows)
    return SimulationError(_element_issue(
        net, element, f"the solver failed at t = {t:.6g} ({reason}); the largest flow there is "
                      f"this element's, {size:.6g}", code="solver-failed"))
