"""``asmplan tools`` through asmplan.cli.main.main: table, --explain, -o, --json, errors."""

from __future__ import annotations

import json

import pytest
from asmplan.cli.main import main
from asmplan.model import Model


def _run(argv, capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(argv)
    out = capsys.readouterr()
    return info.value.code, out.out, out.err


@pytest.fixture(scope="module")
def parts_toml(samples_dir):
    return str(samples_dir / "motor_drive" / "parts.toml")


def _row(out: str, part: str) -> list[str]:
    line = next(x for x in out.splitlines() if f"  {part}  " in x)
    return [c for c in line.split("  ") if c.strip()]


def test_table(parts_toml, capsys):
    code, out, err = _run(["tools", parts_toml], capsys)
    assert code == 0 and err == ""
    assert [c.strip() for c in _row(out, "cover_screw_1")] == ["10", "cover_screw_1", "tool", "phillips_screw_driver",
                                                              "10.5", "phillips_screw"]
    assert [c.strip() for c in _row(out, "standoff_1")][3:5] == ["open_end_wrench, adjustable_wrench", "-"]
    assert "2_finger_adaptive_gripper, 2_finger_parallel_gripper, 3_finger_adaptive_gripper" in _row(out, "motor")[3]
    assert "no_fastening_time: standoff_1" in out
    assert "12 parts (6 fasteners, 6 functional): every part has a tool or gripper" in out


def test_explain_shows_the_fired_rule(parts_toml, capsys):
    code, out, _ = _run(["tools", parts_toml, "--explain", "9"], capsys)
    assert code == 0
    trace = out.split("\n\n", 1)[1]
    assert trace.startswith("end_plate_screw_1 (fastener, no. 9)")
    assert "tool rule slotted_screw: fired (type in [screw, machine_screw, bolt]; head_type = slotted)" in trace
    assert "slotted_screw_driver2 (#2, manual/manual, size 0.8/0.5, 0-0.8 N*m): suitable" in trace
    assert "time rule tool_selection_1: fired -> 8 s" in trace
    assert "tool rule phillips_screw: not applicable: head_type is slotted" in trace


def test_explain_unknown_part(parts_toml, capsys):
    code, _, err = _run(["tools", parts_toml, "--explain", "flux_capacitor"], capsys)
    assert code == 2 and "no part 'flux_capacitor'" in err


def test_output_model_round_trips(parts_toml, tmp_path, capsys):
    out = tmp_path / "sel" / "model.json"
    code, stdout, _ = _run(["tools", parts_toml, "-o", str(out)], capsys)
    assert code == 0 and f"wrote {out}" in stdout
    m = Model.load(out)
    assert m.names[0] == "base" and m.base_part == "base"
    assert [c.name for c in m.tools["grommet"]] == ["hammer"] and m.tools["grommet"][0].time_s == 12.0
    assert m.tools["set_screw"][0].rule == "hex_socket; time: separate_screw_tightening"
    again = tmp_path / "again.json"
    m.save(again)
    assert json.loads(again.read_text())["tools"] == json.loads(out.read_text())["tools"]
    # the written model is itself an input: the selection repeats from its attributes
    code, stdout, _ = _run(["tools", str(out), "--json"], capsys)
    data = json.loads(stdout)
    assert code == 0
    assert {p["part"]: [c["name"] for c in p["choices"]] for p in data["parts"]} == {
        k: [c.name for c in v] for k, v in m.tools.items()}


def test_attributes_merged_into_a_model(parts_toml, samples_dir, tmp_path, capsys):
    src = samples_dir / "motor_drive" / "model.json"
    if not src.exists():
        pytest.skip("the planner's motor drive model.json is not in this checkout")
    out = tmp_path / "m.json"
    code, _, _ = _run(["tools", str(src), "--attributes", parts_toml, "-o", str(out)], capsys)
    assert code == 0
    m, original = Model.load(out), Model.load(src)
    assert (m.precedence == original.precedence).all()  # the rest of the model is kept
    # Table 2 as the planner typed it: the same families and times, part by part
    assert {k: {(c.name, c.time_s) for c in v} for k, v in m.tools.items()} == {
        k: {(c.name, c.time_s) for c in v} for k, v in original.tools.items()}


def test_json(parts_toml, capsys):
    code, out, _ = _run(["tools", parts_toml, "--json"], capsys)
    data = json.loads(out)
    motor_screw = next(p for p in data["parts"] if p["part"] == "motor_screw_1")
    assert motor_screw["choices"][0]["entries"] == ["slotted_screw_driver1", "powered_slotted_screw_driver1"]
    assert motor_screw["derived"]["access"].startswith("obstructed_access yes, restricted_vision yes")
    assert data["findings"][0]["code"] == "no_fastening_time"


def test_missing_input(tmp_path, capsys):
    code, _, err = _run(["tools", str(tmp_path / "none.json")], capsys)
    assert code != 0 and err == f"error: {tmp_path / 'none.json'}: file not found\n"


def test_bad_parts_file(tmp_path, capsys):
    bad = tmp_path / "parts.toml"
    bad.write_text('[parts.a]\nkind = "widget"\n')
    code, _, err = _run(["tools", str(bad)], capsys)
    assert code != 0 and err.startswith(f"error: {bad}:2: [parts.a]: kind must be functional or fastener")


def test_strict_fails_on_gaps_but_still_writes(tmp_path, capsys):
    parts = tmp_path / "parts.toml"
    parts.write_text('[parts.base]\nkind = "functional"\nmass_kg = 0.2\nenveloping_shape = "prismatic"\n'
                     'dimensions_mm = [50, 40, 30]\n'
                     '[parts.s]\nkind = "fastener"\nfastener = { type = "screw", head_type = "torx", head_size_1 = 20 }\n')
    out = tmp_path / "m.json"
    code, stdout, err = _run(["tools", str(parts), "--strict", "-o", str(out)], capsys)
    assert code == 1
    assert err == "error: 1 part(s) without a tool or gripper: s\n"
    assert "s     tool     NO TOOL" in stdout
    assert Model.load(out).tools == {"base": Model.load(out).tools["base"], "s": []}
    code, _, _ = _run(["tools", str(parts)], capsys)
    assert code == 0
