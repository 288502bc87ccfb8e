"""Apply part merges to the geometry: the boolean union of each group's meshes becomes one part.

The union is manifold3d's (exact on the coincident faces that touching CAD
parts share). A group whose members do not touch would become several bodies,
which is not one part: that is refused, as is a member whose mesh is not a
closed manifold (the union of an open shell is undefined).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry.assembly import Assembly, Part
from .levels import part_position
from .merge import combine_attributes, merged_name, renamed_attributes

log = logging.getLogger(__name__)


def resolve_assembly_part(assembly: Assembly, token: str | int) -> int:
    """Index of a part of ``assembly`` by name, ``number`` attribute or 1-based position."""
    if isinstance(token, (int, np.integer)):
        if not 0 <= int(token) < len(assembly.parts):
            raise InputError(assembly.source, f"part index {token} out of range")
        return int(token)
    k = part_position(assembly.names, assembly.parts, token)
    if k is None:
        raise InputError(assembly.source, f"no part {token!r} to merge; parts are: {', '.join(assembly.names)}")
    return k


def to_manifold(part: Part, source=None):
    """The part's mesh as a ``manifold3d.Manifold``; InputError when it is not a closed manifold."""
    from manifold3d import Error, Manifold, Mesh64

    def attempt(v: np.ndarray, f: np.ndarray):
        m = Manifold(Mesh64(np.ascontiguousarray(v, dtype=np.float64), np.ascontiguousarray(f, dtype=np.uint64)))
        return m, m.status()

    m, status = attempt(part.vertices, part.faces)
    if status != Error.NoError:
        # CAD exports split vertices along seams: weld them, drop degenerate faces, retry
        mesh = part.to_trimesh(process=True)
        mesh.merge_vertices()
        mesh.update_faces(mesh.nondegenerate_faces())
        m, status = attempt(mesh.vertices, mesh.faces)
    if status != Error.NoError or m.is_empty():
        raise InputError(source, f"{part.name}: mesh is not a closed manifold ({status.name}): cannot merge it")
    return m


@dataclass(frozen=True)
class RedesignTolerances:
    """Tolerances of the mesh union.

    weld_fraction : touching faces are welded across ``weld_fraction x`` the
        assembly's scale (a gap narrower than that between two merged parts is
        filled; nothing else changes)
    weld_min_m : lower limit of the weld width
    """

    weld_fraction: float = 1e-5
    weld_min_m: float = 1e-7


AXES6 = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


def union_parts(parts: Sequence[Part], source=None, weld_m: float = 1e-6):
    """(vertices (n, 3) float, faces (m, 3) int, volume_m3) of the union of ``parts``' meshes.

    Parts that only touch (coincident faces, zero clearance) stay two bodies
    under an exact boolean, so they are welded: for each pair and axis d, the
    slab ``(A + w d) & B`` shifted back by ``w d / 2`` straddles the shared face;
    every point of it lies between a point of A and one of B within ``w``, so
    it adds no volume except to fill gaps narrower than ``w``.
    """
    from manifold3d import Manifold, OpType

    def bodies_of(m) -> int:
        # a negative-volume shell is a sealed cavity (a groove capped by the
        # neighbour), not a second body
        return sum(1 for c in m.decompose() if c.volume() > 0.0)

    solids = [to_manifold(p, source) for p in parts]
    u = Manifold.batch_boolean(solids, OpType.Add)
    if bodies_of(u) > 1:
        glue = []
        for a in range(len(solids)):
            for b in range(len(solids)):
                if a == b:
                    continue
                for d in AXES6:
                    step = tuple(weld_m * c for c in d)
                    g = solids[a].translate(step) ^ solids[b]
                    if not g.is_empty() and g.volume() > 0.0:
                        glue.append(g.translate(tuple(-0.5 * c for c in step)))
        if glue:
            u = Manifold.batch_boolean([*solids, *glue], OpType.Add)
    bodies = bodies_of(u)
    if bodies != 1:
        raise InputError(
            source,
            f"{', '.join(p.name for p in parts)} do not touch: their union is {bodies} separate bodies, not one part",
        )
    mesh = u.to_mesh64()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)
    return v, f, float(u.volume())


def redesign(
    assembly: Assembly,
    merges: Sequence[Sequence[str | int]],
    *,
    name: str | None = None,
    tolerances: RedesignTolerances | None = None,
) -> Assembly:
    """A new assembly with each group in ``merges`` made one part by mesh union.

    merges : groups of part names, seed numbers (``number`` attribute) or
        1-based positions, e.g. ``[["2", "3"], ["4", "5"]]``
    The merged part is named after its members (``bearing_2+gear_3``), takes
    the first member's place, its material when they share one (else None,
    with ``materials`` listing them), their total mass, ``merged_from`` and a
    ``number`` like ``2+3``; ``moves_relative_to`` lists are renamed throughout.
    """
    src = assembly.source
    tol = tolerances or RedesignTolerances()
    weld_m = max(tol.weld_min_m, tol.weld_fraction * assembly.scale_m)
    groups: list[list[int]] = []
    seen: set[int] = set()
    for g in merges:
        idx = sorted({resolve_assembly_part(assembly, t) for t in g})
        if len(idx) < 2:
            raise InputError(src, f"a merge needs at least two distinct parts, got {list(g)}")
        if seen.intersection(idx):
            raise InputError(src, f"part {assembly.parts[min(seen.intersection(idx))].name} is in more than one merge")
        seen.update(idx)
        groups.append(idx)
    names = assembly.names
    rename: dict[str, str] = {}
    for g in groups:
        nm = merged_name([names[k] for k in g])
        for k in g:
            rename[names[k]] = nm
    lead = {g[0]: g for g in groups}
    parts: list[Part] = []
    for k, p in enumerate(assembly.parts):
        if k in lead:
            members = [assembly.parts[m] for m in lead[k]]
            nm = rename[p.name]
            v, f, vol = union_parts(members, src, weld_m)
            attrs, material, kind = combine_attributes(
                [(m.name, m.attributes, m.material, m.kind) for m in members], nm, rename
            )
            masses = [m.mass_kg for m in members]
            attrs["union_volume_m3"] = vol
            attrs["weld_m"] = weld_m
            parts.append(Part(
                name=nm, vertices=v, faces=f, kind=kind, material=material,
                mass_kg=None if any(x is None for x in masses) else float(sum(masses)),
                attributes=attrs, source=f"dfa.redesign: union of {', '.join(m.name for m in members)}",
            ))
            log.info("merged %s into %s (%.3g m^3)", ", ".join(m.name for m in members), nm, vol)
        elif k in seen:
            continue
        else:
            parts.append(Part(
                name=p.name, vertices=p.vertices.copy(), faces=p.faces.copy(), kind=p.kind,
                material=p.material, mass_kg=p.mass_kg, attributes=renamed_attributes(p.attributes, rename),
                source=p.source,
            ))
    base = None if assembly.base_part is None else rename.get(assembly.base_part, assembly.base_part)
    meta = dict(assembly.metadata)
    meta["dfa_merged"] = [[names[k] for k in g] for g in groups]
    return Assembly(parts=parts, source=None, name=name or f"{assembly.name or 'assembly'}_redesigned",
                    base_part=base, metadata=meta)
