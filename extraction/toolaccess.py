"""Mechanical feasibility (seed 001 section 2.4): can a tool reach each fastener?

For each fastener (``kind = "fastener"`` from the sidecar, or recognised from
its shape: a cylinder with a head) we build the volume its tool sweeps: a
cylinder along the fastener's axis on its tool side, from the underside of the
head (a socket covers the head) out to the tool's length. Part k obstructs
fastening (i, j) when k enters the tool volume of fastener i (joined to j).

The tool side is the head for a headed fastener; for a headless one (a nut) it
is the face away from the parts it bears on (axial contacts); failing both,
the upper end. The tool's size is a default (:class:`ToolDefaults`) until the
tooling stage supplies the chosen tool (``ExtractOptions.tool_sizes``).

Parts the fastener itself touches are the parts being joined. One that passes
through the fastener (a bolt or stud in a nut's deep socket: their contact is
around the fastener's axis) is not an obstruction; any other joined part that
enters the volume (a counterbore wall a socket does not fit) is reported as a
finding, since no order of assembly can cure it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.assembly import Finding
from ..model import ToolObstruction
from .contact import ContactResult, fcl_object

NO_TOOL_TYPES = ("washer", "spacer", "shim")


@dataclass(frozen=True)
class ToolDefaults:
    """Default tool envelope until tooling chooses the real tool.

    radius_factor : tool radius over the head's circumradius (a socket's wall)
    min_wall_m : at least this much wall around the head
    length_m : how far the tool reaches out from the fastener's tool end
    clearance_rel : the volume starts this fraction of the fastener length
        beyond the head's underside, so the faces the head bears on are not hit
    head_ratio : a fastener has a head where its radius exceeds the shank's by this factor
    """

    radius_factor: float = 1.25
    min_wall_m: float = 0.002
    length_m: float = 0.1
    clearance_rel: float = 0.02
    head_ratio: float = 1.3


@dataclass
class ToolVolume:
    """The cylinder a fastener's tool sweeps: from ``start_m`` along ``direction`` for ``length_m``."""

    fastener: int
    start_m: np.ndarray
    direction: np.ndarray
    radius_m: float
    length_m: float
    side: str  # how the tool side was chosen: "head", "free_face", "upper_end"
    sized_by: str  # "default" or "tooling"

    def to_dict(self) -> dict[str, Any]:
        return {
            "fastener": self.fastener,
            "start_m": np.round(self.start_m, 9).tolist(),
            "direction": np.round(self.direction, 9).tolist(),
            "radius_m": self.radius_m,
            "length_m": self.length_m,
            "side": self.side,
            "sized_by": self.sized_by,
        }


@dataclass
class ToolAccessResult:
    """Sparse obstructions, the tool volumes, fasteners recognised from shape, findings."""

    tool_access: list[ToolObstruction]
    volumes: dict[int, ToolVolume]
    recognised: list[int] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)


@dataclass
class AxisProfile:
    """A part's shape along its symmetry axis.

    s : (b,) bin centres along the axis from ``centre`` (metres); r : (b,) largest radius per bin
    """

    centre: np.ndarray
    axis: np.ndarray
    s: np.ndarray
    r: np.ndarray
    lo: float
    hi: float
    round: bool
    point_s: np.ndarray  # (k,) axial coordinates of the vertices and surface samples
    point_r: np.ndarray  # (k,) their radii  # the two cross inertias agree: a body of revolution (or a hex)


def axis_profile(mesh, bins: int = 24) -> AxisProfile:
    """Symmetry axis (from the surface's second moments) and radius profile along it."""
    tri = np.asarray(mesh.triangles, dtype=float)
    area = np.asarray(mesh.area_faces, dtype=float)
    # second moments of the surface, from each triangle's three edge midpoints (exact
    # for a triangle's area moment); a body of revolution shares its symmetry axis
    mids = (tri + np.roll(tri, -1, axis=1)) / 2
    w = np.repeat(area / 3, 3)
    pts = mids.reshape(-1, 3)
    centre = (pts * w[:, None]).sum(axis=0) / max(w.sum(), 1e-30)
    d = pts - centre
    cov = (d * w[:, None]).T @ d / max(w.sum(), 1e-30)
    vals, vecs = np.linalg.eigh(cov)
    vecs = vecs.T
    # the symmetry axis has the one moment unlike the other two
    gaps = [abs(vals[k] - vals[(k + 1) % 3]) + abs(vals[k] - vals[(k + 2) % 3]) - abs(vals[(k + 1) % 3] - vals[(k + 2) % 3]) for k in range(3)]
    k = int(np.argmax(gaps))
    others = [vals[(k + 1) % 3], vals[(k + 2) % 3]]
    roundish = abs(others[0] - others[1]) <= 0.1 * max(max(others), 1e-30)
    axis = np.array(vecs[k], dtype=float)
    axis /= np.linalg.norm(axis)
    # vertices alone miss a long shank's middle: add surface samples (fixed seed)
    import trimesh

    samples, _ = trimesh.sample.sample_surface(mesh, 4000, seed=0)
    v = np.concatenate([np.asarray(mesh.vertices, dtype=float), samples]) - centre
    s = v @ axis
    r = np.linalg.norm(v - s[:, None] * axis, axis=1)
    lo, hi = float(s.min()), float(s.max())
    edges = np.linspace(lo, hi, bins + 1)
    idx = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, bins - 1)
    rmax = np.zeros(bins)
    np.maximum.at(rmax, idx, r)
    # bins without a vertex (long shank, few rings) take their neighbours' radius
    filled = np.zeros(bins, dtype=bool)
    filled[idx] = True
    if not filled.all():
        rmax[~filled] = np.interp(np.flatnonzero(~filled), np.flatnonzero(filled), rmax[filled])
    return AxisProfile(centre, axis, (edges[:-1] + edges[1:]) / 2, rmax, lo, hi, bool(roundish), s, r)


def head_side(p: AxisProfile, ratio: float) -> tuple[int, float] | None:
    """(+1 or -1 end of the axis, axial coordinate where the head starts), or None if headless."""
    b = len(p.r)
    mid = p.r[b // 4 : 3 * b // 4]
    shank = float(np.median(mid)) if len(mid) else float(p.r.min())
    big = p.r > ratio * max(shank, 1e-12)
    for sign, order in ((-1, range(b)), (1, range(b - 1, -1, -1))):
        order = list(order)
        if big[order[0]] and not big[order[-1]]:
            k = 0
            while k < b and big[order[k]]:
                k += 1
            # the head's underside: the innermost surface point wider than the shank
            limit = ratio * max(shank, 1e-12)
            wide = p.point_r > limit
            mid_s = p.s[order[min(k, b - 1)]]
            cand = p.point_s[wide & ((p.point_s >= mid_s) if sign > 0 else (p.point_s <= mid_s))]
            if len(cand) == 0:
                return sign, float(p.s[order[k - 1]])
            return sign, float(cand.min() if sign > 0 else cand.max())
    return None


def looks_like_fastener(mesh, ratio: float) -> bool:
    """A cylinder with a head: round, a straight shank over half its length, a short head at one end."""
    if len(mesh.faces) < 12:
        return False
    p = axis_profile(mesh)
    if not p.round:
        return False
    hs = head_side(p, ratio)
    if hs is None:
        return False
    sign, edge = hs
    length = p.hi - p.lo
    head_len = (p.hi - edge) if sign > 0 else (edge - p.lo)
    shank = p.r[(p.s < edge) if sign > 0 else (p.s > edge)]
    if len(shank) < len(p.r) // 2 or head_len > 0.4 * length:
        return False
    shank_r = float(np.median(shank))
    return bool(shank.std() <= 0.15 * shank_r and length >= 3 * shank_r)


def _rotation_to(d: np.ndarray) -> np.ndarray:
    """3x3 rotation taking +z to unit vector d."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, d)
    c = float(z @ d)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-9:  # (anti)parallel: the formula below divides by 1 + c
        return np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx * (1 / (1 + c))


def tool_volume(k: int, mesh, contacts: ContactResult, defaults: ToolDefaults, size: tuple[float, float] | None) -> ToolVolume:
    """The tool volume of fastener ``k`` (mesh in metres)."""
    p = axis_profile(mesh)
    length = p.hi - p.lo
    hs = head_side(p, defaults.head_ratio)
    if hs is not None:
        sign, edge = hs
        side = "head"
    else:
        # headless (a nut): the tool comes from the face away from what it bears on
        push = 0.0
        for (a, b), patch in contacts.patches.items():
            if k in (a, b):
                _, nrm, w = patch.oriented(k)
                ax = nrm @ p.axis
                axial = np.abs(ax) > 0.9
                push += float((np.sign(ax[axial]) * np.maximum(w[axial], 1e-12)).sum())
        if abs(push) > 0:
            sign, side = (-1 if push > 0 else 1), "free_face"
        else:
            sign, side = (1 if p.axis[2] >= 0 else -1), "upper_end"
        edge = p.lo if sign > 0 else p.hi  # the socket covers the whole nut
    direction = p.axis * sign
    head_r = float(p.r[(p.s > edge) if sign > 0 else (p.s < edge)].max(initial=p.r.max()))
    start_s = edge + sign * defaults.clearance_rel * length
    end_s = p.hi if sign > 0 else p.lo
    reach = sign * (end_s - start_s)  # from the head's underside to the tool end
    if size is not None:
        radius, tool_len, sized = float(size[0]), float(size[1]), "tooling"
    else:
        radius = max(defaults.radius_factor * head_r, head_r + defaults.min_wall_m)
        tool_len, sized = defaults.length_m, "default"
    start = p.centre + p.axis * start_s
    return ToolVolume(k, start, direction, radius, float(max(reach, 0.0) + tool_len), side, sized)


def obstructions(vol: ToolVolume, meshes: Sequence, objects: dict, skip: set[int], bounds: np.ndarray | None = None) -> list[int]:
    """Parts (not in ``skip``) whose surface enters the tool cylinder.

    bounds : (n, 2, 3) float part bounds, if already at hand
    """
    import fcl

    d = vol.direction
    a, b = vol.start_m, vol.start_m + d * vol.length_m
    # the cylinder's box: ends +- radius across the axis
    pad = vol.radius_m * np.sqrt(np.clip(1 - d**2, 0, 1))
    lo, hi = np.minimum(a, b) - pad, np.maximum(a, b) + pad
    cyl = fcl.CollisionObject(fcl.Cylinder(vol.radius_m, vol.length_m), fcl.Transform(_rotation_to(d), (a + b) / 2))
    if bounds is None:
        bounds = np.array([m.bounds for m in meshes], dtype=float).reshape(-1, 2, 3)
    near = np.flatnonzero(np.all(bounds[:, 1] >= lo, axis=1) & np.all(bounds[:, 0] <= hi, axis=1))
    hits = []
    for k in (int(x) for x in near):
        if k in skip:
            continue
        m = meshes[k]
        if k not in objects:
            objects[k] = fcl_object(m)
        if fcl.collide(cyl, objects[k], fcl.CollisionRequest(), fcl.CollisionResult()):
            hits.append(k)
    return hits


def _threaded_on(contacts: ContactResult, i: int, k: int, axis: np.ndarray) -> bool:
    """Whether part k passes through fastener i (their contact is around i's axis).

    A stud or shaft a nut is threaded on, or a bolt through a nut, sits inside
    a deep socket's bore: not an obstruction.
    """
    patch = contacts.patch(i, k)
    if patch is None:
        return False
    _, nrm, w = patch.oriented(i)
    radial = np.abs(nrm @ axis) < 0.3
    return bool(radial.any() and w[radial].sum() >= 0.5 * max(w.sum(), 1e-30))


def compute_tool_access(
    meshes: Sequence,
    names: Sequence[str],
    kinds: Sequence[str],
    attributes: Sequence[Mapping[str, Any]],
    contacts: ContactResult,
    defaults: ToolDefaults | None = None,
    recognise: bool = True,
    tool_sizes: Mapping[str, tuple[float, float]] | None = None,
    objects: dict | None = None,
) -> ToolAccessResult:
    """Tool volumes of every fastener and the parts that obstruct them.

    meshes : n trimesh meshes (metres); kinds, attributes : per part (sidecar);
    recognise : also treat functional parts shaped like a headed fastener as fasteners;
    tool_sizes : fastener name -> (radius_m, length_m) of the chosen tool.
    """
    defaults = defaults or ToolDefaults()
    objects = contacts.objects if objects is None else objects
    n = len(meshes)
    kinds = list(kinds)
    findings: list[Finding] = []
    recognised: list[int] = []
    if recognise:
        for k in range(n):
            if kinds[k] != "fastener" and contacts.liaison[k].any() and looks_like_fastener(meshes[k], defaults.head_ratio):
                kinds[k] = "fastener"
                recognised.append(k)
                findings.append(
                    Finding("fastener_recognised", f"{names[k]} is shaped like a headed fastener; treated as one", (names[k],))
                )
    out: list[ToolObstruction] = []
    volumes: dict[int, ToolVolume] = {}
    bounds = np.array([m.bounds for m in meshes], dtype=float).reshape(n, 2, 3)
    for i in range(n):
        if kinds[i] != "fastener":
            continue
        spec = attributes[i].get("fastener") if isinstance(attributes[i].get("fastener"), Mapping) else {}
        ftype = str(spec.get("type", "")).lower()
        if ftype in NO_TOOL_TYPES or (not ftype and any(w in names[i].lower() for w in NO_TOOL_TYPES)):
            continue  # placed, not driven: no tool to reach it with
        joined = [int(j) for j in np.flatnonzero(contacts.liaison[i])]
        if not joined:
            continue
        vol = tool_volume(i, meshes[i], contacts, defaults, None if tool_sizes is None else tool_sizes.get(names[i]))
        volumes[i] = vol
        hits = obstructions(vol, meshes, objects, {i}, bounds)
        for k in hits:
            if k in joined:
                if kinds[k] != "fastener" and not _threaded_on(contacts, i, k, vol.direction):
                    findings.append(
                        Finding(
                            "tool_meets_joined_part",
                            f"the tool volume of {names[i]} enters {names[k]}, which it fastens: "
                            "no assembly order frees it (a smaller tool or a different side is needed)",
                            (names[i], names[k]),
                        )
                    )
                continue
            for j in joined:
                out.append(ToolObstruction(i, j, k))
    out.sort(key=lambda t: t.to_list())
    return ToolAccessResult(out, volumes, recognised, findings)
