"""A four-box assembly with a hand-made model and plan, shared by the viz tests.

base plate; a block on it (in along -z); a side piece beside the block (in
along -x); a bolt on top of the block (in along -z, another tool).
"""

from __future__ import annotations

import numpy as np
from asmplan.geometry import Assembly, Part
from asmplan.model import Model, PartInfo, ToolChoice
from asmplan.plan import Plan, Step

BOXES = {
    "base": ((0.0, 0.0, 0.0), (1.0, 1.0, 0.2), "functional", "steel"),
    "block": ((0.2, 0.2, 0.2), (0.8, 0.8, 0.6), "functional", "aluminium"),
    "side": ((0.8, 0.2, 0.2), (1.0, 0.8, 0.4), "functional", "plastic"),
    "bolt": ((0.4, 0.4, 0.6), (0.6, 0.6, 0.8), "fastener", "steel"),
}
# (direction, mover, obstacle): obstacle blocks mover translating along direction
BLOCKING = [
    ("-z", "block", "base"),
    ("-z", "side", "base"),
    ("-z", "bolt", "block"),
    ("-z", "bolt", "base"),
    ("-x", "side", "block"),
]

LIAISON = [("base", "block"), ("base", "side"), ("block", "side"), ("block", "bolt")]


def box(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """(8, 3) vertices and (12, 3) outward-facing triangles of an axis-aligned box."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    f = np.array([
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
        [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
        [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # -z, +z
    ])
    return v, f


def assembly() -> Assembly:
    parts = []
    for name, (lo, hi, kind, material) in BOXES.items():
        v, f = box(lo, hi)
        parts.append(Part(name, v, f, kind=kind, material=material))
    return Assembly(parts, name="boxes", base_part="base")


def model() -> Model:
    names = list(BOXES)
    infos = [
        PartInfo(n, kind=k, material=m, centroid_m=tuple((np.add(lo, hi) / 2).tolist()), bounds_m=(lo, hi))
        for n, (lo, hi, k, m) in BOXES.items()
    ]
    m = Model(parts=infos, base_part="base", name="boxes")
    n = len(names)
    blocks = np.zeros((6, n, n), dtype=bool)
    opp = m.opposite()
    for d, i, j in BLOCKING:
        a = m.direction_index(d)
        blocks[a, names.index(i), names.index(j)] = True
        blocks[opp[a], names.index(j), names.index(i)] = True
    m.blocks = blocks
    liaison = np.zeros((n, n), dtype=bool)
    for a, b in LIAISON:
        liaison[names.index(a), names.index(b)] = liaison[names.index(b), names.index(a)] = True
    m.liaison = liaison
    m.tools = {
        "base": [ToolChoice("fixture", "gripper", 4.0)],
        "block": [ToolChoice("parallel_gripper", "gripper", 2.0)],
        "side": [ToolChoice("parallel_gripper", "gripper", 2.5)],
        "bolt": [ToolChoice("hex_key_5", "tool", 6.0, "hex_socket", ["tool rule hex_socket fired (head_type socket)"])],
    }
    m.validate()
    return m


def plan(planner: str = "ga", merges: list[list[str]] | None = None) -> Plan:
    steps = [
        Step("base", "-z", "fixture", 4.0),
        Step("block", "-z", "parallel_gripper", 2.0, tool_change=True),
        Step("side", "-x", "parallel_gripper", 2.5, direction_change=True),
        Step("bolt", "-z", "hex_key_5", 6.0, direction_change=True, tool_change=True, why=["bolt needs the hex key"]),
    ]
    return Plan(
        steps=steps,
        planner=planner,
        feasible=True,
        totals={"direction_changes": 2, "tool_changes": 2, "time_s": 14.5},
        optimal=None,
        iterations=5,
        history={"best": [5.0, 4.0, 4.0, 3.0, 3.0], "mean": [7.0, 6.0, 5.5, 4.0, 3.5]},
        merges=merges or [],
    )
