"""Read STEP (.step .stp) through cascadio (OpenCASCADE) into raw parts named by product.

cascadio tessellates the STEP into a GLB (metres, the STEP's own axes). We read
that GLB's node tree ourselves, depth first, because trimesh's scene graph
forgets the node order and renames repeated instances arbitrarily: each mesh
node is a part, named after its STEP product (the glTF mesh name) and made
unique in tree order (``bolt``, ``bolt_2``...); the instance path is kept in
``Part.source`` and the product in ``attributes["product"]``.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import struct
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ..errors import InputError
from .assembly import Part
from .raw import RawScene
from .tolerances import DEFAULT_TOLERANCES, GeometryTolerances

_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
GENERIC_MATERIAL = re.compile(r"^mat_\d+$")  # cascadio's names for STEP colours, not materials


def read_step(path: Path, tolerances: GeometryTolerances | None = None) -> RawScene:
    import cascadio

    tol = tolerances or DEFAULT_TOLERANCES

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "step.glb"
        log_path = Path(tmp) / "occ.log"
        with _captured_output(log_path):
            status = cascadio.step_to_glb(
                str(path), str(out), tol_linear=tol.step_linear_deflection,
                tol_angular=tol.step_angular_deflection_rad, include_materials=True,
            )
        if status != 0 or not out.is_file() or out.stat().st_size == 0:
            raise InputError(path, f"cannot read STEP file ({_occ_error(log_path)})")
        data = out.read_bytes()
    try:
        gltf, binary = _split_glb(data)
    except (ValueError, struct.error, json.JSONDecodeError) as err:
        raise InputError(path, f"cannot read STEP file (bad tessellation output: {err})") from None
    raw = RawScene(format="step", meters_per_unit=1.0, up=None)
    nodes = gltf.get("nodes", [])
    scene = gltf.get("scenes", [{}])[gltf.get("scene", 0)]
    if nodes and scene.get("nodes"):
        top = nodes[scene["nodes"][0]]
        raw.name = str(top.get("name") or "") if len(scene["nodes"]) == 1 else ""
    counts: dict[str, int] = {}
    for node, world, trail in _walk(nodes, scene.get("nodes", [])):
        if "mesh" not in node:
            continue
        mesh = gltf["meshes"][node["mesh"]]
        v, f, materials = _mesh_triangles(gltf, binary, mesh)
        if len(f) == 0:
            continue
        v = v @ world[:3, :3].T + world[:3, 3]
        if np.linalg.det(world[:3, :3]) < 0:
            f = f[:, ::-1]
        product = str(mesh.get("name") or node.get("name") or "part")
        k = counts[product] = counts.get(product, 0) + 1
        attributes: dict = {"product": product}
        material = materials[0] if materials else None
        if material is not None and GENERIC_MATERIAL.match(material):
            material = None  # a colour, not a material
        step_materials = ((mesh.get("extras") or {}).get("cascadio") or {}).get("materials") or []
        named = [m["name"] for m in step_materials if isinstance(m, dict) and m.get("name")]
        if named:  # STEP material assignments (AP214/AP242), when the file has them
            material = str(named[0])
            attributes["step_materials"] = step_materials
        raw.parts.append(Part(
            name=product if k == 1 else f"{product}_{k}",
            vertices=v, faces=f, source=f"{path}:{'/'.join(trail)}",
            material=material, attributes=attributes,
        ))
    return raw


def _walk(nodes: list[dict], roots: list[int]) -> Iterator[tuple[dict, np.ndarray, list[str]]]:
    """Depth-first (node, world_from_node 4x4, names from the root)."""
    stack = [(r, np.eye(4), []) for r in reversed(roots)]
    while stack:
        idx, parent, trail = stack.pop()
        node = nodes[idx]
        world = parent @ _local(node)
        names = [*trail, str(node.get("name", idx))]
        yield node, world, names
        for c in reversed(node.get("children", [])):
            stack.append((c, world, names))


def _local(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T  # glTF is column-major
    m = np.eye(4)
    x, y, z, w = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m[:3, :3] = r * np.asarray(node.get("scale", [1.0, 1.0, 1.0]))[None, :]
    m[:3, 3] = node.get("translation", [0.0, 0.0, 0.0])
    return m


def _split_glb(data: bytes) -> tuple[dict, bytes]:
    magic, version, _length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2:
        raise ValueError("not a glTF 2 binary")
    offset, gltf, binary = 12, None, b""
    while offset + 8 <= len(data):
        size, kind = struct.unpack_from("<II", data, offset)
        chunk = data[offset + 8: offset + 8 + size]
        if kind == 0x4E4F534A:
            gltf = json.loads(chunk)
        elif kind == 0x004E4942:
            binary = chunk
        offset += 8 + size
    if gltf is None:
        raise ValueError("no JSON chunk")
    return gltf, binary


def _accessor(gltf: dict, binary: bytes, index: int) -> np.ndarray:
    acc = gltf["accessors"][index]
    view = gltf["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(_DTYPES[acc["componentType"]])
    width = _WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride") or dtype.itemsize * width
    count = acc["count"]
    if stride == dtype.itemsize * width:
        arr = np.frombuffer(binary, dtype=dtype, count=count * width, offset=start)
    else:
        rows = np.frombuffer(binary, dtype=np.uint8, count=stride * (count - 1) + dtype.itemsize * width, offset=start)
        arr = np.lib.stride_tricks.as_strided(rows, (count, dtype.itemsize * width), (stride, 1)).copy().view(dtype)
    return arr.reshape(count, width) if width > 1 else arr.reshape(count)


def _mesh_triangles(gltf: dict, binary: bytes, mesh: dict) -> tuple[np.ndarray, np.ndarray, list[str]]:
    verts, faces, materials, offset = [], [], [], 0
    for prim in mesh.get("primitives", []):
        if prim.get("mode", 4) != 4 or "POSITION" not in prim.get("attributes", {}):
            continue  # points and lines are not solids
        v = _accessor(gltf, binary, prim["attributes"]["POSITION"]).astype(np.float64)
        idx = (_accessor(gltf, binary, prim["indices"]).astype(np.int64) if "indices" in prim
               else np.arange(len(v), dtype=np.int64))
        verts.append(v)
        faces.append(idx[: len(idx) // 3 * 3].reshape(-1, 3) + offset)
        offset += len(v)
        if "material" in prim:
            name = gltf.get("materials", [])[prim["material"]].get("name")
            if name:
                materials.append(str(name))
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), []
    return np.concatenate(verts), np.concatenate(faces), materials


@contextlib.contextmanager
def _captured_output(log_path: Path) -> Iterator[None]:
    """Send OpenCASCADE's C-level stdout/stderr chatter to ``log_path`` (it would garble the CLI)."""
    sys.stdout.flush()
    sys.stderr.flush()
    with open(log_path, "wb") as log:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.dup2(log.fileno(), 1)
            os.dup2(log.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _occ_error(log_path: Path) -> str:
    text = log_path.read_text(encoding="utf-8", errors="replace") if log_path.exists() else ""
    text = re.sub(r"\x1b\[[0-9;]*m", "", text)
    for line in text.splitlines():
        if "ERR" in line or "Error" in line:
            return " ".join(line.replace("*", " ").split())[:200]
    return "OpenCASCADE could not parse it"
