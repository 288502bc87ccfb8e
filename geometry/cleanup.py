"""Mesh repair that changes topology, never shape: merge seam duplicates, drop degenerate faces.

CAD exports split vertices along UV and normal seams and emit zero-area slivers;
both make a closed solid look open. We merge and drop before judging
watertightness, and keep the geometry otherwise exactly as given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tolerances import GeometryTolerances


@dataclass
class MeshReport:
    """What :func:`clean_mesh` did and found for one part.

    merged_vertices : vertices removed by merging duplicates
    degenerate_faces : faces dropped (repeated vertex or zero area)
    duplicate_faces : exact duplicate faces dropped
    boundary_edges : edges used by one face only (0 for a closed mesh)
    nonmanifold_edges : edges used by more than two faces, or twice the same way
    flipped : the closed mesh was inside out and has been turned outside in
    volume_m3 : signed volume after repair (meaningful only when closed)
    """

    merged_vertices: int = 0
    degenerate_faces: int = 0
    duplicate_faces: int = 0
    boundary_edges: int = 0
    nonmanifold_edges: int = 0
    flipped: bool = False
    volume_m3: float = 0.0

    @property
    def watertight(self) -> bool:
        return self.boundary_edges == 0 and self.nonmanifold_edges == 0


def merge_vertices(vertices: np.ndarray, faces: np.ndarray, merge_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices on a ``merge_m`` grid and drop unreferenced ones.

    vertices : (n, 3) float ; faces : (m, 3) int  ->  (k, 3) float, (m, 3) int
    The first vertex of each group is kept exactly (no averaging).
    """
    if len(vertices) == 0:
        return vertices, faces
    used = np.unique(faces.reshape(-1)) if len(faces) else np.zeros(0, dtype=np.int64)
    keys = np.round(vertices[used] / merge_m).astype(np.int64)
    first, inverse = unique_rows(keys)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = inverse
    return vertices[used[first]], remap[faces]


def unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique rows of an (n, k) int array: (index of each group's first row, (n,) group of each row).

    Groups are numbered in sorted row order, like ``np.unique(axis=0)``, which is
    many times slower (it sorts a structured view).
    """
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    order = np.lexsort(rows.T[::-1])
    s = rows[order]
    new = np.empty(len(s), dtype=bool)
    new[0] = True
    new[1:] = (s[1:] != s[:-1]).any(axis=1)
    group_sorted = np.cumsum(new) - 1
    inverse = np.empty(len(rows), dtype=np.int64)
    inverse[order] = group_sorted
    # lexsort is stable, so the first sorted row of a group is its first occurrence
    first = order[new]
    return first, inverse


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) float: area of each triangle."""
    if len(faces) == 0:
        return np.zeros(0)
    t = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume enclosed by a triangle mesh (positive for outward-facing triangles)."""
    if len(faces) == 0:
        return 0.0
    t = vertices[faces]
    centre = vertices.mean(axis=0)  # about the centroid: far less cancellation than about the origin
    a, b, c = t[:, 0] - centre, t[:, 1] - centre, t[:, 2] - centre
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def edge_counts(faces: np.ndarray) -> tuple[int, int]:
    """(boundary edges, non-manifold edges) of a triangle mesh.

    A closed, consistently wound mesh uses every undirected edge exactly twice,
    once in each direction.
    """
    if len(faces) == 0:
        return 0, 0
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]).astype(np.int64)
    undirected = np.sort(directed, axis=1)
    n = int(faces.max()) + 1
    _, inv, counts = np.unique(undirected[:, 0] * n + undirected[:, 1], return_inverse=True, return_counts=True)
    # +1 for a < b direction, -1 for b < a: a well-wound shared edge sums to 0
    sign = np.where(directed[:, 0] < directed[:, 1], 1, -1)
    balance = np.bincount(inv, weights=sign, minlength=len(counts))
    boundary = int(np.sum(counts == 1))
    nonmanifold = int(np.sum((counts > 2) | ((counts == 2) & (balance != 0))))
    return boundary, nonmanifold


def clean_mesh(
    vertices: np.ndarray, faces: np.ndarray, tol: GeometryTolerances
) -> tuple[np.ndarray, np.ndarray, MeshReport]:
    """Merge seam duplicates, drop degenerate and duplicate faces, orient a closed mesh outward.

    vertices : (n, 3) float ; faces : (m, 3) int  ->  cleaned vertices, faces and a :class:`MeshReport`
    """
    rep = MeshReport()
    n0 = len(np.unique(faces.reshape(-1))) if len(faces) else 0
    v, f = merge_vertices(vertices, faces, tol.merge_m)
    rep.merged_vertices = n0 - len(v)
    if len(f):
        repeated = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
        f = f[~repeated]
        rep.degenerate_faces = int(repeated.sum())
    if len(f):
        # same triangle twice with the same winding: a duplicated sheet, keep one
        first, _ = unique_rows(_canonical(f))
        keep = np.zeros(len(f), dtype=bool)
        keep[np.sort(first)] = True
        rep.duplicate_faces = int((~keep).sum())
        f = f[keep]
    if len(f):
        diag = float(np.linalg.norm(np.ptp(v, axis=0))) if len(v) else 0.0
        tiny = face_areas(v, f) <= tol.degenerate_area_rel * diag * diag
        if tiny.any():
            # a zero-area face with three distinct vertices can be the only thing
            # closing a T-junction; drop it only if that does not open the mesh
            before = edge_counts(f)
            after = edge_counts(f[~tiny])
            if sum(after) <= sum(before):
                f = f[~tiny]
                rep.degenerate_faces += int(tiny.sum())
    if len(f):
        used = np.unique(f.reshape(-1))
        if len(used) < len(v):
            remap = np.full(len(v), -1, dtype=np.int64)
            remap[used] = np.arange(len(used))
            v, f = v[used], remap[f]
    rep.boundary_edges, rep.nonmanifold_edges = edge_counts(f)
    rep.volume_m3 = signed_volume(v, f)
    if rep.watertight and rep.volume_m3 < 0:
        f = f[:, ::-1].copy()
        rep.volume_m3 = -rep.volume_m3
        rep.flipped = True
    return v, np.ascontiguousarray(f), rep


def _canonical(f: np.ndarray) -> np.ndarray:
    """Each face rotated so its smallest index comes first (winding kept)."""
    k = np.argmin(f, axis=1)
    idx = (k[:, None] + np.arange(3)[None, :]) % 3
    return np.take_along_axis(f, idx, axis=1)
