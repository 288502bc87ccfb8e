"""Constructive planner: greedy disassembly, a feasible sequence in O(n^2) tests.

Assembly is disassembly reversed (DESIGN.md, seed 002 s. 3.1). Starting from
the full assembly ``S``, the planner removes, one at a time, a part ``i`` that
could have been the last one inserted: ``i`` can go into ``S - {i}``
(:meth:`Problem.feasible_directions`), no remaining part needs ``i`` before
it (precedence), and the base part only when it is alone. The removals read
backwards are the assembly sequence.

When only geometry, precedence, allowed directions, tool access, grippers and
a base part constrain the problem, this greedy never needs to turn back: each
of those tests can only get easier as ``S`` shrinks, and the claim below holds.
If any feasible sequence ``s`` exists, then in every set ``S`` the greedy
reaches (closed under precedence), the part of ``S`` that ``s`` places last is
removable: the parts placed before it in ``s`` include ``S`` minus it, so
nothing of ``S`` blocks it or sits in its tool's way, its predecessors are in
``S`` (closed) and no part of ``S`` needs it (they come before it in ``s``).
So the greedy finds a sequence whenever one exists, and a dead end proves
there is none.

The liaison and stability predicates (a part must touch, or rest on, a part
already in) and seed 002's auxiliary resources break that monotony: removing
a part can strand another. There the search backtracks depth first out of
dead ends and remembers the sets proven dead, so no set is explored twice;
the candidates are ordered so that a removal that strands a remaining part's
last contact (or support) is tried last.

Consecutive interference (the model's ``consecutive_interference``: right after
part k goes in along d, part p may not be next) breaks it as well: in
disassembly order the part removed just before k is the one inserted right
after it, so k may be removed only along a direction the rule allows before
that part. The search then backtracks over (set, part removed just before),
the states the rule's feasibility depends on; a dead end of that search
(complete) still proves there is no sequence.

Among the removable parts the one that keeps the direction and the tool in
hand (the last removed part's, which is the next one inserted) is preferred,
so the sequence is already a fair plan under the change-count objectives.
Tests of :mod:`tests.test_planner_greedy` check it against the brute force.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleError, PlanningError
from .base import Budget, Planner, Result, register, relative_gap
from .objective import Objective, evaluate
from .problem import Problem, bits, successor_masks


@dataclass
class GreedyOutcome:
    """What :func:`disassemble` found: an assembly sequence or None, and how."""

    sequence: list[int] | None
    nodes: int
    backtracks: int
    monotone: bool  # no predicate breaks monotony: a None is a proof of infeasibility
    complete: bool  # the search was not cut short (by nodes or deadline)


def is_monotone(problem: Problem) -> bool:
    """Whether every active predicate only gets easier as parts are removed (no backtracking)."""
    o = problem.options
    if problem.aux:
        return False
    if problem.consecutive:  # which part may come next depends on the one removed before it
        return False
    if any(problem.or_mask or []):  # OR groups: the member a part counts on may go first
        return False
    if o.require_liaison and problem.liaison_mask is not None:
        return False
    if o.require_stability and problem.support_mask is not None:
        return False
    return True


class _Tables:
    """Per-part masks the disassembly needs (succ, dependents, contacts)."""

    def __init__(self, problem: Problem):
        n = problem.n
        self.succ = successor_masks(problem.pred_mask)  # succ[j]: parts that need j before them
        rel = [problem.related_mask(i) for i in range(n)]
        # dep[r]: parts whose removability may change when r is removed
        self.dep = [0] * n
        for i, m in enumerate(rel):
            for j in bits(m):
                self.dep[j] |= 1 << i
        for j in range(n):
            self.dep[j] |= problem.pred_mask[j]  # r's predecessors lose a successor
        o = problem.options
        self.contact: list[int] | None = None
        needs = []
        if o.require_liaison and problem.liaison_mask is not None:
            needs.append(problem.liaison_mask)
        if o.require_stability and problem.support_mask is not None:
            needs.append(problem.support_mask)
        # an OR group is a need too: one of its parts must remain when the part comes out
        for k in range(max((len(g) for g in problem.or_mask or []), default=0)):
            needs.append([g[k] if len(g) > k else 0 for g in problem.or_mask])
        self.needs = [[m & ~(1 << i) for i, m in enumerate(x)] for x in needs]
        # parts whose need (contact / support) may rely on part r
        self.needed_by = []
        for x in self.needs:
            nb = [0] * n
            for i, m in enumerate(x):
                for j in bits(m):
                    nb[j] |= 1 << i
            self.needed_by.append(nb)


def _bit_list(m: int) -> list[int]:
    """The set bits of ``m`` as single-bit ints."""
    out = []
    while m:
        low = m & -m
        out.append(low)
        m ^= low
    return out


def _strands(t: _Tables, rest: int, part: int) -> bool:
    """Whether removing ``part`` leaves a remaining part none of whose contacts (supports) remain."""
    if rest.bit_count() <= 1:
        return False
    for need, nb in zip(t.needs, t.needed_by, strict=True):
        x = nb[part] & rest
        while x:
            low = x & -x
            k = low.bit_length() - 1
            x ^= low
            if not need[k] & rest:
                return True
    return False


#: share of the time budget after which a monotone greedy stops ranking its choices
HURRY_SHARE = 0.7

#: seconds per part of the answer's evaluation after the disassembly (0.2 s at 8,000 parts on
#: the shared 2-core machine, twice that kept)
EVAL_S_PER_PART = 5e-5

#: seconds per part of the relaxation's lower bound (relax.lower_bound: 0.62 s at 8,000 parts),
#: which the greedy computes only when that much of its budget is left
BOUND_S_PER_PART = 1e-4

#: above this many removable parts, a step orders them by (strands, change cost) only
FAST_CANDIDATES = 256


def _lazy_sorted(items: dict[int, int], key: Callable[[int], tuple]) -> Iterator[int]:
    """``sorted(items, key=key)``, with the first item found in one pass and the rest sorted
    only when it is asked for (a greedy rarely looks past its first choice)."""
    keys = {i: key(i) for i in items}
    if not keys:
        return
    first = min(keys, key=keys.__getitem__)
    yield first
    for i in sorted(keys, key=keys.__getitem__):
        if i != first:
            yield i


def disassemble(
    problem: Problem,
    dir_weight: float = 1.0,
    tool_weight: float = 1.0,
    max_nodes: int | None = None,
    deadline: float | None = None,
    tools: list[int] | None = None,
    rng: np.random.Generator | None = None,
    jitter: np.random.Generator | None = None,
    hurry_at: float | None = None,
    finish: bool = False,
) -> GreedyOutcome:
    """Greedy disassembly with backtracking only where a predicate breaks monotony.

    ``tools[i]``: bitmask of part ``i``'s candidate tools (None: from the
    problem). With ``rng`` the removable parts are tried in random order
    instead (a random feasible sequence, with the same guarantee); with
    ``jitter`` only the ties of the greedy's order are broken at random. Returns
    the assembly sequence (the removals reversed) or None.

    ``hurry_at`` (a ``time.perf_counter()`` time): from then on, on a monotone problem,
    the removable parts are taken in index order, unranked (any removable part keeps the
    rest feasible there), so that the sequence is finished in about a dictionary update a
    step: how an 8,000-part model still gets its plan within the time budget.

    ``finish``: on a monotone problem (at most n removals, never a turn back) the sequence
    is always finished: ``deadline`` no longer cuts the search short but is when to hurry
    (unless ``hurry_at`` says when); on other problems both apply as given.
    """
    n = problem.n
    if n == 0:
        return GreedyOutcome([], 0, 0, True, True)
    t = _Tables(problem)
    mono = is_monotone(problem)
    if finish and mono:
        hurry_at, deadline = (deadline if hurry_at is None else hurry_at), None
    if tools is None:
        names: dict[str, int] = {}
        tools = []
        for c in problem.tool_candidates:
            m = 0
            for x in c:
                m |= 1 << names.setdefault(x, len(names))
            tools.append(m)
    base = problem.base
    full = problem.full
    # consecutive interference: removing k right after p (p goes in right after k) needs a
    # direction of k that the rule allows before p; forbid[(k, p)] = k's direction bits it forbids
    forbid: dict[tuple[int, int], int] = {}
    for (k, dk), m in problem.consecutive.items():
        for p_ in bits(m):
            forbid[(k, p_)] = forbid.get((k, p_), 0) | 1 << dk
    consec = bool(forbid)

    def usable(i: int, dm: int, p: int) -> int:
        """Direction bits of ``dm`` along which ``i`` may go in right before ``p`` (0: none)."""
        return dm & ~forbid.get((i, p), 0) if consec and p >= 0 else dm

    def removable(S: int, i: int) -> int:
        """Direction bits along which ``i`` can be the last part inserted into ``S``; 0: none."""
        rest = S & ~(1 << i)
        if t.succ[i] & rest:
            return 0
        if base is not None and i == base and rest:
            return 0
        m = 0
        for a in problem.feasible_directions(rest, i):
            m |= 1 << a
        return m

    pairs_cache: dict[tuple[int, int], list[tuple[int, int]]] = {}

    def _pairs(i: int, dm: int) -> list[tuple[int, int]]:
        """(direction bit, tool bit) pairs part ``i`` may take with direction bits ``dm``."""
        got = pairs_cache.get((i, dm))
        if got is None:
            got = pairs_cache[(i, dm)] = [
                (db, tb_) for db in _bit_list(dm) for tb_ in (_bit_list(tools[i]) or [0])
            ]
        return got

    def order(S: int, cand: dict[int, int], cur_d: int, cur_t: int) -> Iterable[int]:
        if hurry_at is not None and mono and not t.needs and time.perf_counter() > hurry_at:
            return cand  # past the hurry time: any removable part will do (monotone)
        if rng is not None:
            parts = [int(x) for x in rng.permutation(sorted(cand))] if cand else []
            if t.needs:
                parts.sort(key=lambda i: _strands(t, S & ~(1 << i), i))
            return parts

        def cost(i: int) -> float:
            c = 0.0
            if cur_d and not cand[i] & cur_d:
                c += dir_weight
            if cur_t and tools[i] and not tools[i] & cur_t:
                c += tool_weight
            return c

        tie = None if jitter is None else dict(zip(cand, jitter.random(len(cand)), strict=True))
        if len(cand) > FAST_CANDIDATES:
            # many removable parts (a wide product: 400 a step at 8,000 parts): no group sizes,
            # and the rest is sorted only if the first choice is backtracked (the full key made
            # the greedy quadratic: 60 s at 8,000 parts)
            def quick(i: int) -> tuple:
                strand = bool(t.needs) and _strands(t, S & ~(1 << i), i)
                return (strand, cost(i), tie[i] if tie is not None else i)

            return _lazy_sorted(cand, quick)
        costs = {i: cost(i) for i in cand}
        # how many removable parts share each (direction, tool): keep to (or, when a change
        # is due, start) the group that can run longest
        group: dict[tuple[int, int], int] = {}
        if len(cand) > 1:
            for i, dm in cand.items():
                for pr in _pairs(i, dm):
                    group[pr] = group.get(pr, 0) + 1

        def key(i: int) -> tuple:
            strand = bool(t.needs) and _strands(t, S & ~(1 << i), i)
            size = 0
            if group:
                dm = cand[i] & cur_d or cand[i]
                tm = tools[i] & cur_t or tools[i]
                size = max(
                    group.get(pr, 0) for pr in _pairs(i, dm) if not tm or pr[1] & tm
                )
            return (strand, costs[i], -size, tie[i] if tie is not None else i)

        return sorted(cand, key=key)

    # cand: removable part -> its direction bits, for the current set
    cand = {}
    for i in range(n):
        m = removable(full, i)
        if m:
            cand[i] = m
    dead: set = set()  # dead sets (with the rule: dead (set, part removed just before))
    removed: list[int] = []
    S = full
    nodes = backtracks = 0
    # a frame: (set, candidates, iterator over ordered candidates, direction / tool chains)
    stack = [(S, cand, iter(order(S, cand, 0, 0)), 0, 0)]
    while stack:
        S, cand, it, cur_d, cur_t = stack[-1]
        last = removed[-1] if removed else -1  # the part inserted right after this frame's removal
        nxt = None
        for i in it:
            child = S & ~(1 << i)
            if (child, i) in dead if consec else child in dead:
                continue
            if consec and not usable(i, cand[i], last):
                continue  # the rule forbids i right before last along each of i's directions
            nxt = i
            break
        if nxt is None:
            dead.add((S, last) if consec else S)
            stack.pop()
            if removed:
                removed.pop()
            backtracks += 1
            if mono:
                break  # monotone: a dead end proves that no sequence exists
            continue
        nodes += 1
        if max_nodes is not None and nodes > max_nodes:
            return GreedyOutcome(None, nodes, backtracks, mono, False)
        if deadline is not None and time.perf_counter() > deadline:
            return GreedyOutcome(None, nodes, backtracks, mono, False)
        i = nxt
        removed.append(i)
        child = S & ~(1 << i)
        if not child:
            return GreedyOutcome(removed[::-1], nodes, backtracks, mono, True)
        d_i = usable(i, cand[i], last)
        # update the candidates: only the parts whose tests involve i can change
        if problem.aux:
            recheck = child
            new = {}
        elif mono:
            # monotone: a frame is never gone back to (a dead end ends the search), so its
            # candidates are updated in place, not copied (a copy a step: 2 s at 8,000 parts)
            recheck = t.dep[i] & child
            new = cand
            new.pop(i, None)
            for k in bits(recheck):
                new.pop(k, None)
        else:
            recheck = t.dep[i] & child
            new = {k: v for k, v in cand.items() if k != i and not recheck >> k & 1}
        x = recheck
        while x:
            low = x & -x
            k = low.bit_length() - 1
            x ^= low
            m = removable(child, k)
            if m:
                new[k] = m
        if child & (child - 1) == 0:  # one part left: it goes first, which needs nothing else
            k = child.bit_length() - 1
            m = removable(child, k)
            if m:
                new[k] = m
        nd = (cur_d & d_i) or d_i
        tt = tools[i]
        nt = ((cur_t & tt) or tt) if tt else cur_t
        stack.append((child, new, iter(order(child, new, nd, nt)), nd, nt))
    return GreedyOutcome(None, nodes, backtracks, mono, True)


@register("greedy")
class GreedyPlanner(Planner):
    """Greedy disassembly: a feasible sequence fast, with the relaxation's lower bound and gap."""

    description = (
        "greedy disassembly with the predicates (backtracking only where liaison, stability or"
        " resources break monotony): a feasible plan in O(n^2) tests, with a lower bound and gap"
    )
    defaults = {"max_nodes": 0, "bound": True}

    def solve(
        self, problem: Problem, objective: Objective, budget: Budget, rng: np.random.Generator
    ) -> Result:
        t0 = time.perf_counter()
        deadline = None if budget.time_s is None else t0 + budget.time_s
        w = objective.weights
        cd = float(w["direction_changes"]) + float(w["time"]) * objective.reorientation_s
        ct = float(w["tool_changes"]) + float(w["time"]) * objective.tool_change_s
        mn = int(self.params["max_nodes"]) or None
        end = deadline
        hurry = None
        if deadline is not None:
            # on a monotone problem: finish every time, unranked once HURRY_SHARE of the budget
            # is gone, the answer's evaluation (which no deadline stops) kept out of it
            own = max(budget.time_s - EVAL_S_PER_PART * problem.n, 0.0)
            hurry = t0 + HURRY_SHARE * own
        out = disassemble(problem, max(cd, 0.0), max(ct, 0.0), mn, deadline, hurry_at=hurry, finish=True)
        if out.sequence is None:
            if out.complete:
                from .diagnosis import diagnose

                diag = diagnose(problem)
                raise InfeasibleError("no feasible sequence: " + diag.summary(), diag)
            raise PlanningError(
                f"greedy: no feasible sequence within {out.nodes} nodes"
                + (" or the time budget" if deadline is not None else "")
                + "; raise the budget or try the exact planner"
            )
        ev = evaluate(problem, objective, out.sequence)
        lb = gap = None
        # the relaxation's bound checks its deadline once, early: start it only when its whole
        # cost fits (else no bound, said so by its absence)
        if self.params["bound"] and (end is None or time.perf_counter() + BOUND_S_PER_PART * problem.n < end):
            from .relax import lower_bound

            lb = lower_bound(problem, objective, deadline=end)
            if math.isfinite(lb):
                gap = relative_gap(ev.cost, lb)
        optimal = True if gap is not None and gap <= 1e-12 else None
        msg = f"greedy disassembly: cost {ev.cost:g}"
        if lb is not None:
            msg += f", lower bound {lb:g}, gap {100 * (gap or 0):.1f}%"
        return Result(
            sequence=out.sequence,
            evaluation=ev,
            planner=self.name,
            success=bool(ev.feasible),
            message=msg,
            iterations=out.nodes,
            elapsed_s=time.perf_counter() - t0,
            seed=None,
            optimal=optimal,
            lower_bound=lb,
            gap=gap,
            params=dict(self.params),
            extra={"nodes": out.nodes, "backtracks": out.backtracks, "monotone": out.monotone},
        )
