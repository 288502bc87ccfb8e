"""Every bad input ends in one line ``error: <file>: <problem>`` and a non-zero exit, never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
from asmplan.cli.main import main

USDA_NO_MESH = '#usda 1.0\n(\n    defaultPrim = "a"\n)\ndef Xform "a"\n{\n    def Cube "c"\n    {\n    }\n}\n'


def _box_glb(path: Path) -> bytes:
    import trimesh

    data = trimesh.Scene([trimesh.creation.box()]).export(file_type="glb")
    path.write_bytes(data)
    return data


def _run(capsys, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(["info", *args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _assert_one_line_error(code: int, err: str, path: Path, problem: str) -> None:
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {path}: "), lines[0]
    assert problem in lines[0], lines[0]
    assert "Traceback" not in err


def test_missing_file(tmp_path, capsys):
    path = tmp_path / "nope.step"
    code, out, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, "file not found")
    assert out == ""


def test_unknown_extension(tmp_path, capsys):
    path = tmp_path / "part.xyz"
    path.write_text("1 2 3\n")
    code, _, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, "unknown file type '.xyz'; readable: .3mf .glb")


@pytest.mark.parametrize(
    ("name", "content", "problem"),
    [
        ("bad.glb", b"garbage", "cannot read GLB file"),
        ("bad.usda", b"not usd at all", "not a readable USD file"),
        ("bad.stp", b"hello world\n", "cannot read STEP file (ERR StepFile"),
        ("bad.ply", b"\x00\x01binary", "cannot read PLY file"),
        ("bad.off", b"OFF garbage\n", "cannot read OFF file"),
        ("bad.3mf", b"PK junk", "cannot read 3MF file"),
    ],
)
def test_corrupt_file(tmp_path, capsys, name, content, problem):
    path = tmp_path / name
    path.write_bytes(content)
    code, _, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, problem)


def test_truncated_files(tmp_path, capsys, realdata_dir):
    glb = tmp_path / "t.glb"
    data = _box_glb(glb)
    glb.write_bytes(data[: len(data) // 2])
    code, _, err = _run(capsys, str(glb))
    _assert_one_line_error(code, err, glb, "cannot read GLB file")

    step = tmp_path / "t.stp"
    step.write_bytes((realdata_dir / "as1" / "as1-oc-214.stp").read_bytes()[:200_000])
    code, _, err = _run(capsys, str(step))
    _assert_one_line_error(code, err, step, "unexpected end of file")

    import trimesh
    from asmplan.geometry import Assembly, Part, write_usd

    box = trimesh.creation.box()
    usdc = write_usd(Assembly([Part("b", box.vertices, box.faces)], name="b"), tmp_path / "t.usdc")
    usdc.write_bytes(usdc.read_bytes()[:300])
    code, _, err = _run(capsys, str(usdc))
    _assert_one_line_error(code, err, usdc, "possibly truncated")


@pytest.mark.parametrize(
    ("name", "content"),
    [("empty.stl", b""), ("empty_ascii.stl", b"solid x\nendsolid x\n"), ("points.obj", b"v 0 0 0\nv 1 0 0\n")],
)
def test_empty_scene(tmp_path, capsys, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    code, _, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, "empty scene: no triangle meshes")


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_nonfinite_vertices(tmp_path, capsys, bad):
    path = tmp_path / "tri.obj"
    path.write_text(f"v 0 0 0\nv 1 0 0\nv {bad} 1 0\nf 1 2 3\n")
    code, _, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, "part 'tri' has NaN or infinite vertex coordinates")


def test_usd_stage_without_meshes(tmp_path, capsys):
    path = tmp_path / "cube_only.usda"
    path.write_text(USDA_NO_MESH)
    code, _, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, "USD stage has no meshes")


@pytest.mark.parametrize(
    ("toml", "problem"),
    [
        ("[assembly\nname = 'x'\n", "malformed sidecar TOML"),
        ('[assembly]\nunits = "furlong"\n', "unknown units 'furlong'"),
        ('[assembly]\nup = "+x"\n', "unknown up axis '+x'"),
        ('[assembly]\ncolour = "red"\n', "unknown [assembly] key(s) ['colour']"),
        ('[parts.box]\nkind = "widget"\n', "[parts.box] kind 'widget' is not one of functional, fastener"),
        ('[parts.box]\nmass_kg = -1\n', "[parts.box] mass_kg must be a positive number"),
        ('[parts.box]\nmoves_relative_to = "shaft"\n', "moves_relative_to must be a list of part names"),
        ('[assembly]\nunits = "mm"\nmeters_per_unit = 0.001\n', "not both"),
    ],
)
def test_malformed_sidecar(tmp_path, capsys, toml, problem):
    glb = tmp_path / "box.glb"
    _box_glb(glb)
    side = tmp_path / "assembly.toml"
    side.write_text(toml)
    code, _, err = _run(capsys, str(glb))
    _assert_one_line_error(code, err, side, problem)


def test_sidecar_named_but_missing(tmp_path, capsys):
    glb = tmp_path / "box.glb"
    _box_glb(glb)
    side = tmp_path / "other.toml"
    code, _, err = _run(capsys, str(glb), "--sidecar", str(side))
    _assert_one_line_error(code, err, side, "sidecar file not found")


def test_folder_without_part_files(tmp_path, capsys):
    (tmp_path / "readme.txt").write_text("no parts here")
    code, _, err = _run(capsys, str(tmp_path))
    _assert_one_line_error(code, err, tmp_path, "folder holds no part files")


def test_all_faces_degenerate(tmp_path, capsys):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n")
    code, _, err = _run(capsys, str(path))
    _assert_one_line_error(code, err, path, "empty scene: every face is degenerate")
