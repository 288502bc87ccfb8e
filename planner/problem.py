"""The planning problem: a feasibility oracle over placed sets, built from a model file.

Placed sets are Python ints used as bitsets (bit ``i`` set = part ``i`` placed),
so any number of parts works and set tests are single integer operations.

Insertion of part ``i`` along direction ``a`` into the placed set ``S`` is
feasible when (DESIGN.md, seed 002 section 3.1: assembly is disassembly
reversed) no part of ``S`` blocks ``i`` translating along the opposite
direction, ``blocks[opp(a), i, j]`` false for every ``j`` in ``S``, and,
depending on :class:`ProblemOptions`:

- precedence (seed 000 Table 1): every ``j`` with ``precedence[i, j]`` is in ``S``,
  and at least one part of each of ``i``'s OR groups (``model.or_precedence``);
- the part's allowed directions (``model.part_directions``; seed 000's last row);
- liaison (seed 001 s. 2.1): ``i`` touches some part of ``S``;
- stability (seed 001 s. 2.3, seed 002 eq. 9): some part of ``S`` supports ``i``
  (``support[i, j] >= 1`` or ``stability[i, j] >= 1``);
- tool access (seed 001 s. 2.4): no part of ``S`` lies in the tool volume needed
  to fasten ``i`` (any triple ``(i, j, k)`` of ``model.tool_access`` with ``k`` in ``S``);
- robotic resources (seed 002 s. 2.2): the grasp resource of ``i`` travels with
  ``i`` and must not be blocked by ``S``; the auxiliary resource of a placed
  part ``p`` stays until every part in liaison with ``p`` is placed, and
  meanwhile obstructs the parts it lists in ``Resource.obstructs``.

The first part (``S`` empty) needs none of liaison, stability or blocking; when
a base part is set only it may go first.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import OptionError, PlanningError
from ..model import Model
from .merging import CASES, MergeLinks, MergeRule

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ProblemOptions:
    """Which predicates the feasibility oracle applies (geometry always applies).

    require_liaison, require_stability, require_fastener_order : True, False, or
        None for "by the model": on for a model extracted from geometry
        (``provenance.extractor`` set) unless its sidecar's ``predicates`` list
        leaves it out, off for one typed in from a paper, which keeps its
        paper's predicates. For a model from geometry, stability means
        support under gravity (see :func:`physical_masks`); for a typed-in one,
        seed 001/002's support or stability matrix.
    """

    require_liaison: bool | None = None
    require_stability: bool | None = None
    require_tool_access: bool = False
    use_precedence: bool = True
    use_resources: bool = True
    base: str | None = None  # overrides model.base_part; "" means "no base part"
    require_fastener_order: bool | None = None

    def resolved(self, model: Model) -> ProblemOptions:
        """These options with every None decided for ``model``."""
        geo = from_geometry(model)
        listed = (model.extra or {}).get("predicates")  # the sidecar's (a paper's) list

        def pick(v: bool | None, name: str) -> bool:
            if v is not None:
                return bool(v)
            return geo and (listed is None or name in listed)

        return replace(
            self,
            require_liaison=pick(self.require_liaison, "liaison"),
            require_stability=pick(self.require_stability, "stability"),
            require_fastener_order=pick(self.require_fastener_order, "fastener_order") and bool(model.fastens),
        )


@dataclass
class Gravity:
    """Support under gravity of several placed parts together (a beam on two posts).

    alone : [i] mask of parts that carry i alone (stability grade >= 1, or a sidecar link)
    below : [i] mask of parts whose contact pushes i upwards (``support == 1``)
    footprints : i -> j -> (xmin, ymin, xmax, ymax) where j pushes i up, seen from above
    com_xy : [i] i's centre of mass, seen from above (None: unknown)

    i is carried by a placed set S when some part of S carries it alone, or the
    footprints of the parts of S below it together span its centre of mass
    (inside their convex hull, seen from above).
    """

    alone: list[int]
    below: list[int]
    footprints: dict[int, dict[int, tuple[float, float, float, float]]]
    com_xy: list[tuple[float, float] | None]
    _memo: dict[tuple[int, int], bool] = field(default_factory=dict, repr=False)

    @classmethod
    def from_model(cls, model: Model) -> Gravity:
        n = model.n
        kinds = [p.kind for p in model.parts]
        sup = np.zeros((n, n), dtype=int) if model.support is None else np.asarray(model.support, dtype=int)
        stab = np.zeros((n, n), dtype=int) if model.stability is None else np.asarray(model.stability, dtype=int)
        fast = np.array([k == "fastener" for k in kinds])
        special = fast[:, None] | fast[None, :]
        alone = ((stab >= 1) & ~special) | ((sup == 2) & ~special)
        below = (sup == 1) & ~special
        np.fill_diagonal(alone, False)
        np.fill_diagonal(below, False)
        fps: dict[int, dict[int, tuple[float, float, float, float]]] = {}
        index = {nm: k for k, nm in enumerate(model.names)}
        for key, rect in ((model.extra or {}).get("support_footprints") or {}).items():
            a, _, b = str(key).partition("|")
            if a in index and b in index and len(rect) == 4:
                fps.setdefault(index[a], {})[index[b]] = tuple(float(x) for x in rect)  # type: ignore[assignment]
        com = [None if p.centroid_m is None else (float(p.centroid_m[0]), float(p.centroid_m[1])) for p in model.parts]

        def masks(m: np.ndarray) -> list[int]:
            return [sum(1 << int(j) for j in np.flatnonzero(r)) for r in m]

        return cls(masks(alone), masks(below), fps, com)

    def carried(self, placed: int, i: int) -> bool:
        """Whether the placed parts ``placed`` (a mask) hold part i up."""
        if self.alone[i] & placed:
            return True
        under = self.below[i] & placed
        if not under:
            return False
        key = (i, under)
        got = self._memo.get(key)
        if got is None:
            got = self._memo[key] = self._spans(i, bits(under))
        return got

    def _spans(self, i: int, under: list[int]) -> bool:
        com = self.com_xy[i]
        fp = self.footprints.get(i, {})
        if com is None or any(j not in fp for j in under):
            return True  # no footprint recorded (an older model): a part below it will do
        rects = [fp[j] for j in under]
        size = max(max(r[2] - r[0], r[3] - r[1]) for r in rects)
        eps = max(1e-3 * size, 1e-9)
        x, y = com
        if any(r[0] - eps <= x <= r[2] + eps and r[1] - eps <= y <= r[3] + eps for r in rects):
            return True
        pts = sorted({(r[a], r[b]) for r in rects for a in (0, 2) for b in (1, 3)})
        return _in_hull(pts, (x, y), eps)


def _in_hull(pts: list[tuple[float, float]], q: tuple[float, float], eps: float) -> bool:
    """Whether q lies in the convex hull of pts (within eps), by the monotone chain."""
    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    if len(hull) < 3:  # collinear footprints: q on the segment, within eps
        a, b = np.array(pts[0]), np.array(pts[-1])
        d = b - a
        t = float(np.clip(np.dot(np.array(q) - a, d) / max(float(d @ d), 1e-30), 0.0, 1.0))
        return float(np.linalg.norm(a + t * d - np.array(q))) <= eps
    for k in range(len(hull)):
        a, b = hull[k], hull[(k + 1) % len(hull)]
        edge = float(np.hypot(b[0] - a[0], b[1] - a[1]))
        if cross(a, b, q) < -eps * edge:
            return False
    return True


def from_geometry(model: Model) -> bool:
    """Whether ``model`` was extracted from geometry (not typed in from a paper)."""
    return bool((model.provenance or {}).get("extractor"))


UNCARRIED = "nothing in the CAD can carry it (no part below it, no fastener holds it): assumed held in place"


def physical_masks(model: Model) -> tuple[list[int], list[str], list[int]]:
    """Per part, the mask of parts that hold it up under gravity, and why a part needs none.

    For part i (a model from geometry):

    - a fastener needs none here: it follows the parts it fastens (``fastens``)
      and is held by them or by its thread (reason "fastener");
    - a part held by a fastener (it is in some ``fastens`` list) needs none: the
      fastener goes in after it and holds it (reason "held by <fastener>");
    - a part resting on the work table (its bottom at the assembly's lowest
      level, within the contact tolerance) needs none (reason "on the table");
    - otherwise some placed part j must carry it: ``support[i, j] == 1`` (a
      contact of j pushes i upwards) or a stability grade ``stability[i, j] >= 1``,
      not counting special links with fasteners; a link the sidecar names
      (``support == 2`` between functional parts) holds it too;
    - a part no part at all could carry (``UNCARRIED``: its fasteners or joint
      left out of the CAD, or held sideways) is assumed held, and said so,
      rather than making every order infeasible.

    Returns (masks, reasons, carriers): a part that needs no support gets the mask
    of every part (any placed part will do) and a reason, the others ""; carriers
    are the parts that carry each part, whatever else holds it.
    """
    n = model.n
    full = (1 << n) - 1
    kinds = [p.kind for p in model.parts]
    sup = np.zeros((n, n), dtype=int) if model.support is None else np.asarray(model.support, dtype=int)
    stab = np.zeros((n, n), dtype=int) if model.stability is None else np.asarray(model.stability, dtype=int)
    fast = np.array([k == "fastener" for k in kinds])
    special = fast[:, None] | fast[None, :]
    carries = (sup == 1) | ((stab >= 1) & ~special) | ((sup == 2) & ~special)
    np.fill_diagonal(carries, False)
    held: dict[int, str] = {}
    for f, joined in (model.fastens or {}).items():
        for j in joined:
            held.setdefault(model.index(j), f)
    lows = [p.bounds_m[0][2] for p in model.parts if p.bounds_m is not None]
    floor = min(lows) if lows else None
    tol = float((model.provenance or {}).get("contact_tol_m") or 0.0)
    masks: list[int] = []
    reasons: list[str] = []
    carriers: list[int] = []
    for i in range(n):
        b = model.parts[i].bounds_m
        if fast[i]:
            why = "fastener"
        elif i in held:
            why = f"held by {held[i]}"
        elif floor is not None and b is not None and b[0][2] <= floor + max(tol, 1e-9):
            why = "on the table"
        elif not carries[i].any():
            why = UNCARRIED
        else:
            why = ""
        reasons.append(why)
        carriers.append(sum(1 << int(j) for j in np.flatnonzero(carries[i])))
        masks.append(full if why else carriers[-1])
    return masks, reasons, carriers


@dataclass
class AuxResource:
    """An auxiliary resource while it is in the assembly (seed 002 s. 2.2).

    present once ``part`` is placed and until every part of ``release_mask`` is placed.
    obstructs : per direction index ``a``, bitmask of parts whose insertion along
        ``a`` it blocks (they would translate along ``opp(a)`` to come out)
    """

    name: str
    part: int
    release_mask: int
    obstructs: list[int]


def _consecutive_masks(model: Model, dnames: list[str]) -> dict[tuple[int, int], int]:
    """(previous part, its direction index) -> mask of parts that cannot come right after."""
    out: dict[tuple[int, int], int] = {}
    for i, dname, j in model.consecutive:
        key = (i, dnames.index(dname))
        out[key] = out.get(key, 0) | 1 << j
    return out


def bits(mask: int) -> list[int]:
    """Indices of the set bits of ``mask``, ascending."""
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def successor_masks(pred_mask: list[int]) -> list[int]:
    """Per part ``j``, the parts that need ``j`` before them (``pred_mask`` transposed)."""
    succ = [0] * len(pred_mask)
    for i, m in enumerate(pred_mask):
        for j in bits(m):
            succ[j] |= 1 << i
    return succ


@dataclass
class Problem:
    """Feasibility oracle and per-part data the objectives and planners share.

    n parts, D directions; masks are ints over parts. Build with :meth:`from_model`.

    allowed : per part, the direction indices it may be inserted along
    block_mask : [a][i] mask of parts that block inserting ``i`` along ``a``
    pred_mask : [i] mask of parts that must precede ``i``
    or_mask : [i] masks of ``i``'s OR groups: one part of each must precede ``i``
    liaison_mask : [i] mask of parts in contact with ``i`` (None: no liaison data)
    support_mask : [i] mask of parts that support ``i`` (None: no data)
    support_value : (n, n) int, s_ij of seed 002 eq. 9 (support, else stability, else 0)
    tool_block_mask : [i] mask of parts that obstruct fastening ``i``
    grasp_block : [a][i] mask of parts that block ``i``'s grasp resource inserted along ``a``
    grasp_names : [i] names of ``i``'s grasp resources
    aux : auxiliary resources
    setup_s : (from, to) -> seconds between consecutive tasks (seed 003), may be empty
    task_time_s : (n,) float, the model's task time, else the least fastening time of its tools
    tool_time_s : [i] tool name -> fastening time, for parts timed by their tools
    merge_links : case -> :class:`~.merging.MergeLinks` for the ``levels`` term
        (seed 001 section 4); filled on demand from ``model`` by :meth:`merge_rule`,
        or given with :meth:`set_merge_link`
    model : the model the problem was built from (None when built by hand)
    consecutive : (previous part, its direction) -> mask of parts that cannot come right
        after it (the model's consecutive interference; :meth:`follows`)
    """

    n: int
    names: list[str]
    direction_names: list[str]
    base: int | None
    tool_candidates: list[list[str]]
    task_time_s: np.ndarray
    opp: list[int] = field(default_factory=list)
    allowed: list[list[int]] = field(default_factory=list)
    block_mask: list[list[int]] = field(default_factory=list)
    pred_mask: list[int] = field(default_factory=list)
    or_mask: list[list[int]] = field(default_factory=list)
    liaison_mask: list[int] | None = None
    support_mask: list[int] | None = None
    support_value: np.ndarray | None = None
    tool_block_mask: list[int] | None = None
    grasp_block: list[list[int]] | None = None
    grasp_names: list[list[str]] = field(default_factory=list)
    aux: list[AuxResource] = field(default_factory=list)
    setup_s: dict[tuple[int, int], float] = field(default_factory=dict)
    tool_time_s: list[dict[str, float]] = field(default_factory=list)
    options: ProblemOptions = field(default_factory=ProblemOptions)
    name: str = ""
    merge_links: dict[int, MergeLinks] = field(default_factory=dict, repr=False)
    model: Model | None = field(default=None, repr=False, compare=False)
    fasten_mask: list[int] = field(default_factory=list)
    gravity_why: list[str] = field(default_factory=list)
    carrier_mask: list[int] = field(default_factory=list)
    gravity: Gravity | None = field(default=None, repr=False, compare=False)
    sub_bases: list[int] = field(default_factory=list)
    consecutive: dict[tuple[int, int], int] = field(default_factory=dict)
    _merge_rules: dict[tuple[int, str], MergeRule] = field(
        default_factory=dict, repr=False, compare=False
    )
    # :func:`.base.check_feasible`'s answer, once computed ([] until then): ``run`` compares
    # several planners on one problem, and the proof does not change (0.12 s at 8,000 parts)
    _infeasibility: list = field(default_factory=list, init=False, repr=False, compare=False)

    # ------------------------------------------------------------------ build
    @classmethod
    def from_model(cls, model: Model, options: ProblemOptions | None = None) -> Problem:
        """Compile ``model`` into bitmask tables under ``options``.

        Raises PlanningError when an option asks for data the model does not hold,
        or names a base part that does not exist.
        """
        opt = (options or ProblemOptions()).resolved(model)
        n, D = model.n, len(model.directions)
        names = model.names
        dnames = model.direction_names
        opp = [int(x) for x in model.opposite()]

        def masks_of(rows: np.ndarray) -> list[int]:
            return [sum(1 << int(j) for j in np.flatnonzero(r)) for r in rows]

        # base part
        base_name = model.base_part if opt.base is None else (opt.base or None)
        base = None
        if base_name is not None:
            try:
                base = model.index(base_name)
            except KeyError as err:
                raise OptionError(str(err).strip("'\"")) from None

        # directions each part may take
        allowed = [list(range(D)) for _ in range(n)]
        for pname, dl in (model.part_directions or {}).items():
            try:
                i = model.index(pname)
            except KeyError as err:
                raise PlanningError(
                    f"part_directions: {str(err).strip(chr(34) + chr(39))}"
                ) from None
            try:
                allowed[i] = sorted({model.direction_index(x) for x in dl})
            except KeyError as err:
                raise PlanningError(
                    f"part_directions[{pname}]: {str(err).strip(chr(34) + chr(39))}"
                ) from None

        # geometric blocking: inserting i along a is stopped by j when j blocks i along opp(a)
        if model.blocks is not None:
            block_mask = [masks_of(model.blocks[opp[a]]) for a in range(D)]
        else:
            block_mask = [[0] * n for _ in range(D)]

        pred_mask = [0] * n
        if opt.use_precedence and model.precedence is not None:
            pred_mask = masks_of(model.precedence)
        or_mask: list[list[int]] = [[] for _ in range(n)]
        if opt.use_precedence:
            for i, group in model.or_precedence:
                or_mask[i].append(sum(1 << j for j in group))
        # fastener order: a fastener after the parts it fastens or sits on (``model.fastens``)
        fasten_mask = [0] * n
        if opt.require_fastener_order:
            try:
                for f, joined in (model.fastens or {}).items():
                    k = model.index(f)
                    for j in joined:
                        fasten_mask[k] |= 1 << model.index(j)
            except KeyError as err:
                raise PlanningError(f"fastens: {str(err).strip(chr(34) + chr(39))}") from None
            pred_mask = [p | q for p, q in zip(pred_mask, fasten_mask, strict=True)]

        liaison_mask = None
        if model.liaison is not None:
            liaison_mask = masks_of(model.liaison)
        elif opt.require_liaison:
            raise OptionError("require_liaison: the model has no liaison matrix")
        contact_mask = liaison_mask

        sv = None
        if model.support is not None:
            sv = np.asarray(model.support, dtype=int)
        elif model.stability is not None:
            sv = np.asarray(model.stability, dtype=int)
        support_mask = None
        gravity_why: list[str] = [""] * n
        carrier_mask: list[int] = []
        gravity = None
        if sv is not None and from_geometry(model):
            support_mask, gravity_why, carrier_mask = physical_masks(model)
            gravity = Gravity.from_model(model)
        elif sv is not None:
            support_mask = masks_of(sv >= 1)
        elif opt.require_stability:
            raise OptionError(
                "require_stability: the model has neither a support nor a stability matrix"
            )
        # a group of parts touching nothing of the rest starts its own subassembly at its base
        sub_bases: list[int] = []
        for sub in (model.extra or {}).get("subassemblies") or []:
            if isinstance(sub, dict) and sub.get("base") in names and sub["base"] != base_name:
                sub_bases.append(model.index(sub["base"]))

        tool_block = None
        if opt.require_tool_access:
            tool_block = [0] * n
            for t in model.tool_access:
                tool_block[t.fastener] |= 1 << t.obstructs

        for r in model.resources:
            if not 0 <= r.part < n:
                raise PlanningError(
                    f"resource {r.name!r}: part index {r.part} out of range 0..{n - 1}"
                )
        # tools and grippers: tooling's choices, else seed 002's grasp resources
        grasp_names: list[list[str]] = [[] for _ in range(n)]
        for r in model.resources:
            if r.kind == "grasp":
                grasp_names[r.part].append(r.name)
        tool_candidates: list[list[str]] = []
        for i, nm in enumerate(names):
            choices = (model.tools or {}).get(nm)
            if choices:
                tool_candidates.append(list(dict.fromkeys(c.name for c in choices)))
            else:
                tool_candidates.append(list(grasp_names[i]))

        # a part's time: the model's task time, else the chosen tool's fastening time
        task = np.zeros(n, dtype=float)
        tool_time: list[dict[str, float]] = [{} for _ in range(n)]
        try:
            for nm, t in (model.task_times_s or {}).items():
                task[model.index(nm)] = float(t)
            setup: dict[tuple[int, int], float] = {}
            for row in model.extra.get("setup_times_s") or []:
                a_, b_, s_ = row
                setup[(model.index(a_), model.index(b_))] = float(s_)
        except (KeyError, ValueError, TypeError) as err:
            raise PlanningError(
                f"task or setup times: {str(err).strip(chr(34) + chr(39))}"
            ) from None
        for i, nm in enumerate(names):
            if (model.task_times_s or {}).get(nm) is None and model.tools and model.tools.get(nm):
                times = {c.name: float(c.time_s) for c in model.tools[nm] if c.time_s is not None}
                if times:
                    tool_time[i] = times
                    task[i] = min(times.values())  # the least; tool_time_s has each tool's

        grasp_block = None
        aux: list[AuxResource] = []
        if opt.use_resources and model.resources:
            grasp_block = [[0] * n for _ in range(D)]
            for r in model.resources:
                obstr = [0] * D
                for dname, parts in r.obstructs.items():
                    d = model.direction_index(dname)
                    # r obstructs p translating along d: inserting p along opp(d) is stopped
                    for p in parts:
                        obstr[opp[d]] |= 1 << int(p)
                if r.kind == "grasp":
                    for dname, parts in r.blocked_by.items():
                        d = model.direction_index(dname)
                        for p in parts:
                            grasp_block[opp[d]][r.part] |= 1 << int(p)
                elif r.kind == "auxiliary":
                    if contact_mask is not None:
                        rel = contact_mask[r.part] & ~(1 << r.part)
                    else:  # nothing says when it may leave: it stays to the end
                        rel = ((1 << n) - 1) & ~(1 << r.part)
                    aux.append(AuxResource(r.name, r.part, rel, obstr))
                else:
                    raise PlanningError(
                        f"resource {r.name!r}: kind {r.kind!r} is not 'grasp' or 'auxiliary'"
                    )

        full = (1 << n) - 1
        for k in sub_bases:  # any placed part will do: it starts a new subassembly
            if liaison_mask is not None:
                liaison_mask = [full if i == k else m for i, m in enumerate(liaison_mask)]
            if support_mask is not None:
                support_mask = [full if i == k else m for i, m in enumerate(support_mask)]
                gravity_why[k] = "base of a subassembly"

        return cls(
            n=n,
            names=names,
            direction_names=dnames,
            base=base,
            tool_candidates=tool_candidates,
            task_time_s=task,
            tool_time_s=tool_time,
            opp=opp,
            allowed=allowed,
            block_mask=block_mask,
            pred_mask=pred_mask,
            or_mask=or_mask,
            liaison_mask=liaison_mask,
            support_mask=support_mask,
            support_value=sv if sv is not None else np.zeros((n, n), dtype=int),
            tool_block_mask=tool_block,
            grasp_block=grasp_block,
            grasp_names=grasp_names,
            aux=aux,
            setup_s=setup,
            options=opt,
            name=model.name,
            model=model,
            fasten_mask=fasten_mask,
            gravity_why=gravity_why,
            carrier_mask=carrier_mask,
            gravity=gravity,
            sub_bases=sub_bases,
            consecutive=_consecutive_masks(model, dnames),
        )

    def follows(self, prev: int, prev_dir: int, part: int) -> bool:
        """Whether ``part`` may come right after ``prev`` inserted along ``prev_dir`` (the
        model's consecutive interference; True before the first step and without the rule)."""
        if not self.consecutive or prev < 0 or prev_dir < 0:
            return True
        return not self.consecutive.get((prev, prev_dir), 0) >> part & 1

    def step_time(self, part: int, tool: str | None) -> float:
        """Seconds to place ``part`` with ``tool`` (task time, or that tool's fastening time)."""
        if self.tool_time_s and tool is not None:
            t = self.tool_time_s[part].get(tool)
            if t is not None:
                return t
        return float(self.task_time_s[part])

    # ------------------------------------------------------------ merging
    def set_merge_link(
        self, link: np.ndarray, compat: np.ndarray | None = None, case: int | None = None
    ) -> None:
        """Give the ``levels`` term its merge matrices instead of asking the DFA stage.

        link : (n, n) bool, pairs that may merge when placed one after the other
            along one direction; compat : (n, n) bool or None, pairs that may
            share a merged part (chains; None: no condition beyond ``link``);
            case : 1 or 2, or None for both.
        """
        links = MergeLinks.given(self.n, link, compat)
        for c in CASES if case is None else (int(case),):
            if c not in CASES:
                raise PlanningError(f"unknown DFA case {c!r}; valid cases: 1, 2")
            self.merge_links[c] = links
        self._merge_rules.clear()

    def merge_rule(self, case: int = 1, grouping: str = "pairs") -> MergeRule:
        """The merge rule of the ``levels`` term (seed 001 section 4) for ``case`` and ``grouping``.

        Matrices given with :meth:`set_merge_link`, else computed once from the
        model by :func:`asmplan.merge_rule.link_for` (contact and one direction; case 2
        also one material and no relative motion, from the sidecar).
        """
        rule = self._merge_rules.get((case, grouping))
        if rule is not None:
            return rule
        if case not in CASES:
            raise PlanningError(f"unknown DFA case {case!r}; valid cases: 1, 2")
        links = self.merge_links.get(case)
        if links is None:
            if self.model is None:
                raise PlanningError(
                    "the levels term needs merge links: build the problem with Problem.from_model"
                    " or give them with Problem.set_merge_link"
                )
            links = self.merge_links[case] = MergeLinks.from_model(self.model, case)
        rule = self._merge_rules[(case, grouping)] = MergeRule(links, grouping, case)
        return rule

    # ------------------------------------------------------------ predicates
    @property
    def full(self) -> int:
        return (1 << self.n) - 1

    def aux_present(self, placed: int) -> list[AuxResource]:
        """Auxiliary resources in the assembly once ``placed`` is placed."""
        return [r for r in self.aux if placed >> r.part & 1 and (r.release_mask & ~placed)]

    def can_start(self, part: int) -> bool:
        """Whether ``part`` may be the first part placed.

        With a base part only the base may; a base part that has predecessors
        (AND, or an OR group) can never go first, so the problem has no feasible
        sequence (the diagnosis says so) rather than a plan that ignores its precedence.
        """
        if self.base is not None and part != self.base:
            return False
        return self.pred_mask[part] == 0 and not (self.or_mask and self.or_mask[part])

    def related_mask(self, i: int) -> int:
        """Parts whose presence may change whether ``i`` can go in: its predecessors, OR groups,
        contacts, supports, tool-access obstacles and blockers (grasp resources included)."""
        m = self.pred_mask[i]
        for g in self.or_mask[i] if self.or_mask else []:
            m |= g
        if self.liaison_mask is not None:
            m |= self.liaison_mask[i]
        if self.support_mask is not None:
            m |= self.support_mask[i]
        if self.tool_block_mask is not None:
            m |= self.tool_block_mask[i]
        for a in range(len(self.block_mask)):
            m |= self.block_mask[a][i]
            if self.grasp_block is not None:
                m |= self.grasp_block[a][i]
        return m

    def _part_ok(self, placed: int, part: int) -> bool:
        """The direction-independent predicates for adding ``part`` to non-empty ``placed``."""
        if self.pred_mask[part] & ~placed:
            return False
        if self.or_mask and any(not g & placed for g in self.or_mask[part]):
            return False
        o = self.options
        if (
            o.require_liaison
            and self.liaison_mask is not None
            and not (self.liaison_mask[part] & placed)
        ):
            return False
        if (
            o.require_stability
            and self.support_mask is not None
            and not (self.support_mask[part] & placed)
        ):
            return False
        if o.require_stability and self.gravity is not None and not self._carried(placed, part):
            return False
        if self.tool_block_mask is not None and self.tool_block_mask[part] & placed:
            return False
        return True

    def _carried(self, placed: int, part: int) -> bool:
        """Support under gravity beyond the mask test: the placed parts below ``part`` together
        carry its centre of mass (parts that need no support pass)."""
        if self.gravity is None or (self.gravity_why and self.gravity_why[part]):
            return True
        return self.gravity.carried(placed, part)

    def _dir_ok(self, placed: int, part: int, a: int, aux: list[AuxResource]) -> bool:
        if self.block_mask[a][part] & placed:
            return False
        if self.grasp_block is not None and self.grasp_block[a][part] & placed:
            return False
        for r in aux:
            if r.obstructs[a] >> part & 1:
                return False
        return True

    def feasible_directions(self, placed: int, part: int) -> list[int]:
        """Direction indices along which ``part`` can be inserted into ``placed`` (a bitmask)."""
        if placed >> part & 1:
            return []
        if placed == 0:
            return list(self.allowed[part]) if self.can_start(part) else []
        if not self._part_ok(placed, part):
            return []
        aux = self.aux_present(placed) if self.aux else []
        return [a for a in self.allowed[part] if self._dir_ok(placed, part, a, aux)]

    def feasible_moves(self, placed: int) -> list[tuple[int, list[int]]]:
        """``(part, directions)`` for every unplaced part that can go next."""
        out = []
        if placed == 0:
            for i in range(self.n):
                if self.can_start(i) and self.allowed[i]:
                    out.append((i, list(self.allowed[i])))
            return out
        aux = self.aux_present(placed) if self.aux else []
        rest = self.full & ~placed
        while rest:
            low = rest & -rest
            i = low.bit_length() - 1
            rest ^= low
            if not self._part_ok(placed, i):
                continue
            dirs = [a for a in self.allowed[i] if self._dir_ok(placed, i, a, aux)]
            if dirs:
                out.append((i, dirs))
        return out

    def check_sequence(self, sequence: Sequence[int]) -> list[int]:
        """The sequence as a list of ints, or PlanningError when it is not a permutation of the parts."""
        seq = [int(x) for x in sequence]
        if sorted(seq) != list(range(self.n)):
            raise PlanningError(
                f"a sequence must list each of the {self.n} parts once (0-based indices); got {seq}"
            )
        return seq

    def first_infeasible(self, sequence: Sequence[int]) -> int | None:
        """Position of the first step that cannot be done, or None when all can."""
        placed = 0
        for k, i in enumerate(self.check_sequence(sequence)):
            if not self.feasible_directions(placed, i):
                return k
            placed |= 1 << i
        return None

    def is_feasible(self, sequence: Sequence[int]) -> bool:
        """Whether every step of ``sequence`` (part indices) can be done in order."""
        return self.first_infeasible(sequence) is None

    # ---------------------------------------------------------- explanation
    def blockers(self, placed: int, part: int, a: int) -> list[str]:
        """Names of what stops inserting ``part`` along direction ``a`` into ``placed``."""
        out = [self.names[j] for j in bits(self.block_mask[a][part] & placed)]
        if self.grasp_block is not None:
            out += [
                f"{self.names[j]} (blocks the gripper)"
                for j in bits(self.grasp_block[a][part] & placed)
            ]
        for r in self.aux_present(placed):
            if r.obstructs[a] >> part & 1:
                out.append(f"{r.name} (auxiliary resource of {self.names[r.part]})")
        return out

    def held_how(self, placed: int, part: int) -> str:
        """How ``part`` stays put once added to ``placed`` under the physical predicates
        (empty for a model typed in from a paper, or with stability off)."""
        if not self.gravity_why or not self.options.require_stability:
            return ""
        nm = self.names
        if placed == 0:
            return "support: the first part, on the work table or fixture"
        why = self.gravity_why[part]
        under = bits(self.carrier_mask[part] & placed) if self.carrier_mask else []
        if under and why != "fastener":
            return "support: rests on " + ", ".join(nm[j] for j in under)
        if why == "fastener":
            after = bits(self.fasten_mask[part]) if self.fasten_mask else []
            return "support: a fastener" + (", after " + ", ".join(nm[j] for j in after) if after else "")
        if why.startswith("held by "):
            return f"support: {why} (placed after it)"
        return f"support: {why}" if why else ""

    def why_not(self, placed: int, part: int) -> list[str]:
        """Human-readable reasons why ``part`` cannot be added to ``placed`` (empty when it can)."""
        nm = self.names
        if placed >> part & 1:
            return [f"{nm[part]} is already placed"]
        if placed == 0:
            if self.can_start(part):
                return []
            if self.base is not None and part != self.base:
                return [f"the base part {nm[self.base]} goes first"]
            before = ", ".join(nm[j] for j in bits(self.pred_mask[part]))
            ors = ["one of " + ", ".join(nm[j] for j in bits(g)) for g in (self.or_mask[part] if self.or_mask else [])]
            before = "; ".join(x for x in [before, *ors] if x)
            if self.base == part:
                return [f"it is the base part, which goes first, but precedence says it must follow {before}"]
            return ["must follow " + before]
        out = []
        fasten = self.fasten_mask[part] if self.fasten_mask else 0
        missing = self.pred_mask[part] & ~placed & ~fasten
        if missing:
            out.append("precedence: needs " + ", ".join(nm[j] for j in bits(missing)) + " first")
        for g in self.or_mask[part] if self.or_mask else []:
            if not g & placed:
                out.append("precedence: needs one of " + ", ".join(nm[j] for j in bits(g)) + " first")
        if fasten & ~placed:
            out.append("fastener order: needs " + ", ".join(nm[j] for j in bits(fasten & ~placed))
                       + " first (the parts it fastens or sits on)")
        o = self.options
        if (
            o.require_liaison
            and self.liaison_mask is not None
            and not (self.liaison_mask[part] & placed)
        ):
            out.append("liaison: touches no placed part")
        if (
            o.require_stability
            and self.support_mask is not None
            and not (self.support_mask[part] & placed)
        ):
            out.append("stability: no placed part supports it"
                       + (" under gravity (nothing placed below it, no fastener holds it)"
                          if self.gravity_why else ""))
        elif o.require_stability and not self._carried(placed, part):
            out.append("stability: the placed parts below it do not carry its centre of mass (it would tip)")
        if self.tool_block_mask is not None and self.tool_block_mask[part] & placed:
            out.append(
                "tool access: "
                + ", ".join(nm[j] for j in bits(self.tool_block_mask[part] & placed))
                + " in the tool's way"
            )
        for a in self.allowed[part]:
            b = self.blockers(placed, part, a)
            if b:
                out.append(f"along {self.direction_names[a]}: blocked by " + ", ".join(b))
        return out
