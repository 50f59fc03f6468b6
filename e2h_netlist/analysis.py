"""Structure of a circuit: its graph, its states, and what can be solved how.

The analyser runs before any symbolic work and returns a :class:`Verdict` (as libCellML's
analyser does): either valid, holding the :class:`Structure` the derivation starts from, or
not, holding every degenerate part as a located :class:`Issue` with a stable code:

- ``dangling-node``: a node touched by one element only;
- ``floating-part``: a part with no path to ground;
- ``pressure-loop``: a loop of pressure-fixing elements (capacitors, chambers, sources) other
  than one capacitor across pressure sources;
- ``flow-cut-set``: a cut set of flow-fixing elements (inductors, flow sources) other than
  one inductor in series with flow sources;
- ``ideal-valves-in-series``: one-way elements in series through compliance-free nodes;
- ``valve-only-node``: a compliance-free node joined only through one-way elements;
- ``piecewise-cluster``: a switching element inside a linear system of several unknown
  pressures (its algebra is piecewise);
- ``implicit-algebra``: an element whose law is implicit in its flow (``Role.IMPLICIT``),
  which this version does not solve.

Implicit algebra of pressures is solved, not refused: where a pressure-dependent resistance
decides its own pressure, where a flow law (a stenosis, a resistor given by its flow) joins
groups whose pressures are unknown, or where clusters need each other's pressures, the
cluster is marked implicit (``Structure.implicit``) and the derivation solves it by Newton's
method inside every right-hand-side evaluation.

Elements are told apart by their role (``elements.Role``), never by their kind's name.

A storage element that sources alone fix is *driven* (``ElementKind.can_be_driven``): a
capacitor whose two nodes are joined by pressure sources alone, an inductor that forms a
cut set with flow sources alone. It holds no state: the sources give its pressure across
(its flow), the time derivative of theirs its flow (its pressure across). A driven capacitor
then acts as a flow-fixing element inside its sources' tree, a driven inductor as a
pressure-fixing element of the forest (its flow follows from Kirchhoff's current law, which
makes it the sources'). Loops of pressure sources alone and cut sets of flow sources alone,
and those with more than one storage element in them, stay refused.

Pressure-fixing elements form a forest; each tree is a *group* whose node pressures
are one root pressure plus known offsets. The group holding ground is known; every
other group has one unknown pressure, fixed by Kirchhoff's current law. Series runs of
resistors and valves through compliance-free nodes are *chains*, collapsed exactly into
one edge. Free groups joined by chains form *clusters*, solved one by one, in order.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import networkx as nx

from .elements import STATE, Role
from .errors import Issue, NetlistError
from .netlist import Netlist

# the stable codes of the analyser's issues (see the module docstring)
CODES = ("dangling-node", "floating-part", "pressure-loop", "flow-cut-set",
         "ideal-valves-in-series", "valve-only-node", "piecewise-cluster", "implicit-algebra",
         "pressure-reads-free-node", "pressure-reads-itself")


@dataclass
class Chain:
    """Resistive elements in series from node ``a`` to node ``b`` through ``interior`` nodes."""

    elements: list[str]
    signs: list[int]  # +1 where the element points from a towards b
    interior: list[str]  # interior[i] lies between elements[i] and elements[i + 1]
    a: str
    b: str

    @property
    def name(self) -> str:
        return self.elements[0] if len(self.elements) == 1 else "+".join(self.elements)


@dataclass
class Structure:
    netlist: Netlist
    graph: nx.MultiGraph
    states: list[str]
    parent: dict[str, tuple[str, str]]  # node -> (parent node, pressure element) in its tree
    order: list[str]  # nodes of the forest, each after its parent
    root: dict[str, str]  # node -> root of its group
    ground_root: str
    chains: list[Chain]
    clusters: list[list[str]]  # free group roots, in the order they must be solved
    group_nodes: dict[str, list[str]] = field(default_factory=dict)
    flow_laws: list[str] = field(default_factory=list)  # explicit flow-law elements, in order
    # driven elements (no state): element -> [(source, sign)], its flow (a driven inductor)
    # or its pressure across (a driven capacitor) being the sum of sign * the source's
    driven: dict[str, list[tuple[str, int]]] = field(default_factory=dict)
    roles: dict[str, Role] = field(default_factory=dict)  # how each element enters the laws
    implicit: list[bool] = field(default_factory=list)  # per cluster: solved by Newton
    linking: list[str] = field(default_factory=list)  # flow laws between groups, in order

    def __post_init__(self) -> None:
        if not self.roles:  # every element as its kind says (nothing driven)
            self.roles = {n: el.kind.role for n, el in self.netlist.elements.items()}


@dataclass(frozen=True)
class Verdict:
    """What the analyser decided: valid with a :class:`Structure`, or the located issues."""

    netlist: Netlist
    issues: tuple[Issue, ...]
    structure: Structure | None

    @property
    def valid(self) -> bool:
        return not self.issues

    @property
    def codes(self) -> list[str]:
        return [i.code for i in self.issues]

    def raise_if_invalid(self) -> Structure:
        """The structure of a valid verdict; a :class:`NetlistError` of all issues otherwise."""
        if self.issues or self.structure is None:
            raise NetlistError(list(self.issues))
        return self.structure


def _element_list(names):
    return ", ".join(sorted(names))


Refuse = Callable[..., None]


def analyse(net: Netlist) -> Verdict:
    """The verdict on a loaded netlist's structure; never raises for a bad circuit."""
    issues: list[Issue] = []

    def refuse(code: str, message: str, element: str | None = None) -> None:
        el = net.elements.get(element) if element else None
        issues.append(Issue(message, net.file, el.line if el else None,
                            f"element '{element}'" if element else None, element, code=code))

    def verdict(structure: Structure | None = None) -> Verdict:
        return Verdict(net, tuple(issues), None if issues else structure)

    graph = nx.MultiGraph()
    for name, el in net.elements.items():
        graph.add_edge(*el.nodes, key=name)

    # a node touched by only one element can carry no flow and fix no pressure
    for node in graph.nodes:
        if graph.degree(node) == 1 and node != net.ground:
            (_, _, name), = graph.edges(node, keys=True)
            refuse("dangling-node",
                   f"node {node!r} is touched by this element only: connect it to another "
                   "element", name)

    for component in nx.connected_components(graph):
        if net.ground not in component:
            names = [k for _, _, k in graph.subgraph(component).edges(keys=True)]
            refuse("floating-part", f"no path to ground ({net.ground!r}) from the part made of "
                   f"{_element_list(names)}", sorted(names)[0])
    if issues:
        return verdict()

    role = {name: el.kind.role for name, el in net.elements.items()}
    driven_capacitors = _across_sources(net, role)
    driven_inductors = _in_series_with_sources(net, role)
    for name in driven_inductors:
        role[name] = Role.PRESSURE  # its pressure across is fixed: L times the sources' rate
    states = [name for name, el in net.elements.items() if el.kind.state
              and name not in driven_capacitors and name not in driven_inductors]
    states = [state for name in states  # each followed by its element's further states
              for state in [name] + [f"{name}:{sub}"
                                     for sub in net.elements[name].kind.internal_states]]

    # pressure-fixing elements must form a forest
    forest = nx.Graph()
    forest.add_nodes_from(graph.nodes)
    tree_of = _UnionFind()  # which tree of the forest a node is in, without a search each time
    for name, el in net.elements.items():
        if role[name] is not Role.PRESSURE or name in driven_capacitors:
            continue
        a, b = el.nodes
        if not tree_of.union(a, b):
            path = nx.shortest_path(forest, a, b)
            loop = [forest.edges[u, v]["element"] for u, v in zip(path, path[1:])] + [name]
            refuse("pressure-loop",
                   "a loop of capacitors, chambers and pressure sources fixes the same pressure "
                   f"twice: {_element_list(loop)}", name)
            continue
        forest.add_edge(a, b, element=name)

    # flow-fixing elements must not form a cut set
    rest = nx.Graph()
    rest.add_nodes_from(graph.nodes)
    rest.add_edges_from(el.nodes for name, el in net.elements.items()
                        if role[name] is not Role.FLOW)
    for part in nx.connected_components(rest):
        if net.ground in part:
            continue
        cut = sorted({k for u, v, k in graph.edges(part, keys=True)
                      if role[k] is Role.FLOW and not (u in part and v in part)})
        refuse("flow-cut-set", "a cut set of inductors and flow sources: the flows of "
               f"{_element_list(cut)} around node(s) {_element_list(part)} are not free",
               cut[0])
    if issues:
        return verdict()
    driven = dict(driven_inductors)
    for name in driven_capacitors:  # the sources on the path of the forest between its nodes
        a, b = net.elements[name].nodes
        path = nx.shortest_path(forest, a, b)
        driven[name] = [(forest.edges[u, v]["element"],
                         1 if net.elements[forest.edges[u, v]["element"]].nodes[0] == u else -1)
                        for u, v in zip(path, path[1:])]
        role[name] = Role.FLOW  # its flow is fixed: C times the sources' rate

    # orient the forest: ground's tree from ground, the others from their first node
    parent, order, root = {}, [], {}
    node_order = [net.ground] + [n for n in net.nodes if n != net.ground]
    for start in node_order:
        if start in root:
            continue
        root[start] = start
        order.append(start)
        for u, v in nx.bfs_edges(forest, start):
            parent[v] = (u, forest.edges[u, v]["element"])
            root[v] = start
            order.append(v)
    group_nodes: dict[str, list[str]] = {}
    for n in order:
        group_nodes.setdefault(root[n], []).append(n)
    _pressure_reading_forest(net, role, parent, root, refuse)
    if issues:
        return verdict()

    referenced = {node for el in net.elements.values() for e in el.fields.values()
                  for node in e.nodes}
    chains = _chains(net, graph, role, group_nodes, root, referenced)

    ideal = {name for name, el in net.elements.items()
             if el.kind.role is Role.SWITCHING and el.kind.is_one_way(el.fields)}
    for chain in chains:
        valves = [e for e in chain.elements if e in ideal]
        if len(valves) > 1 and chain.interior:
            refuse("ideal-valves-in-series",
                   "ideal valves in series through compliance-free nodes leave the pressure "
                   f"between them undefined when they close: {_element_list(valves)}", valves[0])

    interior = {n for c in chains for n in c.interior}
    free_roots = [r for r in group_nodes if r != net.ground and r not in interior]
    touching: dict[str, list[Chain]] = {r: [] for r in free_roots}
    for chain in chains:
        for end in {root[chain.a], root[chain.b]}:
            if end in touching and root[chain.a] != root[chain.b]:
                touching[end].append(chain)
    by_flow_law = {root[n] for k, el in net.elements.items() if role[k] is Role.FLOW_LAW
                   for n in el.nodes}
    for r in free_roots:
        if len(group_nodes[r]) > 1:
            continue  # a group with compliance: its chains are checked below like any other
        through = touching[r]
        if r in by_flow_law:
            continue  # a flow law joins it too
        if through and all(any(e in ideal for e in c.elements) for c in through):
            names = sorted({e for c in through for e in c.elements if e in ideal})
            refuse("valve-only-node",
                   f"compliance-free node {r!r} is joined only through valves and flow sources "
                   f"({_element_list(names)}): its pressure is undefined when they close",
                   names[0])

    # a flow law is explicit where its end pressures are known before its flow is needed:
    # inside one pressure group, its flow enters no group's balance (only the flows through
    # the group's own pressure-fixing elements). Between groups it enters the balance that
    # decides an unknown pressure: it joins that group's cluster, solved by Newton's method
    flow_laws, linking = [], []
    for name, el in net.elements.items():
        if role[name] is Role.FLOW_LAW:
            a, b = el.nodes
            (flow_laws if root[a] == root[b] else linking).append(name)
        elif role[name] is Role.IMPLICIT:
            refuse("implicit-algebra", "its law is implicit in its flow, which this version "
                   "does not solve", name)
    if issues:
        return verdict()

    clusters, implicit = _clusters(net, chains, linking, root, free_roots, refuse)
    return verdict(Structure(net, graph, states, parent, order, root, net.ground, chains,
                             clusters, group_nodes, flow_laws, driven, role,
                             implicit, linking))


def _pressure_reading_forest(net: Netlist, role: dict[str, Role], parent: dict, root: dict,
                             refuse: Refuse) -> None:
    """Pressure-fixing elements whose law reads node pressures (a pressure source that
    follows a node, a chamber whose volume offset reads one): each pressure they read must be
    fixed by the states before theirs, so they and the nodes they read must be in ground's
    tree (elsewhere a pressure is an unknown of a cluster solved after the forest), and no
    such pressure may depend, through the forest's path from ground, on the element itself."""
    readers = {}  # (a field that may not read them is refused by the loader already)
    for name, el in net.elements.items():
        nodes = set().union(*(e.nodes for f, e in el.fields.items()
                              if el.kind.fields[f].depends == STATE))
        if role[name] is Role.PRESSURE and nodes:
            readers[name] = nodes
    if not readers:
        return
    ground_root = root[net.ground]
    for name in sorted(readers):
        outside = sorted(n for n in readers[name] | set(net.elements[name].nodes)
                         if root[n] != ground_root)
        if outside:
            refuse("pressure-reads-free-node",
                   f"its law reads node pressures, so it and the nodes it reads must be joined "
                   f"to ground through capacitors, chambers and pressure sources alone; node "
                   f"{outside[0]!r} is not", name)
    needs = nx.DiGraph()  # element -> the forest's elements its law needs the pressures of
    for name, nodes in readers.items():
        for node in nodes:
            while node in parent:
                node, element = parent[node]
                needs.add_edge(name, element)
    for name in sorted(readers):
        if name in needs and any(d == name or name in nx.descendants(needs, d)
                                 for d in needs.successors(name)):
            refuse("pressure-reads-itself",
                   "its law reads a node pressure that depends on its own pressure across",
                   name)


def _across_sources(net: Netlist, role: dict[str, Role]) -> set[str]:
    """Capacitors (storage elements that can be driven) whose two nodes are joined by
    pressure sources alone: their pressure across is the sources'."""
    sources = _UnionFind()
    for name, el in net.elements.items():
        if role[name] is Role.PRESSURE and not el.kind.state \
                and not any(e.nodes for e in el.fields.values()):
            # a loop of sources alone is refused with the forest; a source that follows a
            # node's pressure has no time derivative of its own to drive a capacitor with
            sources.union(*el.nodes)
    return {name for name, el in net.elements.items()
            if role[name] is Role.PRESSURE and el.kind.state and el.kind.can_be_driven
            and sources.find(el.nodes[0]) == sources.find(el.nodes[1])}


def _in_series_with_sources(net: Netlist,
                            role: dict[str, Role]) -> dict[str, list[tuple[str, int]]]:
    """Inductors that form a cut set with flow sources alone, each with its flow as the
    signed sum of those sources' flows.

    The parts joined by elements that do not fix a flow are contracted to one node each;
    an inductor is in series with flow sources exactly when it is a bridge of the graph
    of inductors on those parts: removing it splits them, and only flow sources cross
    between the two sides. Kirchhoff's current law on one side gives its flow.
    """
    part = _UnionFind()
    for name, el in net.elements.items():
        part.find(el.nodes[0]), part.find(el.nodes[1])
        if role[name] is not Role.FLOW:
            part.union(*el.nodes)
    inductors = nx.MultiGraph()
    for name, el in net.elements.items():
        if role[name] is Role.FLOW and el.kind.state and el.kind.can_be_driven:
            a, b = (part.find(n) for n in el.nodes)
            if a != b:
                inductors.add_edge(a, b, key=name)
    driven = {}
    for u, v in nx.bridges(inductors):
        (name,) = inductors[u][v]
        rest = inductors.copy()
        rest.remove_edge(u, v, key=name)
        a, _ = (part.find(n) for n in net.elements[name].nodes)
        side = nx.node_connected_component(rest, a)  # the side of its node a
        sources = []
        for other, el in net.elements.items():  # the flow out of that side is zero
            if role[other] is Role.FLOW and not el.kind.state:
                ina, inb = (part.find(n) in side for n in el.nodes)
                if ina != inb:
                    sources.append((other, -1 if ina else 1))
        if sources:  # else an inductor cut set with no source: refused as one
            driven[name] = sources
    return driven


class _UnionFind:
    """Disjoint sets of nodes, with path halving."""

    def __init__(self):
        self.up: dict[str, str] = {}

    def find(self, x):
        up = self.up
        up.setdefault(x, x)
        while up[x] != x:
            up[x] = up[up[x]]
            x = up[x]
        return x

    def union(self, a, b) -> bool:
        """Join the sets of a and b; False if they were one set already."""
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        self.up[ra] = rb
        return True


def _chains(net, graph, role, group_nodes, root, referenced) -> list[Chain]:
    """Collapse series runs of resistive elements through compliance-free nodes."""

    def is_interior(node):
        if node == net.ground or len(group_nodes.get(root[node], ())) != 1 or node in referenced:
            return False
        incident = list(graph.edges(node, keys=True))
        return len(incident) == 2 and all(role[k].chains for _, _, k in incident)

    interior = {n for n in graph.nodes if is_interior(n)}
    seen, chains = set(), []
    for name, el in net.elements.items():
        if not role[name].chains or name in seen:
            continue
        # walk to one end of the run, then collect it from there
        node, element = el.nodes[0], name
        visited = {name}
        while node in interior:
            (u, v, k1), (u2, v2, k2) = graph.edges(node, keys=True)
            nxt = k2 if k1 == element else k1
            if nxt in visited:
                break  # a closed loop of resistors: any start will do
            visited.add(nxt)
            other = net.elements[nxt].nodes
            element, node = nxt, other[0] if other[1] == node else other[1]
        start = node
        elements, signs, inner = [], [], []
        current, element = start, element
        while True:
            a, b = net.elements[element].nodes
            elements.append(element)
            signs.append(1 if a == current else -1)
            seen.add(element)
            current = b if a == current else a
            if current not in interior or current == start:
                break
            inner.append(current)
            (u, v, k1), (u2, v2, k2) = graph.edges(current, keys=True)
            element = k2 if k1 == element else k1
            if element in seen:
                break
        chains.append(Chain(elements, signs, inner, start, current))
    return chains


def _clusters(net, chains, linking, root, free_roots, refuse: Refuse
              ) -> tuple[list[list[str]], list[bool]]:
    """Free groups joined by chains and flow laws, in an order where each is solved after
    those it needs, and which of them are implicit (solved by Newton's method).

    A cluster is implicit where its algebra is not linear in its unknown pressures: a flow
    law between groups touches it, a resistance of one of its chains depends on one of its
    own pressures, or clusters need each other's pressures (they are merged into one).
    """
    links = nx.Graph()
    links.add_nodes_from(free_roots)
    free = set(free_roots)
    ends_of = [(c.a, c.b, c.elements) for c in chains]
    ends_of += [(*net.elements[name].nodes, [name]) for name in linking]
    for a, b, _ in ends_of:
        ra, rb = root[a], root[b]
        if ra in free and rb in free and ra != rb:
            links.add_edge(ra, rb)
    position = {r: i for i, r in enumerate(free_roots)}
    clusters = [sorted(c, key=position.__getitem__) for c in nx.connected_components(links)]
    clusters.sort(key=lambda c: position[c[0]])
    cluster_of = {r: i for i, c in enumerate(clusters) for r in c}
    nonlinear = set()
    for name in linking:
        nonlinear.update(cluster_of[root[n]] for n in net.elements[name].nodes
                         if root[n] in cluster_of)

    # which clusters does each cluster's algebra need (pressure-dependent laws)?
    needs = nx.DiGraph()
    needs.add_nodes_from(range(len(clusters)))
    for a, b, elements in ends_of:
        ends = {cluster_of[r] for r in (root[a], root[b]) if r in cluster_of}
        for ename in elements:
            for fexpr in net.elements[ename].fields.values():
                for node in fexpr.nodes:
                    used = cluster_of.get(root[node])
                    if used is None:
                        continue
                    if used in ends:
                        nonlinear.add(used)
                    for end in ends:
                        if end != used:
                            needs.add_edge(end, used)
    # clusters that need each other are one system; the merged systems in dependency order
    merged = nx.condensation(needs)
    order = list(reversed(list(nx.topological_sort(merged))))
    result, implicit = [], []
    for m in order:
        members = sorted(merged.nodes[m]["members"])
        roots = sorted((r for i in members for r in clusters[i]), key=position.__getitem__)
        result.append(roots)
        implicit.append(len(members) > 1 or any(i in nonlinear for i in members))

    # several unknown pressures solved as one linear system: valves would make it piecewise
    cluster_at = {r: k for k, c in enumerate(result) for r in c}
    for chain in chains:
        ends = {root[chain.a], root[chain.b]}
        for r in ends:
            k = cluster_at.get(r)
            if k is None or implicit[k] or len(result[k]) == 1:
                continue
            for ename in chain.elements:
                if net.elements[ename].kind.role is Role.SWITCHING:
                    nodes = sorted(q for q in ends if q in cluster_at)
                    refuse("piecewise-cluster",
                           "a valve between compliance-free nodes that are joined to further "
                           f"compliance-free nodes ({_element_list(nodes)}) makes their "
                           "algebra piecewise, which this version does not solve: add a "
                           "compliance at one of them", ename)
                    return [], []
    return result, implicit
