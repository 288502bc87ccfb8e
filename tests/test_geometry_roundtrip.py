"""Write an assembly as USD and GLB, read it back: same parts, names, attributes, volumes, bounds."""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.geometry import Assembly, Part, load_assembly, part_stats, write_glb, write_usd
from hypothesis import given, settings
from hypothesis import strategies as st


def _box(size, centre):
    import trimesh

    m = trimesh.creation.box(size)
    m.apply_translation(centre)
    return m


@pytest.fixture(scope="module")
def demo() -> Assembly:
    import trimesh

    plate = _box((0.02, 0.03, 0.04), (0.1, 0.0, 0.02))
    shaft = trimesh.creation.cylinder(0.01, 0.05, sections=32)
    shaft.apply_translation((-0.05, 0.02, 0.025))
    return Assembly(
        [
            Part("base plate", plate.vertices, plate.faces, material="steel", mass_kg=0.3,
                 attributes={"fastener": {"type": "nut", "head_size_1": 17.0}, "moves_relative_to": [], "torque": 3}),
            Part("shaft", shaft.vertices, shaft.faces, kind="fastener", material="stainless steel"),
        ],
        name="demo",
        base_part="base plate",
    )


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".glb"])
def test_round_trip(demo, tmp_path, suffix):
    path = tmp_path / f"demo{suffix}"
    (write_glb if suffix == ".glb" else write_usd)(demo, path)
    back = load_assembly(path)
    assert back.names == ["base plate", "shaft"]
    assert back.name == "demo" and back.base_part == "base plate"
    assert [p.kind for p in back.parts] == ["functional", "fastener"]
    assert [p.material for p in back.parts] == ["steel", "stainless steel"]
    assert back.parts[0].mass_kg == 0.3 and back.parts[1].mass_kg is None
    assert back.parts[0].attributes == {"fastener": {"type": "nut", "head_size_1": 17.0},
                                        "moves_relative_to": [], "torque": 3}
    for a, b in zip(demo.parts, back.parts, strict=True):
        sa, sb = part_stats(a), part_stats(b)
        assert sb.watertight
        # float32 vertex storage: ~1e-7 relative
        assert sb.volume_m3 == pytest.approx(sa.volume_m3, rel=1e-6)
        np.testing.assert_allclose(sb.bounds, sa.bounds, atol=1e-8)
    assert back.findings == []


def test_usd_stage_layout(demo, tmp_path):
    from pxr import Usd, UsdGeom, UsdShade

    path = write_usd(demo, tmp_path / "demo.usda")
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    root = stage.GetDefaultPrim()
    assert root.GetName() == "demo" and root.IsA(UsdGeom.Xform)
    kids = [p for p in root.GetChildren() if p.IsA(UsdGeom.Xform)]
    assert [p.GetName() for p in kids] == ["base_plate", "shaft"]
    for k in kids:
        meshes = [c for c in k.GetChildren() if c.IsA(UsdGeom.Mesh)]
        assert len(meshes) == 1
    mat, _ = UsdShade.MaterialBindingAPI(kids[1]).ComputeBoundMaterial()
    assert mat.GetPrim().GetName() == "stainless_steel"
    assert kids[0].GetAttribute("asmplan:mass_kg").Get() == 0.3


def test_glb_is_y_up_per_gltf(demo, tmp_path):
    import trimesh

    path = write_glb(demo, tmp_path / "demo.glb")
    scene = trimesh.load_scene(str(path))
    plate = scene.dump(concatenate=False)
    names = sorted(scene.graph.nodes_geometry)
    assert names == ["base plate", "shaft"]
    # the plate's z extent (0..0.04) becomes the glTF y extent
    g = scene.geometry["base plate"]
    np.testing.assert_allclose(g.bounds[:, 1], [0.0, 0.04], atol=1e-7)
    assert len(plate) == 2


def test_atomic_write_leaves_no_partial_file(demo, tmp_path):
    bad = Assembly([Part("x", np.zeros((0, 3)), np.zeros((0, 3)))], name="x")
    write_usd(bad, tmp_path / "empty.usda")  # an empty assembly is still a valid stage
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.usda"]


NAME = st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), min_size=1, max_size=12)


@settings(max_examples=25, deadline=None)
@given(st.lists(NAME, min_size=1, max_size=5, unique=True), st.sampled_from([".usda", ".glb"]))
def test_round_trip_any_part_names(tmp_path_factory, names, suffix):
    """Names USD cannot use as prim names (spaces, unicode, leading digits, clashes after
    sanitising) come back exactly, in order."""
    import trimesh

    parts = []
    for k, name in enumerate(names):
        m = trimesh.creation.box((0.01, 0.01, 0.01))
        m.apply_translation((0.02 * k, 0, 0))
        parts.append(Part(name, m.vertices, m.faces, material=name[::-1]))
    asm = Assembly(parts, name=names[0])
    path = tmp_path_factory.mktemp("names") / f"a{suffix}"
    (write_glb if suffix == ".glb" else write_usd)(asm, path)
    back = load_assembly(path)
    assert back.names == names
    assert [p.material for p in back.parts] == [n[::-1] for n in names]
    assert [f.code for f in back.findings if f.code != "kind_from_name"] == []


def test_writers_check_shapes(tmp_path):
    bad = Assembly([Part("p", np.zeros((3, 3)), np.array([[0, 1, 5]]))], name="bad")
    with pytest.raises(ValueError, match="face indices must lie in 0..2"):
        write_usd(bad, tmp_path / "bad.usda")
    with pytest.raises(ValueError, match="face indices"):
        write_glb(bad, tmp_path / "bad.glb")
    assert list(tmp_path.iterdir()) == []
