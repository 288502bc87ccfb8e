"""Prepare each part's mesh for judging: merge seams, drop degenerate faces, close small holes.

Real CAD exports contain open parts (seams with duplicated vertices, missing
caps, degenerate slivers). Blocking and contact need closed, outward-oriented
solids, so every part goes through :func:`prepare_parts` once. What could not
be closed is judged as a shell (thin material along its surface) or by its
convex hull (``Tolerances.open_part_fallback``), and
:attr:`PreparedPart.approximation` records which, so the model never hides an
approximated answer.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..geometry.assembly import Assembly, Part
from .tolerances import Tolerances

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

log = logging.getLogger(__name__)

APPROXIMATIONS = (None, "repaired", "convex_hull", "shell")


@dataclass
class PreparedPart:
    """One part as the extraction judges it.

    mesh : trimesh.Trimesh, metres, assembly frame; closed and outward-oriented
        unless ``approximation == "shell"``
    watertight : whether ``mesh`` is closed
    approximation : None (judged as given), "repaired" (holes filled / faces
        re-oriented), "convex_hull" (open part replaced by its hull) or "shell"
        (open part judged as a thin surface)
    volume_m3 : enclosed volume (for a shell, the volume its surface encloses
        as if it were closed, which is close for a nearly closed part)
    repairs : what was done, in words, for the diagnosis
    """

    name: str
    index: int
    mesh: trimesh.Trimesh
    watertight: bool
    approximation: str | None
    volume_m3: float
    repairs: list[str] = field(default_factory=list)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: axis-aligned bounds of the judged mesh, metres."""
        return np.asarray(self.mesh.bounds, dtype=float)


def prepare_parts(assembly: Assembly, tol: Tolerances) -> list[PreparedPart]:
    """Judgeable meshes for every part of ``assembly``, in the assembly's order."""
    if tol.open_part_fallback not in ("shell", "convex_hull"):
        raise ValueError(
            f"unknown open_part_fallback {tol.open_part_fallback!r}; use 'shell' or 'convex_hull'"
        )
    return [prepare_part(p, k, tol) for k, p in enumerate(assembly.parts)]


def prepare_part(part: Part, index: int, tol: Tolerances) -> PreparedPart:
    """Repair one part (see module docstring)."""
    import trimesh

    mesh = trimesh.Trimesh(part.vertices, part.faces, process=True)  # merges exact duplicates
    repairs: list[str] = []
    _clean(mesh)
    if len(mesh.faces) == 0:
        raise ValueError(f"part {part.name!r} has no non-degenerate faces")
    changed = False
    if not mesh.is_watertight:
        diag = float(np.linalg.norm(mesh.extents))
        n_before = len(mesh.vertices)
        _merge_close_vertices(mesh, tol.merge_rel * diag)
        if len(mesh.vertices) < n_before:
            repairs.append(f"merged {n_before - len(mesh.vertices)} seam vertices")
            changed = True
        if not mesh.is_watertight:
            filled = _fill_holes(mesh, tol.hole_fill_max_edges)
            if filled:
                repairs.append(
                    f"filled {filled} hole(s) of at most {tol.hole_fill_max_edges} edges"
                )
                changed = True
    if mesh.is_watertight:
        flipped = _orient_outward(mesh)
        if flipped:
            repairs.append("re-oriented faces outward")
            changed = True
        approx = "repaired" if changed else None
        vol = float(mesh.volume)
        if vol <= 0.0:
            # closed but enclosing nothing (a flat or self-cancelling surface)
            repairs.append("closed surface encloses no volume: judged as a shell")
            return PreparedPart(part.name, index, mesh, True, "shell", 0.0, repairs)
        return PreparedPart(part.name, index, mesh, True, approx, vol, repairs)

    # Could not be closed: judge it as the user chose, and say so.
    trimesh.repair.fix_winding(mesh)
    open_vol = abs(float(mesh.volume))
    if tol.open_part_fallback == "convex_hull":
        hull = mesh.convex_hull
        repairs.append("still open after repair: judged by its convex hull")
        log.info("part %s judged by its convex hull", part.name)
        return PreparedPart(
            part.name, index, hull, True, "convex_hull", float(hull.volume), repairs
        )
    repairs.append("still open after repair: judged as a shell")
    log.info("part %s judged as a shell", part.name)
    return PreparedPart(part.name, index, mesh, False, "shell", open_vol, repairs)


def _clean(mesh: trimesh.Trimesh) -> None:
    """Drop degenerate and duplicate faces and unused vertices, in place."""
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()


def _merge_close_vertices(mesh: trimesh.Trimesh, radius_m: float) -> None:
    """Weld vertices closer than ``radius_m`` (seams whose copies differ by rounding)."""
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    if radius_m <= 0.0:
        return
    tree = cKDTree(mesh.vertices)
    pairs = tree.query_pairs(radius_m, output_type="ndarray")
    if len(pairs) == 0:
        return
    import scipy.sparse as sp

    n = len(mesh.vertices)
    g = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(g, directed=False)
    # keep the first vertex of each group as its representative
    first = np.full(labels.max() + 1, -1)
    order = np.arange(n)[::-1]
    first[labels[order]] = order
    mesh.faces = first[labels][mesh.faces]
    _clean(mesh)


def _boundary_loops(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    """Closed loops of boundary edges, as vertex-index arrays in the faces' winding."""
    edges = mesh.edges  # directed, in face winding
    key = np.sort(edges, axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = edges[counts[inv.ravel()] == 1]
    if len(boundary) == 0:
        return []
    nxt: dict[int, int] = {}
    for a, b in boundary:
        if a in nxt:  # a vertex where two holes meet: not a simple loop
            return []
        nxt[int(a)] = int(b)
    loops: list[np.ndarray] = []
    seen: set[int] = set()
    for start in list(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        cur = nxt[start]
        while cur != start:
            if cur in seen or cur not in nxt:
                loop = []
                break
            loop.append(cur)
            seen.add(cur)
            cur = nxt[cur]
        if len(loop) >= 3:
            loops.append(np.array(loop))
    return loops


def _fill_holes(mesh: trimesh.Trimesh, max_edges: int) -> int:
    """Close simple boundary loops of at most ``max_edges`` edges; returns how many.

    A loop whose vertices are collinear is a T-junction (a vertex lying on a
    neighbour's edge, common in CAD tessellations): the face on its long edge is
    split at those vertices. Any other loop is fan-filled from its centroid.
    """
    loops = [lp for lp in _boundary_loops(mesh) if len(lp) <= max_edges]
    if not loops:
        return 0
    edge_face = {
        (int(a), int(b)): int(f) for (a, b), f in zip(mesh.edges, mesh.edges_face, strict=True)
    }
    verts = [mesh.vertices]
    faces = mesh.faces.copy()
    drop: set[int] = set()
    new_faces = []
    n = len(mesh.vertices)
    for lp in loops:
        split = _t_junction(mesh.vertices, faces, lp, edge_face)
        if split is not None:
            f, fan = split
            if f in drop:
                continue  # two junctions on one face: leave it open rather than guess
            drop.add(f)
            new_faces.append(fan)
            continue
        c = mesh.vertices[lp].mean(axis=0)
        verts.append(c[None, :])
        # boundary edges run a->b in the existing faces' winding; the cap runs b->a
        a = lp
        b = np.roll(lp, -1)
        new_faces.append(np.column_stack([b, a, np.full(len(lp), n)]))
        n += 1
    keep = np.array([k not in drop for k in range(len(faces))], dtype=bool)
    mesh.vertices = np.vstack(verts)
    mesh.faces = np.vstack([faces[keep], *new_faces]) if new_faces else faces[keep]
    _clean(mesh)
    return len(loops)


def _t_junction(
    vertices: np.ndarray, faces: np.ndarray, loop: np.ndarray, edge_face: dict[tuple[int, int], int]
) -> tuple[int, np.ndarray] | None:
    """(face to replace, faces replacing it) when ``loop`` is a collinear T-junction sliver."""
    pts = vertices[loop]
    nxt = np.roll(loop, -1)
    lengths = np.linalg.norm(vertices[nxt] - pts, axis=1)
    k = int(np.argmax(lengths))
    a, b = int(loop[k]), int(nxt[k])
    ab = vertices[b] - vertices[a]
    L = float(np.linalg.norm(ab))
    if L <= 0:
        return None
    off = np.linalg.norm(np.cross(pts - vertices[a], ab / L), axis=1)
    if off.max() > 1e-4 * L:
        return None  # a real hole, not a sliver
    f = edge_face.get((a, b))
    if f is None:
        return None
    tri = [int(x) for x in faces[f]]
    c = next(x for x in tri if x not in (a, b))
    # loop runs a -> b -> m1 -> ... -> a; along the face's edge a -> b the junction
    # vertices come in reverse loop order
    rest = list(np.roll(loop, -(k + 2))[: len(loop) - 2])[::-1]
    chain = [a, *[int(x) for x in rest], b]
    return f, np.array([[p, q, c] for p, q in zip(chain[:-1], chain[1:], strict=True)])


def _orient_outward(mesh: trimesh.Trimesh) -> bool:
    """Make a closed mesh's winding consistent and outward; True when faces were flipped."""
    import trimesh

    if mesh.is_winding_consistent and mesh.volume > 0:
        # as exported: leave nested shells (cavities) as the CAD oriented them
        return False
    before = mesh.faces.copy()
    trimesh.repair.fix_normals(mesh, multibody=True)
    if mesh.volume < 0:
        mesh.invert()
    return not np.array_equal(before, mesh.faces)
