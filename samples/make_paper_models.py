"""Write the seed papers' worked examples as model files (reproducible; run from anywhere).

- ``motor_drive/model.json``: seed 000 (Mishra & Deb), Table 1 precedence matrix
  (row i, column j = 1: j must precede i), its "Assembly directions" row, and
  Table 2's grippers / tools and fastening times. No geometry: feasibility is
  precedence alone, as in the paper.
- ``gearbox_tasks/model.json``: seed 003 (Ramteke & Zanwar) section III, the five
  subassembly tasks P01, P02, P09, P16, P26 with their times, the stated task
  dependencies ("1 > 2" read as task 1 before task 2) and the stated
  task-to-task times (1->2 10 s, 2->3 7 s, 3->4 8 s, 4->5 7 s, 5->1 90 s).

Usage: python samples/make_paper_models.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from asmplan.model import Model, PartInfo, ToolChoice

HERE = Path(__file__).resolve().parent

# ---- seed 000 -----------------------------------------------------------
MOTOR_PARTS = [
    ("base", "functional"),
    ("bushing_1", "functional"),
    ("motor", "functional"),
    ("end_plate", "functional"),
    ("sensor", "functional"),
    ("cover", "functional"),
    ("motor_screw_1", "fastener"),
    ("set_screw", "fastener"),
    ("end_plate_screw_1", "fastener"),
    ("cover_screw_1", "fastener"),
    ("standoff_1", "fastener"),
    ("grommet", "fastener"),
]
# Table 1, rows 1..12 (row i, column j = 1: part j must precede part i)
MOTOR_TABLE1 = """
0 0 0 0 0 0 0 0 0 0 0 0
1 0 0 0 0 0 0 0 0 0 0 0
1 0 0 0 0 0 0 0 0 0 0 0
1 1 1 0 1 0 1 1 0 0 1 0
1 0 0 0 0 0 0 0 0 0 0 0
1 1 1 1 1 0 1 1 1 0 1 1
1 0 1 0 0 0 0 0 0 0 0 0
1 0 0 0 1 0 0 0 0 0 0 0
1 1 1 1 1 0 1 1 0 0 1 0
1 1 1 1 1 1 1 1 1 0 1 1
1 0 0 0 0 0 0 0 0 0 0 0
1 1 1 1 1 0 1 1 1 0 1 0
"""
MOTOR_DIRECTIONS = ["-z", "-z", "-z", "-z", "-z", "+z", "-z", "+x", "-z", "-y", "-z", "-z"]
GRIPPERS = ["2_finger_adaptive_gripper", "2_finger_parallel_gripper", "3_finger_adaptive_gripper"]
# Table 2: tool/gripper names (in the table's order) and fastening time (s) or None ("-")
MOTOR_TABLE2: list[tuple[list[str], float | None]] = [
    (GRIPPERS, None),
    (["2_finger_parallel_gripper", "2_finger_adaptive_gripper", "3_finger_adaptive_gripper"], None),
    (GRIPPERS, None),
    (GRIPPERS, None),
    (GRIPPERS, None),
    (GRIPPERS, None),
    (["slotted_screw_driver"], 12.0),
    (["allen_key"], 5.0),
    (["slotted_screw_driver"], 8.0),
    (["phillips_screw_driver"], 10.5),
    (["open_end_wrench", "adjustable_wrench"], None),
    (["hammer"], 12.0),
]
ALL_TOOLS = GRIPPERS + [
    "slotted_screw_driver",
    "allen_key",
    "phillips_screw_driver",
    "open_end_wrench",
    "adjustable_wrench",
    "hammer",
]


def motor_drive() -> Model:
    """Seed 000's motor drive (Tables 1 and 2) as a model."""
    n = len(MOTOR_PARTS)
    prec = np.array(
        [[int(x) for x in row.split()] for row in MOTOR_TABLE1.strip().splitlines()], dtype=bool
    )
    assert prec.shape == (n, n)
    parts = [
        PartInfo(name, kind=kind, attributes={"number": k + 1})
        for k, (name, kind) in enumerate(MOTOR_PARTS)
    ]
    tools = {}
    for (name, kind), (names, t) in zip(MOTOR_PARTS, MOTOR_TABLE2, strict=True):
        ck = "gripper" if kind == "functional" else "tool"
        tools[name] = [ToolChoice(x, ck, t, rule="seed 000 Table 2") for x in names]
    return Model(
        parts=parts,
        precedence=prec,
        part_directions={
            name: [d] for (name, _), d in zip(MOTOR_PARTS, MOTOR_DIRECTIONS, strict=True)
        },
        base_part="base",
        tools=tools,
        name="motor_drive",
        source="seed 000 (Mishra & Deb), Tables 1-2",
        provenance={
            "typed_in_from": "seed 000 Table 1 (precedence, directions row) and Table 2 (tools)"
        },
        extra={"paper_sequence_numbers": [1, 2, 3, 7, 11, 5, 8, 4, 9, 12, 6, 10]},
    )


# ---- seed 003 -----------------------------------------------------------
GEARBOX_TASKS = [  # (subassembly, task time s = sum of its work elements, section III)
    ("P01", 12.0),
    ("P02", 22.0),
    ("P09", 49.0),
    ("P16", 52.0),
    ("P26", 13.0),
]
GEARBOX_DEPENDENCIES = [(1, 2), (1, 3), (1, 5), (2, 3), (3, 4), (4, 5)]  # "a > b": a before b
GEARBOX_SETUP = [(1, 2, 10.0), (2, 3, 7.0), (3, 4, 8.0), (4, 5, 7.0), (5, 1, 90.0)]


def gearbox_tasks() -> Model:
    """Seed 003's 5-task subassembly problem (section III) as a model."""
    n = len(GEARBOX_TASKS)
    names = [t for t, _ in GEARBOX_TASKS]
    prec = np.zeros((n, n), dtype=bool)
    for a, b in GEARBOX_DEPENDENCIES:
        prec[b - 1, a - 1] = True  # a must precede b
    return Model(
        parts=[
            PartInfo(nm, kind="subassembly", attributes={"task": k + 1})
            for k, nm in enumerate(names)
        ],
        precedence=prec,
        task_times_s={nm: t for nm, t in GEARBOX_TASKS},
        name="gearbox_tasks",
        source="seed 003 (Ramteke & Zanwar), section III",
        extra={
            "setup_times_s": [[names[a - 1], names[b - 1], s] for a, b, s in GEARBOX_SETUP],
            "paper_sequence_tasks": [2, 1, 3, 4, 5],
            "paper_time_s": 109.0,
        },
    )


def main() -> None:
    motor_drive().save(HERE / "motor_drive" / "model.json")
    gearbox_tasks().save(HERE / "gearbox_tasks" / "model.json")


if __name__ == "__main__":
    main()
