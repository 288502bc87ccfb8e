"""Write an :class:`Assembly` as USD (.usda/.usdc) or glTF binary (.glb), atomically.

USD layout (what :func:`asmplan.geometry.load_assembly` reads back, and what
``viz.write_animated_usd`` animates)::

    /<assembly>                 Xform, default prim; asmplan:name, asmplan:base_part
        /<part>                 Xform, one per part; asmplan:name, asmplan:kind,
                                asmplan:material, asmplan:mass_kg, asmplan:<attribute>
            /mesh               Mesh (triangles, assembly frame, metres)
        /Materials/<material>   UsdShade.Material bound to the part Xform

Stage: metersPerUnit 1, upAxis Z. Nested attribute values (lists, tables) are
JSON strings flagged with ``customData = {asmplan_json = true}``. Prim names are
made valid USD identifiers; the exact names live in ``asmplan:name``.

glTF is metres and +Y up by specification, so :func:`write_glb` turns the
assembly's +z-up frame into +y-up (a rotation of -90 degrees about x, exact) and
the reader turns it back. One node and one mesh per part, both named after the
part; mesh ``extras.asmplan`` holds kind, mass and attributes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..fileio import atomic_path
from .assembly import Assembly

USD_SUFFIXES = (".usda", ".usdc", ".usd")
JSON_FLAG = "asmplan_json"

# z-up assembly frame -> glTF's y-up frame: (x, y, z) -> (x, z, -y); exact in floating point
GLTF_FROM_ASSEMBLY = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])


def write_usd(assembly: Assembly, path: str | Path) -> Path:
    """Write ``assembly`` to a .usda/.usdc/.usd file at ``path`` (atomic); returns the path."""
    from pxr import Gf, Usd, UsdGeom, UsdShade, Vt

    path = Path(path)
    check_parts(assembly)
    if path.suffix.lower() not in USD_SUFFIXES:
        raise InputError(path, f"USD output must end in {', '.join(USD_SUFFIXES)}")
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    root_name = usd_identifier(assembly.name or path.stem)
    root = UsdGeom.Xform.Define(stage, f"/{root_name}").GetPrim()
    stage.SetDefaultPrim(root)
    _set_attr(root, "name", assembly.name or path.stem)
    if assembly.base_part:
        _set_attr(root, "base_part", assembly.base_part)

    used: set[str] = {"Materials"}
    materials: dict[str, Any] = {}
    for part in assembly.parts:
        prim_name = _unique(usd_identifier(part.name), used)
        xform = UsdGeom.Xform.Define(stage, root.GetPath().AppendChild(prim_name))
        mesh = UsdGeom.Mesh.Define(stage, xform.GetPath().AppendChild("mesh"))
        v = part.vertices.astype(np.float32)
        mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(v))
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(part.faces), 3, dtype=np.int32)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(part.faces.astype(np.int32).reshape(-1)))
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
        if len(v):
            mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, v.min(0))), Gf.Vec3f(*map(float, v.max(0)))]))
        p = xform.GetPrim()
        _set_attr(p, "name", part.name)
        _set_attr(p, "kind", part.kind)
        if part.mass_kg is not None:
            _set_attr(p, "mass_kg", float(part.mass_kg))
        for key, value in part.attributes.items():
            if key in ("name", "kind", "material", "mass_kg"):
                continue
            _set_attr(p, key, value)
        if part.material:
            _set_attr(p, "material", part.material)
            if part.material not in materials:
                mpath = root.GetPath().AppendChild("Materials").AppendChild(
                    _unique(usd_identifier(part.material), {str(m.GetPath().name) for m in materials.values()})
                )
                if not stage.GetPrimAtPath(mpath.GetParentPath()):
                    UsdGeom.Scope.Define(stage, mpath.GetParentPath())
                materials[part.material] = _preview_material(stage, mpath, part.material)
            UsdShade.MaterialBindingAPI.Apply(p).Bind(materials[part.material])
    with atomic_path(path) as tmp:
        if not stage.GetRootLayer().Export(str(tmp)):
            raise InputError(path, "USD export failed")
    return path


def write_glb(assembly: Assembly, path: str | Path) -> Path:
    """Write ``assembly`` to a binary glTF file at ``path`` (atomic); returns the path."""
    import trimesh

    path = Path(path)
    check_parts(assembly)
    scene = trimesh.Scene()
    scene.metadata["asmplan"] = {"name": assembly.name, "base_part": assembly.base_part}
    for index, part in enumerate(assembly.parts):
        v = trimesh.transform_points(part.vertices, GLTF_FROM_ASSEMBLY) if len(part.vertices) else part.vertices
        mesh = trimesh.Trimesh(v, part.faces, process=False)
        if part.material:
            mat = trimesh.visual.material.PBRMaterial(name=part.material, baseColorFactor=_colour(part.material))
            mesh.visual = trimesh.visual.TextureVisuals(material=mat)
        mesh.metadata["asmplan"] = _jsonable(
            {"index": index, "name": part.name, "kind": part.kind, "material": part.material, "mass_kg": part.mass_kg,
             "attributes": part.attributes}
        )
        scene.add_geometry(mesh, node_name=part.name, geom_name=part.name)
    data = scene.export(file_type="glb")
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path


def check_parts(assembly: Assembly) -> None:
    """ValueError unless every part has vertices (n, 3) finite and faces (m, 3) indexing them."""
    for p in assembly.parts:
        if p.vertices.ndim != 2 or p.vertices.shape[1] != 3 or p.faces.ndim != 2 or p.faces.shape[1] != 3:
            raise ValueError(f"part {p.name!r}: vertices must be (n, 3) and faces (m, 3), "
                             f"got {p.vertices.shape} and {p.faces.shape}")
        if not np.isfinite(p.vertices).all():
            raise ValueError(f"part {p.name!r}: vertices must be finite")
        if len(p.faces) and (p.faces.min() < 0 or p.faces.max() >= len(p.vertices)):
            raise ValueError(f"part {p.name!r}: face indices must lie in 0..{len(p.vertices) - 1}")


def usd_identifier(name: str) -> str:
    """A valid USD prim name for ``name`` (letters, digits, underscore; not starting with a digit)."""
    out = "".join(c if (c.isascii() and (c.isalnum() or c == "_")) else "_" for c in name) or "_"
    return f"_{out}" if out[0].isdigit() else out


def _unique(name: str, used: set[str]) -> str:
    out, k = name, 2
    while out in used:
        out, k = f"{name}_{k}", k + 1
    used.add(out)
    return out


def _set_attr(prim, key: str, value: Any) -> None:
    """Author ``asmplan:<key>`` on ``prim`` with a USD type matching ``value``."""
    from pxr import Sdf

    name = f"asmplan:{usd_identifier(key)}"
    if isinstance(value, bool):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Bool, custom=True).Set(value)
    elif isinstance(value, int):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Int64, custom=True).Set(value)
    elif isinstance(value, float) and math.isfinite(value):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Double, custom=True).Set(value)
    elif isinstance(value, str):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.String, custom=True).Set(value)
    else:
        attr = prim.CreateAttribute(name, Sdf.ValueTypeNames.String, custom=True)
        attr.Set(json.dumps(_jsonable(value), sort_keys=True))
        attr.SetCustomDataByKey(JSON_FLAG, True)
    if usd_identifier(key) != key:  # keep the exact key so the reader gives it back
        prim.GetAttribute(name).SetCustomDataByKey("asmplan_key", key)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, str | int | float | bool):
        return value
    return str(value)


def _colour(material: str) -> list[float]:
    """A stable display colour per material name (viewers only; never read back)."""
    import zlib

    h = zlib.crc32(material.encode())
    return [0.35 + 0.5 * ((h >> s) & 255) / 255 for s in (0, 8, 16)] + [1.0]


def _preview_material(stage, mpath, name: str):
    from pxr import Gf, Sdf, UsdShade

    material = UsdShade.Material.Define(stage, mpath)
    material.GetPrim().CreateAttribute("asmplan:name", Sdf.ValueTypeNames.String, custom=True).Set(name)
    shader = UsdShade.Shader.Define(stage, mpath.AppendChild("PreviewSurface"))
    shader.CreateIdAttr("UsdPreviewSurface")
    r, g, b, _ = _colour(name)
    shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(r, g, b))
    shader.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.5)
    shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(0.4)
    material.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
    return material
