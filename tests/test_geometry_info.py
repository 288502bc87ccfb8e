"""``asmplan info`` on the gear sample, as a table and as JSON."""

from __future__ import annotations

import json
import tomllib

import pytest
from asmplan.cli.main import main

GEAR9 = ["shaft_1", "bearing_2", "gear_3", "bearing_4", "gear_5", "disc_6", "disc_7", "nut_8", "nut_9"]


def _info(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        main(["info", *args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def test_info_table(samples_dir, capsys):
    code, out, err = _info(capsys, str(samples_dir / "gear9" / "gear9.usda"))
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("gear9: 9 parts from ") and lines[0].endswith("(usd), base part shaft_1")
    header = lines[2].split()
    assert header[:4] == ["name", "kind", "material", "triangles"]
    rows = {line.split()[0]: line.split() for line in lines[4:13]}
    assert list(rows) == GEAR9
    side = tomllib.loads((samples_dir / "gear9" / "assembly.toml").read_text())["parts"]
    assert {n: r[1:3] for n, r in rows.items()} == {n: [side[n]["kind"], side[n]["material"]] for n in GEAR9}
    assert rows["nut_8"][1] == "fastener"
    assert rows["shaft_1"][-1] == "yes"
    assert "findings: 0" in out


def test_info_json_lists_findings(tmp_path, capsys):
    import trimesh

    a = trimesh.creation.box((1, 1, 1))
    b = trimesh.creation.box((1, 1, 1))
    b.apply_translation((0.5, 0, 0))  # half inside a
    a.export(tmp_path / "block.stl")
    b.export(tmp_path / "bolt_m6.stl")
    (tmp_path / "assembly.toml").write_text('[assembly]\nunits = "mm"\n[parts.block]\nmaterial = "pom"\n')
    code, out, _ = _info(capsys, str(tmp_path), "--json")
    assert code == 0
    data = json.loads(out)
    assert [p["name"] for p in data["parts"]] == ["block", "bolt_m6"]
    assert [p["kind"] for p in data["parts"]] == ["functional", "fastener"]
    assert data["parts"][0]["material"] == "pom"
    assert data["format"] == "folder"
    assert all(p["watertight"] for p in data["parts"])
    assert data["parts"][1]["volume_m3"] == pytest.approx(1e-9, rel=1e-9)
    assert sum(data["parts"][1]["bounds_m"], []) == pytest.approx([0.0, -0.0005, -0.0005, 0.001, 0.0005, 0.0005])
    (ov,) = [f for f in data["findings"] if f["code"] == "interpenetration"]
    assert ov["parts"] == ["block", "bolt_m6"]
    assert ov["value"] == pytest.approx(0.5e-9, rel=1e-9)
    assert ov["details"]["fraction"] == pytest.approx(0.5)


def test_info_help_has_example(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["info", "--help"])
    assert exc.value.code == 0
    assert "Example: asmplan info" in capsys.readouterr().out
