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

Implicit algebra. Where a cluster of compliance-free pressures is not linear in itself (a
stenosis or another flow law at a junction, a tube law of the node's own pressure,
clusters that need each other's pressures), its pressures stay unknowns ``z`` and the
derivation writes a :class:`Block`: each group's residual (its net outflow) and the Newton
step -G^-1 g, G = dg/dz eliminated as a straight line over the cluster alone. The generated
code solves each block by Newton's method inside every right-hand-side evaluation
(:mod:`e2h_netlist.codegen.newton`, the same loop in numpy and C), from the last solution.
This was chosen over a DAE integrator (SUNDIALS IDA) because the circuit stays an ODE in its
states: every integrator (scipy's, CVODE in the compiled driver), the periodic steady state
and restarts work unchanged, explicit circuits generate exactly the code they did, and the
implicit part is local and small (one unknown per junction of a vessel tree), so solving
each cluster on its own, in dependency order, costs work in proportion to the circuit. The
Jacobian stays exact: dz/dx = -G^-1 dg/dx per block, by the implicit-function theorem,
solved by the same sparse elimination of that block's G (:func:`_jacobian`); no matrix of
the whole circuit is formed or inverted.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import sympy as sp

from . import expressions as ex
from . import symbolic
from .analysis import Chain, Structure, Verdict
from .elements import INFINITY, MODE, Role


ZERO = sp.Integer(0)


@dataclass
class Equations:
    name: str
    states: list[str]
    state_kinds: list[str]  # "pressure", "flow", "volume", or a further state's name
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
    # implicit clusters, in the order they are solved; empty for an explicit circuit
    blocks: list[Block] = field(default_factory=list)
    jac_assignments: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    bound_outputs: dict[str, sp.Expr] = field(default_factory=dict)  # "D[ST]" -> expression
    # the slopes of laws' functions, each assigned just after its law: assignment number
    # (from 1) -> [(symbol, expression)]; Jacobian entries and Newton steps use them
    slopes: dict[int, list[tuple[sp.Symbol, sp.Expr]]] = field(default_factory=dict)
    # the elements whose laws are locked to a discrete mode (``ElementKind.modes``):
    # (element, its mode, a run-time constant; the index of its state; its switching
    # function and the mode its state alone calls for, in the assigned symbols)
    modes: list[tuple[str, sp.Symbol, int, sp.Expr, sp.Expr]] = field(default_factory=list)

    @property
    def z(self) -> list[sp.Symbol]:
        """The unknowns of every implicit cluster, in order."""
        return [z for b in self.blocks for z in b.z]


@dataclass
class Block:
    """One implicit cluster: unknown pressures ``z`` with residuals (net outflows of their
    groups) that vanish at the solution, and the Newton step -G^-1 g, G = dg/dz, as a
    straight line (``step_assignments`` then ``step``); the generated step function returns
    the residuals, the step and the residuals' ``scales``. ``residuals`` and ``step`` are in
    t, the states, the parameters and the unknowns of this and earlier blocks."""

    z: list[sp.Symbol]
    nodes: list[str]  # the node whose pressure each unknown is (its group's root)
    elements: list[str]  # the elements whose laws make up the residuals
    residuals: list[sp.Expr]
    step: list[sp.Expr] = field(default_factory=list)
    step_assignments: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    end: int = 0  # the residuals are complete after this many assignments
    # where Newton's method starts when the last solution does not do: each unknown's
    # known neighbour pressures, averaged (a law is defined at no pressure drop)
    guess: list[sp.Expr] = field(default_factory=list)
    # the sum of the magnitudes of each residual's terms: a residual is balanced where it is
    # below a small fraction of that (newton.BALANCE), whatever the units of the flows
    scales: list[sp.Expr] = field(default_factory=list)


class _Program:
    """An ordered list of assignments with fresh, readable symbol names."""

    def __init__(self, names: set[str] | None = None):
        self.assignments: list[tuple[sp.Symbol, sp.Expr]] = []
        self.names: set[str] = set() if names is None else names  # shared: one namespace

    def assign(self, name: str, expr, always: bool = False) -> sp.Expr:
        expr = sp.sympify(expr)
        if expr.is_Atom and not always:
            return expr
        base, i = name, 1
        while name in self.names:
            i += 1
            name = f"{base}_{i}"
        self.names.add(name)
        sym = symbolic.symbol(name)
        self.assignments.append((sym, expr))
        return sym


def state_kind(net, state: str) -> str:
    """What a state is: its element kind's ``state`` ("pressure", "flow", "volume"), or the
    name of an element's further state (``element:radius`` is "radius")."""
    element, _, sub = state.partition(":")
    return sub or net.elements[element].kind.state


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
        self.mode: dict[str, sp.Expr] = {}  # the mode of each element locked to one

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
        if el.kind.modes:
            if name not in self.mode:  # a run-time constant (1 until a run sets it)
                self.mode[name] = self.prog.assign(f"mode_{name}", sp.Integer(1), always=True)
            values[MODE] = self.mode[name]
        return values

    # --- the derivation -------------------------------------------------------------
    def run(self) -> Equations:
        s, net = self.s, self.net
        self.signals()
        for name in net.elements:  # fields without pressures can be built right away
            self.fields[name] = self.element_fields(name, with_pressures=False)

        # offsets of every node from the root of its pressure tree; below an element whose
        # law reads node pressures (in ground's tree, the analyser checked) they wait for
        # those pressures
        offset = {}
        waits = []
        for node in s.order:
            if node not in s.parent:
                offset[node] = ZERO
                continue
            up, ename = s.parent[node]
            if up not in offset or any(e.nodes for e in net.elements[ename].fields.values()):
                waits.append(node)
                continue
            offset[node] = offset[up] + self.forest_across(node)
        self.offset = offset

        for node in s.group_nodes[s.ground_root]:
            if node in offset:
                self.P[node] = self.prog.assign(f"P_{node}", offset[node])
        while waits:  # each pass settles those whose parent and read pressures are known
            ready = [n for n in waits if s.parent[n][0] in self.P and
                     all(m in self.P for e in net.elements[s.parent[n][1]].fields.values()
                         for m in e.nodes)]
            assert ready, "the analyser refuses a forest whose laws read in a cycle"
            for node in ready:
                ename = s.parent[node][1]
                self.fields[ename] = self.element_fields(ename, with_pressures=True)
                offset[node] = offset[s.parent[node][0]] + self.forest_across(node)
                self.P[node] = self.prog.assign(f"P_{node}", offset[node])
            waits = [n for n in waits if n not in offset]

        # flows that inductors and flow sources push into each group, in element order
        self.injected: dict[str, list[sp.Expr]] = {}
        self.flow_elements_at: dict[str, list[str]] = {}  # group root -> flow elements at it
        self.element_order = {name: i for i, name in enumerate(net.elements)}
        for name, el in net.elements.items():
            if s.roles[name] is not Role.FLOW:
                continue
            for r in {s.root[n] for n in el.nodes}:
                self.flow_elements_at.setdefault(r, []).append(name)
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
        self.done_chains = done_chains
        self.blocks: list[Block] = []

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
        laws_at: dict[str, list[str]] = {}  # group root -> flow laws between groups at it
        for name in s.linking:
            for end in {s.root[n] for n in net.elements[name].nodes}:
                laws_at.setdefault(end, []).append(name)
        for k, cluster in enumerate(s.clusters):
            if s.implicit[k]:
                self.solve_implicit(cluster, chains_at, laws_at)
            else:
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
        bound_outputs = {}
        for name, el in net.elements.items():
            if el.kind.bounds:
                a, b = el.nodes
                for letter, e in el.kind.bound_outputs(self.fields[name], self.Q[name],
                                                       self.P[a] - self.P[b]).items():
                    bound_outputs[f"{letter}[{name}]"] = e
        rates = {}
        for name in s.states:
            if name not in net.elements:  # an element's further state: its rate is below
                continue
            el = net.elements[name]
            a, b = el.nodes
            rate = el.kind.derivative(self.fields[name], self.state_of(name), self.Q[name],
                                      self.P[a] - self.P[b])
            if el.kind.internal_states:
                rates.update({name if sub == el.kind.state else f"{name}:{sub}": r
                              for sub, r in rate.items()})
            else:
                rates[name] = rate
        rhs = [rates[name] for name in s.states]
        modes = []
        for i, name in enumerate(s.states):
            el = net.elements.get(name)  # (an element's further state: none has a mode)
            if el is not None and el.kind.modes:
                a, b = el.nodes
                f, x, across = self.fields[name], self.x[name], self.P[a] - self.P[b]
                modes.append((name, self.mode[name], i, el.kind.mode_switch(f, x, across),
                              el.kind.mode_of_state(f, x, across)))
        volumes = {}
        for name, el in net.elements.items():
            state = self.state_of(name)
            v = el.kind.volume(self.fields[name], self.fixed.get(name) if state is None else state)
            if v is not None:
                volumes[name] = v

        xs = [self.x[n] for n in s.states]
        jac_prog = _Program(self.prog.names)
        slopes: dict[int, list[tuple[sp.Symbol, sp.Expr]]] = {}
        jac = _jacobian(self.prog.assignments, rhs, xs, self.blocks, jac_prog, slopes)
        initial = []
        for name in s.states:
            element, _, sub = name.partition(":")
            kind = net.elements[element].kind
            fname = kind.internal_states[sub] if sub else kind.initial_field
            initial.append(self.fields[element].get(fname, ZERO))
        positive = []
        for name, el in net.elements.items():
            for fname, fspec in el.kind.fields.items():
                if fspec.positive and fname in self.fields[name]:
                    positive.append((name, fname, self.fields[name][fname]))
        return Equations(
            name=net.name, states=list(s.states),
            state_kinds=[state_kind(net, n) for n in s.states], x=xs,
            parameters=list(net.parameters), p=[self.par[n] for n in net.parameters], t=self.t,
            assignments=self.prog.assignments, rhs=rhs, jacobian=jac, initial=initial,
            pressures={n: self.P[n] for n in net.nodes}, flows={n: self.Q[n] for n in net.elements},
            volumes=volumes, tables=self.tables, positive=positive, driven=dict(s.driven),
            blocks=self.blocks, jac_assignments=jac_prog.assignments, slopes=slopes,
            bound_outputs=bound_outputs, modes=modes)

    # --- what pressure-fixing and flow-fixing elements fix ------------------------------
    def forest_across(self, node) -> sp.Expr:
        """P(node) - P(parent) along the element of the forest that joins them."""
        ename = self.s.parent[node][1]
        across = self.prog.assign(f"dP_{ename}", self.pressure_across(ename))
        return across if node == self.net.elements[ename].nodes[0] else -across

    def pressure_across(self, name) -> sp.Expr:
        """The pressure across an element of the forest (a driven inductor's: L dQ/dt)."""
        if name in self.s.driven:
            return self.driven_law(name)
        el = self.net.elements[name]
        return el.kind.pressure_across(self.fields[name], self.state_of(name))

    def fixed_flow(self, name) -> sp.Expr:
        """The flow of a flow-fixing element (a driven capacitor's: C d(dp)/dt)."""
        if name in self.s.driven:
            return self.driven_law(name)
        el = self.net.elements[name]
        return el.kind.flow(self.fields[name], self.state_of(name))

    def state_of(self, name):
        """An element's state symbol (None without one); for a kind with further states,
        a mapping of each state's name (``kind.state`` included) to its symbol."""
        kind = self.net.elements[name].kind
        if name not in self.x or not kind.internal_states:
            return self.x.get(name)
        return {kind.state: self.x[name],
                **{sub: self.x[f"{name}:{sub}"] for sub in kind.internal_states}}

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

    # --- implicit clusters ----------------------------------------------------------
    def solve_implicit(self, cluster: list[str], chains_at, laws_at):
        """Unknown pressures whose balances are not linear in them, left as unknowns ``z``.

        Each group's residual is its net outflow: the flows of the chains and flow laws that
        leave it, less what inductors and flow sources push in. The generated code finds
        the ``z`` where every residual vanishes by Newton's method (:class:`Block`), and the
        Jacobian follows from the implicit-function theorem (:func:`_jacobian`).
        """
        s, net = self.s, self.net
        zs = [symbolic.symbol(f"z_{r}") for r in cluster]
        members = set(cluster)
        for r, z in zip(cluster, zs):
            self.P[r] = z
            for node in s.group_nodes[r]:
                if node != r:
                    self.P[node] = self.prog.assign(f"P_{node}", z + self.offset[node])
        # what leaves each group through inductors and flow sources (``injected`` holds each
        # flow at the group it leaves, and its negative at the one it enters)
        outflow = {r: list(self.injected.get(r, ())) for r in cluster}
        around: dict[str, list[sp.Expr]] = {r: [] for r in cluster}  # known neighbours
        elements: list[str] = []
        seen = set()
        for r in cluster:
            for i in chains_at.get(r, []):
                chain = s.chains[i]
                ra, rb = s.root[chain.a], s.root[chain.b]
                if i in seen or ra == rb:
                    continue
                seen.add(i)
                self.chain(i, chain)
                self.done_chains.add(i)
                elements += chain.elements
                q = self.chain_flow[i]
                self.neighbours(around, members, chain.a, chain.b)
                if ra in members:
                    outflow[ra].append(q)
                if rb in members:
                    outflow[rb].append(-q)
            for name in laws_at.get(r, []):
                if name in self.Q:
                    continue
                el = net.elements[name]
                a, b = el.nodes
                f = self.element_fields(name, with_pressures=True)
                self.fields[name] = f
                q = self.prog.assign(f"Q_{name}", el.kind.flow_of_pressures(f, self.P[a] - self.P[b]))
                self.Q[name] = q
                self.neighbours(around, members, a, b)
                elements.append(name)
                if s.root[a] in members:
                    outflow[s.root[a]].append(q)
                if s.root[b] in members:
                    outflow[s.root[b]].append(-q)
        pushing = {name for r in cluster for name in self.flow_elements_at.get(r, ())}
        elements += sorted(pushing, key=self.element_order.get)  # for the messages
        residuals = [self.prog.assign(f"g_{r}", sp.Add(*outflow[r]), always=True)
                     for r in cluster]
        scales = [sp.Add(*(sp.Abs(q) for q in outflow[r])) for r in cluster]
        guess = [sp.Add(*around[r]) / len(around[r]) if around[r] else ZERO for r in cluster]
        self.blocks.append(Block(zs, list(cluster), elements, residuals,
                                 end=len(self.prog.assignments), guess=guess,
                                 scales=scales))

    def neighbours(self, around, members, a, b):
        """The known pressure at each end of an edge, less its offset, for the other end's
        unknown (a start of Newton's method)."""
        s = self.s
        ra, rb = s.root[a], s.root[b]
        if ra in members and rb not in members:
            around[ra].append(self.P[b] - self.offset[a])
        elif rb in members and ra not in members:
            around[rb].append(self.P[a] - self.offset[b])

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
        for name in s.flow_laws + s.linking:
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


# at or below this, the slope of a root sqrt(u) (of any u**e, e < 0 fractional) is taken as 0
TINY = sp.Float(1e-100)


def _regularised(d: sp.Expr) -> sp.Expr:
    """A derivative with every negative fractional power of a varying base kept finite.

    The slope of sqrt(u) is unbounded where u reaches 0 (an orifice or flow law where the
    flow starts, a stenosis without a linear loss at no flow). Wherever u > TINY the
    derivative is the exact one; at and beyond the kink u**e is taken as 0, the slope from
    the side where the law is flat (no flow), where the unregularised expression is infinite,
    or 0 * infinite, i.e. NaN, in C and a ZeroDivisionError in Python. The power's own base is
    kept at TINY there too, so that it is finite whichever branch the generated code computes
    first (common subexpressions are computed before the branch is known). An integrator's
    Newton matrix thus never holds an infinite (or 1e50) entry at the kink; the implicit
    clusters' Newton iteration falls back on bisection where the slope vanishes.
    """
    if not d.has(sp.Pow):
        return d

    def unbounded(e):
        return (e.is_Pow and e.exp.is_Rational and not e.exp.is_integer and e.exp < 0
                and not e.base.is_number)

    def bounded(e):
        if _above_tiny(e.base):  # as sympy would find, at a small part of its cost
            return e
        inside = sp.Gt(e.base, TINY)
        return sp.Piecewise((sp.Pow(sp.Piecewise((e.base, inside), (TINY, True)), e.exp),
                             inside), (sp.Integer(0), True))

    return d.replace(unbounded, bounded)


def _above_tiny(base: sp.Expr) -> bool:
    """Whether ``base`` is plainly above TINY: a sum of a number above it and terms that are
    positive numbers times absolute values (a stenosis's R^2 + 4 S |dp| with S > 0). False
    says nothing (sympy's relation decides then)."""
    if not base.is_Add:
        return False
    above = False
    for term in base.args:
        if term.is_Number:
            if not term.is_positive:
                return False
            above = above or bool(term > TINY)
        elif term.is_Mul and all((a.is_Number and a.is_positive) or isinstance(a, sp.Abs)
                                 for a in term.args):
            continue
        else:
            return False
    return above


def _diff(expr: sp.Expr, sym: sp.Symbol) -> sp.Expr:
    return _regularised(sp.diff(expr, sym))


def _eliminate(A: list[dict[int, sp.Expr]], b: list[dict], assign) -> list[dict]:
    """x with A x = b, by sparse Gaussian elimination (diagonal pivots, fewest entries
    first), every step an assignment: the straight line of a small cluster's solve.

    ``A[i]`` maps column -> entry of row i; ``b[i]`` maps a key (one right-hand side per
    key) -> entry; the result maps each unknown to {key: value}.
    """
    rows = [dict(r) for r in A]
    rhs = [dict(v) for v in b]
    remaining = set(range(len(rows)))
    order = []
    while remaining:
        p = min(remaining, key=lambda q: (len(rows[q]), q))
        remaining.discard(p)
        inv = assign(f"piv_{p}", _inverse(rows[p][p]))
        for q in sorted(remaining):
            if p not in rows[q]:
                continue
            factor = assign(f"fac_{q}_{p}", rows[q].pop(p) * inv)
            for k, a in rows[p].items():
                if k != p:
                    rows[q][k] = assign(f"a_{q}_{k}", rows[q].get(k, ZERO) - factor * a)
            for key, v in rhs[p].items():
                rhs[q][key] = assign(f"r_{q}", rhs[q].get(key, ZERO) - factor * v)
        order.append((p, inv))
    x: list[dict] = [{} for _ in rows]
    for p, inv in reversed(order):
        keys = set(rhs[p]).union(*(x[k].keys() for k in rows[p] if k != p))
        for key in sorted(keys, key=str):
            total = rhs[p].get(key, ZERO) - sp.Add(*(a * x[k].get(key, ZERO)
                                                     for k, a in rows[p].items() if k != p))
            x[p][key] = assign(f"x_{p}", total * inv)
    return x


def _inverse(d: sp.Expr) -> sp.Expr:
    """1/d, left unevaluated unless d is a number: sympy's evaluation of a power of a sum
    (a cluster's sum of slopes) looks for common factors at a cost that dominates a big
    tree's derivation, for a pivot that is printed as the division it is anyway."""
    return 1 / d if d.is_number else sp.Pow(d, -1, evaluate=False)


def _jacobian(assignments, rhs, xs, blocks, prog: _Program, slopes: dict):
    """Sparse d(rhs)/dx by forward accumulation through the assignments.

    The unknowns of an implicit block are independent variables until its residuals g are
    complete; then the block's Newton step -G^-1 g (G = dg/dz) is written into the block,
    and dz/dx = -G^-1 dg/dx (the implicit-function theorem) is solved by sparse elimination
    of that small G alone, in ``prog``'s assignments. From there on each z is a function of
    the state like any assigned symbol, and every gradient that held a z takes its part.

    The slope of a law's function (a stenosis's flow) is named where the law is assigned,
    in ``slopes`` (assignment number -> its slopes' assignments): the Newton steps and
    the Jacobian entries that need it share it rather than each writing it out.
    """
    index = {x: j for j, x in enumerate(xs)}
    slope_prog = _Program(prog.names)
    deriv: dict[sp.Symbol, dict] = {}
    free_z: set[sp.Symbol] = set()
    ends = {}
    for k, block in enumerate(blocks):
        ends.setdefault(block.end, []).append(k)

    def varies(sym):
        return sym in index or sym in free_z or bool(deriv.get(sym))

    def gradient(expr, name=None):
        grad: dict = {}
        linear = _partials(expr, varies, name)
        for sym in expr.free_symbols:
            if sym in index or sym in free_z:
                key = index.get(sym, sym)
                d = linear[sym] if linear is not None else _diff(expr, sym)
                if d != 0:
                    grad[key] = grad.get(key, ZERO) + d
            elif sym in deriv and deriv[sym]:
                d = linear[sym] if linear is not None else _diff(expr, sym)
                if d == 0:
                    continue
                for j, dj in deriv[sym].items():
                    grad[j] = grad.get(j, ZERO) + d * dj
        return grad

    def solve_block(block, since):
        zs = block.z
        where = {z: i for i, z in enumerate(zs)}
        G, B = [], []
        for g in block.residuals:
            grad = deriv.get(g, {})
            G.append({where[key]: d for key, d in grad.items() if key in where})
            B.append({key: -d for key, d in grad.items() if key not in where})
        for i, row in enumerate(G):
            if i not in row:
                row[i] = ZERO  # a residual that does not see its own unknown: G is singular
        step_prog = _Program(prog.names)
        step = _eliminate(G, [{"g": -g} for g in block.residuals], step_prog.assign)
        block.step = [x.get("g", ZERO) for x in step]
        block.step_assignments = step_prog.assignments
        dz = _eliminate(G, B, prog.assign)
        free_z.difference_update(zs)
        for z, d in zip(zs, dz):
            deriv[z] = {j: v for j, v in d.items() if v != 0}
        for sym in since:  # gradients that held a z: its part, through dz/dx
            grad = deriv.get(sym)
            if not grad or not any(key in where for key in grad):
                continue
            total = {}
            for key, d in grad.items():
                if key in where:
                    for j, dj in deriv[key].items():
                        total[j] = total.get(j, ZERO) + d * dj
                else:
                    total[key] = total.get(key, ZERO) + d
            deriv[sym] = total

    free_z.update(z for block in blocks for z in block.z)
    started = 0
    for n, (sym, expr) in enumerate(assignments, start=1):
        before = len(slope_prog.assignments)
        deriv[sym] = gradient(expr, lambda e, sym=sym: slope_prog.assign(f"d_{sym.name}", e))
        if len(slope_prog.assignments) > before:
            slopes[n] = slope_prog.assignments[before:]
        for k in ends.get(n, ()):
            solve_block(blocks[k], [s for s, _ in assignments[started:n]])
            started = n
    jac = {}
    for i, expr in enumerate(rhs):
        for j, d in gradient(sp.sympify(expr)).items():
            if d != 0:
                jac[(i, j)] = d
    return jac


def _partials(expr: sp.Expr, varies, name=None) -> dict | None:
    """{symbol: d expr / d symbol} read off without ``sp.diff``, else None.

    A sum of number * symbol terms (:func:`_linear_coefficients`), or a law's function of
    such a sum whose other arguments do not vary (``varies(symbol)`` false for all their
    symbols: a stenosis's flow of its pressure drop): then the chain rule, the function's
    regularised slope found once for all its symbols, where ``sp.diff`` would find it
    anew for each (the same expression: coefficient times slope); ``name(slope)`` names
    it (an assigned symbol) when given.
    """
    linear = _linear_coefficients(expr)
    if linear is not None or not isinstance(expr, sp.Function) or not expr.args:
        return linear
    if any(varies(sym) for a in expr.args[1:] for sym in a.free_symbols):
        return None
    inner = _linear_coefficients(expr.args[0])
    if not inner:  # not linear, or constant (a table's index): nothing to read off
        return None
    slope = _regularised(expr.fdiff(1))
    if name is not None:
        slope = name(slope)
    return {sym: slope if c == 1 else c * slope for sym, c in inner.items()}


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
