"""Pictures of circuits: every element kind gets the symbol its role and state call for, the
schematic names every element and node, the row follows the circuit, a big circuit becomes
a graph, and a bad file name is one clear error."""
import re

import numpy as np
import pytest
from matplotlib.image import imread

import e2h_netlist as e2h
from e2h_netlist import draw
from e2h_netlist.elements import ELEMENT_KINDS
from conftest import circuit, netlist

EVERY_KIND = """
    name: kinds
    signals:
      s: "1 + 0*t"
    elements:
      src: {type: pressure_source, nodes: [a, ground], P: s}
      Ra: {type: resistor, nodes: [a, b], R: 1}
      V1: {type: valve, nodes: [b, c], R: 1}
      Cc: {type: capacitor, nodes: [c, ground], C: 1}
      L1: {type: inductor, nodes: [c, d], L: 1}
      Ch: {type: chamber, nodes: [d, ground], E: 1, v0: 10}
      O1: {type: orifice, nodes: [d, f], CQ: 1}
      Cf: {type: capacitor, nodes: [f, ground], C: 1}
      F1: {type: flow_source, nodes: [ground, f], Q: s}
      S1: {type: stenosis, nodes: [f, ground], R: 1, S: 0.1}
      IV: {type: inertial_valve, nodes: [c, d], L: 1}
      Xc: {type: exponential_chamber, nodes: [b, ground], E: 1, Kp: 1, Kv: 0.01, v0: 10}
      SC: {type: sphere_chamber, nodes: [c, ground], rho: 1, thick0: 0.1, radius0: 1}
"""


def test_every_kind_has_the_symbol_of_its_role():
    net = netlist(EVERY_KIND)
    assert {el.type for el in net.elements.values()} == set(ELEMENT_KINDS)
    expected = {"src": "pressure_source", "Ra": "resistor", "V1": "valve", "Cc": "capacitor",
                "L1": "inductor", "Ch": "chamber", "O1": "flow_law", "Cf": "capacitor",
                "F1": "flow_source", "S1": "flow_law", "IV": "inductor", "Xc": "chamber",
                "SC": "chamber"}
    assert {name: draw.symbol(el) for name, el in net.elements.items()} == expected


def test_the_row_walks_along_the_circuit():
    assert draw.row_order(e2h.load(circuit("rc_ladder.yaml"))) == ["n1", "n2", "n3", "n4"]
    assert draw.row_order(netlist(EVERY_KIND)) == ["a", "b", "c", "d", "f"]


def test_schematic_names_every_element_and_node(tmp_path):
    for name in ("closed_loop_heart", "windkessel3", "rc_ladder"):
        net = e2h.load(circuit(f"{name}.yaml"))
        path = tmp_path / f"{name}.svg"
        assert net.draw(path) == "schematic"
        svg = path.read_text()
        texts = set(re.findall(r">([^<>]+)</text>", svg)) | set(
            re.findall(r"<!-- (\S+) -->", svg))
        words = " ".join(texts) + svg
        for label in list(net.elements) + [n for n in net.nodes if n != net.ground]:
            assert label in words, f"{name}: {label} not drawn"
    png = tmp_path / "heart.png"
    draw.draw(e2h.load(circuit("closed_loop_heart.yaml")), png)
    image = imread(png)
    assert image.shape[0] > 200 and image.shape[1] > 300
    assert (image[..., :3] < 0.2).all(axis=-1).mean() > 0.005  # black lines on white


def test_a_big_circuit_is_a_graph(tmp_path):
    net = e2h.load(circuit("eye2heart.yaml"))
    assert len(net.elements) > draw.SCHEMATIC_UP_TO
    path = tmp_path / "e2h.png"
    assert draw.draw(net, path) == "graph"
    image = imread(path)
    valve = np.array([0xd6, 0x27, 0x28]) / 255  # the valves' colour is in the picture
    assert np.any(np.all(np.abs(image[..., :3] - valve) < 0.03, axis=-1))
    assert draw.draw(e2h.load(circuit("windkessel3.yaml")), tmp_path / "g.svg",
                     style="graph") == "graph"


def test_a_bad_picture_name_is_refused(tmp_path):
    net = e2h.load(circuit("windkessel3.yaml"))
    with pytest.raises(e2h.NetlistError, match=r"\.svg or \.png"):
        net.draw(tmp_path / "x.jpg")
    with pytest.raises(e2h.NetlistError, match="unknown style"):
        net.draw(tmp_path / "x.svg", style="pretty")


def test_subcircuit_instances_are_boxes(tmp_path):
    net = e2h.load(circuit("windkessel_pair.yaml"))
    assert draw.instances(net) == {"left": ["left.p"], "right": ["right.p"]}
    path = tmp_path / "pair.svg"
    assert net.draw(path) == "schematic"
    svg = path.read_text()
    assert svg.count("stroke-dasharray") >= 8  # two dashed boxes, four sides each
    assert "left" in svg and "right" in svg
    assert draw.instances(e2h.load(circuit("windkessel3.yaml"))) == {}


def _graph_of(net):
    import networkx as nx

    g = nx.Graph()
    nodes = [n for n in net.nodes if n != net.ground]
    g.add_nodes_from(nodes)
    g.add_edges_from(el.nodes for el in net.elements.values() if net.ground not in el.nodes)
    return g, nodes


def test_the_graph_of_a_composed_circuit_leaves_room_around_its_ports():
    """Two eyes on one heart: the ports gather four branches onto the aorta and the vena
    cava; laid out plainly, two nodes there come within half an element's length of each
    other (0.52), and the heart's labels overlap. The layout keeps every two nodes at least
    0.8 median element lengths apart, and within each subcircuit instance every node stays
    nearer its own instance's centre than any other instance's."""
    net = e2h.load(circuit("eye2heart_bilateral.yaml"))
    g, nodes = _graph_of(net)
    boxes = draw.instances(net)
    pos = draw.positions(g, nodes, boxes)
    assert set(pos) == set(nodes)
    assert draw.room(pos, g) >= 0.8
    centres = {name: np.mean([pos[n] for n in members], axis=0)
               for name, members in boxes.items()}
    for name, members in boxes.items():
        for n in members:
            nearest = min(centres, key=lambda b: np.linalg.norm(pos[n] - centres[b]))
            assert nearest == name, (n, nearest)
