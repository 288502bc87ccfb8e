"""Validation of a loaded assembly: findings, never fatal.

Non-watertight parts, zero-area faces, zero-volume parts, duplicate names, and
interpenetrating pairs (real CAD models screws larger than their holes, and
tessellation makes coincident cylinders overlap): overlap volume by manifold3d
boolean intersection, after a bounding-box broad phase so far-apart pairs cost
nothing.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..model import Overlap
from .assembly import Assembly, Finding, Part
from .cleanup import edge_counts, face_areas, signed_volume
from .tolerances import DEFAULT_TOLERANCES, GeometryTolerances


@dataclass
class PartStats:
    """Measured facts about one part (what ``asmplan info`` shows).

    bounds : (2, 3) float, metres
    """

    name: str
    triangles: int
    bounds: np.ndarray
    volume_m3: float
    area_m2: float
    watertight: bool
    boundary_edges: int
    nonmanifold_edges: int
    zero_area_faces: int


def part_stats(part: Part, tolerances: GeometryTolerances | None = None) -> PartStats:
    tol = tolerances or DEFAULT_TOLERANCES
    areas = face_areas(part.vertices, part.faces)
    diag = float(np.linalg.norm(np.ptp(part.vertices, axis=0))) if len(part.vertices) else 0.0
    boundary, nonmanifold = edge_counts(part.faces)
    return PartStats(
        name=part.name,
        triangles=len(part.faces),
        bounds=part.bounds,
        volume_m3=signed_volume(part.vertices, part.faces),
        area_m2=float(areas.sum()),
        watertight=boundary == 0 and nonmanifold == 0 and len(part.faces) > 0,
        boundary_edges=boundary,
        nonmanifold_edges=nonmanifold,
        zero_area_faces=int(np.sum(areas <= tol.degenerate_area_rel * diag * diag)),
    )


def validate(assembly: Assembly, tolerances: GeometryTolerances | None = None) -> list[Finding]:
    """Findings for ``assembly`` (see module docstring); the assembly is not changed."""
    tol = tolerances or DEFAULT_TOLERANCES
    out: list[Finding] = []
    for name, n in Counter(assembly.names).items():
        if n > 1:
            out.append(Finding("duplicate_name", f"{n} parts are called {name!r}", (name,), float(n)))
    stats = [part_stats(p, tol) for p in assembly.parts]
    for p, s in zip(assembly.parts, stats, strict=True):
        if not s.watertight:
            out.append(Finding(
                "not_watertight",
                f"{p.name}: not watertight ({s.boundary_edges} open edges, {s.nonmanifold_edges} non-manifold); "
                "volume is approximate and interpenetration is not checked",
                (p.name,), float(s.boundary_edges + s.nonmanifold_edges),
                {"boundary_edges": s.boundary_edges, "nonmanifold_edges": s.nonmanifold_edges},
            ))
        if s.zero_area_faces:
            out.append(Finding(
                "degenerate_faces", f"{p.name}: {s.zero_area_faces} zero-area faces", (p.name,), float(s.zero_area_faces),
            ))
        diag = float(np.linalg.norm(np.ptp(p.vertices, axis=0))) if len(p.vertices) else 0.0
        if abs(s.volume_m3) <= tol.zero_volume_rel * diag**3:
            out.append(Finding("zero_volume", f"{p.name}: encloses no volume (a sheet or a curve?)", (p.name,), s.volume_m3))
    for ov in _interpenetrations(assembly, tol, stats):
        a, b = assembly.parts[ov.i].name, assembly.parts[ov.j].name
        out.append(Finding(
            "interpenetration",
            f"{a} and {b} interpenetrate: {ov.volume_m3 * 1e9:.3g} mm^3, about {ov.depth_m * 1e3:.3g} mm deep",
            (a, b), ov.volume_m3, {"depth_m": ov.depth_m, "fraction": ov.fraction},
        ))
    return out


def find_interpenetrations(assembly: Assembly, tolerances: GeometryTolerances | None = None) -> list[Overlap]:
    """Pairs of parts whose solids overlap, with overlap volume and a depth estimate.

    Only closed (watertight) parts have an inside, so open parts are skipped.
    ``depth_m`` is 2 V / A for the intersection solid (volume V, surface area A):
    exact for a thin slab, and for the thin shells that oversize screws make in
    their holes; ``fraction`` is V over the smaller part's volume.
    """
    tol = tolerances or DEFAULT_TOLERANCES
    return _interpenetrations(assembly, tol, None)


def _interpenetrations(assembly: Assembly, tol: GeometryTolerances, stats: list[PartStats] | None) -> list[Overlap]:
    parts = assembly.parts
    n = len(parts)
    if n < 2:
        return []
    lo = np.array([p.bounds[0] for p in parts])
    hi = np.array([p.bounds[1] for p in parts])
    # broad phase: boxes that overlap with positive extent on every axis
    overlap = (lo[:, None, :] < hi[None, :, :]) & (lo[None, :, :] < hi[:, None, :])
    cand = np.argwhere(np.triu(overlap.all(axis=2), k=1))
    if len(cand) == 0:
        return []
    known: dict[int, PartStats] = dict(enumerate(stats)) if stats is not None else {}
    solids: dict[int, object] = {}
    # one common origin near the parts keeps the (double precision) booleans well conditioned
    centre = 0.5 * (lo.min(axis=0) + hi.max(axis=0))
    out: list[Overlap] = []
    for i, j in cand:
        i, j = int(i), int(j)
        for k in (i, j):
            if k not in known:
                known[k] = part_stats(parts[k], tol)
            if k not in solids:
                solids[k] = _solid(parts[k], centre) if known[k].watertight else None
        a, b = solids[i], solids[j]
        if a is None or b is None:
            continue
        inter = a ^ b
        vol = float(inter.volume())
        smaller = min(abs(known[i].volume_m3), abs(known[j].volume_m3))
        if vol <= max(tol.overlap_volume_abs_m3, tol.overlap_volume_rel * smaller):
            continue
        area = float(inter.surface_area())
        depth = 2.0 * vol / area if area > 0 else 0.0
        out.append(Overlap(i, j, vol, depth, vol / smaller if smaller > 0 else 0.0))
    return out


def _solid(part: Part, centre: np.ndarray):
    """A manifold3d solid of ``part`` translated by ``-centre``, or None if it is not manifold."""
    import manifold3d

    mesh = manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(part.vertices - centre, dtype=np.float64),
        tri_verts=np.ascontiguousarray(part.faces, dtype=np.uint64),
    )
    solid = manifold3d.Manifold(mesh)
    return solid if solid.status() == manifold3d.Error.NoError else None
