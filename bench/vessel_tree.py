"""Generated circuits for the scale benchmarks: an RC ladder and a binary vascular tree.

The tree is what 0D vessel-network users build (and what svZeroDSolver is made for):
vessel k of a binary tree numbered like a heap (root 1, children 2k and 2k + 1, as many
vessels as asked for) is a resistor, then a compliance to ground, then an inductor —
svZeroDSolver's BloodVessel (R, C, L). Vessels meet at junctions without compliance, every
vessel without children ends in an RCR Windkessel, and a periodic tabulated flow drives the
root. Vessel values follow Poiseuille flow and thin-walled elastic tubes, with radii
shrinking by Murray's law and a slight left/right asymmetry, so outlets differ.

With ``make_tree(n, stenosis=ratio)`` every vessel also carries a stenosis (svZeroDSolver's
BloodVessel with a stenosis coefficient: a ``stenosis`` element in place of the resistor),
so that every junction's pressure is implicit.

The same :class:`Tree` is written as an e2h netlist (:func:`tree_netlist`) and as an
svZeroDSolver configuration (:func:`tree_svzerod`). A 1023-vessel tree has 4606 elements
and 2558 states. Run ``python bench/vessel_tree.py tree 1023 > tree.yaml`` to look at one.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

# blood and wall (cgs), converted to mmHg, ml, s
MMHG = 1333.22  # dyn/cm^2
VISCOSITY = 0.04  # g/(cm s)
DENSITY = 1.06  # g/cm^3
ROOT_RADIUS = 1.2  # cm
LENGTH_PER_RADIUS = 8.0
MURRAY = 2.0 ** (-1.0 / 3.0)  # radius ratio child/parent for a symmetric split
ASYMMETRY = 0.06  # left child a little wider, right one a little narrower

# the periphery, shared out among the outlets in proportion to their radius cubed
R_PERIPHERAL = 1.05  # mmHg s/ml, all outlets in parallel
C_PERIPHERAL = 1.0  # ml/mmHg, all outlets together
PROXIMAL_FRACTION = 0.06  # Rp / (Rp + Rd) of every outlet

# the inflow: a half-sine ejection, then rest; linearly interpolated between table points
PERIOD = 1.0  # s
EJECTION = 0.3  # s
PEAK_FLOW = 420.0  # ml/s
TABLE_POINTS = 101


def wall_stiffness(radius):
    """Eh/r0 of an artery of this radius, dyn/cm^2 (Olufsen's fit)."""
    return 2.0e7 * math.exp(-22.53 * radius) + 8.65e5


@dataclass
class Vessel:
    k: int  # heap number: parent k // 2, children 2k and 2k + 1
    radius: float
    length: float
    R: float
    C: float
    L: float
    S: float = 0.0  # stenosis coefficient: the loss (R + S|Q|) Q; 0 without a stenosis


@dataclass
class Outlet:
    k: int  # the vessel it ends
    Rp: float
    C: float
    Rd: float


@dataclass
class Tree:
    vessels: list[Vessel]
    outlets: list[Outlet]
    inflow_t: list[float]
    inflow_q: list[float]
    period: float

    @property
    def n(self):
        return len(self.vessels)

    def children(self, k):
        return [c for c in (2 * k, 2 * k + 1) if c <= self.n]


# a stenosis (when asked for): its expansion loss, svZeroDSolver's stenosis coefficient
# S = Kt rho / (2 A0^2) (A0/As - 1)^2 (Young and Tsai's Kt), for a throat of area A0 / ratio
KT = 1.52


def stenosis_coefficient(radius: float, area_ratio: float) -> float:
    """S of a vessel of this radius narrowed to 1/area_ratio of its area, mmHg s^2/ml^2."""
    a0 = math.pi * radius ** 2
    return KT * DENSITY / (2 * a0 ** 2) * (area_ratio - 1) ** 2 / MMHG


def make_tree(n_vessels: int, stenosis: float | None = None) -> Tree:
    """The tree; with ``stenosis`` (an area ratio A0/As > 1), a stenosis on every vessel."""
    if n_vessels < 1:
        raise ValueError("a tree needs at least one vessel")
    radius = {1: ROOT_RADIUS}
    for k in range(2, n_vessels + 1):
        side = 1.0 + ASYMMETRY if k % 2 == 0 else 1.0 - ASYMMETRY
        radius[k] = radius[k // 2] * MURRAY * side
    vessels = []
    for k in range(1, n_vessels + 1):
        r = radius[k]
        length = LENGTH_PER_RADIUS * r
        vessels.append(Vessel(
            k, r, length,
            R=8 * VISCOSITY * length / (math.pi * r ** 4) / MMHG,
            C=3 * math.pi * r ** 2 * length / (2 * wall_stiffness(r)) * MMHG,
            L=DENSITY * length / (math.pi * r ** 2) / MMHG,
            S=stenosis_coefficient(r, stenosis) if stenosis else 0.0))
    leaves = [v for v in vessels if 2 * v.k > n_vessels]
    weight = sum(v.radius ** 3 for v in leaves)
    outlets = []
    for v in leaves:
        share = v.radius ** 3 / weight  # this outlet's share of the peripheral flow
        total = R_PERIPHERAL / share
        outlets.append(Outlet(v.k, Rp=PROXIMAL_FRACTION * total, C=C_PERIPHERAL * share,
                              Rd=(1 - PROXIMAL_FRACTION) * total))
    ts = [PERIOD * i / (TABLE_POINTS - 1) for i in range(TABLE_POINTS)]
    qs = [PEAK_FLOW * math.sin(math.pi * t / EJECTION) if t < EJECTION else 0.0 for t in ts]
    return Tree(vessels, outlets, ts, qs, PERIOD)


# --- names shared by both writers, so results can be compared by name -----------------
def vessel_in(k):
    """The node where vessel k starts: the inlet, or its parent's junction."""
    return "inlet" if k == 1 else f"j{k // 2}"


def vessel_out(k):
    return f"j{k}"


def _num(x: float) -> str:
    return repr(float(x))


def _list(xs) -> str:
    return "[" + ", ".join(_num(x) for x in xs) + "]"


def tree_netlist(tree: Tree, name: str | None = None) -> str:
    """The tree as e2h netlist YAML text."""
    lines = [f"name: {name or f'vessel_tree_{tree.n}'}",
             f"description: binary vascular tree of {tree.n} vessels (R, C, L each), "
             f"{len(tree.outlets)} RCR outlets, periodic tabulated inflow",
             f"period: {_num(tree.period)}",
             "signals:",
             "  q_in:",
             f"    table: {{t: {_list(tree.inflow_t)}, value: {_list(tree.inflow_q)}}}",
             "    periodic: true",
             "elements:",
             "  inflow: {type: flow_source, nodes: [ground, inlet], Q: q_in}"]
    for v in tree.vessels:
        k, a, b, m = v.k, vessel_in(v.k), vessel_out(v.k), f"m{v.k}"
        loss = (f"  R{k}: {{type: stenosis, nodes: [{a}, {m}], R: {_num(v.R)}, S: {_num(v.S)}}}"
                if v.S else f"  R{k}: {{type: resistor, nodes: [{a}, {m}], R: {_num(v.R)}}}")
        lines += [loss,
                  f"  C{k}: {{type: capacitor, nodes: [{m}, ground], C: {_num(v.C)}}}",
                  f"  L{k}: {{type: inductor, nodes: [{m}, {b}], L: {_num(v.L)}}}"]
    for o in tree.outlets:
        k, w = o.k, f"w{o.k}"
        lines += [f"  Rp{k}: {{type: resistor, nodes: [{vessel_out(k)}, {w}], R: {_num(o.Rp)}}}",
                  f"  Cw{k}: {{type: capacitor, nodes: [{w}, ground], C: {_num(o.C)}}}",
                  f"  Rd{k}: {{type: resistor, nodes: [{w}, ground], R: {_num(o.Rd)}}}"]
    return "\n".join(lines) + "\n"


def tree_svzerod(tree: Tree, cycles: int, steps_per_cycle: int) -> dict:
    """The same tree as an svZeroDSolver configuration, starting from rest like ours.

    svZeroDSolver integrates with a fixed step of period / (steps_per_cycle - 1) and
    reports every vessel's inlet and outlet pressure and flow.
    """
    index = {v.k: i for i, v in enumerate(tree.vessels)}  # svZeroD vessel ids count from 0
    vessels, junctions = [], []
    for v in tree.vessels:
        entry = {"vessel_id": index[v.k], "vessel_name": f"V{v.k}", "vessel_length": v.length,
                 "zero_d_element_type": "BloodVessel",
                 "zero_d_element_values": {"R_poiseuille": v.R, "C": v.C, "L": v.L}}
        if v.S:
            entry["zero_d_element_values"]["stenosis_coefficient"] = v.S
        bcs = {}
        if v.k == 1:
            bcs["inlet"] = "INFLOW"
        if not tree.children(v.k):
            bcs["outlet"] = f"RCR{v.k}"
        if bcs:
            entry["boundary_conditions"] = bcs
        vessels.append(entry)
        if tree.children(v.k):
            junctions.append({"junction_name": f"J{v.k}", "junction_type": "NORMAL_JUNCTION",
                              "inlet_vessels": [index[v.k]],
                              "outlet_vessels": [index[c] for c in tree.children(v.k)]})
    bcs = [{"bc_name": "INFLOW", "bc_type": "FLOW",
            "bc_values": {"t": list(tree.inflow_t), "Q": list(tree.inflow_q)}}]
    for o in tree.outlets:
        bcs.append({"bc_name": f"RCR{o.k}", "bc_type": "RCR",
                    "bc_values": {"Rp": o.Rp, "C": o.C, "Rd": o.Rd, "Pd": 0.0}})
    return {
        "simulation_parameters": {
            "number_of_cardiac_cycles": cycles,
            "number_of_time_pts_per_cardiac_cycle": steps_per_cycle,
            "output_all_cycles": False,  # the last cycle only
            "steady_initial": False,  # from rest, as the netlist starts
        },
        "boundary_conditions": bcs,
        "junctions": junctions,
        "vessels": vessels,
    }


def rc_ladder_netlist(n_sections: int) -> str:
    """A ladder of n resistor-capacitor sections driven by the tree's periodic inflow."""
    tree = make_tree(1)
    lines = [f"name: rc_ladder_{n_sections}",
             f"description: RC ladder of {n_sections} sections, periodic tabulated inflow",
             f"period: {_num(tree.period)}",
             "parameters:",
             "  R: 0.002",
             "  C: 0.01",
             "  R_out: 1.0",
             "signals:",
             "  q_in:",
             f"    table: {{t: {_list(tree.inflow_t)}, value: {_list(tree.inflow_q)}}}",
             "    periodic: true",
             "elements:",
             "  inflow: {type: flow_source, nodes: [ground, n0], Q: q_in}"]
    for i in range(n_sections):
        lines += [f"  C{i}: {{type: capacitor, nodes: [n{i}, ground], C: C}}",
                  f"  R{i}: {{type: resistor, nodes: [n{i}, n{i + 1}], R: R}}"]
    lines.append(f"  R_out: {{type: resistor, nodes: [n{n_sections}, ground], R: R_out}}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    kind = sys.argv[1] if len(sys.argv) > 1 else "tree"
    size = int(sys.argv[2]) if len(sys.argv) > 2 else 31
    if kind == "tree":
        sys.stdout.write(tree_netlist(make_tree(size)))
    elif kind == "ladder":
        sys.stdout.write(rc_ladder_netlist(size))
    else:
        sys.exit("usage: vessel_tree.py tree|ladder SIZE")
