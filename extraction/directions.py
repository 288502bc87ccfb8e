"""Directions worth testing beyond the six axes (``--directions auto``).

Real assemblies are not aligned with their file's axes: chair legs splay, a
bolt sits at 45 degrees, a part rests on a slope. The parts' own geometry
suggests the directions parts actually move along:

- contact normals (moving off a face, or along it);
- axes of cylindrical surfaces: pins, bolts, shafts and the bores they sit in;
- normals of each part's large planar faces (a block on a slope: the slope's
  normal and its tangents);
- the principal axes of each part and of the whole assembly, where they are
  well defined (distinct moments of inertia).

Candidates are clustered by angle as lines (v and -v are one line), weighted
by the area or volume behind them, the six axes come first, and each extra
line is returned as an opposite pair named by its unit vector.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..model import Contact, Direction, axis_directions
from .prepare import PreparedPart
from .tolerances import Tolerances

# a planar face counts when it holds this share of its part's area
_FACET_SHARE = 0.04
# curved patches: adjacent faces bending less than this are one patch
_PATCH_ANGLE_RAD = np.radians(35.0)
# a patch is a cylinder when its normals' spread along the axis is below this share
_CYLINDER_FLATNESS = 0.02
# principal axes are used only when the moments differ by this share
_DISTINCT_MOMENTS = 0.05


def direction_name(v: np.ndarray) -> str:
    """Name of a unit vector, e.g. ``(0.866,0,0.5)``; axis vectors keep their axis names."""
    for d in axis_directions():
        if np.allclose(v, d.vector, atol=1e-9):
            return d.name
    parts = []
    for c in np.round(np.asarray(v, dtype=float), 4):
        s = f"{c:.4f}".rstrip("0").rstrip(".")
        parts.append("0" if s in ("-0", "") else s)
    return "(" + ",".join(parts) + ")"


def _canonical(v: np.ndarray) -> np.ndarray:
    """The representative of the line through ``v``: first clear non-zero component positive."""
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v)
    k = int(np.argmax(np.abs(v) > 1e-9))
    return v if v[k] > 0 else -v


def _candidates(
    parts: Sequence[PreparedPart], contacts: Sequence[Contact]
) -> list[tuple[np.ndarray, float, str]]:
    """(unit vector, weight, why) for every line the geometry suggests."""
    out: list[tuple[np.ndarray, float, str]] = []
    for c in contacts:
        normals = np.asarray(c.normals, dtype=float).reshape(-1, 3)
        w = max(float(c.area_m2), 1e-12)
        for nrm in normals:
            if np.linalg.norm(nrm) > 1e-9:
                out.append((nrm, w, f"contact normal {c.i}-{c.j}"))
    for p in parts:
        mesh = p.mesh
        total = float(mesh.area)
        if total <= 0:
            continue
        # large planar faces
        if len(mesh.facets):
            for nrm, area in zip(mesh.facets_normal, mesh.facets_area, strict=True):
                if area >= _FACET_SHARE * total:
                    out.append((nrm, float(area), f"face of {p.name}"))
        out.extend(_cylinder_axes(p))
        ax = _principal_axes(mesh)
        for v in ax:
            out.append((v, total * 0.5, f"principal axis of {p.name}"))
    return out


def _cylinder_axes(p: PreparedPart) -> list[tuple[np.ndarray, float, str]]:
    """Axes of curved patches whose normals all lie in one plane (cylinders, bores)."""
    import trimesh

    mesh = p.mesh
    n_faces = len(mesh.faces)
    # faces of large planar faces are flat; the rest (small facets included: the
    # quads of a tessellated cylinder) may belong to curved patches
    in_facet = np.zeros(n_faces, dtype=bool)
    total = float(mesh.area)
    for f, area in zip(mesh.facets, mesh.facets_area, strict=True):
        if area >= _FACET_SHARE * total:
            in_facet[f] = True
    adj = mesh.face_adjacency
    if len(adj) == 0:
        return []
    ang = mesh.face_adjacency_angles
    curved = ~in_facet
    keep = curved[adj[:, 0]] & curved[adj[:, 1]] & (ang < _PATCH_ANGLE_RAD)
    groups = trimesh.graph.connected_components(adj[keep], nodes=np.nonzero(curved)[0], min_len=3)
    out = []
    areas = mesh.area_faces
    for g in groups:
        nrm = mesh.face_normals[g]
        a = areas[g]
        m = (nrm * a[:, None]).T @ nrm
        w, vec = np.linalg.eigh(m)
        if w[-1] <= 0 or w[0] > _CYLINDER_FLATNESS * w[-1] or w[1] < 0.2 * w[-1]:
            continue  # normals not spread in a plane: a sphere, a cone or a flat strip
        out.append((vec[:, 0], float(a.sum()), f"cylinder axis of {p.name}"))
    return out


def _principal_axes(mesh) -> list[np.ndarray]:
    """Principal axes of a closed mesh whose moments of inertia are distinct."""
    if not mesh.is_watertight or mesh.volume <= 0:
        return []
    moments = np.asarray(mesh.principal_inertia_components, dtype=float)
    vecs = np.asarray(mesh.principal_inertia_vectors, dtype=float)
    scale = max(float(np.abs(moments).max()), 1e-300)
    out = []
    for k in range(3):
        others = np.delete(moments, k)
        if np.all(np.abs(others - moments[k]) > _DISTINCT_MOMENTS * scale):
            out.append(vecs[k])
    return out


def _assembly_axes(parts: Sequence[PreparedPart]) -> list[tuple[np.ndarray, float, str]]:
    import trimesh

    closed = [p.mesh for p in parts if p.watertight and p.volume_m3 > 0]
    if not closed:
        return []
    whole = trimesh.util.concatenate(closed)
    total = float(whole.area)
    return [(v, total, "principal axis of the assembly") for v in _principal_axes(whole)]


def _lines(
    parts: Sequence[PreparedPart], contacts: Sequence[Contact], tol: Tolerances
) -> list[list]:
    """Candidate lines clustered by angle: [unit vector, weight, first reason], heaviest first."""
    cos_dedup = float(np.cos(np.radians(tol.direction_dedup_deg)))
    cands = _candidates(parts, contacts) + _assembly_axes(parts)
    cands.sort(key=lambda c: -c[1])
    axes = [np.asarray(d.vector) for d in axis_directions()]
    lines: list[list] = []
    for v, w, why in cands:
        v = _canonical(v)
        if any(abs(float(v @ a)) > cos_dedup for a in axes):
            continue  # the six axes are always tested
        for ln in lines:
            if abs(float(v @ ln[0])) > cos_dedup:
                ln[1] += w
                break
        else:
            lines.append([v, w, why])
    lines.sort(key=lambda ln: -ln[1])
    return lines


def suggest_directions(
    parts: list[PreparedPart],
    contacts: Sequence[Contact] = (),
    tol: Tolerances | None = None,
    max_pairs: int = 12,
) -> list[Direction]:
    """The six axes, then up to ``max_pairs`` opposite pairs the geometry suggests.

    Lines closer than ``tol.direction_dedup_deg`` to an axis or to a heavier
    line are merged into it. Each pair is ``+v`` then ``-v``, named by the vector.
    """
    lines = _lines(parts, contacts, tol or Tolerances())
    out = axis_directions()
    for v, _w, _why in lines[:max_pairs]:
        out.append(Direction(direction_name(v), tuple(float(c) for c in v)))
        out.append(Direction(direction_name(-v), tuple(float(-c) for c in v)))
    return out


def explain_directions(
    parts: list[PreparedPart], contacts: Sequence[Contact] = (), tol: Tolerances | None = None
) -> list[tuple[str, float, str]]:
    """(name, weight, first reason) of every suggested line beyond the axes, heaviest first."""
    return [
        (direction_name(v), w, why) for v, w, why in _lines(parts, contacts, tol or Tolerances())
    ]
