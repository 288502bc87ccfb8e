"""Seed 000 (Mishra & Deb) Table 2: tools, grippers and fastening times of the motor drive.

The facts are ``samples/motor_drive/parts.toml`` (the paper's names, numbers and fastener
data; assumed values where the paper gives none); the selection runs the shipped
catalogue and rules. The expected values below are Table 2, typed from the paper.
"""

from __future__ import annotations

import pytest
from asmplan.model import Model
from asmplan.tooling import load_parts_file, select_tools

GRIPPERS = {"2_finger_adaptive_gripper", "2_finger_parallel_gripper", "3_finger_adaptive_gripper"}

# seed 000 Table 2: part no. -> (name, tools/grippers, fastening time s or None for "-")
TABLE_2 = {
    1: ("base", GRIPPERS, None),
    2: ("bushing_1", GRIPPERS, None),
    3: ("motor", GRIPPERS, None),
    4: ("end_plate", GRIPPERS, None),
    5: ("sensor", GRIPPERS, None),
    6: ("cover", GRIPPERS, None),
    7: ("motor_screw_1", {"slotted_screw_driver"}, 12.0),
    8: ("set_screw", {"allen_key"}, 5.0),
    9: ("end_plate_screw_1", {"slotted_screw_driver"}, 8.0),
    10: ("cover_screw_1", {"phillips_screw_driver"}, 10.5),
    11: ("standoff_1", {"open_end_wrench", "adjustable_wrench"}, None),
    12: ("grommet", {"hammer"}, 12.0),
}


@pytest.fixture(scope="module")
def motor_drive(samples_dir) -> Model:
    return load_parts_file(samples_dir / "motor_drive" / "parts.toml")


@pytest.fixture(scope="module")
def selection(motor_drive):
    return select_tools(motor_drive)


def test_parts_in_table_1_order(motor_drive):
    assert [p.attributes["number"] for p in motor_drive.parts] == list(range(1, 13))
    assert motor_drive.names == [TABLE_2[k][0] for k in range(1, 13)]
    assert motor_drive.base_part == "base"


@pytest.mark.parametrize("number", sorted(TABLE_2))
def test_table_2_part_by_part(selection, number):
    name, expected, time_s = TABLE_2[number]
    ps = selection.part(number)
    assert ps.part == name
    assert set(ps.names) == expected
    times = {c.time_s for c in ps.choices}
    assert times == {time_s}, f"{name}: times {times}, Table 2 gives {time_s}"


def test_several_grippers_kept_for_one_part(selection):
    # Table 2 keeps every suitable gripper; the planner chooses among them
    for number in range(1, 7):
        ps = selection.part(number)
        assert ps.kind == "gripper" and len(ps.choices) == 3
        assert all(c.kind == "gripper" for c in ps.choices)


def test_fasteners_get_tools_only(selection):
    for number in range(7, 13):
        assert all(c.kind == "tool" for c in selection.part(number).choices)


def test_paper_part_counts_contradict_table_2(motor_drive):
    """Seed 000 section 3 says the 12 parts are "7 functional parts and 5 different
    fasteners" (7 + 5 = 12, so it counts table rows); its own Table 2 gives grippers to 6
    parts (rows 1-6) and tools to 6 fastener rows (7-12: motor screw, set screw, end plate
    screw, cover screw, standoff, grommet). Both cannot hold; this sample follows Table 2.
    ("5 different fasteners" does fit if the motor and end plate screws, both slotted
    screws, count as one kind: there are 5 distinct fastener type/head kinds.)"""
    text_functional, text_fasteners = 7, 5
    kinds = [p.kind for p in motor_drive.parts]
    assert len(kinds) == 12 == text_functional + text_fasteners
    assert kinds.count("functional") == 6 != text_functional
    assert kinds.count("fastener") == 6 != text_fasteners
    gripped = [k for k, (_, tools, _) in TABLE_2.items() if tools == GRIPPERS]
    assert len(gripped) == 6 and len(TABLE_2) - len(gripped) == 6
    fastener_kinds = {(p.attributes["fastener"]["type"], p.attributes["fastener"].get("head_type"))
                      for p in motor_drive.parts if p.kind == "fastener"}
    assert len(fastener_kinds) == 5  # the motor screw and end plate screw share ("screw", "slotted")


def test_fig_4_rule_fires_for_the_slotted_end_plate_screw(selection):
    """Fig. 4 (tool_selection_1): slotted screw, added and secured, easy reach, no obstructed
    access, no restricted vision, difficult alignment, no torsional resistance -> 8 s."""
    choice = selection.part("end_plate_screw_1").choices[0]
    assert choice.rule == "slotted_screw; time: tool_selection_1"
    assert any(line.startswith("time rule tool_selection_1: fired -> 8 s") for line in choice.trace)
    # the DFA chart cell agrees with the paper's rule (no conflict line in the trace)
    assert not any(line.startswith("time: ") for line in choice.trace)


def test_every_choice_explains_itself(selection):
    for ps in selection.parts:
        for c in ps.choices:
            assert c.rule and c.trace
            assert c.trace[0].startswith(f"{c.kind} rule ")
            assert any(line.startswith("suitable: ") for line in c.trace)
    # why the other rules failed is kept too
    motor_screw = selection.part("motor_screw_1").choices[0]
    assert "not used: tool rule phillips_screw: not applicable: head_type is slotted" in "\n".join(motor_screw.trace)


def test_size_and_torque_pick_the_catalogue_entries(selection):
    # motor screw: slot 0.6 x 0.4 (the paper); both Fig. 3 drivers no. 1 (hand) and no. 81
    # (powered, 0.05-0.3 N*m) fit 0.2 N*m; the robotic no. 91 is not for manual assembly
    assert selection.part("motor_screw_1").entries == {
        "slotted_screw_driver": ["slotted_screw_driver1", "powered_slotted_screw_driver1"]}
    assert selection.part("set_screw").entries == {"allen_key": ["allen_key1"]}
    assert selection.part("end_plate_screw_1").entries == {"slotted_screw_driver": ["slotted_screw_driver2"]}
    assert selection.part("standoff_1").entries == {
        "open_end_wrench": ["open_end_wrench1"], "adjustable_wrench": ["adjustable_wrench1", "adjustable_wrench2"]}


def test_only_the_standoff_lacks_a_time(selection):
    assert [(f.code, f.parts) for f in selection.findings] == [("no_fastening_time", ("standoff_1",))]


def test_robotic_assembly_swaps_hand_tools_for_robot_tools(motor_drive):
    robotic = Model(parts=motor_drive.parts, extra={"assembly_method": "robotic"})
    sel = select_tools(robotic)
    assert sel.part("motor_screw_1").entries == {"slotted_screw_driver": ["robotic_slotted_screw_driver1"]}
    assert sel.part("cover_screw_1").entries == {"phillips_screw_driver": ["robotic_phillips_screw_driver_ph2"]}
    # no robot end-effector for the Allen key, wrenches or hammer in the default shop
    for name in ("set_screw", "standoff_1", "grommet"):
        assert sel.part(name).choices == []
        assert any(f.code == "no_tool" and f.parts == (name,) and "assembly_method" in f.message
                   for f in sel.findings)


def test_apply_fills_model_tools(motor_drive, selection):
    m = selection.apply(motor_drive)
    assert set(m.tools) == set(motor_drive.names)
    assert {c.name for c in m.tools["standoff_1"]} == {"open_end_wrench", "adjustable_wrench"}
    assert m.tools["cover_screw_1"][0].time_s == 10.5
    assert motor_drive.tools is None  # apply copies
    assert m.provenance["tooling"]["rules"].endswith("rules.toml")
    assert m.provenance["tooling"]["derived"]["end_plate_screw_1"]["access"].startswith("obstructed_access no")
