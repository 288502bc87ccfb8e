"""The merge rule: which pairs of parts may become one part, read by DFA and by the planner alike.

A model fact, kept below both stages (``asmplan.dfa`` reports and applies merges;
``asmplan.planner``'s ``levels`` objective counts them), so neither imports the other.
What it knows about pairs of parts: contact, material, relative motion, and where
each came from.

Seed 001 section 4 (Fig. 3) merges two consecutive parts of a sequence when
they touch and go in along the same direction (case 1); case 2 also asks that
they are of one material and that merging does not disturb the function, i.e.
they do not move relative to each other. Contact comes from the model
(extraction's liaison). Material and motion come from the model's parts,
which carry the sidecar's ``material`` and ``moves_relative_to``; geometry can
fill in motion only when asked (:attr:`DfaOptions.infer_rotation`): a part
whose contact with another is a bore on a cylinder may turn on it. Nothing is
guessed silently: every fact not stated by the user is listed in
:attr:`PairFacts.assumptions`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .errors import PlanningError
from .model import Model

GROUPINGS = ("pairs", "chains")
UNKNOWN_POLICIES = ("block", "allow")


@dataclass(frozen=True)
class DfaTolerances:
    """Tolerances of the geometric motion inference (no bare literals in loops).

    axis_cos : a contact normal counts as perpendicular to the rotation axis
        when ``|n . axis| <= axis_cos`` and parallel when ``>= 1 - axis_cos``
    min_spread_cos : the radial normals of a cylindrical contact must spread
        around the axis: some pair of them has ``n1 . n2 <= min_spread_cos``
    """

    axis_cos: float = 0.02
    min_spread_cos: float = 0.0


@dataclass(frozen=True)
class DfaOptions:
    """How parts may merge (seed 001 section 4, Fig. 3).

    case : 1 contact and same direction; 2 also same material and no relative motion
    grouping : "pairs" merges disjoint consecutive pairs, as seed 001's tables
        do ((2-3) and (4-5), never 2-3-4-5); "chains" lets a merged group grow
        along the sequence while each next part qualifies with every member
    merge_fasteners : seed 001 never merges a nut (Tables 3-4 leave 7-8 and 6-9
        apart although they touch and share a direction); a fastener exists to
        be separate (Boothroyd's third question), so by default it is not merged
    unknown_material, unknown_motion : "block" (default) treats an unknown fact
        as forbidding a case 2 merge, "allow" as permitting it; either way the
        assumption is reported
    infer_rotation : flag a cylindrical contact (a bore on a shaft) as relative
        motion where the user gave no ``moves_relative_to`` for the pair
    """

    case: int = 1
    grouping: str = "pairs"
    merge_fasteners: bool = False
    unknown_material: str = "block"
    unknown_motion: str = "block"
    infer_rotation: bool = False
    tolerances: DfaTolerances = field(default_factory=DfaTolerances)

    def __post_init__(self) -> None:
        if self.case not in (1, 2):
            raise PlanningError(f"unknown DFA case {self.case!r}; valid cases: 1, 2")
        if self.grouping not in GROUPINGS:
            raise PlanningError(f"unknown grouping {self.grouping!r}; valid: {', '.join(GROUPINGS)}")
        for label, v in (("unknown_material", self.unknown_material), ("unknown_motion", self.unknown_motion)):
            if v not in UNKNOWN_POLICIES:
                raise PlanningError(f"{label} must be one of {', '.join(UNKNOWN_POLICIES)}, got {v!r}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "case": self.case,
            "grouping": self.grouping,
            "merge_fasteners": self.merge_fasteners,
            "unknown_material": self.unknown_material,
            "unknown_motion": self.unknown_motion,
            "infer_rotation": self.infer_rotation,
        }


class TriState:
    """An (n, n) table of True / False / None (unknown) kept as int8 (1 / 0 / -1): ``t[i, j]``
    reads one fact as a Python value. An (n, n) object array took 0.5 GB and seconds to fill
    at 8,000 parts."""

    __slots__ = ("codes",)

    def __init__(self, codes: np.ndarray) -> None:
        self.codes = codes

    def __getitem__(self, ij: tuple[int, int]) -> bool | None:
        c = int(self.codes[ij])
        return None if c < 0 else c == 1

    def __setitem__(self, ij: tuple[int, int], value: bool | None) -> None:
        if not self.codes.flags.writeable:  # an all-unknown table (a read-only view) until now
            self.codes = np.array(self.codes)
        self.codes[ij] = -1 if value is None else int(bool(value))

    @classmethod
    def unknown(cls, n: int) -> TriState:
        """An (n, n) table of unknowns held as a read-only view of one cell (no n^2 memory, no
        n^2 fill: 0.04 s a table at 8,000 parts); a write makes it a real array."""
        return cls(np.broadcast_to(np.int8(-1), (n, n)))

    @property
    def shape(self) -> tuple[int, ...]:
        return self.codes.shape


@dataclass
class PairFacts:
    """Per-pair facts of a model, each with where it came from.

    contact : (n, n) bool, symmetric (the model's liaison)
    same_material : (n, n) True / False / None (unknown): a :class:`TriState` (or an object array)
    moves : (n, n) True / False / None (unknown), relative motion in operation: the same
    motion_source : (i, j) -> "sidecar" or "geometry: ..." for every known motion fact
    assumptions : what was not stated by the user and how it was decided
    """

    names: list[str]
    contact: np.ndarray
    same_material: TriState | np.ndarray
    moves: TriState | np.ndarray
    kinds: list[str]
    base: int | None
    motion_source: dict[tuple[int, int], str] = field(default_factory=dict)
    assumptions: list[str] = field(default_factory=list)
    # what :meth:`for_options` needs to state another case's assumptions over the same tables:
    # (infer_rotation, tolerances) the tables were built with, and the case-free notes
    tables_of: tuple | None = field(default=None, repr=False, compare=False)
    notes: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)
    _upper: tuple[np.ndarray, np.ndarray] | None = field(default=None, init=False, repr=False, compare=False)
    _rows: dict[int, list[int]] | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def n(self) -> int:
        return len(self.names)

    def contact_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """(i, j) with i < j and ``contact[i, j]``, row by row (np.argwhere(np.triu(contact, 1))'s
        order), computed once: the pairs every link test runs over (sparse in contact)."""
        if self._upper is None:
            i, j = true_pairs(self.contact)
            up = i < j
            self._upper = (i[up], j[up])
            rows: dict[int, list[int]] = {}
            for a, b in zip(i.tolist(), j.tolist(), strict=True):
                rows.setdefault(a, []).append(b)
            self._rows = rows
        return self._upper

    def touching(self, i: int) -> list[int]:
        """The parts ``contact[i]`` names, ascending (``np.flatnonzero(contact[i])``)."""
        if self._rows is None:
            self.contact_pairs()
        return self._rows.get(i, [])

    def for_options(self, options: DfaOptions) -> PairFacts:
        """These facts with the assumptions ``options`` states (its case and unknown policies),
        the tables shared: what :func:`pair_facts` of the same model and options gives, without
        building the (n, n) tables again. ``options`` must infer motion as these facts did."""
        if self.tables_of is not None and self.tables_of != (options.infer_rotation, options.tolerances):
            raise ValueError("for_options: these facts were built with another infer_rotation / tolerances")
        out = replace(self, assumptions=_assumptions(self, options))
        out._upper, out._rows = self._upper, self._rows
        return out


def cylindrical_axis(normals: np.ndarray, tol: DfaTolerances) -> np.ndarray | None:
    """The axis a contact could turn about when it includes a bore on a cylinder, else None.

    normals : (k, 3) float, unit contact normals of one contact. The contact is
    revolute-compatible when every normal is perpendicular to one axis (the
    cylinder) or parallel to it (a shoulder face), and the perpendicular ones
    spread around the axis (a real bore, not one flat face).
    """
    nrm = np.asarray(normals, dtype=float).reshape(-1, 3)
    if len(nrm) < 3:
        return None
    def fit(sample: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """Axis = least-variance direction of ``sample``; every normal radial or axial to it?"""
        _, _, vt = np.linalg.svd(sample, full_matrices=False)
        axis = vt[-1] / np.linalg.norm(vt[-1])
        dots = np.abs(nrm @ axis)
        radial = nrm[dots <= tol.axis_cos]
        ok = bool(((dots <= tol.axis_cos) | (dots >= 1.0 - tol.axis_cos)).all()) and len(radial) >= 3
        return axis, dots, radial, ok

    # the axis is the direction most perpendicular to the radial normals; try the
    # least-variance direction of all normals, then of the non-axial ones
    axis, dots, radial, ok = fit(nrm)
    if not ok:
        # shoulder faces dominate the SVD: fit the axis to the radial normals alone
        cands = nrm[dots < 1.0 - tol.axis_cos]
        if len(cands) < 3:
            return None
        axis, _, radial, ok = fit(cands)
        if not ok:
            return None
    if float((radial @ radial.T).min()) > tol.min_spread_cos:
        return None
    return axis


def _axis_label(axis: np.ndarray) -> str:
    k = int(np.argmax(np.abs(axis)))
    if abs(axis[k]) > 0.999:
        return "xyz"[k]
    return "(" + ", ".join(f"{c:.3f}" for c in axis) + ")"


def true_pairs(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.nonzero`` of a 2-D bool array, in its order, fast when few cells are set: the bytes
    are scanned as 64-bit words first (0.025 s instead of 0.15 s for 8,000 x 8,000)."""
    a = np.ascontiguousarray(a, dtype=bool)
    cols = a.shape[1] if a.ndim == 2 else 1
    flat = a.reshape(-1).view(np.uint8)
    m = flat.size // 8 * 8
    words = np.flatnonzero(flat[:m].view(np.uint64))
    r, c = np.nonzero(flat[:m].reshape(-1, 8)[words])
    pos = np.concatenate([words[r] * 8 + c, np.flatnonzero(flat[m:]) + m])
    return pos // cols, pos % cols


class MotionSource(Mapping):
    """(i, j) -> where a motion fact came from: "geometry: ..." where it was inferred, else
    "sidecar" for every pair whose motion is known (a dict of every known pair held n^2 entries
    when the sidecar declares motion)."""

    def __init__(self, codes: np.ndarray, geometry: dict[tuple[int, int], str]) -> None:
        self.codes, self.geometry = codes, geometry

    def __getitem__(self, ij: tuple[int, int]) -> str:
        if ij in self.geometry:
            return self.geometry[ij]
        i, j = ij
        if i != j and 0 <= i < len(self.codes) and 0 <= j < len(self.codes) and self.codes[i, j] >= 0:
            return "sidecar"
        raise KeyError(ij)

    def __iter__(self) -> Iterator[tuple[int, int]]:
        i, j = true_pairs(self.codes >= 0)
        keys = {(int(a), int(b)) for a, b in zip(i.tolist(), j.tolist(), strict=True) if a != b}
        return iter(sorted(keys | set(self.geometry)))

    def __len__(self) -> int:
        return sum(1 for _ in self)


def pair_facts(model: Model, options: DfaOptions | None = None) -> PairFacts:
    """Collect contact, material and motion facts of every pair of ``model``'s parts.

    The tables depend on ``options`` only through ``infer_rotation`` and its tolerances: for
    another case over the same model, :meth:`PairFacts.for_options` restates the assumptions
    without building them again."""
    opt = options or DfaOptions()
    n, names = model.n, model.names
    contact = np.zeros((n, n), dtype=bool) if model.liaison is None else np.asarray(model.liaison, dtype=bool)
    mats = [p.material for p in model.parts]
    same = TriState.unknown(n)
    known = np.array([m is not None for m in mats], dtype=bool)
    if known.any():  # in numpy: a Python loop over the pairs took minutes at 8,000 parts
        code: dict[str, int] = {}
        codes = np.array([-1 if m is None else code.setdefault(m, len(code)) for m in mats])
        # 1 where the materials match, 0 where not (one (n, n) compare, read as int8), then -1
        # on the rows and columns of the parts of unknown material
        same = TriState((codes[:, None] == codes[None, :]).view(np.int8))
        same.codes[~known, :] = -1
        same.codes[:, ~known] = -1

    declared: list[set[str] | None] = []
    for p in model.parts:
        mr = p.attributes.get("moves_relative_to")
        declared.append(None if mr is None else {str(x) for x in mr})
    bad_names: list[str] = []
    for k, d in enumerate(declared):
        if d:
            bad = sorted(d - set(names))
            if bad:
                bad_names.append(f"{names[k]}: moves_relative_to names unknown part(s) {', '.join(bad)} (ignored)")
    moves = TriState.unknown(n)
    has = np.array([d is not None for d in declared], dtype=bool)
    if has.any():  # in numpy: the pair loop was 64 M Python steps at 8,000 parts
        moves = TriState(np.full((n, n), -1, dtype=np.int8))
        # a pair is known (False) when either part declares its motion, True when either names the other
        moves.codes[has, :] = 0
        moves.codes[:, has] = 0
        index = {nm: k for k, nm in enumerate(names)}
        for i, d in enumerate(declared):
            for nm in d or ():
                j = index.get(nm)
                if j is not None and j != i:
                    moves.codes[i, j] = moves.codes[j, i] = 1
        np.fill_diagonal(moves.codes, -1)
    geometry: dict[tuple[int, int], str] = {}
    rotation: list[str] = []
    if opt.infer_rotation:
        for c in model.contacts:
            i, j = c.i, c.j
            if moves[i, j] is not None:
                continue
            axis = cylindrical_axis(c.normals, opt.tolerances)
            if axis is not None:
                why = f"geometry: cylindrical contact about {_axis_label(axis)} (infer_rotation)"
                moves[i, j] = moves[j, i] = True
                geometry[i, j] = geometry[j, i] = why
                rotation.append(f"assumed {names[i]} and {names[j]} turn relative to each other: {why[10:]}")
    base = None
    if model.base_part is not None and model.base_part in names:
        base = names.index(model.base_part)
    facts = PairFacts(
        names=list(names), contact=contact, same_material=same, moves=moves,
        kinds=[p.kind for p in model.parts], base=base, motion_source=MotionSource(moves.codes, geometry),
        tables_of=(opt.infer_rotation, opt.tolerances),
        notes={"no_liaison": model.liaison is None, "unknown_material": [names[i] for i in range(n) if mats[i] is None],
               "bad_names": bad_names, "rotation": rotation},
    )
    facts.assumptions = _assumptions(facts, opt)
    return facts


def _assumptions(facts: PairFacts, opt: DfaOptions) -> list[str]:
    """What the facts assume under ``opt`` (case 2 adds the unknown materials and motions)."""
    notes, names = facts.notes, facts.names
    out: list[str] = []
    if notes.get("no_liaison"):
        out.append("the model has no liaison matrix: no two parts count as touching")
    unknown_mat = notes.get("unknown_material", [])
    if unknown_mat and opt.case == 2:
        verb = "forbids" if opt.unknown_material == "block" else "permits"
        out.append(f"material unknown for {', '.join(unknown_mat)}: an unknown material {verb} a case 2 merge")
    out.extend(notes.get("bad_names", []))
    out.extend(notes.get("rotation", []))
    if opt.case == 2:
        ci, cj = facts.contact_pairs()  # the touching pairs (i < j): a loop over all pairs took seconds
        unknown = _tri_codes(facts.moves, ci, cj) < 0
        pairs = list(zip(ci[unknown].tolist(), cj[unknown].tolist(), strict=True))
        if pairs:
            verb = "forbids" if opt.unknown_motion == "block" else "permits"
            listed = ", ".join(f"{names[i]}/{names[j]}" for i, j in pairs)
            out.append(f"relative motion unknown for touching pair(s) {listed}: unknown motion {verb} a case 2 merge")
    return out


def _tri_codes(a: TriState | np.ndarray, i: np.ndarray | int, j: np.ndarray | int) -> np.ndarray:
    """The int8 codes (1 / 0 / -1) of a tri-state table at pairs (i, j)."""
    if isinstance(a, TriState):
        return a.codes[i, j]
    vals = np.atleast_1d(np.asarray(a, dtype=object)[i, j])  # facts made by hand: object arrays
    return np.array([-1 if x is None else int(bool(x)) for x in vals], dtype=np.int8)


def part_link(
    facts: PairFacts, i: int, j: int, options: DfaOptions, require_contact: bool = True
) -> tuple[bool, list[str]]:
    """Whether parts i and j may form one part, direction aside; the reasons against it."""
    nm = facts.names
    reasons: list[str] = []
    ok = True
    for k in (i, j):
        if facts.base is not None and k == facts.base:
            ok = False
            reasons.append(f"{nm[k]} is the base part (it has no insertion to save)")
        if facts.kinds[k] == "fastener" and not options.merge_fasteners:
            ok = False
            reasons.append(f"{nm[k]} is a fastener: it exists to be separate (merge_fasteners to allow)")
    if require_contact and not facts.contact[i, j]:
        ok = False
        reasons.append(f"{nm[i]} and {nm[j]} do not touch")
    if options.case == 2:
        sm = facts.same_material[i, j]
        if sm is False:
            ok = False
            reasons.append(f"{nm[i]} and {nm[j]} are of different materials")
        elif sm is None:
            if options.unknown_material == "block":
                ok = False
            reasons.append(f"material of {nm[i]} or {nm[j]} unknown ({options.unknown_material}ed)")
        mv = facts.moves[i, j]
        if mv is True:
            ok = False
            src = facts.motion_source.get((i, j), "sidecar")
            reasons.append(f"{nm[i]} moves relative to {nm[j]} ({src})")
        elif mv is None:
            if options.unknown_motion == "block":
                ok = False
            reasons.append(f"motion of {nm[i]} relative to {nm[j]} unknown ({options.unknown_motion}ed)")
    return ok, reasons


def link_ok(facts: PairFacts, options: DfaOptions, require_contact: bool = True) -> np.ndarray:
    """(n, n) bool: :func:`part_link`'s verdict for every pair at once (its reasons aside; the
    diagonal False), in numpy: pair by pair it took minutes at 8,000 parts."""
    n = facts.n
    excl = np.array([(facts.base is not None and k == facts.base)
                     or (facts.kinds[k] == "fastener" and not options.merge_fasteners) for k in range(n)], dtype=bool)
    ok = ~excl[:, None] & ~excl[None, :]
    if require_contact:
        ok &= np.asarray(facts.contact, dtype=bool)
    if options.case == 2:
        def as_tri(a: TriState | np.ndarray) -> np.ndarray:
            if isinstance(a, TriState):
                return a.codes
            # facts made by hand: from the object arrays
            return np.frompyfunc(lambda x: -1 if x is None else int(bool(x)), 1, 1)(a).astype(np.int8)

        sm, mv = as_tri(facts.same_material), as_tri(facts.moves)
        ok &= sm != 0
        if options.unknown_material == "block":
            ok &= sm != -1
        ok &= mv != 1
        if options.unknown_motion == "block":
            ok &= mv != -1
    np.fill_diagonal(ok, False)
    return ok


def link_matrix(facts: PairFacts, options: DfaOptions, compat: np.ndarray | None = None) -> np.ndarray:
    """(n, n) bool: pairs that may merge when they go in along one direction.

    compat : :func:`link_ok` of these facts and options without the contact test, when the
        caller has it already: the link is then that and contact (one (n, n) pass fewer).
    """
    ok = link_ok(facts, options) if compat is None else compat & np.asarray(facts.contact, dtype=bool)
    up = np.triu(ok, 1)  # part_link(i, j) for i < j, mirrored
    return up | up.T


class SparseLink:
    """The link matrix of :func:`link_matrix` kept as each part's linked neighbours: ``l[i, j]``
    reads one cell, :meth:`neighbours` a row (ascending). The link is sparse in contact (a
    part touches a few others); the (n, n) matrix took 0.5 s a case at 8,000 parts."""

    __slots__ = ("n", "rows", "_sorted")

    def __init__(self, n: int, i: np.ndarray, j: np.ndarray) -> None:
        self.n = n
        rows: dict[int, set[int]] = {}
        for a, b in zip(i.tolist(), j.tolist(), strict=True):
            rows.setdefault(a, set()).add(b)
            rows.setdefault(b, set()).add(a)
        self.rows = rows
        self._sorted: dict[int, list[int]] = {}

    def __getitem__(self, ij: tuple[int, int]) -> bool:
        r = self.rows.get(ij[0])
        return r is not None and ij[1] in r

    def neighbours(self, i: int) -> list[int]:
        got = self._sorted.get(i)
        if got is None:
            got = self._sorted[i] = sorted(self.rows.get(i, ()))
        return got

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n, self.n)

    def toarray(self) -> np.ndarray:
        out = np.zeros((self.n, self.n), dtype=bool)
        for a, r in self.rows.items():
            out[a, list(r)] = True
        return out


class PairCompat:
    """:func:`link_ok` without the contact test, one cell at a time (``c[i, j]``): the pairs that
    may share a merged part, which the chains grouping asks of each member; no (n, n) pass."""

    __slots__ = ("excl", "facts", "options")

    def __init__(self, facts: PairFacts, options: DfaOptions) -> None:
        self.facts, self.options = facts, options
        self.excl = _excluded(facts, options)

    def __getitem__(self, ij: tuple[int, int]) -> bool:
        i, j = int(ij[0]), int(ij[1])
        if i == j or self.excl[i] or self.excl[j]:
            return False
        if self.options.case == 2:
            return bool(_case2_ok(self.facts, self.options, i, j)[0])
        return True


def _excluded(facts: PairFacts, options: DfaOptions) -> np.ndarray:
    """Parts that merge with nothing: the base, and fasteners unless ``merge_fasteners``."""
    return np.array([(facts.base is not None and k == facts.base)
                     or (facts.kinds[k] == "fastener" and not options.merge_fasteners) for k in range(facts.n)],
                    dtype=bool)


def _case2_ok(facts: PairFacts, options: DfaOptions, i, j) -> np.ndarray:
    """Case 2's material and motion tests at pairs (i, j), as :func:`link_ok` makes them."""
    sm, mv = _tri_codes(facts.same_material, i, j), _tri_codes(facts.moves, i, j)
    ok = (np.atleast_1d(sm) != 0) & (np.atleast_1d(mv) != 1)
    if options.unknown_material == "block":
        ok &= np.atleast_1d(sm) != -1
    if options.unknown_motion == "block":
        ok &= np.atleast_1d(mv) != -1
    return ok


def merge_links(facts: PairFacts, options: DfaOptions) -> tuple[SparseLink, PairCompat]:
    """The link (:func:`link_matrix`'s cells, as a :class:`SparseLink`) and the compatibility
    (:func:`link_ok` without contact, as a :class:`PairCompat`) of ``facts`` under ``options``,
    tested over the touching pairs only (:meth:`PairFacts.contact_pairs`, computed once per
    facts and shared by the cases)."""
    ci, cj = facts.contact_pairs()
    excl = _excluded(facts, options)
    ok = ~excl[ci] & ~excl[cj]
    if options.case == 2 and len(ci):
        ok &= _case2_ok(facts, options, ci, cj)
    return SparseLink(facts.n, ci[ok], cj[ok]), PairCompat(facts, options)


def link_for(model: Model, options: DfaOptions | None = None) -> np.ndarray:
    """(n, n) bool: which part pairs may merge when they go in along one direction."""
    opt = options or DfaOptions()
    return link_matrix(pair_facts(model, opt), opt)
