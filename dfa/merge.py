"""The model of a design in which groups of parts are made as one part (matrices only).

Translational blocking of a union is exact from its members: the merged part
is obstructed along d by whatever obstructs any member, and obstructs whatever
any member obstructs. Liaison, precedence and tool access combine the same
way; support and stability take the members' best grade. Tools are dropped
(tooling must choose again for the new part) and the merged part's task time
is its slowest member's, since it is handled once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import PlanningError
from ..model import Contact, Model, Overlap, PartInfo, Resource, ToolObstruction


def merged_name(names: Sequence[str]) -> str:
    """Name of a merged part: its members' names joined by ``+``, in the given order."""
    return "+".join(names)


def _resolve_groups(model: Model, groups: Sequence[Sequence[int | str]]) -> list[list[int]]:
    from .levels import resolve_part

    out: list[list[int]] = []
    seen: set[int] = set()
    for g in groups:
        idx = sorted({resolve_part(model, t) for t in g})
        if len(idx) < 2:
            raise PlanningError(f"a merge needs at least two distinct parts, got {list(g)}")
        clash = seen.intersection(idx)
        if clash:
            raise PlanningError(f"part {model.names[min(clash)]} is in more than one merge")
        seen.update(idx)
        out.append(idx)
    return out


def combine_attributes(
    members: Sequence[tuple[str, dict[str, Any], str | None, str]], name: str, rename: dict[str, str]
) -> tuple[dict[str, Any], str | None, str]:
    """Attributes, material and kind of a part made of ``members`` (name, attributes, material, kind).

    ``rename`` maps every merged part's old name to its new one, so that
    ``moves_relative_to`` lists stay consistent across the whole design.
    """
    mats = [m[2] for m in members]
    material = mats[0] if len(set(mats)) == 1 else None
    attrs: dict[str, Any] = {}
    for _, a, _, _ in members:
        for k, v in a.items():
            attrs.setdefault(k, v)
    attrs["merged_from"] = [m[0] for m in members]
    nums = [m[1].get("number") for m in members]
    if all(x is not None for x in nums):
        attrs["number"] = "+".join(str(x) for x in nums)
    if material is None and any(m is not None for m in mats):
        attrs["materials"] = list(mats)
    mr = [m[1].get("moves_relative_to") for m in members]
    if any(x is not None for x in mr):
        union: list[str] = []
        for x in mr:
            for other in x or []:
                o = rename.get(other, other)
                if o != name and o not in union:
                    union.append(o)
        attrs["moves_relative_to"] = union
    else:
        attrs.pop("moves_relative_to", None)
    kind = "fastener" if all(m[3] == "fastener" for m in members) else "functional"
    return attrs, material, kind


def renamed_attributes(attributes: dict[str, Any], rename: dict[str, str]) -> dict[str, Any]:
    """A copy of an unmerged part's attributes with merged parts' names updated."""
    attrs = dict(attributes)
    if attrs.get("moves_relative_to") is not None:
        mapped: list[str] = []
        for o in attrs["moves_relative_to"]:
            o2 = rename.get(o, o)
            if o2 not in mapped:
                mapped.append(o2)
        attrs["moves_relative_to"] = mapped
    return attrs


def _merge_part(parts: list[PartInfo], name: str, rename: dict[str, str]) -> PartInfo:
    attrs, material, kind = combine_attributes(
        [(p.name, p.attributes, p.material, p.kind) for p in parts], name, rename
    )
    vols = [p.volume_m3 for p in parts]
    volume = None if any(v is None for v in vols) else float(sum(vols))
    masses = [p.mass_kg for p in parts]
    mass = None if any(m is None for m in masses) else float(sum(masses))
    centroid = None
    if volume and all(p.centroid_m is not None for p in parts):
        c = sum(np.asarray(p.centroid_m) * p.volume_m3 for p in parts) / volume
        centroid = tuple(float(x) for x in c)
    bounds = None
    if all(p.bounds_m is not None for p in parts):
        lo = np.min([p.bounds_m[0] for p in parts], axis=0)
        hi = np.max([p.bounds_m[1] for p in parts], axis=0)
        bounds = (tuple(map(float, lo)), tuple(map(float, hi)))
    return PartInfo(name=name, kind=kind, material=material, mass_kg=mass, volume_m3=volume,
                    centroid_m=centroid, bounds_m=bounds, attributes=attrs)


def merge_model(model: Model, groups: Sequence[Sequence[int | str]]) -> Model:
    """A copy of ``model`` with each group of parts (names, numbers or indices) made one part.

    The merged part takes the place of its first member in part order and is
    named after its members (``bearing_2+gear_3``).
    """
    idx_groups = _resolve_groups(model, groups)
    n = model.n
    names = model.names
    new_of = list(range(n))  # old index -> new index (before compaction)
    lead = {}
    for g in idx_groups:
        for k in g:
            new_of[k] = g[0]
        lead[g[0]] = g
    keep = [k for k in range(n) if new_of[k] == k]
    pos = {k: p for p, k in enumerate(keep)}
    to_new = np.array([pos[new_of[k]] for k in range(n)])
    rename = {}
    for g in idx_groups:
        nm = merged_name([names[k] for k in g])
        for k in g:
            rename[names[k]] = nm
    parts: list[PartInfo] = []
    for k in keep:
        if k in lead:
            parts.append(_merge_part([model.parts[m] for m in lead[k]], rename[names[k]], rename))
        else:
            p = model.parts[k]
            attrs = renamed_attributes(p.attributes, rename)
            parts.append(PartInfo(p.name, p.kind, p.material, p.mass_kg, p.volume_m3, p.centroid_m,
                                  p.bounds_m, attrs, p.approximation))
    m = len(keep)

    def fold_bool(a: np.ndarray | None) -> np.ndarray | None:
        if a is None:
            return None
        out = np.zeros((m, m), dtype=bool)
        ii, jj = np.nonzero(a)
        out[to_new[ii], to_new[jj]] = True
        np.fill_diagonal(out, False)
        return out

    def fold_max(a: np.ndarray | None) -> np.ndarray | None:
        if a is None:
            return None
        out = np.zeros((m, m), dtype=a.dtype)
        # the largest grade of the members' pairs (only grades above 0 can raise a cell; a
        # loop over the n^2 pairs was a minute at 8,000 parts)
        ii, jj = np.nonzero(np.asarray(a) > 0)
        ni, nj = to_new[ii], to_new[jj]
        keep = ni != nj
        np.maximum.at(out, (ni[keep], nj[keep]), np.asarray(a)[ii[keep], jj[keep]])
        return out

    blocks = None
    if model.blocks is not None:
        blocks = np.stack([fold_bool(model.blocks[a]) for a in range(len(model.directions))])
    contacts: dict[tuple[int, int], Contact] = {}
    for c in model.contacts:
        a, b = int(to_new[c.i]), int(to_new[c.j])
        if a == b:
            continue
        flip = a > b
        a, b = min(a, b), max(a, b)
        nrm = -np.asarray(c.normals) if flip else np.asarray(c.normals)
        if (a, b) in contacts:
            old = contacts[(a, b)]
            contacts[(a, b)] = Contact(a, b, old.area_m2 + c.area_m2, np.vstack([old.normals, nrm]),
                                       min(old.distance_m, c.distance_m))
        else:
            contacts[(a, b)] = Contact(a, b, c.area_m2, nrm.reshape(-1, 3), c.distance_m)
    part_dirs = None
    if model.part_directions is not None:
        part_dirs = {}
        for k in keep:
            members = lead.get(k, [k])
            allowed = None
            for mbr in members:
                ds = model.part_directions.get(names[mbr])
                if ds is not None:
                    allowed = list(ds) if allowed is None else [d for d in allowed if d in ds]
            if allowed is not None:
                part_dirs[parts[pos[k]].name] = allowed
    task_times = None
    if model.task_times_s is not None:
        task_times = {}
        for k in keep:
            ts = [model.task_times_s[names[mbr]] for mbr in lead.get(k, [k]) if names[mbr] in model.task_times_s]
            if ts:
                task_times[parts[pos[k]].name] = float(max(ts))
    tool_access = []
    for t in model.tool_access:
        f, j, o = (int(to_new[t.fastener]), int(to_new[t.joined]), int(to_new[t.obstructs]))
        if len({f, j, o}) == 3:
            tool_access.append(ToolObstruction(f, j, o))
    resources = [
        Resource(r.name, r.kind, int(to_new[r.part]),
                 {d: sorted({int(to_new[x]) for x in v if to_new[x] != to_new[r.part]}) for d, v in r.obstructs.items()},
                 {d: sorted({int(to_new[x]) for x in v if to_new[x] != to_new[r.part]}) for d, v in r.blocked_by.items()})
        for r in model.resources
    ]
    overlaps = [Overlap(int(to_new[o.i]), int(to_new[o.j]), o.volume_m3, o.depth_m, o.fraction)
                for o in model.overlaps if to_new[o.i] != to_new[o.j]]
    base = None if model.base_part is None else rename.get(model.base_part, model.base_part)
    out = Model(
        parts=parts,
        directions=list(model.directions),
        liaison=fold_bool(model.liaison),
        blocks=blocks,
        contacts=[contacts[k] for k in sorted(contacts)],
        support=fold_max(model.support),
        stability=fold_max(model.stability),
        tool_access=tool_access,
        precedence=fold_bool(model.precedence),
        part_directions=part_dirs,
        base_part=base,
        tools=None,
        task_times_s=task_times,
        resources=resources,
        overlaps=overlaps,
        findings=list(model.findings),
        name=model.name,
        source=model.source,
        provenance={**model.provenance, "dfa_merged": [[names[k] for k in g] for g in idx_groups]},
        extra=dict(model.extra),
    )
    out.validate()
    return out


class _Late(Exception):
    """The deadline passed before the answer was found."""


def _greedy_disassembly(problem, deadline: float | None = None) -> list[int] | None:
    """A feasible sequence by greedy disassembly, or None when greedy gets stuck.

    Remove, while possible, a part that could have gone in last: no remaining
    part needs it before itself and it can be inserted into the others. When
    every predicate is monotone (fewer parts present never makes a removal
    impossible: blocking, precedence, tool access, grasp), getting stuck proves
    that no sequence exists; otherwise it proves nothing. Raises :class:`_Late`
    once ``deadline`` (a ``time.perf_counter()`` value) has passed.
    """
    import time

    from ..planner.problem import bits

    remaining = problem.full
    order: list[int] = []
    needed_by = [0] * problem.n  # parts that must come after i (i in their precedence mask)
    for i in range(problem.n):  # over the set bits (a loop over the n^2 pairs: 30 s at 8,000 parts)
        for j in bits(problem.pred_mask[i]):
            needed_by[j] |= 1 << i
    while remaining:
        if deadline is not None and time.perf_counter() > deadline:
            raise _Late
        progressed = False
        for p in range(problem.n):
            if not remaining >> p & 1:
                continue
            rest = remaining & ~(1 << p)
            if needed_by[p] & rest:
                continue
            if rest and problem.base == p:
                continue
            if (rest and problem.feasible_directions(rest, p)) or (not rest and problem.can_start(p)):
                order.append(p)
                remaining = rest
                progressed = True
                break
        if not progressed:
            return None
    return order[::-1]


def _monotone(problem) -> bool:
    o = problem.options
    return not (o.require_liaison or o.require_stability or problem.aux)


def assemblability_options(given=None):
    """The predicates DFA's third question judges a merged design by, unless ``given``.

    "Must the parts be separate for assembly?" asks whether the merged design can still be
    put together at all: geometric assemblability (blocking, precedence, the base part), as
    Boothroyd-Dewhurst's question means it. The step-by-step physical predicates of a plan
    (liaison, support under gravity, fastener order) are the planner's business; with them
    on, proving that a merged gearbox cannot be built took minutes a pair.
    """
    if given is not None:
        return given
    from ..planner import ProblemOptions

    return ProblemOptions(require_liaison=False, require_stability=False, require_fastener_order=False)


def any_feasible(problem, max_states: int = 1_000_000,
                 deadline: float | None = None) -> tuple[bool | None, list[int]]:
    """Whether some sequence assembles everything: (answer, a witness sequence).

    Greedy disassembly first (exact and fast when every predicate is
    monotone); otherwise the planner's backtracking disassembly
    (:func:`asmplan.planner.greedy.disassemble`), None when it visited
    ``max_states`` nodes without an answer, or when ``deadline`` (a
    ``time.perf_counter()`` value) passed first.
    """
    try:
        seq = _greedy_disassembly(problem, deadline)
    except _Late:
        return None, []
    if seq is not None and problem.is_feasible(seq):
        return True, seq
    if seq is None and _monotone(problem):
        return False, []
    # the planner's disassembly backtracks with a memory of dead sets and drops states that
    # strand a part (its contacts or supports all gone): far faster than a forward search
    # where liaison and support break monotony (the extracted gearbox: minutes before)
    from ..planner.greedy import disassemble

    out = disassemble(problem, max_nodes=max_states, deadline=deadline)
    if out.sequence is not None and problem.is_feasible(out.sequence):
        return True, list(out.sequence)
    return (False if out.complete else None), []
