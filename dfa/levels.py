"""Assembly levels of a sequence after merging parts (seed 001 section 4, Fig. 3; Tables 3-4).

A sequence of n parts has n - 1 levels (insertions after the base). Two
consecutive parts that may merge (:func:`asmplan.merge_rule.part_link`) and go
in along the same direction become one part: one level fewer. Seed 001's
tables merge disjoint pairs, (2-3) and (4-5), never a chain 2-3-4-5 though 3-4
touch and share a direction; ``grouping="pairs"`` reproduces that and is the
default, ``grouping="chains"`` lets a group grow.

For pairs the grouping of a fixed sequence and directions is a maximum
matching on a path, which greedy left-to-right finds; directions are chosen,
where the model leaves a choice, to merge most and then to change direction
least. :func:`fewest_levels` searches every feasible sequence (exact dynamic
programme over placed sets, beam search past a state budget).

Pure functions for a planner objective: :func:`link_for` gives the (n, n)
mergeable matrix and :func:`levels_step_cost` the cost of one step given the
previous one (exact for chains; for pairs the planner also needs whether the
previous part was already paired, which :func:`fewest_levels` tracks).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import PlanningError
from ..merge_rule import DfaOptions, PairFacts, merge_links, pair_facts, part_link
from ..model import Model, parse_direction

NONE = -1  # no direction / no part


@dataclass
class MergeDecision:
    """Two consecutive parts of the sequence, merged or not, and why."""

    first: str
    second: str
    merged: bool
    reasons: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"first": self.first, "second": self.second, "merged": self.merged, "reasons": self.reasons}


@dataclass
class LevelReduction:
    """A sequence, its merged groups and its level count (seed 001 Tables 3-4).

    groups : the sequence cut into groups, in order (singletons included); the
        base part is its own first group
    links : one decision per consecutive pair after the base
    levels_before : n - 1; levels : levels_before minus the merges
    labels : display label per part name (the seed number where parts carry one)
    """

    sequence: list[str]
    directions: list[str | None]
    groups: list[list[str]]
    links: list[MergeDecision]
    levels: int
    levels_before: int
    direction_changes: int
    feasible: bool
    options: DfaOptions
    assumptions: list[str] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)
    infeasible_at: int | None = None

    @property
    def merges(self) -> list[MergeDecision]:
        return [m for m in self.links if m.merged]

    @property
    def rejected(self) -> list[MergeDecision]:
        return [m for m in self.links if not m.merged]

    def notation(self) -> str:
        """Seed 001's notation, e.g. ``1-(2-3)-(4-5)-6-7-9-8``."""
        lab = self.labels or {}
        out = []
        for g in self.groups:
            s = "-".join(lab.get(x, x) for x in g)
            out.append(f"({s})" if len(g) > 1 else s)
        return "-".join(out)

    def direction_string(self, numbering: str = "seed001") -> str:
        """Insertion directions after the base, grouped like :meth:`notation` (seed 001 numbers 1..6)."""
        nums = {"+x": "1", "-x": "2", "+y": "3", "-y": "4", "+z": "5", "-z": "6"}
        by_part = dict(zip(self.sequence, self.directions, strict=True))
        out = []
        for g in self.groups[1:]:
            ds = [by_part[x] or "?" for x in g]
            if numbering == "seed001":
                ds = [nums.get(d, d) for d in ds]
            s = "-".join(ds)
            out.append(f"({s})" if len(g) > 1 else s)
        return "-".join(out)

    def to_dict(self) -> dict[str, Any]:
        return {
            "sequence": self.sequence,
            "directions": self.directions,
            "notation": self.notation(),
            "groups": self.groups,
            "levels_before": self.levels_before,
            "levels": self.levels,
            "merges": len(self.merges),
            "direction_changes": self.direction_changes,
            "feasible": self.feasible,
            "infeasible_at": self.infeasible_at,
            "links": [m.to_dict() for m in self.links],
            "options": self.options.to_dict(),
            "assumptions": self.assumptions,
        }


def part_labels(model: Model) -> dict[str, str]:
    """Seed numbers (attribute ``number``) as labels when every part has a distinct one, else names."""
    nums = [p.attributes.get("number") for p in model.parts]
    if all(x is not None for x in nums) and len({str(x) for x in nums}) == len(nums):
        return {p.name: str(x) for p, x in zip(model.parts, nums, strict=True)}
    return {p.name: p.name for p in model.parts}


def resolve_part(model: Model, token: str | int) -> int:
    """Index of a part named by name, seed ``number`` attribute, or (ints) index.

    Strings that are digits match the ``number`` attribute first, then a
    1-based position; ints are 0-based indices.
    """
    if isinstance(token, (int, np.integer)):
        return model.index(int(token))
    t = str(token).strip()
    if not t.isdigit():  # a name: the model's name table (a list scan per token was quadratic)
        try:
            return model.index(t)
        except KeyError:
            pass
    k = part_position(model.names, model.parts, token)
    if k is None:
        raise PlanningError(f"no part {token!r}; parts are: {', '.join(model.names)}")
    return k


def part_position(names: Sequence[str], parts: Sequence[Any], token: str | int) -> int | None:
    """Position of the part a text token names: its name, else (digits) its ``number``
    attribute, else a 1-based position; None when nothing matches.

    ``parts`` are a model's or an assembly's parts (anything with ``attributes``).
    """
    t = str(token).strip()
    if t in names:
        return list(names).index(t)
    if t.isdigit():
        for k, p in enumerate(parts):
            if str(p.attributes.get("number", "")) == t:
                return k
        if 1 <= int(t) <= len(parts):
            return int(t) - 1
    return None


def parse_sequence(model: Model, text: str | Sequence[str | int]) -> list[int]:
    """Part indices of ``1-2-3-...`` / ``1,2,3`` / a list of names, numbers or indices."""
    if isinstance(text, str):
        tokens = [x for x in text.replace(",", "-").replace(" ", "-").split("-") if x]
    else:
        tokens = list(text)
    seq = [resolve_part(model, t) for t in tokens]
    if sorted(seq) != list(range(model.n)):
        raise PlanningError(f"a sequence must name each of the {model.n} parts once; got {len(seq)} entries: {text}")
    return seq


def parse_directions(model: Model, text: str | Sequence[str | None], n_steps: int) -> list[int]:
    """Direction indices per step from ``4-4-3-...`` or names; n-1 entries mean "after the base"."""
    toks: list[str | None]
    if isinstance(text, str):
        named = any(c in text.lower() for c in "xyz")
        seps = text.replace(",", " ") if named else text.replace(",", " ").replace("-", " ")
        toks = list(seps.split())
    else:
        toks = list(text)
    if len(toks) == n_steps - 1:
        toks = [None, *toks]
    if len(toks) != n_steps:
        raise PlanningError(f"{len(toks)} directions for {n_steps} steps (give n or n - 1)")
    out = []
    for t in toks:
        if t is None:
            out.append(NONE)
            continue
        try:
            out.append(model.direction_index(parse_direction(t)))
        except (ValueError, KeyError) as err:
            raise PlanningError(str(err)) from None
    return out


def levels_step_cost(link: np.ndarray, prev_part: int, prev_dir: int, part: int, direction: int) -> float:
    """Levels added by placing ``part`` along ``direction`` right after ``prev_part`` (chains).

    0 for the first part (the base) and for a merge into the previous part, 1 otherwise.
    """
    if prev_part < 0:
        return 0.0
    if direction >= 0 and direction == prev_dir and link[prev_part, part]:
        return 0.0
    return 1.0


# ------------------------------------------------------------------ grouping core
def _facts_for(model: Model, opt: DfaOptions, facts: PairFacts | None) -> PairFacts:
    """The pair facts under ``opt``: the caller's (built once per model and shared by the cases
    and the part count), with ``opt``'s assumptions, else built here."""
    if facts is None:
        return pair_facts(model, opt)
    if facts.tables_of is not None and facts.tables_of != (opt.infer_rotation, opt.tolerances):
        return pair_facts(model, opt)  # other motion facts: these tables do not apply
    return facts.for_options(opt)


def _neighbours(link, i: int) -> list[int]:
    """Parts linked to ``i``, ascending (a :class:`.SparseLink`'s row, or a dense matrix's)."""
    if hasattr(link, "neighbours"):
        return link.neighbours(i)
    return np.flatnonzero(link[i]).tolist()


def _step(group: tuple[int, ...], prev: int, prev_dir: int, part: int, d: int,
          link: np.ndarray, compat: np.ndarray, grouping: str) -> tuple[bool, tuple[int, ...]]:
    """Whether ``part`` merges into the open group, and the open group after it."""
    if group and d >= 0 and d == prev_dir and link[prev, part]:
        if grouping == "chains" and all(compat[m, part] for m in group):
            return True, (*group, part)
        if grouping == "pairs":
            return True, ()
    return False, (part,)


def _dir_options(problem, seq: list[int]) -> tuple[list[list[int]], int | None]:
    opts, placed, bad = [], 0, None
    for k, i in enumerate(seq):
        ds = problem.feasible_directions(placed, i) if k else []
        if k and not ds:
            bad = k if bad is None else bad
            ds = list(problem.allowed[i]) or [NONE]
        opts.append(ds or [NONE])
        placed |= 1 << i
    return opts, bad


def reduce_levels(
    model: Model,
    sequence: Sequence[int | str] | str,
    directions: Sequence[int | str | None] | str | None = None,
    case: int | None = None,
    *,
    options: DfaOptions | None = None,
    problem=None,
    facts: PairFacts | None = None,
) -> LevelReduction:
    """Merge parts along ``sequence`` (seed 001 Fig. 3) and count its levels.

    sequence : part names, seed numbers / 1-based positions as strings
        (``"1-2-3-..."``), or 0-based indices; the first is the base
    directions : per step (or per step after the base) axis names or seed 001
        numbers; None lets the model's blocking choose (most merges, then
        fewest direction changes)
    case : 1 or 2 (overrides ``options.case``)
    problem, facts : the model's Problem and :func:`.pair_facts` when the caller has them (the
        facts of any case: their assumptions are restated for this one), else built here
    """
    opt = options or DfaOptions()
    if case is not None:
        opt = DfaOptions(**{**opt.__dict__, "case": int(case)})
    seq = parse_sequence(model, sequence)
    if problem is None:
        from ..planner import Problem

        problem = Problem.from_model(model)
    facts = _facts_for(model, opt, facts)
    link, compat = merge_links(facts, opt)
    dir_opts, bad = _dir_options(problem, seq)
    if directions is not None:
        given = parse_directions(model, directions, len(seq))
        dir_opts = [[g] if g >= 0 else o for g, o in zip(given, dir_opts, strict=True)]
        dir_opts[0] = [NONE]
        placed = 0
        bad = None
        for k, i in enumerate(seq):
            if k and given[k] >= 0 and given[k] not in problem.feasible_directions(placed, i):
                bad = k if bad is None else bad
            placed |= 1 << i
    dir_opts[0] = [NONE]

    # Viterbi over (direction, open group): maximise merges, then minimise direction changes
    states: dict[tuple[int, tuple[int, ...]], tuple[tuple[int, int], Any]] = {(NONE, ()): ((0, 0), None)}
    layers = []
    for k, i in enumerate(seq):
        new: dict[tuple[int, tuple[int, ...]], tuple[tuple[int, int], Any]] = {}
        for (pd, grp), (score, _) in states.items():
            for d in dir_opts[k]:
                if k == 0:
                    merged, g2 = False, ()
                else:
                    merged, g2 = _step(grp, seq[k - 1], pd, i, d, link, compat, opt.grouping)
                dc = 1 if (k > 1 and d >= 0 and pd >= 0 and d != pd) else 0
                sc = (score[0] - (1 if merged else 0), score[1] + dc)
                key = (d, g2)
                if key not in new or sc < new[key][0]:
                    new[key] = (sc, ((pd, grp), d, merged))
        layers.append(new)
        states = new
    key = min(states, key=lambda s: (states[s][0], s[0]))
    chosen: list[tuple[int, bool]] = []
    for layer in reversed(layers):
        _, (back, d, merged) = layer[key]
        chosen.append((d, merged))
        key = back
    chosen.reverse()
    return _build(model, facts, opt, seq, chosen, bad)


def _build(model: Model, facts: PairFacts, opt: DfaOptions, seq: list[int],
           chosen: list[tuple[int, bool]], bad: int | None) -> LevelReduction:
    names = model.names
    dnames = model.direction_names
    groups: list[list[str]] = []
    links: list[MergeDecision] = []
    dc = 0
    prev_d = NONE
    for k, (i, (d, merged)) in enumerate(zip(seq, chosen, strict=True)):
        if k >= 2 and d >= 0 and prev_d >= 0 and d != prev_d:
            dc += 1
        if k >= 1:
            q = seq[k - 1]
            ok, reasons = part_link(facts, q, i, opt)
            pd = chosen[k - 1][0]
            if pd != d or d < 0:
                reasons = [*reasons, f"directions differ ({_dn(dnames, pd)} then {_dn(dnames, d)})"]
            if merged:
                reasons = [f"touch, both along {_dn(dnames, d)}" + (", same material, no relative motion" if opt.case == 2 else "")]
            elif ok and pd == d and d >= 0:
                reasons = [*reasons, f"{names[q]} is already merged with {groups[-1][0]}" if opt.grouping == "pairs"
                           else f"{names[i]} does not qualify with every member of {'+'.join(groups[-1])}"]
            links.append(MergeDecision(names[q], names[i], merged, reasons))
        if merged:
            groups[-1].append(names[i])
        else:
            groups.append([names[i]])
        prev_d = d if k >= 1 else prev_d
    n_merges = sum(1 for m in links if m.merged)
    levels_before = len(seq) - 1
    assumptions = list(facts.assumptions)
    if facts.base is None:
        assumptions.append(f"no base part named: the first part ({names[seq[0]]}) is taken as the base")
    elif seq[0] != facts.base:
        assumptions.append(f"the sequence starts with {names[seq[0]]}, not the base part {names[facts.base]}")
    return LevelReduction(
        sequence=[names[i] for i in seq],
        directions=[None] + [_dn(dnames, d) if d >= 0 else None for d, _ in chosen[1:]],
        groups=groups,
        links=links,
        levels=levels_before - n_merges,
        levels_before=levels_before,
        direction_changes=dc,
        feasible=bad is None,
        options=opt,
        assumptions=assumptions,
        labels=part_labels(model),
        infeasible_at=bad,
    )


def _dn(dnames: list[str], d: int) -> str:
    return dnames[d] if 0 <= d < len(dnames) else "none"


# ------------------------------------------------------------------ fewest levels
class _Completable:
    """Memoised test: can every remaining part still be placed from this placed set?"""

    def __init__(self, problem) -> None:
        self.problem = problem
        self.memo: dict[int, bool] = {problem.full: True}

    def _children(self, mask: int) -> list[int]:
        return [mask | 1 << i for i, _ in self.problem.feasible_moves(mask)]

    def __call__(self, mask: int) -> bool:
        memo = self.memo
        if mask in memo:
            return memo[mask]
        stack = [(mask, iter(self._children(mask)))]
        while stack:
            m, it = stack[-1]
            if memo.get(m):  # a child finished the assembly
                stack.pop()
                if stack:
                    memo[stack[-1][0]] = True
                continue
            nxt = next(it, None)
            if nxt is None:
                memo[m] = False
                stack.pop()
                continue
            if nxt in memo:
                if memo[nxt]:
                    memo[m] = True
                continue
            stack.append((nxt, iter(self._children(nxt))))
        return memo[mask]


@dataclass
class FewestLevels:
    """The feasible sequence with fewest levels (then fewest direction changes).

    optimal : True when every feasible sequence was covered (exact programme),
        False when the state budget forced a beam search
    states : search states expanded
    """

    best: LevelReduction | None
    optimal: bool
    states: int
    message: str = ""
    # seconds from the search's stop to the answer (the greedy completion and the build), and
    # whether the budget cut the search: what dfa_report scales its reserves by
    finish_s: float = field(default=0.0, repr=False, compare=False)
    hurried: bool = field(default=False, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "best": None if self.best is None else self.best.to_dict(),
            "optimal": self.optimal,
            "states": self.states,
            "message": self.message,
        }


# seconds per part kept back from a fewest-levels budget for the greedy completion and the
# answer's build (measured at 8,000 parts, the link sparse: 0.15-0.25 s on the shared 2-core
# machine; dfa_report scales it by what the first case's took)
FINISH_S_PER_PART = 4e-5


def _greedy_finish(problem, key: tuple, score: tuple, link: np.ndarray, compat: np.ndarray, opt: DfaOptions,
                   history: list[dict], memo: dict | None = None) -> dict | None:
    """Complete the state ``key`` one part at a time, greedily: a part that merges with the last
    (a linked neighbour along the direction in hand), else one along that direction, else the
    first that can go; each step appended to ``history`` (for the back pointers). The parts that
    can go next are kept up to date (only those whose tests involve the part just placed are
    looked at again), so a step costs about the neighbours of a part, not n. Returns the last
    layer ({final key: entry}) or None at a dead end."""
    from ..planner.problem import bits

    n = problem.n
    full = (1 << n) - 1
    mask, ld, grp = key
    moves = dict(problem.feasible_moves(mask))
    dep = None if memo is None or memo.get("problem") is not problem else memo.get("dep")
    if dep is None:
        dep = [0] * n  # dep[j]: parts whose feasibility may change once j is placed
        if not problem.aux:
            for i in range(n):
                for j in bits(problem.related_mask(i)):
                    dep[j] |= 1 << i
        if memo is not None:  # the problem's alone: the next case's completion reuses it
            memo.update(problem=problem, dep=dep)
    entry = None
    while mask != full:
        if not moves:
            return None
        last = grp[-1] if grp else NONE
        pick = None
        if last != NONE and ld != NONE:
            for i in _neighbours(link, last):
                if ld in moves.get(i, ()):
                    pick = (i, ld)
                    break
        if pick is None and ld != NONE:
            pick = next(((i, ld) for i, dirs in moves.items() if ld in dirs), None)
        if pick is None:
            i = next(iter(moves))
            pick = (i, moves[i][0])
        i, d = pick
        merged, g2 = _step(grp, last, ld, i, d, link, compat, opt.grouping)
        dc = 1 if (ld >= 0 and d != ld) else 0
        score = (score[0] - (1 if merged else 0), score[1] + dc)
        nk = (mask | 1 << i, d, g2)
        entry = {nk: (score, key, i, d, merged)}
        history.append(entry)
        key, mask, ld, grp = nk, nk[0], d, g2
        if problem.aux:
            moves = dict(problem.feasible_moves(mask))
            continue
        moves.pop(i, None)
        for k in bits(dep[i] & ~mask):
            dirs = problem.feasible_directions(mask, k)
            if dirs:
                moves[k] = dirs
            else:
                moves.pop(k, None)
    return entry


def fewest_levels(
    model: Model,
    options: DfaOptions | None = None,
    *,
    problem=None,
    max_states: int = 20_000,
    beam_width: int = 1_000,
    budget_s: float | None = None,
    deadline: float | None = None,
    facts: PairFacts | None = None,
    finish_s: float | None = None,
    memo: dict | None = None,
) -> FewestLevels:
    """Search all feasible sequences for the fewest levels after merging (seed 001 section 4).

    Dynamic programme over (placed set, last direction, open group), layer by
    layer; a layer larger than ``max_states`` is cut to the ``beam_width``
    best states and the answer is then not proven optimal.

    ``budget_s``: once spent, the search goes on from the best state only (beam width 1,
    no look-ahead: a greedy completion), so an 8,000-part model still ends near the budget;
    the answer is then not proven optimal, and on a model with dead ends the greedy
    completion may fail (a PlanningError that says so, never a claim of infeasibility).
    ``deadline`` (a ``time.perf_counter()`` value) overrides the end ``budget_s`` gives (the
    report's shared budget); either way the search stops ``finish_s`` seconds before it
    (default :data:`FINISH_S_PER_PART` times n), the time the greedy completion and the
    answer's build take.
    ``problem``, ``facts``: the model's Problem and pair facts when the caller has them (as
    :func:`reduce_levels`), else built here; ``memo``: a dict the caller keeps between the cases
    of one problem (the greedy completion's dependency masks, built once).
    """
    import time

    from ..errors import PlanningError

    if deadline is None and budget_s is not None:
        deadline = time.perf_counter() + budget_s
    if deadline is not None:
        deadline -= FINISH_S_PER_PART * model.n if finish_s is None else finish_s
    hurry = False
    from ..errors import InfeasibleError

    opt = options or DfaOptions()
    if problem is None:
        from ..planner import Problem

        problem = Problem.from_model(model)
    facts = _facts_for(model, opt, facts)
    link, compat = merge_links(facts, opt)
    n = model.n
    alive = _Completable(problem)
    # state: (mask, last dir, open group) -> ((-merges, dc), back key, part, dir, merged); the
    # open group ends with the last part whenever the last part can still take a merge
    layer: dict[tuple, tuple] = {}
    for i, _dirs in problem.feasible_moves(0):
        layer[(1 << i, NONE, ())] = ((0, 0), None, i, NONE, False)
    history = [layer]
    expanded = 0
    exact = True
    moves_of: dict[int, list] = {}  # many states share a placed set
    for _step_k in range(1, n):
        new: dict[tuple, tuple] = {}
        if deadline is not None and time.perf_counter() > deadline:
            hurry, exact = True, False
            break  # greedy from the best state of this layer (below)
        for key, (score, *_rest) in layer.items():
            if deadline is not None and new and time.perf_counter() > deadline:
                hurry, exact = True, False
                break  # the rest of this layer is not looked at: greedy from here
            mask, ld, grp = key
            last = grp[-1] if grp else NONE
            expanded += 1
            moves = moves_of.get(mask)
            if moves is None:
                moves = moves_of[mask] = problem.feasible_moves(mask)
            for i, dirs in moves:
                for d in dirs:
                    merged, g2 = _step(grp, last, ld, i, d, link, compat, opt.grouping)
                    dc = 1 if (ld >= 0 and d != ld) else 0
                    sc = (score[0] - (1 if merged else 0), score[1] + dc)
                    nk = (mask | 1 << i, d, g2)
                    if nk not in new or sc < new[nk][0]:
                        new[nk] = (sc, key, i, d, merged)
        if not new:
            break
        if len(new) > max_states and not hurry:
            # beam: the best states among those from which the assembly can still be finished
            exact = False
            keep = []
            for k in sorted(new, key=lambda s: new[s][0]):
                if alive(k[0]):
                    keep.append(k)
                    if len(keep) >= beam_width:
                        break
            new = {k: new[k] for k in keep}
        layer = new
        history.append(layer)
        moves_of.clear()
        if hurry:
            break
    full = (1 << n) - 1
    t_stop = time.perf_counter()
    if hurry and not any(k[0] == full for k in layer):
        top = min(layer, key=lambda s: layer[s][0])
        layer = _greedy_finish(problem, top, layer[top][0], link, compat, opt, history, memo)
        if layer is None:
            raise PlanningError(f"{model.name or 'model'}: the fewest-levels search ran out of its "
                                f"{budget_s:g} s budget and its greedy completion met a dead end; "
                                "raise --budget-s")
    goals = [k for k in layer if k[0] == full]
    if not goals:
        raise InfeasibleError(f"{model.name or 'model'}: no feasible sequence to merge along")
    key = min(goals, key=lambda s: (layer[s][0], s[1]))
    seq: list[int] = []
    chosen: list[tuple[int, bool]] = []
    for lay in reversed(history):
        _, back, i, d, merged = lay[key]
        seq.append(i)
        chosen.append((d, merged))
        key = back
    seq.reverse()
    chosen.reverse()
    best = _build(model, facts, opt, seq, chosen, None)
    msg = "optimal over all feasible sequences" if exact else f"beam search (width {beam_width}): not proven optimal"
    if hurry:
        msg = (f"time budget of {budget_s:g} s spent: beam search (width {beam_width}) then a greedy "
               "completion: not proven optimal")
    return FewestLevels(best=best, optimal=exact, states=expanded, message=msg,
                        finish_s=time.perf_counter() - t_stop, hurried=hurry)
