"""``asmplan info`` on the gear sample, as a table and as JSON."""

from __future__ import annotations

import json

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
    assert rows["nut_8"][1:3] == ["fastener", "steel_class8"]
    assert rows["shaft_1"][-1] == "yes"
    assert "findings: 0" in out


def test_info_json_lists_findings(realdata_dir, capsys):
    code, out, _ = _info(capsys, str(realdata_dir / "industreal_gears"), "--json")
    assert code == 0
    data = json.loads(out)
    assert [p["name"] for p in data["parts"]] == ["gear_base", "gear_large", "gear_medium", "gear_small"]
    assert data["format"] == "folder"
    assert all(p["watertight"] for p in data["parts"])
    assert data["parts"][3]["volume_m3"] == pytest.approx(3.47459e-6, rel=1e-4)
    codes = [f["code"] for f in data["findings"]]
    assert codes.count("degenerate_faces") == 5


def test_info_help_has_example(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["info", "--help"])
    assert exc.value.code == 0
    assert "Example: asmplan info" in capsys.readouterr().out
