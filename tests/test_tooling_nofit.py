"""A part nothing in the shop fits gets an explicit finding naming the part and the unmet
condition, and an empty choice list in model.tools, never a silent gap."""

from __future__ import annotations

import pytest
from asmplan.model import Model, PartInfo
from asmplan.tooling import select_tools


def _screw(name="screw_x", **fastener) -> PartInfo:
    f = {"type": "screw", "head_type": "slotted", "head_size_1": 0.6, "head_size_2": 0.4, "torque_required": 0.2}
    f.update(fastener)
    return PartInfo(name, kind="fastener", attributes={"fastener": f})


def _finding(sel, name):
    found = [f for f in sel.findings if f.parts == (name,) and f.code in ("no_tool", "no_gripper")]
    assert len(found) == 1, sel.findings
    return found[0]


def test_control_the_screw_fits():
    sel = select_tools(Model(parts=[_screw()]))
    assert sel.part("screw_x").names == ["slotted_screw_driver"]
    assert not [f for f in sel.findings if f.code == "no_tool"]


def test_torque_above_every_tools_maximum():
    sel = select_tools(Model(parts=[_screw(torque_required=500.0)]))
    assert sel.part("screw_x").choices == []
    f = _finding(sel, "screw_x")
    assert f.code == "no_tool"
    assert f.message.startswith("screw_x: no tool fits: ")
    # the closest misses first: the drivers whose blade fits fail on torque
    assert f.details["unmet"][0] == (
        "rule slotted_screw: torque_in_range: torque_required 500 above every max_torque (largest 0.5)")
    m = sel.apply()
    assert m.tools == {"screw_x": []}
    assert any(x.code == "no_tool" and x.parts == ("screw_x",) for x in m.findings)


def test_head_size_the_shop_does_not_have():
    sel = select_tools(Model(parts=[_screw(head_size_1=2.0, head_size_2=1.3)]))
    f = _finding(sel, "screw_x")
    assert f.details["unmet"] == [
        "rule slotted_screw: blade_width: head_size_1 2 == size_1: not met (shop has size_1 0.6, 0.8, 1, 1.2)"]
    assert "head_size_1 2" in f.message


def test_missing_head_size_is_named():
    p = _screw()
    del p.attributes["fastener"]["head_size_2"]
    f = _finding(select_tools(Model(parts=[p])), "screw_x")
    assert "blade_thickness: part gives no head_size_2" in f.message


def test_no_rule_for_the_head_type():
    f = _finding(select_tools(Model(parts=[_screw(head_type="torx")])), "screw_x")
    assert f.message.startswith("screw_x: no tool fits: no tool rule applies (")
    assert "head_type is torx" in f.message


def test_tool_family_absent_from_the_catalogue(tmp_path):
    cat = tmp_path / "cat.toml"
    cat.write_text('[[tool]]\nnumber = 1\nname = "h"\ntype = "hammer"\nassembly_type = "manual"\nactuation_type = "manual"\n')
    f = _finding(select_tools(Model(parts=[_screw()]), catalogue=cat), "screw_x")
    assert "rule slotted_screw: the catalogue has no tool of type slotted_screw_driver" in f.message


@pytest.mark.parametrize(
    ("attrs", "unmet"),
    [
        # 30 kg: beyond every payload rating
        ({"mass_kg": 30.0, "enveloping_shape": "prismatic", "dimensions_mm": [80, 60, 40]},
         "payload: mass_kg 30 <= max_payload: not met (shop has max_payload 2.5, 4, 5)"),
        # 400 mm across its smallest side: wider than every gripper opens
        ({"mass_kg": 1.0, "enveloping_shape": "prismatic", "dimensions_mm": [500, 450, 400]},
         "opening: grip_width_mm 400 <= max_opening: not met (shop has max_opening 100, 140, 155)"),
    ],
)
def test_no_gripper(attrs, unmet):
    mass = attrs.pop("mass_kg")
    sel = select_tools(Model(parts=[PartInfo("block", mass_kg=mass, attributes=attrs)]))
    f = _finding(sel, "block")
    assert f.code == "no_gripper" and f.message.startswith("block: no gripper fits: ")
    assert any(unmet in u for u in f.details["unmet"]), f.details["unmet"]


def test_grip_force_is_the_unmet_condition(tmp_path):
    # one weak gripper: 2 kg needs 2 (9.81 + 4.9) 2 / (0.3 x 2) = 98 N per finger > 50 N
    cat = tmp_path / "cat.toml"
    cat.write_text('[[gripper]]\nname = "weak"\nshape_handling = ["prismatic"]\nmax_opening = 100\ngripping_force = 50\n')
    sel = select_tools(Model(parts=[PartInfo("block", mass_kg=2.0, attributes={
        "enveloping_shape": "prismatic", "dimensions_mm": [50, 40, 30]})]), catalogue=cat)
    f = _finding(sel, "block")
    assert "grip_force: 2 kg needs 98.1 N per finger > gripping_force 50 N" in f.message


def test_shape_the_grippers_cannot_hold(tmp_path):
    cat = tmp_path / "cat.toml"
    cat.write_text('[[gripper]]\nname = "parallel"\nshape_handling = ["prismatic"]\nmax_opening = 100\ngripping_force = 100\n')
    sel = select_tools(Model(parts=[PartInfo("ball", mass_kg=0.1, attributes={
        "enveloping_shape": "spherical", "dimensions_mm": [30, 30, 30]})]), catalogue=cat)
    f = _finding(sel, "ball")
    assert "shape: enveloping_shape spherical in shape_handling: not met (shop has shape_handling [prismatic])" in f.message
