"""Hand-built assemblies for the blocking tests (millimetre figures, metres in the parts).

Each builder returns an :class:`Assembly`. Holes are cut with manifold3d using
the very cylinder that fills them, so "zero clearance" is exact: the pin's
and the bore's facets coincide.
"""

from __future__ import annotations

import numpy as np
from asmplan.geometry.assembly import Assembly, Part

MM = 1e-3
SECTIONS = 24


def _mf(mesh):
    import manifold3d as mf

    return mf.Manifold(
        mf.Mesh64(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint64),
        )
    )


def box(lo, hi):
    """trimesh box from corner ``lo`` to ``hi`` (mm)."""
    import trimesh

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def cyl(r, z0, z1, xy=(0.0, 0.0), sections=SECTIONS, axis="z"):
    """trimesh cylinder of radius ``r`` from ``z0`` to ``z1`` along ``axis`` (mm)."""
    import trimesh

    m = trimesh.creation.cylinder(radius=r, height=z1 - z0, sections=sections)
    m.apply_translation((0, 0, (z0 + z1) / 2))
    if axis == "x":
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    elif axis == "y":
        m.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    if axis == "z":
        m.apply_translation((xy[0], xy[1], 0))
    return m


def cut(a, *tools):
    """Mesh ``a`` minus ``tools`` (trimesh in, trimesh out) via manifold3d."""
    import trimesh

    m = _mf(a)
    for t in tools:
        m = m - _mf(t)
    out = m.to_mesh64()
    return trimesh.Trimesh(
        np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts), process=True
    )


def union(*meshes):
    import trimesh

    m = _mf(meshes[0])
    for t in meshes[1:]:
        m = m + _mf(t)
    out = m.to_mesh64()
    return trimesh.Trimesh(
        np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts), process=True
    )


def assembly(named: dict, name: str = "case") -> Assembly:
    """Parts from ``{name: trimesh in mm}``, in insertion order, converted to metres."""
    parts = [Part(k, np.asarray(m.vertices) * MM, np.asarray(m.faces)) for k, m in named.items()]
    return Assembly(parts, name=name)


def peg_in_blind_hole() -> Assembly:
    peg = cyl(5, 10, 30)
    block = cut(box((-20, -20, 0), (20, 20, 20)), peg)
    return assembly({"block": block, "peg": peg}, "peg_in_blind_hole")


def shaft_through_bore() -> Assembly:
    shaft = cyl(5, -20, 30)
    plate = cut(box((-20, -20, 0), (20, 20, 10)), shaft)
    return assembly({"plate": plate, "shaft": shaft}, "shaft_through_bore")


def block_on_plate() -> Assembly:
    return assembly(
        {"plate": box((-50, -50, 0), (50, 50, 10)), "block": box((-10, -10, 10), (10, 10, 30))},
        "block_on_plate",
    )


def bolted_stack() -> Assembly:
    """Bolt (head below) through two plates, washer and nut on top."""
    shank = cyl(4, -4, 16)
    bolt = union(cyl(7, -4, 0), shank)
    plate1 = cut(box((-20, -20, 0), (20, 20, 5)), shank)
    plate2 = cut(box((-20, -20, 5), (20, 20, 10)), shank)
    washer = cut(cyl(8, 10, 11), shank)
    nut = cut(cyl(7, 11, 16, sections=6), shank)
    return assembly(
        {"bolt": bolt, "plate1": plate1, "plate2": plate2, "washer": washer, "nut": nut},
        "bolted_stack",
    )


def oversized_screw() -> Assembly:
    """Screw shank 10 % larger than its blind threaded hole (modelled interference)."""
    hole = cyl(3, 8, 20)
    block = cut(box((-20, -20, 0), (20, 20, 20)), hole)
    screw = union(cyl(3.3, 10, 20.5), cyl(6, 20, 24))
    return assembly({"block": block, "screw": screw}, "oversized_screw")


def thin_pin() -> Assembly:
    """A 0.5 mm diameter pin through a top plate into a blind hole of the bottom plate."""
    pin = cyl(0.25, 1, 6, sections=12)
    bottom = cut(box((-15, -15, 0), (15, 15, 3)), pin)
    top = cut(box((-15, -15, 3), (15, 15, 6)), pin)
    return assembly({"bottom": bottom, "top": top, "pin": pin}, "thin_pin")


def shim_between_plates() -> Assembly:
    """A 0.5 mm shim clamped between two 40 mm plates."""
    return assembly(
        {
            "lower": box((-20, -20, 0), (20, 20, 5)),
            "shim": box((-5, -5, 5), (5, 5, 5.5)),
            "upper": box((-20, -20, 5.5), (20, 20, 10.5)),
        },
        "shim",
    )


SLOPE_DEG = 30.0


def slope() -> Assembly:
    """A 10 mm cube resting on a 30-degree wedge rising along +x."""
    import trimesh

    t = np.tan(np.radians(SLOPE_DEG))
    L, W = 60.0, 30.0
    prof = np.array([[0, 0], [L, 0], [L, L * t]])
    v = np.array([[x, y, z] for y in (-W / 2, W / 2) for x, z in prof])
    f = np.array(
        [[0, 1, 2], [3, 5, 4], [0, 3, 4], [0, 4, 1], [1, 4, 5], [1, 5, 2], [2, 5, 3], [2, 3, 0]]
    )
    wedge = trimesh.Trimesh(v, f, process=True)
    trimesh.repair.fix_normals(wedge)
    cube = box((-5, -5, 0), (5, 5, 10))
    a = np.radians(SLOPE_DEG)
    cube.apply_transform(trimesh.transformations.rotation_matrix(-a, [0, 1, 0]))
    x0 = L / 2
    cube.apply_translation((x0, 0, x0 * t))
    return assembly({"wedge": wedge, "cube": cube}, "slope")


def snap_pin(overlap_top: float = 5.0) -> Assembly:
    """A headed pin whose barb (modelled solid) overlaps the plate it snaps into.

    The barb (r 5) overlaps the plate's 4 mm bore from z -2 to ``overlap_top``:
    on non-overlapping material the pin is locked (head above, barb below),
    and the overlap is about 15 % of the pin, beyond the lenient threshold.
    """
    pin = union(cyl(4, -2, 12), cyl(5, -2, overlap_top), cyl(7, 10, 12))
    plate = cut(box((-20, -20, 0), (20, 20, 10)), cyl(4, -2, 12))
    return assembly({"plate": plate, "pin": pin}, "snap_pin")


def expected(names: list[str], table: dict[str, list[tuple[str, str]]]) -> np.ndarray:
    """(6, n, n) bool from ``{direction: [(moving part, blocker), ...]}`` in axis order."""
    from asmplan.model import AXES

    n = len(names)
    out = np.zeros((6, n, n), dtype=bool)
    for d, pairs in table.items():
        a = AXES.index(d)
        for i, j in pairs:
            out[a, names.index(i), names.index(j)] = True
    return out
