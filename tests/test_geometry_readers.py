"""Readers by file type: USD units and up axis, materials, attributes, mesh formats, folders, sidecar."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from asmplan.geometry import Assembly, Part, load_assembly, part_stats, write_glb, write_usd

BOX_MM = (20.0, 30.0, 40.0)  # a box 20 x 30 x 40 in file units


def _box(size, centre=(0.0, 0.0, 0.0)):
    import trimesh

    m = trimesh.creation.box(size)
    m.apply_translation(centre)
    return m


def _usd_stage(path: Path, meters_per_unit: float | None, up: str | None, translate=(0.0, 0.0, 0.0)):
    """A stage with one part Xform 'block' (translated) holding a box Mesh in stage units."""
    from pxr import Gf, Usd, UsdGeom, Vt

    stage = Usd.Stage.CreateNew(str(path))
    if meters_per_unit is not None:
        UsdGeom.SetStageMetersPerUnit(stage, meters_per_unit)
    if up is not None:
        UsdGeom.SetStageUpAxis(stage, up)
    root = UsdGeom.Xform.Define(stage, "/asm")
    stage.SetDefaultPrim(root.GetPrim())
    part = UsdGeom.Xform.Define(stage, "/asm/block")
    part.AddTranslateOp().Set(Gf.Vec3d(*translate))
    box = _box(BOX_MM)
    mesh = UsdGeom.Mesh.Define(stage, "/asm/block/geo")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(box.vertices.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr([3] * len(box.faces))
    mesh.CreateFaceVertexIndicesAttr(box.faces.reshape(-1).tolist())
    return stage


def test_usd_millimetres_y_up_converted_once(tmp_path):
    """A stage in mm with +Y up: metres, and the stage's +y becomes +z (rotation +90 deg about x)."""
    path = tmp_path / "mm_yup.usda"
    stage = _usd_stage(path, 0.001, "Y", translate=(100.0, 50.0, 0.0))
    stage.GetRootLayer().Save()
    asm = load_assembly(path)
    assert asm.names == ["block"]
    b = asm.parts[0].bounds
    # stage box: x 90..110, y 35..65 (up), z -20..20 (mm); z-up frame: (x, -z, y)
    np.testing.assert_allclose(b, [[0.090, -0.020, 0.035], [0.110, 0.020, 0.065]], atol=1e-9)
    assert part_stats(asm.parts[0]).volume_m3 == pytest.approx(0.02 * 0.03 * 0.04, rel=1e-9)
    assert asm.findings == []
    assert (asm.metadata["source_meters_per_unit"], asm.metadata["source_up"]) == (0.001, "Y")


def test_usd_unauthored_units_use_sidecar_else_usd_fallback(tmp_path):
    path = tmp_path / "bare.usda"
    stage = _usd_stage(path, None, None)
    stage.GetRootLayer().Save()
    # USD's fallbacks: centimetres, +Y up
    b = load_assembly(path).parts[0].bounds
    np.testing.assert_allclose(b[1] - b[0], [0.2, 0.4, 0.3], atol=1e-9)
    side = tmp_path / "assembly.toml"
    side.write_text('[assembly]\nunits = "mm"\nup = "+z"\n')
    b = load_assembly(path).parts[0].bounds
    np.testing.assert_allclose(b[1] - b[0], [0.02, 0.03, 0.04], atol=1e-9)


def test_usd_declared_units_beat_sidecar_with_a_finding(tmp_path):
    path = tmp_path / "m.usda"
    stage = _usd_stage(path, 1.0, "Z")
    stage.GetRootLayer().Save()
    (tmp_path / "assembly.toml").write_text('[assembly]\nunits = "mm"\n')
    asm = load_assembly(path)
    np.testing.assert_allclose(np.ptp(asm.parts[0].vertices, axis=0), BOX_MM, atol=1e-9)
    assert [f.code for f in asm.findings] == ["sidecar_ignored"]


def test_usd_material_binding_attributes_and_mesh_prim_parts(tmp_path):
    from pxr import Sdf, UsdGeom, UsdShade

    path = tmp_path / "mat.usda"
    stage = _usd_stage(path, 1.0, "Z")
    mat = UsdShade.Material.Define(stage, "/asm/Looks/brass")
    UsdShade.MaterialBindingAPI.Apply(stage.GetPrimAtPath("/asm/block")).Bind(mat)
    # a bare Mesh prim directly under the default prim is a part too
    box = _box((1, 1, 1), (5, 0, 0))
    m = UsdGeom.Mesh.Define(stage, "/asm/loose")
    m.CreatePointsAttr([tuple(p) for p in box.vertices])
    m.CreateFaceVertexCountsAttr([3] * len(box.faces))
    m.CreateFaceVertexIndicesAttr(box.faces.reshape(-1).tolist())
    loose = m.GetPrim()
    loose.CreateAttribute("asmplan:material", Sdf.ValueTypeNames.String, custom=True).Set("nylon")
    loose.CreateAttribute("asmplan:kind", Sdf.ValueTypeNames.String, custom=True).Set("fastener")
    loose.CreateAttribute("asmplan:torque_nm", Sdf.ValueTypeNames.Double, custom=True).Set(2.5)
    stage.GetRootLayer().Save()
    asm = load_assembly(path)
    assert asm.names == ["block", "loose"]
    assert asm.part("block").material == "brass"
    loose_part = asm.part("loose")
    assert (loose_part.material, loose_part.kind) == ("nylon", "fastener")
    assert loose_part.attributes == {"torque_nm": 2.5}


def test_usd_left_handed_and_mirrored_meshes_stay_outward(tmp_path):
    from pxr import Gf, UsdGeom

    path = tmp_path / "lh.usda"
    stage = _usd_stage(path, 1.0, "Z")
    UsdGeom.Mesh(stage.GetPrimAtPath("/asm/block/geo")).CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    UsdGeom.Xformable(stage.GetPrimAtPath("/asm/block")).AddScaleOp().Set(Gf.Vec3d(-1, 1, 1))
    stage.GetRootLayer().Save()
    asm = load_assembly(path)
    # left-handed winding flips once, the mirror flips back: outward and positive either way
    assert part_stats(asm.parts[0]).volume_m3 == pytest.approx(24000.0, rel=1e-9)
    assert "inverted" in [f.code for f in asm.findings]


@pytest.mark.parametrize("suffix", [".stl", ".ply", ".off", ".obj", ".3mf"])
def test_single_mesh_formats(tmp_path, suffix):
    box = _box(BOX_MM, (10, 0, 20))
    path = tmp_path / f"block{suffix}"
    box.export(path)
    side = tmp_path / "assembly.toml"
    side.write_text('[assembly]\nunits = "mm"\n[parts.block]\nmaterial = "abs"\nmass_kg = 0.02\n')
    asm = load_assembly(path)
    assert asm.names == ["block"]
    p = asm.parts[0]
    assert (p.material, p.mass_kg) == ("abs", 0.02)
    # 3MF declares millimetres itself; the others take the sidecar's
    np.testing.assert_allclose(p.bounds, [[0.0, -0.015, 0.0], [0.02, 0.015, 0.04]], atol=1e-9)
    assert part_stats(p).watertight


def test_split_components_and_folder(tmp_path):
    import trimesh

    body = trimesh.util.concatenate([_box((1, 1, 1)), _box((1, 2, 1), (3, 0, 0))])
    path = tmp_path / "two.stl"
    body.export(path)
    assert load_assembly(path).names == ["two"]
    split = load_assembly(path, split_components=True)
    assert split.names == ["two_1", "two_2"]
    assert [round(part_stats(p).volume_m3, 9) for p in split.parts] == [1.0, 2.0]

    folder = tmp_path / "parts"
    folder.mkdir()
    _box((1, 1, 1)).export(folder / "base.stl")
    _box((1, 1, 1), (0, 0, 1)).export(folder / "screw_m4.ply")
    (folder / "notes.txt").write_text("ignored")
    asm = load_assembly(folder)
    assert asm.names == ["base", "screw_m4"]
    assert [p.kind for p in asm.parts] == ["functional", "fastener"]  # from the name
    assert asm.metadata["format"] == "folder"


def test_gltf_node_transforms_and_y_up(tmp_path):
    """A GLB from another tool (no asmplan extras): nodes with transforms are parts; +y up -> +z up."""
    import trimesh

    scene = trimesh.Scene()
    tf = trimesh.transformations.translation_matrix((0.0, 2.0, 0.0))  # 2 m "up" in glTF terms
    scene.add_geometry(_box((1, 1, 1)), node_name="lid", geom_name="lid_mesh", transform=tf)
    scene.add_geometry(_box((1, 1, 1)), node_name="pot", geom_name="pot_mesh")
    path = tmp_path / "other.glb"
    path.write_bytes(scene.export(file_type="glb"))
    asm = load_assembly(path)
    assert sorted(asm.names) == ["lid", "pot"]
    np.testing.assert_allclose(asm.part("lid").bounds.mean(axis=0), [0, 0, 2.0], atol=1e-9)


def test_sidecar_base_part_and_unknown_names(tmp_path):
    asm = Assembly([Part("a", _box((1, 1, 1)).vertices, _box((1, 1, 1)).faces)], name="x")
    path = write_usd(asm, tmp_path / "x.usda")
    (tmp_path / "x.assembly.toml").write_text(
        '[assembly]\nbase_part = "a"\n[parts.a]\nkind = "fastener"\nfastener = { type = "screw" }\n'
        '[parts.zz]\nmaterial = "steel"\n'
    )
    back = load_assembly(path)
    assert back.base_part == "a"
    assert back.parts[0].kind == "fastener" and back.parts[0].attributes == {"fastener": {"type": "screw"}}
    assert [f.code for f in back.findings] == ["sidecar_unknown_part"]


def test_duplicate_names_renamed_deterministically(tmp_path):
    import trimesh

    scene = trimesh.Scene()
    for k in range(3):
        m = _box((1, 1, 1), (3 * k, 0, 0))
        m.metadata["asmplan"] = {"index": k, "name": "pin"}
        scene.add_geometry(m, node_name=f"n{k}", geom_name=f"g{k}")
    path = tmp_path / "pins.glb"
    path.write_bytes(scene.export(file_type="glb"))
    asm = load_assembly(path)
    assert asm.names == ["pin", "pin_2", "pin_3"]
    assert [f.code for f in asm.findings] == ["duplicate_name", "duplicate_name"]


def test_write_glb_then_usd_equivalent(tmp_path):
    box = _box((0.01, 0.02, 0.03), (0.5, 0.25, 0.125))
    asm = Assembly([Part("only", box.vertices, box.faces)], name="one")
    a = load_assembly(write_usd(asm, tmp_path / "one.usdc"))
    b = load_assembly(write_glb(asm, tmp_path / "one.glb"))
    np.testing.assert_array_equal(a.parts[0].bounds, b.parts[0].bounds)


def test_obj_objects_are_parts_in_file_order(tmp_path):
    tet = "v {x} 0 0\nv {x1} 0 0\nv {x} 1 0\nv {x} 0 1\nf {a} {c} {b}\nf {a} {b} {d}\nf {a} {d} {c}\nf {b} {c} {d}\n"
    text = "o lid\n" + tet.format(x=0, x1=1, a=1, b=2, c=3, d=4) + "o pot\n" + tet.format(x=5, x1=6, a=5, b=6, c=7, d=8)
    path = tmp_path / "pair.obj"
    path.write_text(text)
    asm = load_assembly(path)
    assert asm.names == ["lid", "pot"]
    assert [part_stats(p).volume_m3 for p in asm.parts] == pytest.approx([1 / 6, 1 / 6])
    assert asm.part("pot").bounds[0, 0] == 5.0


def test_usdz_and_gltf_json(tmp_path):
    import trimesh
    from pxr import UsdUtils

    box = _box((0.1, 0.2, 0.3))
    usdc = write_usd(Assembly([Part("cube", box.vertices, box.faces, material="pla")], name="z"), tmp_path / "z.usdc")
    assert UsdUtils.CreateNewUsdzPackage(str(usdc), str(tmp_path / "z.usdz"))
    z = load_assembly(tmp_path / "z.usdz")
    assert (z.names, z.parts[0].material) == (["cube"], "pla")
    scene = trimesh.Scene()
    scene.add_geometry(box, node_name="cube")
    scene.export(tmp_path / "g.gltf")
    g = load_assembly(tmp_path / "g.gltf")
    assert g.names == ["cube"]
    # glTF +y up: the box's 0.3 m glTF-z extent becomes the assembly's -y
    np.testing.assert_allclose(np.ptp(g.parts[0].vertices, axis=0), [0.1, 0.3, 0.2], atol=1e-7)


def test_usd_wrapper_xform_and_invisible_prims(tmp_path):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(tmp_path / "wrapped.usda"))
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, "Z")
    stage.SetDefaultPrim(UsdGeom.Xform.Define(stage, "/World").GetPrim())
    UsdGeom.Xform.Define(stage, "/World/Product")
    for k, name in enumerate(["a", "b"]):
        box = _box((1, 1, 1), (3 * k, 0, 0))
        m = UsdGeom.Mesh.Define(stage, f"/World/Product/{name}/body")
        m.CreatePointsAttr([tuple(p) for p in box.vertices])
        m.CreateFaceVertexCountsAttr([3] * len(box.faces))
        m.CreateFaceVertexIndicesAttr(box.faces.reshape(-1).tolist())
    hidden = UsdGeom.Mesh.Define(stage, "/World/Product/a/helper")
    hidden.CreatePointsAttr([(0, 0, 9), (1, 0, 9), (0, 1, 9)])
    hidden.CreateFaceVertexCountsAttr([3])
    hidden.CreateFaceVertexIndicesAttr([0, 1, 2])
    hidden.CreatePurposeAttr(UsdGeom.Tokens.guide)
    stage.GetRootLayer().Save()
    asm = load_assembly(tmp_path / "wrapped.usda")
    assert asm.names == ["a", "b"]
    assert asm.part("a").bounds[1, 2] == pytest.approx(0.5)  # the guide triangle at z = 9 is left out
    assert asm.findings == []


def test_obj_up_axis_from_sidecar(tmp_path):
    _box((1.0, 2.0, 3.0), (0, 0, 1.5)).export(tmp_path / "tower.obj")
    (tmp_path / "assembly.toml").write_text('[assembly]\nup = "+y"\nunits = "cm"\nbase_part = "tower"\n')
    asm = load_assembly(tmp_path / "tower.obj")
    assert asm.base_part == "tower"
    # (x, y, z) -> (x, -z, y), then centimetres to metres
    np.testing.assert_allclose(asm.parts[0].bounds, [[-0.005, -0.03, -0.01], [0.005, 0.0, 0.01]], atol=1e-12)


def test_obj_objects_that_are_faces_of_one_solid_stay_one_part(tmp_path):
    """CAD exporters write one OBJ object per B-rep face: open patches, not parts."""
    box = _box((1.0, 1.0, 1.0))
    lines = [f"v {x} {y} {z}" for x, y, z in box.vertices]
    for k, half in enumerate((box.faces[:6], box.faces[6:])):
        lines.append(f"o patch{k}")
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in half]
    path = tmp_path / "block.obj"
    path.write_text("\n".join(lines) + "\n")
    asm = load_assembly(path)
    assert asm.names == ["block"]
    assert part_stats(asm.parts[0]).watertight
    assert part_stats(asm.parts[0]).volume_m3 == pytest.approx(1.0)


def test_usd_time_sampled_points_use_earliest_sample(tmp_path):
    from pxr import UsdGeom, Vt

    path = tmp_path / "anim.usda"
    stage = _usd_stage(path, 1.0, "Z")
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/asm/block/geo")).GetPointsAttr()
    v = np.asarray(points.Get(), dtype=np.float32)
    points.Clear()
    points.Set(Vt.Vec3fArray.FromNumpy(v * 2), 10.0)
    points.Set(Vt.Vec3fArray.FromNumpy(v), 20.0)
    stage.GetRootLayer().Save()
    asm = load_assembly(path)
    np.testing.assert_allclose(np.ptp(asm.parts[0].vertices, axis=0), np.array(BOX_MM) * 2, atol=1e-6)
