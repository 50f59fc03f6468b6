"""Kirchhoff's laws and the element laws, turned into an explicit ODE system with sympy.

The result is a straight-line program: an ordered list of assignments (node pressures,
flows, cluster solutions) followed by the state derivatives, plus its sparse analytic
Jacobian obtained by forward accumulation through the same assignments. Every step is
local (a node, a chain, a cluster), so the work grows with the size of the circuit; no
symbolic matrix of the whole circuit is ever formed, let alone inverted.

The derivation starts only from a valid verdict of the analyser, and asks each element's
kind for its law through its role (``elements.Role``): a switching element's two
resistances make a chain's flow and its interior pressures piecewise, a flow law is
evaluated once the pressures it needs are known. A driven element (a capacitor across
pressure sources, an inductor in series with flow sources: ``Structure.driven``) holds no
state: its law is taken the other way round, from the time derivative of its sources'
signals, differentiated symbolically through the signals' assignments.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import sympy as sp

from . import expressions as ex
from . import symbolic
from .analysis import Chain, Structure, Verdict
from .elements import INFINITY, Role


ZERO = sp.Integer(0)


@dataclass
class Equations:
    name: str
    states: list[str]
    state_kinds: list[str]  # "pressure", "flow" or "volume"
    x: list[sp.Symbol]  # state symbols
    parameters: list[str]
    p: list[sp.Symbol]  # parameter symbols
    t: sp.Symbol
    assignments: list[tuple[sp.Symbol, sp.Expr]]
    rhs: list[sp.Expr]
    jacobian: dict[tuple[int, int], sp.Expr]
    initial: list[sp.Expr]  # initial state, in parameters
    pressures: dict[str, sp.Expr]
    flows: dict[str, sp.Expr]
    volumes: dict[str, sp.Expr]
    tables: list[tuple[tuple, tuple, bool]]
    positive: list[tuple[str, str, sp.Expr]]  # (element, field, expression) to stay > 0
    # elements that sources drive (no state): element -> [(source, sign)] (Structure.driven)
    driven: dict[str, list[tuple[str, int]]] = field(default_factory=dict)


class _Program:
    """An ordered list of assignments with fresh, readable symbol names."""

    def __init__(self):
        self.assignments: list[tuple[sp.Symbol, sp.Expr]] = []
        self.names: set[str] = set()

    def assign(self, name: str, expr) -> sp.Expr:
        expr = sp.sympify(expr)
        if expr.is_Atom:
            return expr
        base, i = name, 1
        while name in self.names:
            i += 1
            name = f"{base}_{i}"
        self.names.add(name)
        sym = symbolic.symbol(name)
        self.assignments.append((sym, expr))
        return sym


def derive(verdict: Verdict) -> Equations:
    """The equations of a circuit the analyser found valid; raises its issues otherwise."""
    return _Derivation(verdict.raise_if_invalid()).run()


class _Derivation:
    def __init__(self, s: Structure):
        self.s = s
        self.net = s.netlist
        self.prog = _Program()
        self.t = symbolic.T
        self.par = {n: symbolic.symbol(f"par_{n}") for n in self.net.parameters}
        self.sig: dict[str, sp.Expr] = {}
        self.x = {n: symbolic.symbol(f"x_{n}") for n in s.states}
        self.P: dict[str, sp.Expr] = {}
        self.Q: dict[str, sp.Expr] = {}
        self.tables: list = []
        self.fields: dict[str, dict[str, sp.Expr]] = {}
        self.conductance: dict[int, tuple] = {}
        self.fixed: dict[str, sp.Expr] = {}  # a driven element's flow or pressure across
        self.driven_laws: dict[str, sp.Expr] = {}  # and the other quantity of its law
        self.signal_rates: dict[sp.Symbol, sp.Expr] = {}
        self.signal_definitions: dict[sp.Symbol, sp.Expr] = {}

    # --- expressions ---------------------------------------------------------------
    def sympy(self, expr: ex.Expression):
        def name_symbol(name):
            return self.par[name] if name in self.par else self.sig[name]

        def node_pressure(node):
            return self.P[node]

        return ex.to_sympy(expr, name_symbol, node_pressure, self.t)

    def signals(self):
        done: set[str] = set()

        def visit(name):
            if name in done:
                return
            sig = self.net.signals[name]
            for dep in sorted(sig.names & set(self.net.signals)):
                visit(dep)
            if sig.is_table:
                self.tables.append((sig.table_t, sig.table_v, sig.periodic))
                value = symbolic.Table(sp.Integer(len(self.tables) - 1), self.t)
            else:
                value = self.sympy(sig.expr)
            self.sig[name] = self.prog.assign(f"sig_{name}", value)
            done.add(name)

        for name in self.net.signals:
            visit(name)

    def element_fields(self, name, with_pressures: bool):
        """The sympy value of every field of an element, defaults filled in."""
        el = self.net.elements[name]
        values = {}
        for fname, fspec in el.kind.fields.items():
            if fname in el.fields:
                if el.fields[fname].nodes and not with_pressures:
                    continue
                values[fname] = self.sympy(el.fields[fname])
            elif fspec.default is not None:
                values[fname] = sp.Float(fspec.default)
        return values

    # --- the derivation -------------------------------------------------------------
    def run(self) -> Equations:
        s, net = self.s, self.net
        self.signals()
        for name in net.elements:  # fields without pressures can be built right away
            self.fields[name] = self.element_fields(name, with_pressures=False)

        # offsets of every node from the root of its pressure tree
        offset = {}
        for node in s.order:
            if node not in s.parent:
                offset[node] = ZERO
                continue
            up, ename = s.parent[node]
            el = net.elements[ename]
            across = self.prog.assign(f"dP_{ename}", self.pressure_across(ename))
            offset[node] = offset[up] + (across if node == el.nodes[0] else -across)
        self.offset = offset

        for node in s.group_nodes[s.ground_root]:
            self.P[node] = self.prog.assign(f"P_{node}", offset[node])

        # flows that inductors and flow sources push into each group, in element order
        self.injected: dict[str, list[sp.Expr]] = {}
        for name, el in net.elements.items():
            if s.roles[name] is not Role.FLOW:
                continue
            q = self.fixed_flow(name)
            ra, rb = s.root[el.nodes[0]], s.root[el.nodes[1]]
            if ra != rb:
                self.injected.setdefault(ra, []).append(q)
                self.injected.setdefault(rb, []).append(-q)

        chains_at: dict[str, list[int]] = {}  # group root -> indices of the chains at it
        waiting: dict[str, list[int]] = {}  # node -> chains that need its pressure
        for i, chain in enumerate(s.chains):
            for end in {s.root[chain.a], s.root[chain.b]}:
                chains_at.setdefault(end, []).append(i)
            for node in self.chain_nodes(chain):
                waiting.setdefault(node, []).append(i)
        self.chain_flow: dict[int, sp.Expr] = {}
        done_chains: set[int] = set()

        def settle_chains(candidates):
            """Flows of chains whose end pressures are all known now, in chain order.

            Only chains waiting on a pressure found since the last pass can have become
            ready, so only those are looked at (looking at all of them after every cluster
            would make the derivation quadratic). A chain unblocked by an interior pressure
            of a chain after it waits for the next pass, as it would in a full sweep.
            """
            heap = sorted(set(candidates))
            later = []
            while heap:
                i = heapq.heappop(heap)
                chain = s.chains[i]
                if i in done_chains or chain.a not in self.P or chain.b not in self.P:
                    continue
                if not self.pressures_known(chain):
                    continue
                self.chain(i, chain)
                done_chains.add(i)
                for node in chain.interior:
                    for j in waiting.get(node, ()):
                        if j > i:
                            heapq.heappush(heap, j)
                        else:
                            later.append(j)
            return later

        later = settle_chains(range(len(s.chains)))
        for cluster in s.clusters:
            self.solve_cluster(cluster, chains_at)
            found = [node for r in cluster for node in s.group_nodes[r]]
            later = settle_chains(later + [i for node in found for i in waiting.get(node, ())])
        assert len(done_chains) == len(s.chains)

        for name in s.flow_laws:  # explicit: every pressure is known by now
            el = net.elements[name]
            a, b = el.nodes
            f = self.element_fields(name, with_pressures=True)
            self.fields[name] = f
            self.Q[name] = self.prog.assign(f"Q_{name}",
                                            el.kind.flow_of_pressures(f, self.P[a] - self.P[b]))
        self.tree_flows()
        for name, el in net.elements.items():
            if s.roles[name] is Role.FLOW:
                self.Q[name] = self.prog.assign(f"Q_{name}", self.fixed_flow(name))
        rhs = []
        for name in s.states:
            el = net.elements[name]
            a, b = el.nodes
            rhs.append(el.kind.derivative(self.fields[name], self.x[name], self.Q[name],
                                          self.P[a] - self.P[b]))
        volumes = {}
        for name, el in net.elements.items():
            v = el.kind.volume(self.fields[name], self.x.get(name, self.fixed.get(name)))
            if v is not None:
                volumes[name] = v

        xs = [self.x[n] for n in s.states]
        jac = _jacobian(self.prog.assignments, rhs, xs)
        initial = []
        for name in s.states:
            el = net.elements[name]
            fname = el.kind.initial_field
            initial.append(self.fields[name].get(fname, ZERO))
        positive = []
        for name, el in net.elements.items():
            for fname, fspec in el.kind.fields.items():
                if fspec.positive and fname in self.fields[name]:
                    positive.append((name, fname, self.fields[name][fname]))
        return Equations(
            name=net.name, states=list(s.states),
            state_kinds=[net.elements[n].kind.state for n in s.states], x=xs,
            parameters=list(net.parameters), p=[self.par[n] for n in net.parameters], t=self.t,
            assignments=self.prog.assignments, rhs=rhs, jacobian=jac, initial=initial,
            pressures={n: self.P[n] for n in net.nodes}, flows={n: self.Q[n] for n in net.elements},
            volumes=volumes, tables=self.tables, positive=positive, driven=dict(s.driven))

    # --- what pressure-fixing and flow-fixing elements fix ------------------------------
    def pressure_across(self, name) -> sp.Expr:
        """The pressure across an element of the forest (a driven inductor's: L dQ/dt)."""
        if name in self.s.driven:
            return self.driven_law(name)
        el = self.net.elements[name]
        return el.kind.pressure_across(self.fields[name], self.x.get(name))

    def fixed_flow(self, name) -> sp.Expr:
        """The flow of a flow-fixing element (a driven capacitor's: C d(dp)/dt)."""
        if name in self.s.driven:
            return self.driven_law(name)
        el = self.net.elements[name]
        return el.kind.flow(self.fields[name], self.x.get(name))

    def driven_law(self, name) -> sp.Expr:
        """A driven element's law the other way round: its sources fix its flow (pressure
        across), the time derivative of that gives its pressure across (flow)."""
        if name not in self.driven_laws:
            total = ZERO
            for source, sign in self.s.driven[name]:
                kind, f = self.net.elements[source].kind, self.fields[source]
                value = (kind.flow(f, None) if self.s.roles[source] is Role.FLOW
                         else kind.pressure_across(f, None))
                total += sign * value
            self.fixed[name] = fixed = self.prog.assign(f"fixed_{name}", total)
            rate = self.prog.assign(f"rate_{name}", self.time_derivative(total))
            el = self.net.elements[name]
            self.driven_laws[name] = el.kind.driven(self.fields[name], rate)
        return self.driven_laws[name]

    def time_derivative(self, expr) -> sp.Expr:
        """d/dt of an expression of t, signals and parameters, by the chain rule through the
        signals' assignments (a table's derivative is its slope, ``symbolic.TableSlope``)."""
        expr = sp.sympify(expr)
        total = sp.diff(expr, self.t)
        if not self.signal_definitions:  # the signals' assignments, made before any law
            signals = set(self.sig.values())
            self.signal_definitions = {s: e for s, e in self.prog.assignments if s in signals}
        for sym in sorted(expr.free_symbols & self.signal_definitions.keys(),
                          key=lambda x: x.name):
            partial = sp.diff(expr, sym)
            if partial != 0:
                total += partial * self.signal_rate(sym)
        return total

    def signal_rate(self, sym: sp.Symbol) -> sp.Expr:
        if sym not in self.signal_rates:
            self.signal_rates[sym] = self.prog.assign(
                f"d{sym.name}", self.time_derivative(self.signal_definitions[sym]))
        return self.signal_rates[sym]

    def chain_nodes(self, chain):
        """The nodes whose pressures a chain's flow needs: its ends and those its R reads."""
        nodes = {chain.a, chain.b}
        for ename in chain.elements:
            for fexpr in self.net.elements[ename].fields.values():
                nodes.update(fexpr.nodes)
        return nodes

    def pressures_known(self, chain):
        for ename in chain.elements:
            for fexpr in self.net.elements[ename].fields.values():
                if any(node not in self.P for node in fexpr.nodes):
                    return False
        return True

    def resistance_fields(self, ename):
        """Fields of a resistive element, pressure-dependent ones included (now known)."""
        if any(e.nodes for e in self.net.elements[ename].fields.values()):
            self.fields[ename] = self.element_fields(ename, with_pressures=True)
        return self.fields[ename]

    def chain_resistances(self, chain: Chain):
        """(forward, reverse) total resistance of a chain; None where an ideal valve blocks."""
        totals = []
        for direction in (1, -1):
            total = ZERO
            for ename, sign in zip(chain.elements, chain.signs):
                el = self.net.elements[ename]
                r = el.kind.resistance(self.resistance_fields(ename), forward=(sign == direction))
                if r is INFINITY:
                    total = None
                    break
                total = total + r
            totals.append(total)
        return totals

    def chain_conductances(self, i, chain):
        """Conductance of a chain when the flow is positive (a -> b) and when negative."""
        if i in self.conductance:
            return self.conductance[i]
        rf, rr = self.chain_resistances(chain)
        gf = ZERO if rf is None else self.prog.assign(f"G_{chain.elements[0]}", 1 / rf)
        if rf is not None and rf == rr:
            gr = gf
        else:
            gr = ZERO if rr is None else self.prog.assign(f"Gr_{chain.elements[0]}", 1 / rr)
        self.conductance[i] = (gf, gr)
        return gf, gr

    def chain(self, i, chain: Chain):
        gf, gr = self.chain_conductances(i, chain)
        drop = self.P[chain.a] - self.P[chain.b]
        if gf == gr:
            q = gf * drop
        else:
            q = sp.Piecewise((gf * drop, sp.Gt(drop, 0)), (gr * drop, True))
        q = self.prog.assign(f"Q_{chain.name.replace('+', '_')}" if len(chain.elements) == 1
                             else f"Qchain_{chain.elements[0]}", q)
        self.chain_flow[i] = q
        for ename, sign in zip(chain.elements, chain.signs):
            self.Q[ename] = q if sign == 1 else self.prog.assign(f"Q_{ename}", -q)
        if not chain.interior:
            return
        # interior pressures: from a up to an ideal valve, from b back to it
        resist = []
        blocked = None
        for j, (ename, sign) in enumerate(zip(chain.elements, chain.signs)):
            kind = self.net.elements[ename].kind
            f = self.resistance_fields(ename)
            if kind.role is Role.SWITCHING:
                backward = kind.resistance(f, False)
                if backward is INFINITY:
                    blocked = j
                    resist.append(None)
                    continue
                r = sp.Piecewise((kind.resistance(f, True), sp.Gt(sign * q, 0)), (backward, True))
            else:
                r = kind.resistance(f, True)
            resist.append(r)
        for k, node in enumerate(chain.interior):  # node k lies after element k
            if blocked is None or k < blocked:
                value = self.P[chain.a] - q * sp.Add(*resist[:k + 1])
            else:
                value = self.P[chain.b] + q * sp.Add(*resist[k + 1:])
            self.P[node] = self.prog.assign(f"P_{node}", value)

    # --- clusters of unknown pressures ---------------------------------------------------
    def solve_cluster(self, cluster: list[str], chains_at):
        s = self.s
        edges = []  # (group root, other root or None, chain index, sign of a-end, gpos, gneg, d0)
        seen = set()
        for r in cluster:
            for i in chains_at.get(r, []):
                if i in seen:
                    continue
                seen.add(i)
                chain = s.chains[i]
                ra, rb = s.root[chain.a], s.root[chain.b]
                if ra == rb:
                    continue  # both ends in one group: no net flow out of it
                gf, gr = self.chain_conductances(i, chain)
                edges.append((chain, ra, rb, gf, gr))
        injections = {r: sp.Add(*self.injected.get(r, ())) for r in cluster}
        piecewise = any(gf != gr for _, _, _, gf, gr in edges)
        if piecewise:
            assert len(cluster) == 1  # a valid verdict has no switching element in a larger one
            self.solve_piecewise_node(cluster[0], edges, injections[cluster[0]])
        else:
            self.solve_linear(cluster, edges, injections)
        for r in cluster:
            for node in s.group_nodes[r]:
                if node != r:
                    self.P[node] = self.prog.assign(f"P_{node}", self.P[r] + self.offset[node])

    def solve_linear(self, cluster, edges, injections):
        """Sparse Gaussian elimination, minimum degree first, each step an assignment."""
        s = self.s
        members = set(cluster)
        A = {r: {} for r in cluster}  # A[r][q]: coefficient of u_q in the KCL of group r
        c = {r: injections[r] for r in cluster}
        for chain, ra, rb, g, _ in edges:
            for here_end, there_end in ((chain.a, chain.b), (chain.b, chain.a)):
                here, there = s.root[here_end], s.root[there_end]
                if here not in members:
                    continue
                # outflow g * (P(here_end) - P(there_end)), P = u_root + offset
                A[here][here] = A[here].get(here, ZERO) + g
                c[here] += g * self.offset[here_end]
                if there in members:
                    A[here][there] = A[here].get(there, ZERO) - g
                    c[here] -= g * self.offset[there_end]
                else:
                    c[here] -= g * self.P[there_end]
        remaining = list(cluster)
        solved = []  # (r, expression of u_r in the unknowns eliminated after it)
        u = {r: symbolic.symbol(f"u_{r}") for r in cluster}
        while remaining:
            r = min(remaining, key=lambda q: (len(A[q]), cluster.index(q)))
            remaining.remove(r)
            pivot = self.prog.assign(f"inv_{r}", 1 / A[r][r])
            others = {q: a for q, a in A.pop(r).items() if q != r}
            solved.append((r, -(c[r] + sp.Add(*(a * u[q] for q, a in others.items()))) * pivot))
            for q in others:  # the structure is symmetric: q's row holds r too
                factor = A[q].pop(r)
                for k, a in others.items():
                    A[q][k] = self.prog.assign(f"A_{q}_{k}", A[q].get(k, ZERO) - factor * a * pivot)
                c[q] = self.prog.assign(f"c_{q}", c[q] - factor * c[r] * pivot)
        for r, expr in reversed(solved):
            self.P[r] = self.prog.assign(f"P_{r}", expr.xreplace(
                {u[q]: self.P[q] for q in cluster if q in self.P}))

    def solve_piecewise_node(self, r, edges, injection):
        """One compliance-free pressure behind valves, solved exactly.

        The net outflow f(u) is increasing and piecewise linear in the node pressure u,
        with a kink where each valve chain changes direction. Each chain's direction at the
        solution follows from the sign of f at its own kink, which is explicit.
        """
        s = self.s
        terms = []  # (other pressure - offset, conductance when outflow > 0, when < 0)
        for chain, ra, rb, gf, gr in edges:
            if ra == r:
                terms.append((self.P[chain.b] - self.offset[chain.a], gf, gr))
            else:
                terms.append((self.P[chain.a] - self.offset[chain.b], gr, gf))

        def outflow_at(u):
            total = injection
            for kink, gpos, gneg in terms:
                d = u - kink
                g = gpos if gpos == gneg else sp.Piecewise((gpos, sp.Gt(d, 0)), (gneg, True))
                total += g * d
            return total

        chosen = []
        for k, (kink, gpos, gneg) in enumerate(terms):
            if gpos == gneg:
                chosen.append(gpos)
                continue
            f_kink = self.prog.assign(f"f_{r}_{k}", outflow_at(kink))
            chosen.append(self.prog.assign(f"g_{r}_{k}",
                                           sp.Piecewise((gpos, sp.Lt(f_kink, 0)), (gneg, True))))
        total_g = sp.Add(*chosen)
        value = (sp.Add(*(g * kink for g, (kink, _, _) in zip(chosen, terms))) - injection) / total_g
        self.P[r] = self.prog.assign(f"P_{r}", value)

    # --- flows through pressure-fixing elements --------------------------------------
    def tree_flows(self):
        """Kirchhoff's current law at each tree node, from the leaves up."""
        s, net = self.s, self.net
        # the terms of the known outflow from each node, summed once when it is complete
        # (adding them up one by one would be quadratic at a node like ground)
        outflow: dict[str, list[sp.Expr]] = {n: [] for n in s.order}
        for i, chain in enumerate(s.chains):
            q = self.chain_flow[i]
            outflow[chain.a].append(q)
            outflow[chain.b].append(-q)
        for name, el in net.elements.items():
            if s.roles[name] is Role.FLOW:
                q = self.fixed_flow(name)
                outflow[el.nodes[0]].append(q)
                outflow[el.nodes[1]].append(-q)
        for name in s.flow_laws:
            a, b = net.elements[name].nodes
            outflow[a].append(self.Q[name])
            outflow[b].append(-self.Q[name])
        for node in reversed(s.order):
            if node not in s.parent:
                continue
            up, ename = s.parent[node]
            a, _ = net.elements[ename].nodes
            leaving = -sp.Add(*outflow[node])  # flow leaving `node` through its parent element
            q = leaving if node == a else -leaving
            self.Q[ename] = self.prog.assign(f"Q_{ename}", q)
            outflow[up].append(-leaving)


def _jacobian(assignments, rhs, xs):
    """Sparse d(rhs)/dx by forward accumulation through the assignments."""
    index = {x: j for j, x in enumerate(xs)}
    deriv: dict[sp.Symbol, dict[int, sp.Expr]] = {}

    def gradient(expr):
        grad: dict[int, sp.Expr] = {}
        linear = _linear_coefficients(expr)
        for sym in expr.free_symbols:
            if sym in index:
                d = linear[sym] if linear is not None else sp.diff(expr, sym)
                if d != 0:
                    grad[index[sym]] = grad.get(index[sym], ZERO) + d
            elif sym in deriv and deriv[sym]:
                d = linear[sym] if linear is not None else sp.diff(expr, sym)
                if d == 0:
                    continue
                for j, dj in deriv[sym].items():
                    grad[j] = grad.get(j, ZERO) + d * dj
        return grad

    for sym, expr in assignments:
        deriv[sym] = gradient(expr)
    jac = {}
    for i, expr in enumerate(rhs):
        for j, d in gradient(sp.sympify(expr)).items():
            if d != 0:
                jac[(i, j)] = d
    return jac


def _linear_coefficients(expr):
    """{symbol: coefficient} of a sum of number * symbol terms, else None.

    Most assignments of a large circuit are such sums (a junction pressure, a flow); their
    derivatives are read off here, the same numbers ``sp.diff`` would return, at a small
    part of its cost.
    """
    coefficients = {}
    for term in expr.args if expr.is_Add else (expr,):
        if term.is_Number:
            continue
        if term.is_Symbol:
            coefficients[term] = sp.S.One
        elif (term.is_Mul and len(term.args) == 2 and term.args[0].is_Number
              and term.args[1].is_Symbol):
            coefficients[term.args[1]] = term.args[0]
        else:
            return None
    return coefficients
