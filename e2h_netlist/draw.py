"""A picture of a netlist's circuit: a schematic for a small one, a laid-out graph for a big one.

Both are drawn from the loaded :class:`~e2h_netlist.netlist.Netlist` alone (no compile), with
pure-Python libraries only (schemdraw for the schematic, networkx and matplotlib for the
graph), so that no system binary (graphviz, LaTeX) is needed.

Each element is drawn by what its kind declares (:class:`~e2h_netlist.elements.Role` and
the kind's state), never by its type name, so a new kind gets a symbol from its role:

- pressure-fixing with a pressure state: a capacitor; with a volume state (a chamber's
  time-varying elastance): a variable capacitor; without a state: a voltage-like source;
- flow-fixing with a flow state: an inductor; without: a current-like source (its arrow a -> b);
- resistive: a resistor; switching: a diode pointing a -> b (a valve's open direction);
- an explicit flow law (an orifice): a variable resistor; an implicit law: a box.

The schematic puts the nodes other than ground on one row, in the order of a walk along the
circuit; an element between neighbours on the row is drawn on it, one between nodes further
apart (or a second one between neighbours) as a bridge above the row, and every element to
ground hangs below its node to its own ground symbol. Element names label the symbols, node
names the dots. The nodes of a subcircuit instance (``left.p``: instance ``left``, see
``docs/subcircuits.md``) sit in a dashed box labelled with the instance's name; the elements
that cross its edge join it at its ports. Past :data:`SCHEMATIC_UP_TO` elements the row grows too wide to read, and
the graph is drawn instead: nodes placed by networkx (Kamada-Kawai), each element an edge
coloured by its symbol's family and labelled with its name, ground drawn as a mark at each
node that has an element to it.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .elements import Role
from .errors import NetlistError

# The netlist imports this module (``Netlist.draw``), so this one names its types without
# importing them: a netlist and its elements, as ``netlist.py`` defines them.
Netlist = Element = Any

SCHEMATIC_UP_TO = 24  # elements; more are drawn as a graph
STEP = 3.0  # schematic units between two neighbouring nodes on the row
FAN = 2.2  # between two elements hanging from one node
LEVEL = 2.2  # between two bridge levels
DROP = 3.0  # length of a hanging element
OUTSIDE_LENGTH = 1.8  # a graph's elements outside the subcircuit instances, in their lengths


def symbol(element: Element) -> str:
    """The symbol's family for an element, from its kind's role and state: one of
    ``capacitor``, ``chamber``, ``pressure_source``, ``inductor``, ``flow_source``,
    ``resistor``, ``valve``, ``flow_law``, ``implicit``."""
    kind = element.kind
    if kind.role is Role.PRESSURE:
        return {"pressure": "capacitor", "volume": "chamber"}.get(kind.state or "",
                                                                   "pressure_source")
    if kind.role is Role.FLOW:  # a chamber whose volume fixes its flow: a chamber
        return {"flow": "inductor", "volume": "chamber"}.get(kind.state or "", "flow_source")
    return {Role.RESISTIVE: "resistor", Role.SWITCHING: "valve", Role.FLOW_LAW: "flow_law",
            Role.IMPLICIT: "implicit"}[kind.role]


COLORS = {"resistor": "#555555", "valve": "#d62728", "capacitor": "#1f77b4",
          "chamber": "#9467bd", "inductor": "#2ca02c", "pressure_source": "#ff7f0e",
          "flow_source": "#ff7f0e", "flow_law": "#8c564b", "implicit": "#8c564b"}


def _schemdraw_element(family: str):
    import schemdraw.elements as elm  # schemdraw is imported when a schematic is drawn

    return {"resistor": elm.Resistor, "valve": elm.Diode, "capacitor": elm.Capacitor,
            "chamber": elm.CapacitorVar, "inductor": elm.Inductor2,
            "pressure_source": elm.SourceV, "flow_source": elm.SourceI,
            "flow_law": elm.ResistorVar, "implicit": elm.RBox}[family]()


def row_order(net: Netlist) -> list[str]:
    """The nodes other than ground in the order of a walk along the circuit: depth first,
    from an end of it (a node with the fewest neighbours), neighbours in netlist order;
    each separate part after the one before."""
    import networkx as nx  # a drawing's: a netlist that is not drawn does without it

    graph = nx.Graph()
    nodes = [n for n in net.nodes if n != net.ground]
    graph.add_nodes_from(nodes)
    for el in net.elements.values():
        a, b = el.nodes
        if net.ground not in (a, b):
            graph.add_edge(a, b)
    order: list[str] = []
    seen: set[str] = set()
    for component in sorted(nx.connected_components(graph),
                            key=lambda c: min(nodes.index(n) for n in c)):
        start = min(component, key=lambda n: (graph.degree(n), nodes.index(n)))
        for n in nx.dfs_preorder_nodes(graph, start,
                                       sort_neighbors=lambda ns: sorted(ns, key=nodes.index)):
            if n not in seen:
                seen.add(n)
                order.append(n)
    return order


def instances(net: Netlist) -> dict[str, list[str]]:
    """The subcircuit instances of a flattened netlist, by the path its nodes are named with
    (``left.p`` belongs to ``left``): instance -> its nodes, in netlist order."""
    found: dict[str, list[str]] = {}
    for node in net.nodes:
        if "." in node and node != net.ground:
            found.setdefault(node.rsplit(".", 1)[0], []).append(node)
    return found


def _bridge_levels(spans: Sequence[tuple[float, float]]) -> list[int]:
    """A level (1, 2, ...) for each bridge (x from, x to) such that bridges on one level
    never overlap: shorter bridges nearer the row."""
    levels = [0] * len(spans)
    taken: dict[int, list[tuple[float, float]]] = {}
    for i in sorted(range(len(spans)), key=lambda i: spans[i][1] - spans[i][0]):
        lo, hi = spans[i]
        level = 1
        while any(lo < h + 0.5 and l - 0.5 < hi for l, h in taken.get(level, [])):
            level += 1
        taken.setdefault(level, []).append((lo, hi))
        levels[i] = level
    return levels


def schematic(net: Netlist, path: str | os.PathLike) -> None:
    """Draw ``net`` as a schematic (schemdraw) into ``path`` (.svg or .png)."""
    import schemdraw
    import schemdraw.elements as elm

    order = row_order(net)
    hanging: dict[str, list[Element]] = {n: [] for n in order}
    between: list[Element] = []
    for el in net.elements.values():
        a, b = el.nodes
        if b == net.ground:
            hanging[a].append(el)
        elif a == net.ground:
            hanging[b].append(el)
        else:
            between.append(el)
    # x of each node: room for the elements hanging from it and from its neighbour
    x: dict[str, float] = {}
    position = 0.0
    for i, n in enumerate(order):
        if i:
            previous = order[i - 1]
            need = (FAN * (max(len(hanging[previous]), 1) - 1) / 2
                    + FAN * (max(len(hanging[n]), 1) - 1) / 2 + FAN)
            position += max(STEP, need)
        x[n] = position
    index = {n: i for i, n in enumerate(order)}
    on_row, bridges, used = [], [], set()
    for el in between:
        a, b = el.nodes
        pair = tuple(sorted((index[a], index[b])))
        if pair[1] - pair[0] == 1 and pair not in used:
            used.add(pair)
            on_row.append(el)
        else:
            bridges.append(el)
    levels = _bridge_levels([tuple(sorted((x[e.nodes[0]], x[e.nodes[1]]))) for e in bridges])

    drawing = schemdraw.Drawing(show=False)
    drawing.config(fontsize=11, unit=STEP)
    for el in on_row:
        a, b = el.nodes
        drawing.add(_schemdraw_element(symbol(el)).endpoints((x[a], 0), (x[b], 0))
                    .label(el.name, loc="top"))
    for el, level in zip(bridges, levels):
        a, b = el.nodes
        height = LEVEL * level
        drawing.add(elm.Line().endpoints((x[a], 0), (x[a], height)))
        drawing.add(_schemdraw_element(symbol(el)).endpoints((x[a], height), (x[b], height))
                    .label(el.name, loc="top"))
        drawing.add(elm.Line().endpoints((x[b], height), (x[b], 0)))
    for n in order:
        els = hanging[n]
        offsets = [FAN * (k - (len(els) - 1) / 2) for k in range(len(els))]
        if len(els) > 1:
            drawing.add(elm.Line().endpoints((x[n] + offsets[0], 0), (x[n] + offsets[-1], 0)))
        for el, dx in zip(els, offsets):
            top, bottom = (x[n] + dx, 0.0), (x[n] + dx, -DROP)
            ends = (top, bottom) if el.nodes[1] == net.ground else (bottom, top)
            drawing.add(_schemdraw_element(symbol(el)).endpoints(*ends)
                        .label(el.name, loc="bottom", ofst=0.25))
            drawing.add(elm.Ground().at(bottom))
        drawing.add(elm.Dot().at((x[n], 0)).label(n, loc="left" if not els else "right",
                                                  color="#1f5fa8", fontsize=10,
                                                  ofst=(0.15, 0.3)))
    for k, (instance, members) in enumerate(instances(net).items()):
        xs = [x[n] for n in members]
        width = [FAN * (max(len(hanging[n]), 1) - 1) / 2 for n in members]
        left = min(v - w for v, w in zip(xs, width)) - 0.9
        right = max(v + w for v, w in zip(xs, width)) + 0.9
        top, bottom = 1.1, -DROP - 0.6
        corners = [(left, bottom), (left, top), (right, top), (right, bottom), (left, bottom)]
        for a, b in zip(corners, corners[1:]):
            drawing.add(elm.Line().endpoints(a, b).linestyle("--").color("#999999")
                        .linewidth(1))
        drawing.add(elm.Label().at((left + 0.1, bottom + 0.1)).label(
            instance, loc="right", fontsize=10, color="#777777"))
    drawing.add(elm.Label().at((x[order[0]] if order else 0, -DROP - 1.3))
                .label(f"{net.name}: {len(net.elements)} elements, ground {net.ground!r}",
                       loc="right", fontsize=10, color="#444444"))
    drawing.save(os.fspath(path), dpi=150 if str(path).lower().endswith(".png") else 72)


def positions(g: Any, nodes: Sequence[str], boxes: dict[str, list[str]] | None = None
              ) -> dict[str, Any]:
    """Where each node of the graph ``g`` (networkx) is drawn, the long axis across the page.

    Kamada-Kawai places the nodes at distances like their distances along the graph; it
    starts from a circle and from a spectral layout (which unfolds a chain of loops, as a
    closed circulation with parts hanging from it is, where the circle can leave two parts
    crossed over each other), and the layout whose two closest nodes are furthest apart
    (:func:`room`) is kept. With subcircuit instances (``boxes``, :func:`instances`), an
    element that is not inside one instance counts :data:`OUTSIDE_LENGTH` times as long: the
    instances' ports gather the branches of several parts onto a few nodes of the circuit
    around them (the two nodes a two-eyed model hangs both eyes from), which get room that
    way, while each instance stays compact in its box."""
    import networkx as nx
    import numpy as np

    if len(g) <= 2:
        pos = nx.kamada_kawai_layout(g) if len(g) > 1 else {n: np.zeros(2) for n in g}
    else:
        owner = {n: name for name, members in (boxes or {}).items() for n in members}
        h = nx.Graph(g)
        for a, b in h.edges:
            inside = a in owner and owner.get(b) == owner[a]
            h[a][b]["length"] = 1.0 if inside or not owner else OUTSIDE_LENGTH
        starts = [None, nx.spectral_layout(h)]
        pos = max((nx.kamada_kawai_layout(h, pos=start, weight="length") for start in starts),
                  key=lambda p: room(p, h))
    points = np.array([pos[n] for n in nodes])
    if len(points) > 2:  # turn the layout so that its long axis runs across the page
        centred = points - points.mean(axis=0)
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
        points = centred @ axes.T
    return {n: points[i] for i, n in enumerate(nodes)}


def room(pos: dict[str, Any], g: Any) -> float:
    """The distance of the two closest nodes of a layout, in median element lengths."""
    import numpy as np

    points = np.array(list(pos.values()))
    gaps = np.linalg.norm(points[:, None] - points[None], axis=-1)
    np.fill_diagonal(gaps, np.inf)
    length = float(np.median([np.linalg.norm(pos[a] - pos[b]) for a, b in g.edges]))
    return float(gaps.min()) / (length or 1.0)


def graph(net: Netlist, path: str | os.PathLike) -> None:
    """Draw ``net`` as a laid-out graph (networkx positions, matplotlib) into ``path``."""
    import networkx as nx
    import numpy as np
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from matplotlib.patches import FancyBboxPatch

    boxes = instances(net)

    def short(name: str) -> str:  # inside its instance's box, a name without the box's path
        prefix = name.rsplit(".", 1)[0] if "." in name else ""
        return name[len(prefix) + 1:] if prefix in boxes else name

    g = nx.Graph()
    nodes = [n for n in net.nodes if n != net.ground]
    g.add_nodes_from(nodes)
    for el in net.elements.values():
        if net.ground not in el.nodes:
            g.add_edge(*el.nodes)
    pos = positions(g, nodes, boxes)
    points = np.array([pos[n] for n in nodes])
    extent = np.ptp(points, axis=0) if len(points) > 1 else np.ones(2)
    span = float(extent.max()) or 1.0
    stub = 0.045 * span  # length of an element to ground, drawn below its node
    width = 17.0
    height = min(13.0, max(6.0, width * 0.8 * float(extent[1] / (extent[0] or 1.0)) + 2.0))
    fig = Figure(figsize=(width, height), layout="constrained")
    ax = fig.add_subplot()
    pair_count: dict[frozenset, int] = {}
    grounded: dict[str, int] = {}
    for el in net.elements.values():
        family = symbol(el)
        color = COLORS[family]
        a, b = el.nodes
        if net.ground in (a, b):
            node = b if a == net.ground else a
            k = grounded.get(node, 0)
            grounded[node] = k + 1
            p = np.asarray(pos[node])
            away = -sum((np.asarray(pos[m]) - p) / (np.linalg.norm(np.asarray(pos[m]) - p)
                                                     or 1.0) for m in g[node])
            base = np.arctan2(away[1], away[0]) if np.linalg.norm(away) > 1e-6 else -np.pi / 2
            angle = base + 0.6 * ((k + 1) // 2) * (-1) ** k  # away from the node's edges
            q = p + stub * np.array([np.cos(angle), np.sin(angle)])
            ax.plot(*zip(p, q), color=color, lw=2.2, zorder=1)
            ax.plot(*q, marker="_", ms=9, mew=2.2, color="black", zorder=2)
            ax.annotate(short(el.name), q, xytext=(0, -8), textcoords="offset points", ha="center",
                        va="top", fontsize=7, color=color)
            continue
        key = frozenset((a, b))
        k = pair_count.get(key, 0)
        pair_count[key] = k + 1
        p, q = np.asarray(pos[a]), np.asarray(pos[b])
        mid = (p + q) / 2
        normal = np.array([-(q - p)[1], (q - p)[0]])
        normal = normal / (np.linalg.norm(normal) or 1.0)
        bend = 0.08 * span * ((k + 1) // 2) * (-1) ** k
        mid = mid + bend * normal
        curve = np.array([p, mid, q])
        ax.plot(curve[:, 0], curve[:, 1], color=color, lw=2.2 if family != "resistor" else 1.4,
                zorder=1)
        if family in ("valve", "flow_source"):  # the open / positive direction, a -> b
            ax.annotate("", q * 0.3 + mid * 0.7, p * 0.3 + mid * 0.7,
                        arrowprops=dict(arrowstyle="-|>", color=color, lw=1.5,
                                        mutation_scale=16), zorder=2)
        ax.annotate(short(el.name), mid, fontsize=7, color=color, ha="center", va="center",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8),
                    zorder=3)
    margin = 0.03 * span
    for instance, members in boxes.items():
        pts = np.array([pos[n] for n in members])
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
        ax.add_patch(FancyBboxPatch(lo, *(hi - lo), boxstyle=f"round,pad={margin / 2}",
                                    fc="#f2f2f2", ec="#9a9a9a", ls="--", lw=1.0, zorder=0))
        ax.annotate(instance, (lo[0], hi[1]), xytext=(2, 4), textcoords="offset points",
                    fontsize=9, color="#555555", style="italic", zorder=5)
    xy = np.array([pos[n] for n in nodes])
    ax.scatter(xy[:, 0], xy[:, 1], s=28, color="#1f5fa8", zorder=4)
    for n in nodes:
        ax.annotate(short(n), pos[n], xytext=(4, 4), textcoords="offset points", fontsize=8,
                    color="#1f5fa8", weight="bold", zorder=5)
    families = [f for f in COLORS if any(symbol(el) == f for el in net.elements.values())]
    handles = [Line2D([], [], color=COLORS[f], lw=2.2, label=f.replace("_", " "))
               for f in families]
    handles.append(Line2D([], [], color="black", marker="_", ls="", ms=9, mew=2.2,
                          label=f"to ground ({net.ground})"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=10,
              title="elements")
    ax.set_title(f"{net.name}: {len(net.elements)} elements, {len(nodes) + 1} nodes "
                 "(valve arrows point a → b"
                 + ("; in a dashed box, names are within its subcircuit instance)" if boxes
                    else ")"))
    ax.set_aspect("equal")
    ax.axis("off")
    fig.savefig(os.fspath(path), dpi=130)


def draw(net: Netlist, path: str | os.PathLike, style: str = "auto") -> str:
    """Draw ``net`` into ``path`` (.svg or .png): ``"schematic"``, ``"graph"``, or
    ``"auto"`` (a schematic up to :data:`SCHEMATIC_UP_TO` elements). Returns the style drawn."""
    suffix = Path(path).suffix.lower()
    if suffix not in (".svg", ".png"):
        raise NetlistError(f"{path}: the picture is written as .svg or .png, not {suffix!r}")
    if style not in ("auto", "schematic", "graph"):
        raise NetlistError(f"unknown style {style!r} (auto, schematic or graph)")
    if style == "auto":
        style = "schematic" if len(net.elements) <= SCHEMATIC_UP_TO else "graph"
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    (schematic if style == "schematic" else graph)(net, path)
    return style
