"""asmplan extract / asmplan explain end to end through click's CliRunner."""

from __future__ import annotations

import json

import pytest
from asmplan.cli.main import cli
from asmplan.geometry import write_glb
from asmplan.model import Model
from click.testing import CliRunner
from extraction_shapes import stack_of_three, to_assembly


@pytest.fixture(scope="module")
def stack_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("stack") / "stack.glb"
    write_glb(to_assembly(stack_of_three(), "stack"), path)
    return path


@pytest.fixture(scope="module")
def model_file(stack_file):
    out = stack_file.parent / "stack.model.json"
    r = CliRunner().invoke(cli, ["extract", str(stack_file), "-o", str(out), "--contact-tol-mm", "0.01"])
    assert r.exit_code == 0, r.output
    return out, r.output


def test_extract_writes_a_model_that_loads(model_file):
    out, text = model_file
    m = Model.load(out)
    assert m.names == ["bottom", "middle", "top"]
    assert m.liaison.sum() == 4 and m.support[1, 0] == 1 and m.support[2, 1] == 1
    assert m.provenance["contact_tol_m"] == pytest.approx(1e-5)
    assert "3 parts, 2 contacts" in text


def test_explain_lists_blockers_contacts_and_supports(model_file):
    out, _ = model_file
    r = CliRunner().invoke(cli, ["explain", str(out), "middle"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    row = {ln.split()[0]: ln for ln in lines if ln.startswith(("+", "-")) and not ln.startswith("--")}
    assert row["+z"].split()[-1] == "top" and row["-z"].split()[-1] == "bottom"
    assert row["+x"].split()[-1] == "free"
    assert any(ln.startswith("bottom") and "1600.00" in ln for ln in lines)
    assert any(ln.startswith("bottom") and "rests on" in ln and "2 completely stable" in ln for ln in lines)
    r = CliRunner().invoke(cli, ["explain", str(out), "middle", "--json"])
    info = json.loads(r.output)
    assert info["blocked_by"]["+z"] == ["top"] and info["rests_on"][0]["part"] == "bottom"
    assert info["touches"][0]["normals"] == [[0.0, 0.0, -1.0]]  # outward from middle, down to bottom


def test_explain_unknown_part_is_a_one_line_error(model_file):
    out, _ = model_file
    r = CliRunner().invoke(cli, ["explain", str(out), "nope"], standalone_mode=False)
    assert r.exception is not None and "no part named 'nope'" in str(r.exception)


def test_bad_input_leaves_no_model_file(tmp_path):
    bad = tmp_path / "broken.stl"
    bad.write_text("solid nothing\nthis is not an stl\n")
    out = tmp_path / "m.json"
    from asmplan.cli.main import main

    with pytest.raises(SystemExit) as e:
        main(["extract", str(bad), "-o", str(out)])
    assert e.value.code != 0
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]


def test_bad_option_is_refused(stack_file, tmp_path):
    out = tmp_path / "m.json"
    r = CliRunner().invoke(cli, ["extract", str(stack_file), "-o", str(out), "--overlap-policy", "loose"])
    assert r.exit_code != 0 and not out.exists()


def test_progress_bar_on_a_terminal(stack_file, tmp_path, monkeypatch):
    import asmplan.cli.extract as mod

    monkeypatch.setattr(mod, "progress_enabled", lambda: True)
    out = tmp_path / "m.json"
    r = CliRunner().invoke(cli, ["extract", str(stack_file), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output
    assert {"prepare", "contacts", "blocking", "support", "tools"} <= set(r.stderr.split())  # stage labels, on stderr
    summary = json.loads(r.stdout)
    assert summary["parts"] == 3 and summary["contacts"] == 2 and Model.load(out).n == 3
