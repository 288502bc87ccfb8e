"""Exact planner: A* / branch and bound over placed sets, with a proven optimum or a gap.

A search state is ``(S, last part, last direction, tool in hand, merge
context)``: ``S`` the placed set as a bitset, the last part only when the
objective has task-to-task setup times (seed 003), the merge context only
when the objective counts seed 001's assembly levels (:mod:`.merging`: which
unplaced parts may still merge into the last part's group; exact for pairs
and chains). Every objective of :mod:`.objective` is a sum of step costs, so
the best path from the empty set to the full set is the optimum. The
heuristic is a consistent lower bound on the cost still to come (so the
reduced step costs are non-negative and the first goal popped is optimal,
even with seed 002's negative stability credits):

- per remaining part: its least possible own cost (task time, minimum setup
  time into it, its largest possible stability credit);
- direction changes: parts with a single allowed direction force their
  directions; every forced direction not yet in hand costs one change
  (one fewer before the first step);
- tool changes: a family of part classes with pairwise disjoint candidate
  sets, each still to be served, costs one change each, the same way;
- levels: every remaining step pays one level unless it merges, and only a
  remaining part with a partner (linked, sharing an allowed direction) can
  merge; with pairs, at most half of them (:meth:`.bounds.Compiled.levels_lb`).

A greedy dive first gives an incumbent; children whose bound reaches it are
pruned (branch and bound). States dominated by a cheaper state of the same
placed set (cheaper by more than one direction and one tool change, and one
merge when the direction or merge context differs) are dropped. Under a state or time budget the search stops with the best
sequence known, the smallest bound on the open list as a proven lower bound,
and the gap between them. :class:`ExactPlanner` (parameter ``polish``, on by default) gives
the A* only ``polish_at`` of a time budget; when it has not proven the optimum by then, lns
(:mod:`.lns`) improves the plan for the rest, and the answer is the cheaper plan with the
larger of the two proven bounds (a state budget alone: the A* as before).

The A* main loop and the dives run compiled where :mod:`.compiled` covers the problem
(parameter ``engine``): the same states in the same order, so the same answer; the
Python code here is their reference.
"""

from __future__ import annotations

import heapq
import logging
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InfeasibleError, OptionError, PlanningError
from .base import Budget, Planner, Result, register, relative_gap
from .bounds import Compiled, compile_problem
from .objective import Objective, evaluate
from .problem import Problem

log = logging.getLogger(__name__)

EPS = 1e-9  # costs are sums of a few floats; ties closer than this are equal


@dataclass
class SearchOutcome:
    """What :func:`astar` found."""

    sequence: list[int] | None
    directions: list[int] | None
    tools: list[str | None] | None
    cost: float  # step costs only (no objective constant); inf when none found
    optimal: bool
    lower_bound: float  # step costs only
    expanded: int
    generated: int
    elapsed_s: float
    message: str = ""


def _children(problem: Problem, cp: Compiled, placed: int, lp: int, d: int, t: int, m: int = 0):
    """Yield (step cost, part, direction, tool index chosen, tool state after, merge context
    after) for every move."""
    aux_before = cp.aux_state(placed) if cp.aux and cp.wr else 0
    moves = cp.moves_cache.get(placed)
    if moves is None:
        moves = problem.feasible_moves(placed)
        if len(cp.moves_cache) < cp.cache_limit:
            cp.moves_cache[placed] = moves
    rule = cp.rule
    for i, dirs in moves:
        if cp.consec and not problem.follows(lp, d, i):
            continue  # interferes with the part just placed along d (consecutive interference)
        base = cp.own[i]
        if cp.ws and placed:
            base -= cp.ws * sum(s for j, s in cp.supp[i] if placed >> j & 1)
        if cp.aux and cp.wr and cp.aux_state(placed | 1 << i) != aux_before:
            base += cp.wr
        if cp.uses_setup and lp >= 0:
            base += cp.wtime * cp.setup.get((lp, i), 0.0)
        for a in dirs[:1] if cp.free_d else dirs:
            c1 = base + (cp.cd if d >= 0 and a != d else 0.0)
            m2 = 0
            if rule is not None:
                merged, m2 = rule.step(m, placed, d, i, a)
                if placed and not merged:
                    c1 += cp.wl
            for tt, xt in cp.tool_iter[i]:
                if tt < 0:
                    yield c1, i, a, -1, t, m2
                else:
                    yield c1 + xt + (cp.ct if t >= 0 and tt != t else 0.0), i, a, tt, tt, m2


def _dive(
    problem: Problem,
    cp: Compiled,
    start,
    g0: float,
    node_limit: int,
    bound: float = math.inf,
    deadline: float | None = None,
    lazy: bool | None = None,
    fast: tuple | None = None,
):
    """Depth-first completion from ``start``: (cost, path) or None.

    Children are tried cheapest bound first; on large problems (``lazy``, by
    default above 60 parts) cheapest step first, with the bound computed only
    for the child entered, so one dive costs O(n) bounds instead of O(n^2).
    Placed sets proven to have no completion are remembered (feasibility
    depends on the set alone) so backtracking never re-enters them.
    """
    full = problem.full
    if lazy is None:
        lazy = problem.n > 60
    dead: set[int] = set()
    prune_dead = not math.isfinite(bound) and not cp.consec  # else feasibility depends on the last step too
    if fast is not None:  # (kernels, tables): the same dive compiled (planner/compiled.py)
        from .compiled import nwords, words

        K, P = fast
        placed, _, d0, t0, _ = start
        path_out = np.zeros((max(problem.n, 1), 3), dtype=np.int64)
        ok, cost, steps = K.dive(
            P, words(placed, nwords(problem.n)), np.int64(d0), np.int64(t0), float(g0),
            np.int64(problem.n), np.int64(node_limit), float(bound),
            -1.0 if deadline is None else float(deadline), bool(lazy), bool(prune_dead), path_out,
        )  # fmt: skip
        if not ok:
            return None
        return float(cost), [(int(i), int(a), int(tt)) for i, a, tt in path_out[:steps]]

    def ordered(state, g):
        placed, lp, d, t, m = state
        ch = []
        for c, i, a, tt, ts, m2 in _children(problem, cp, placed, lp, d, t, m):
            child = placed | 1 << i
            if child in dead:
                continue
            if lazy:
                ch.append((c, c, i, a, tt, ts, m2))
                continue
            f = g + c + cp.h(child, i, a, ts, placed, m2)
            if f < bound - EPS:
                ch.append((f, c, i, a, tt, ts, m2))
        ch.sort(key=lambda x: (x[0], x[2], x[3]))
        return iter(ch)

    nodes = 0
    stack = [(start, g0, ordered(start, g0))]
    path: list[tuple[int, int, int]] = []
    while stack:
        state, g, it = stack[-1]
        if state[0] == full:
            return g, list(path)
        nxt = next(it, None)
        if nxt is None:
            stack.pop()
            if prune_dead:
                dead.add(state[0])
            if path:
                path.pop()
            continue
        nodes += 1
        if nodes > node_limit or (
            deadline is not None and nodes % 8 == 0 and time.perf_counter() > deadline
        ):
            return None
        _, c, i, a, tt, ts, m2 = nxt
        child = (state[0] | 1 << i, i if cp.keep_last else -1, a, ts, m2)
        if lazy:
            f = g + c + cp.h(child[0], child[1], a, ts, state[0], m2)
            if not f < bound - EPS:
                if not math.isfinite(f) and prune_dead:
                    dead.add(child[0])
                continue
        path.append((i, a, tt))
        stack.append((child, g + c, ordered(child, g + c)))
    return None


def _share(t0: float, budget: Budget, share: float) -> float | None:
    """``t0`` plus ``share`` of the time budget (None without one)."""
    return None if budget.time_s is None else t0 + share * budget.time_s


def _greedy_incumbent(
    problem: Problem,
    objective: Objective,
    cp: Compiled,
    best_cost: float,
    best_path,
    deadline: float | None,
):
    """The cheaper of the dive's incumbent and the constructive planner's plan (greedy
    disassembly, :mod:`.greedy`), as (step cost, path); the dive fails on large
    blocked problems where the greedy needs no backtracking."""
    if cp.rule is not None:  # the levels term's merge context is not in the greedy's path
        return best_cost, best_path
    from .greedy import disassemble

    # monotone: always worth finishing (unranked after the deadline)
    out = disassemble(problem, max(cp.cd, 0.0), max(cp.ct, 0.0), 200_000, deadline, finish=True)
    if out.sequence is None:
        return best_cost, best_path
    ev = evaluate(problem, objective, out.sequence)
    if not ev.feasible:
        return best_cost, best_path
    cost = ev.cost - objective.constant(problem)
    if cost >= best_cost - EPS:
        return best_cost, best_path
    index = {x: k for k, x in enumerate(cp.tool_names)}
    path = [
        (i, a, index[t] if t is not None else -1)
        for i, a, t in zip(ev.sequence, ev.directions, ev.tools, strict=True)
    ]
    return cost, path


def _dominated(
    labels: dict[tuple[int, int, int], float],
    d: int,
    t: int,
    m: int,
    g: float,
    cd: float,
    ct: float,
    cl: float = 0.0,
) -> bool:
    """Whether a kept label of the same placed set is at least as good as (d, t, m, g).

    A label (d', t', m', g') can copy any continuation of (d, t, m), paying at
    most one direction change, one tool change and one merge more (``cl``, the
    levels weight: the merges of one continuation from two states differ by at
    most one, see :mod:`.merging`), so it dominates when
    ``g' + cd [d' != d] + ct [t' != t] + cl [(d', m') != (d, m)] <= g``.
    """
    for (d2, t2, m2), g2 in labels.items():
        extra = (cd if d2 != d else 0.0) + (ct if t2 != t else 0.0)
        if cl and (d2 != d or m2 != m):
            extra += cl
        if g2 + extra <= g + EPS:
            return True
    return False


def _path_to(parent: dict, state) -> list[tuple[int, int, int]]:
    path = []
    while parent[state][0] is not None:
        prev, i, a, tt = parent[state]
        path.append((i, a, tt))
        state = prev
    path.reverse()
    return path


def _search_python(
    problem: Problem,
    cp: Compiled,
    best_cost: float,
    max_states: int,
    deadline: float | None,
    dominate: bool,
    budget: Budget,
    n_candidates: int,
    hand_over: tuple | None = None,
):
    """The A* main loop in Python (the reference :mod:`.compiled` mirrors). Returns (goal
    path or None, its cost, why it stopped or "", the open states to dive from as (f, g,
    state, stale, prefix path function), the least bound on the open list, states
    expanded, states generated); None when ``hand_over`` = (time, ask) says so: at that
    time ``ask()`` is called once, and when it returns the kernels the search stops for
    the compiled one to run instead."""
    full = problem.full
    start = (0, -1, -1, -1, 0)
    cd, ct, cl = cp.cd, cp.ct, cp.wl
    State = tuple[int, int, int, int, int]
    g_best: dict[State, float] = {start: 0.0}
    parent: dict[State, tuple] = {start: (None, -1, -1, -1)}
    # per (placed set, last part): (direction, tool, merge context) -> cost of the labels kept
    set_labels: dict[tuple[int, int], dict[tuple[int, int, int], float]] = {}
    h0 = cp.h(0, -1, -1, -1)
    heap: list[tuple[float, int, int, float, State]] = [(h0, 0, 0, 0.0, start)]
    counter = 0
    expanded = 0
    generated = 0
    stopped = ""
    goal_state = None
    if not math.isfinite(h0):
        heap.clear()
    while heap:
        f, negdepth, _, g, state = heapq.heappop(heap)
        if g > g_best.get(state, math.inf) + EPS:
            continue  # stale entry: a cheaper path to this state was found since
        if f >= best_cost - EPS:
            heap.clear()  # nothing left can beat the incumbent: it is optimal
            break
        placed, lp, d, t, m = state
        if placed == full:
            goal_state = state
            best_cost = g
            break
        expanded += 1
        if expanded % 64 == 0 or deadline is not None:  # an expansion may be slow: look every time
            if len(g_best) > max_states:
                stopped = f"state budget of {max_states} states reached"
            elif deadline is not None and time.perf_counter() > deadline:
                stopped = f"time budget of {budget.time_s:g} s reached"
            if stopped:
                heapq.heappush(heap, (f, negdepth, 0, g, state))
                break
            if hand_over is not None and time.perf_counter() > hand_over[0]:
                if hand_over[1]() is not None:
                    return None
                hand_over = None
        for c, i, a, tt, ts, m2 in _children(problem, cp, placed, lp, d, t, m):
            generated += 1
            g2 = g + c
            child_placed = placed | 1 << i
            key = (child_placed, i if cp.keep_last else -1, a, ts, m2)
            old = g_best.get(key)
            if old is not None and old <= g2 + EPS:
                continue
            labels = None
            if dominate:
                sk = (child_placed, key[1])
                labels = set_labels.get(sk)
                if labels is not None and _dominated(labels, a, ts, m2, g2, cd, ct, cl):
                    continue
            f2 = g2 + cp.h(child_placed, key[1], a, ts, placed, m2)
            if f2 >= best_cost - EPS:
                continue
            if dominate:
                if labels is None:
                    labels = set_labels[sk] = {}
                labels[(a, ts, m2)] = g2
            g_best[key] = g2
            parent[key] = (state, i, a, tt)
            counter += 1
            heapq.heappush(heap, (f2, negdepth - 1, counter, g2, key))
    goal_path = _path_to(parent, goal_state) if goal_state is not None else None
    candidates = []
    if stopped:
        for f, _, _, g, state in heapq.nsmallest(n_candidates, heap):
            stale = g > g_best.get(state, math.inf) + EPS
            candidates.append((f, g, state, stale, lambda s=state: _path_to(parent, s)))
    open_lb = min((e[0] for e in heap), default=math.inf)
    return goal_path, best_cost, stopped, candidates, open_lb, expanded, generated


def _search_compiled(
    fast: tuple,
    problem: Problem,
    cp: Compiled,
    best_cost: float,
    max_states: int,
    deadline: float | None,
    dominate: bool,
    budget: Budget,
    n_candidates: int,
):
    """:func:`_search_python` by :mod:`.compiled`'s kernels (the same states, in the same order)."""
    from .compiled import Search, bound

    K, P = fast
    search = Search(K, P, problem.n, bound(K, P, problem.n, 0))
    st = search.run(best_cost, max_states, deadline, dominate)
    goal_path = None
    stopped = ""
    if st == K.GOAL:
        idx = int(search.out[0])
        goal_path, best_cost = search.path(idx), search.g(idx)
    elif st == K.STATES:
        stopped = f"state budget of {max_states} states reached"
    elif st < 0:
        stopped = f"time budget of {budget.time_s:g} s reached"
    candidates = []
    if stopped:
        for f, g, idx in search.open_entries(n_candidates):
            stale = g > search.g(idx) + EPS
            candidates.append((f, g, search.state(idx), stale, lambda i=idx: search.path(i)))
    return goal_path, best_cost, stopped, candidates, search.open_min(), search.expanded, search.generated


def astar(
    problem: Problem,
    objective: Objective,
    budget: Budget | None = None,
    dive_nodes: int = 2000,
    use_dominance: bool = True,
    final_dives: int = 20,
    engine: str = "auto",
) -> SearchOutcome:
    """Cheapest feasible sequence by A* with branch-and-bound pruning (see module docstring).

    engine: "python", "compiled" (:mod:`.compiled`, where it covers the problem) or "auto"
    (compiled when the kernels are loaded in this process; else the Python search, handed
    over to the compiled one after :data:`.compiled.AUTO_SWITCH_S`); both search the same
    states in the same order and return the same answer.
    """
    budget = budget or Budget()
    t0 = time.perf_counter()
    cp = compile_problem(problem, objective)
    start = (0, -1, -1, -1, 0)
    max_states = budget.max_states if budget.max_states is not None else 2_000_000
    # the search stops at SEARCH_SHARE of the time budget; the final dives use the rest
    deadline = None if budget.time_s is None else t0 + SEARCH_SHARE * budget.time_s
    end = None if budget.time_s is None else t0 + budget.time_s

    from .compiled import AUTO_SWITCH_S, may_switch, switch, tables, use_compiled

    K = use_compiled(problem, cp, engine, deadline)
    fast = (K, tables(problem, cp)) if K is not None else None
    best_cost = math.inf
    best_path: list[tuple[int, int, int]] | None = None
    # the constructive plan first (fast), then a dive that must beat it
    best_cost, best_path = _greedy_incumbent(problem, objective, cp, best_cost, best_path, deadline)
    dive = _dive(
        problem, cp, start, 0.0, dive_nodes, best_cost, deadline=_share(t0, budget, 0.3), fast=fast
    )
    if dive is not None and dive[0] < best_cost - EPS:
        best_cost, best_path = dive

    cd, ct, cl = cp.cd, cp.ct, cp.wl
    dominate = use_dominance and cd >= 0 and ct >= 0 and cl >= 0 and not cp.consec
    if fast is not None:
        found = _search_compiled(
            fast, problem, cp, best_cost, max_states, deadline, dominate, budget, 4 * final_dives
        )
    else:
        hand_over = None
        if may_switch(problem, cp, engine):
            hand_over = (time.perf_counter() + AUTO_SWITCH_S, lambda: switch(deadline))
        found = _search_python(
            problem, cp, best_cost, max_states, deadline, dominate, budget, 4 * final_dives,
            hand_over,
        )
        if found is None:  # handed over: the same search from the start, compiled
            K = switch(deadline)
            fast = (K, tables(problem, cp))
            found = _search_compiled(
                fast, problem, cp, best_cost, max_states, deadline, dominate, budget,
                4 * final_dives,
            )
    goal_path, goal_cost, stopped, candidates, open_lb, expanded, generated = found
    if goal_path is not None:
        best_cost = goal_cost

    if stopped and candidates:
        # improve the incumbent: dive from the most promising open states
        tried = 0
        # what is left of the time budget (the search stopped at SEARCH_SHARE of it)
        extra_deadline = end
        for f, g, state, stale, prefix in candidates:
            if tried >= final_dives or f >= best_cost - EPS:
                break
            if stale:
                continue
            tried += 1
            if extra_deadline is not None and time.perf_counter() > extra_deadline:
                break
            got = _dive(
                problem,
                cp,
                state,
                g,
                max(1000, dive_nodes // final_dives),
                best_cost,
                extra_deadline,
                fast=fast,
            )
            if got is not None and got[0] < best_cost - EPS:
                best_cost, best_path = got[0], prefix() + got[1]

    elapsed = time.perf_counter() - t0
    if goal_path is not None:
        path: list[tuple[int, int, int]] | None = goal_path
        optimal, lb = True, best_cost
    else:
        path = best_path
        if stopped:
            lb = min(best_cost, open_lb)
            optimal = bool(path is not None and lb >= best_cost - EPS)
        else:
            # open list exhausted: the incumbent (if any) is optimal; none means infeasible
            lb = best_cost
            optimal = path is not None
    if path is None:
        return SearchOutcome(
            None, None, None, math.inf, False, lb, expanded, generated, elapsed, stopped
        )
    seq = [p[0] for p in path]
    dirs = [p[1] for p in path]
    tools = [cp.tool_names[p[2]] if p[2] >= 0 else None for p in path]
    return SearchOutcome(
        seq, dirs, tools, best_cost, optimal, lb, expanded, generated, elapsed, stopped
    )


def layered_dp(
    problem: Problem,
    objective: Objective,
    budget: Budget | None = None,
    dive_nodes: int = 2000,
    use_dominance: bool = True,
) -> SearchOutcome:
    """Cheapest feasible sequence by dynamic programming over placed sets, layer by layer.

    Each layer holds the placed sets of one size; each set its labels
    ``(last part, direction, tool) -> cost``. Moves are computed once per set
    and applied to all its labels; labels whose bound reaches the incumbent, or
    that a cheaper label of the same set dominates, are dropped. Stopping
    early (budget) still proves ``min over the last layer of cost + bound``.
    """
    budget = budget or Budget()
    t0 = time.perf_counter()
    cp = compile_problem(problem, objective)
    n, full = problem.n, problem.full
    max_states = budget.max_states if budget.max_states is not None else 2_000_000
    deadline = None if budget.time_s is None else t0 + SEARCH_SHARE * budget.time_s
    best_cost = math.inf
    best_path = None
    # the constructive plan first (fast), then a dive that must beat it
    best_cost, best_path = _greedy_incumbent(problem, objective, cp, best_cost, best_path, deadline)
    dive = _dive(
        problem, cp, (0, -1, -1, -1, 0), 0.0, dive_nodes, best_cost, deadline=_share(t0, budget, 0.3)
    )
    if dive is not None and dive[0] < best_cost - EPS:
        best_cost, best_path = dive
    cd, ct, cl = max(cp.cd, 0.0), max(cp.ct, 0.0), abs(cp.wl)
    rule = cp.rule
    Label = tuple[int, int, int, int]  # (last part, direction, tool, merge context)
    layer: dict[int, dict[Label, tuple[float, tuple | None]]] = {0: {(-1, -1, -1, 0): (0.0, None)}}
    layers = [layer]
    total = 1
    expanded = generated = 0
    stopped = ""
    lb_cut = math.inf  # smallest bound among labels pruned by the budget
    # the least g + h over the kept labels of the current layer: every sequence passes
    # through a label of each layer (or one that a kept label dominates), so it is a bound
    cur_lb = cp.h(0, -1, -1, -1)
    for _k in range(n):
        nxt: dict[int, dict[Label, tuple[float, tuple | None]]] = {}
        for placed, labels in layer.items():
            expanded += 1
            if deadline is not None and time.perf_counter() > deadline:
                stopped = f"time budget of {budget.time_s:g} s reached"
                break
            moves = cp.moves_cache.pop(placed, None) or problem.feasible_moves(placed)
            for i, dirs in moves:
                child = placed | 1 << i
                base = cp.own[i]
                if cp.ws and placed:
                    base -= cp.ws * sum(s for j, s in cp.supp[i] if placed >> j & 1)
                if cp.aux and cp.wr and cp.aux_state(child) != cp.aux_state(placed):
                    base += cp.wr
                box = nxt.get(child)
                if box is None:
                    box = nxt[child] = {}
                nlp = i if cp.keep_last else -1
                for (lp, d, t, m), (g, _) in labels.items():
                    if cp.consec and not problem.follows(lp, d, i):
                        continue
                    b0 = g + base
                    if cp.uses_setup and lp >= 0:
                        b0 += cp.wtime * cp.setup.get((lp, i), 0.0)
                    for a in dirs[:1] if cp.free_d else dirs:
                        c1 = b0 + (cp.cd if d >= 0 and a != d else 0.0)
                        m2 = 0
                        if rule is not None:
                            merged, m2 = rule.step(m, placed, d, i, a)
                            if placed and not merged:
                                c1 += cp.wl
                        for tt, xt in cp.tool_iter[i]:
                            if tt < 0:
                                g2, ts = c1, t
                            else:
                                g2, ts = c1 + xt + (cp.ct if t >= 0 and tt != t else 0.0), tt
                            generated += 1
                            key = (nlp, a, ts, m2)
                            old = box.get(key)
                            if old is None or g2 < old[0] - EPS:
                                box[key] = (g2, (placed, (lp, d, t, m), i, a, tt))
        if stopped:
            lb_cut = cur_lb  # mid-layer: the bound of this layer, computed when it was built
            break
        # prune: bound against the incumbent, then dominance within a set (stopped by
        # the deadline, the rest stays unpruned: still valid labels)
        new_lb = math.inf
        pruned_all = True
        for c_no, child in enumerate(list(nxt)):
            if deadline is not None and c_no % 256 == 255 and time.perf_counter() > deadline:
                stopped = f"time budget of {budget.time_s:g} s reached"
                pruned_all = False
                break
            box = nxt[child]
            keep = {}
            for key, val in sorted(box.items(), key=lambda kv: kv[1][0]):
                f = val[0] + cp.h(child, key[0], key[1], key[2], -1, key[3])
                if f >= best_cost - EPS:
                    continue
                if use_dominance and any(
                    v[0]
                    + (cd if k[1] != key[1] else 0.0)
                    + (ct if k[2] != key[2] else 0.0)
                    + (cl if (k[1], k[3]) != (key[1], key[3]) else 0.0)
                    <= val[0] + EPS
                    and k[0] == key[0]
                    and (not cp.consec or k[1] == key[1])  # the next move depends on the direction
                    for k, v in keep.items()
                ):
                    continue
                keep[key] = val
                new_lb = min(new_lb, f)
            if keep:
                nxt[child] = keep
            else:
                del nxt[child]
        total += sum(len(b) for b in nxt.values())
        layer = nxt
        layers.append(layer)
        if not layer:
            break
        if total > max_states:
            stopped = f"state budget of {max_states} states reached"
        elif deadline is not None and time.perf_counter() > deadline:
            stopped = f"time budget of {budget.time_s:g} s reached"
        if pruned_all:
            cur_lb = new_lb
        if stopped and _k < n - 1:
            lb_cut = cur_lb
            break
    else:
        stopped = ""
    elapsed = time.perf_counter() - t0
    final = layers[-1].get(full) if len(layers) == n + 1 else None
    if final:
        key = min(final, key=lambda k: final[k][0])
        g = final[key][0]
        if g < best_cost - EPS or best_path is None:
            path = []
            placed, lab = full, key
            for k in range(n, 0, -1):
                _, back = layers[k][placed][lab]
                placed, lab, i, a, tt = back
                path.append((i, a, tt))
            path.reverse()
            best_cost, best_path = g, path
    if stopped:
        lb = min(best_cost, lb_cut)
        optimal = best_path is not None and lb >= best_cost - EPS
    else:
        lb, optimal = best_cost, best_path is not None
    if best_path is None:
        return SearchOutcome(
            None, None, None, math.inf, False, lb, expanded, generated, elapsed, stopped
        )
    seq = [p[0] for p in best_path]
    dirs = [p[1] for p in best_path]
    tools = [cp.tool_names[p[2]] if p[2] >= 0 else None for p in best_path]
    return SearchOutcome(
        seq, dirs, tools, best_cost, optimal, lb, expanded, generated, elapsed, stopped
    )


def _polish(
    problem: Problem, objective: Objective, out: SearchOutcome, seconds: float,
    rng: np.random.Generator, who: str = "A*",
) -> tuple[SearchOutcome, dict] | None:
    """The unproven answer ``out`` of the A* (or of ``who``, the run search) improved by lns
    (:class:`.lns.LargeNeighbourhoodSearch`, its own exact share off) in ``seconds``: the cheaper plan of the two, the larger
    of their proven bounds (both bound the same optimum) and ``optimal`` only where the bound
    meets the cost. None when too little time is left for lns to search, or lns finds nothing."""
    from .base import finish_reserve, searches_in
    from .lns import LargeNeighbourhoodSearch

    t0 = time.perf_counter()
    tag = "astar" if who == "A*" else "runs"  # the name of the first search's plan in the info
    seconds -= finish_reserve(problem)  # this function's and solve's evaluations
    if not searches_in(problem, "lns", seconds):
        return None
    try:
        r = LargeNeighbourhoodSearch(exact_share=0.0).solve(
            problem, objective, Budget(time_s=seconds), rng
        )
    except PlanningError:
        return None
    if r.sequence is None or not r.evaluation.feasible:
        return None
    const = objective.constant(problem)
    ev = r.evaluation
    info = {"lns_cost": ev.cost, "lns_s": round(time.perf_counter() - t0, 3)}
    if out.sequence is not None:
        info[f"{tag}_cost"] = out.cost + const
    lb = out.lower_bound
    if r.lower_bound is not None and math.isfinite(r.lower_bound):
        lb = max(lb, r.lower_bound - const)
    why = f"{who} {out.message or 'stopped'} at polish_at of the budget, then lns {info['lns_s']:g} s"
    elapsed = out.elapsed_s + time.perf_counter() - t0
    if out.sequence is not None:
        a_cost = evaluate(problem, objective, out.sequence, out.directions, out.tools).cost
        if a_cost <= ev.cost + EPS:  # lns found nothing better: the A*'s plan as it was
            lb = min(lb, out.cost)
            info["kept"] = tag
            return replace(out, lower_bound=lb, optimal=lb >= out.cost - EPS, elapsed_s=elapsed,
                           message=why), info
    cost = ev.cost - const
    lb = min(lb, cost)
    info["kept"] = "lns"
    polished = SearchOutcome(
        list(ev.sequence), list(ev.directions), list(ev.tools), cost, lb >= cost - EPS, lb,
        out.expanded, out.generated, elapsed, why,
    )
    return polished, info


def _better(out: SearchOutcome, other: SearchOutcome, elapsed: float) -> SearchOutcome:
    """The cheaper plan of two searches of one problem, with the larger of their proven bounds."""
    lb = max(out.lower_bound, other.lower_bound)
    best = other if other.sequence is not None and (out.sequence is None or other.cost < out.cost - EPS) else out
    lb = min(lb, best.cost)
    msg = "; then ".join(m for m in (f"run search {other.message}" if other.message else "", out.message) if m)
    return replace(best, lower_bound=lb, optimal=lb >= best.cost - EPS, elapsed_s=elapsed, message=msg,
                   expanded=out.expanded + other.expanded, generated=out.generated + other.generated)


def _by_runs(problem: Problem, objective: Objective, deadline: float, max_states: int,
             engine: str = "auto") -> SearchOutcome | None:
    """The run search (:mod:`.runs`: exact on monotone problems with change costs) until
    ``deadline``: a beam's plan, then A* over runs from it. None where it does not apply or
    finds no plan (an infeasible problem is left to the A*, whose diagnosis says why)."""
    from .runs import Tables, applies, beam, search

    t0 = time.perf_counter()
    cp = compile_problem(problem, objective)
    if applies(problem, objective, cp) is not None:
        return None
    tb = Tables(problem, cp)
    # a narrow beam's plan to prune by (a millisecond at 40 parts; wider beams are lns's, in
    # the polish: here they cost the proofs time, 0.9 s of 2.4 at random_model(40))
    b = beam(problem, objective, 16, min(deadline, t0 + 0.2 * (deadline - t0)), cp, tb)
    s = search(problem, objective, deadline, cp, tb, upper=b.cost, incumbent=b.sequence,
               max_states=max_states, engine=engine)
    if s.sequence is None:
        return None
    own = sum(cp.own)
    ev = evaluate(problem, objective, s.sequence)
    msg = "" if s.optimal else f"stopped after {s.states} states"
    return SearchOutcome(list(s.sequence), list(ev.directions), list(ev.tools), s.cost + own, s.optimal,
                         s.lower_bound + own, s.states, s.states, time.perf_counter() - t0, msg)


METHODS = ("astar", "dp", "cpsat")
ENGINES = ("auto", "compiled", "python")
#: share of a time budget the search may use; the final dives (A*) or the bound
#: over the last layer (DP) and the evaluation use the rest, so a run ends within it
SEARCH_SHARE = 0.9
#: share of a time budget the A* gets before lns polishes its unproven plan (``polish``):
#: beyond the A*'s reach its bound hardly moves (random_product(60, seed=1), 10 s: bound 8.0
#: at 3 s, 6 s and 10 s) while lns's windows and restarts keep improving the plan
POLISH_AT = 0.6


@register("exact")
class ExactPlanner(Planner):
    """A* / branch and bound: proven optimum, or best found with lower bound and gap."""

    description = (
        "A* with a consistent bound and branch and bound over placed sets (proves optimality),"
        " or over runs where that is exact (monotone problems, change costs); under a time"
        " budget, lns polishes a plan it has not proven by polish_at of it"
    )
    defaults = {
        "method": "astar",
        "dive_nodes": 2000,
        "dominance": True,
        "max_states": 2_000_000,
        "final_dives": 20,
        "workers": 2,  # method=cpsat: CP-SAT search workers (at most 2)
        "engine": "auto",  # method=astar: "compiled" (numba, planner/compiled.py), "python" or "auto"
        # method=astar under a time budget: when the A* has not proven the optimum by polish_at
        # of the budget, lns (planner/lns.py) improves the plan for the rest; false: the A* alone
        "polish": True,
        "polish_at": POLISH_AT,
        # method=astar, where the run search is exact (runs.py: monotone problems, change costs):
        # it takes the A*'s place under a time budget (to polish_at, then lns polishes); without
        # one it runs for runs_s seconds, then the A* runs on and the better plan and bound are
        # kept; at most runs_states states; false: the A* alone
        "runs": True,
        "runs_s": 5.0,
        "runs_states": 500_000,
        "runs_max_n": 300,  # ... on problems of at most this many parts (beyond, lns's beams in the polish)
    }

    def solve(
        self, problem: Problem, objective: Objective, budget: Budget, rng: np.random.Generator
    ) -> Result:
        b = Budget(
            time_s=budget.time_s,
            iterations=budget.iterations,
            evaluations=budget.evaluations,
            max_states=budget.max_states or int(self.params["max_states"]),
        )
        method = self.params["method"]
        if method not in METHODS:
            raise OptionError(f"exact: unknown method {method!r}; valid: {', '.join(METHODS)}")
        if self.params["engine"] not in ENGINES:
            raise OptionError(
                f"exact: unknown engine {self.params['engine']!r}; valid: {', '.join(ENGINES)}"
            )
        if method == "cpsat":
            if problem.consecutive:
                raise OptionError("exact: method cpsat does not model consecutive interference "
                                  "(the model's consecutive_interference): use method astar or dp")
            from .cpsat import plan_cpsat

            return plan_cpsat(problem, objective, budget, rng, dict(self.params))
        polish_info: dict | None = None
        runs_info: dict | None = None
        if method == "dp":
            out = layered_dp(
                problem,
                objective,
                b,
                int(self.params["dive_nodes"]),
                bool(self.params["dominance"]),
            )
        else:
            polish = self.params["polish"]
            if not isinstance(polish, bool):
                raise OptionError(f"exact: polish must be true or false, got {polish!r}")
            at = self.params["polish_at"]
            if isinstance(at, bool) or not isinstance(at, (int, float)) or not 0 < at <= 1:
                raise OptionError(f"exact: polish_at must be a share of the budget in (0, 1], got {at!r}")
            # the levels term is not windowed by lns (it would hand back its start plan)
            polishing = polish and b.time_s is not None and at < 1 and not objective.uses_levels()
            t0 = time.perf_counter()
            first = None
            if self.params["runs"] and problem.n <= int(self.params["runs_max_n"]):
                # under a time budget the run search takes the A*'s place (it is the stronger search
                # where it applies): until polish_at when polishing, else the A*'s share
                share = at if polishing else SEARCH_SHARE
                until = t0 + (share * b.time_s if b.time_s is not None else float(self.params["runs_s"]))
                first = _by_runs(problem, objective, until,
                                 min(b.max_states, int(self.params["runs_states"])), str(self.params["engine"]))
                if first is not None:
                    runs_info = {"cost": first.cost + objective.constant(problem), "states": first.expanded,
                                 "s": round(first.elapsed_s, 3), "proven": first.optimal,
                                 "kept": True}
                if b.time_s is not None:
                    b = replace(b, time_s=max(b.time_s - (time.perf_counter() - t0), 0.0))
            a_budget = b
            if polishing:
                a_budget = Budget(time_s=at * b.time_s, iterations=b.iterations,
                                  evaluations=b.evaluations, max_states=b.max_states)
            if first is not None and (first.optimal or b.time_s is not None):
                out = first
                if polishing and not out.optimal:
                    got = _polish(problem, objective, out, b.time_s, rng, "run search")
                    if got is not None:
                        out, polish_info = got
                        runs_info["kept"] = polish_info["kept"] == "runs"
            else:
                t1 = time.perf_counter()
                out = astar(
                    problem,
                    objective,
                    a_budget,
                    int(self.params["dive_nodes"]),
                    bool(self.params["dominance"]),
                    int(self.params["final_dives"]),
                    str(self.params["engine"]),
                )
                if polishing and not out.optimal and (out.sequence is not None or out.message):
                    got = _polish(problem, objective, out, b.time_s - (time.perf_counter() - t1), rng)
                    if got is not None:
                        out, polish_info = got
                if first is not None:
                    out = _better(out, first, time.perf_counter() - t0)
                    runs_info["kept"] = out.sequence == first.sequence
        if out.sequence is None:
            if out.message:
                raise PlanningError(
                    f"exact planner: {out.message} before any feasible sequence was found;"
                    " raise the budget or try a metaheuristic"
                )
            from .diagnosis import diagnose

            diag = diagnose(problem)
            raise InfeasibleError("no feasible sequence: " + diag.summary(), diag)
        ev = evaluate(problem, objective, out.sequence, out.directions, out.tools)
        const = objective.constant(problem)
        lb = out.lower_bound + const
        gap = None
        if math.isfinite(lb):
            gap = relative_gap(ev.cost, lb)
        if out.optimal:
            msg = f"proven optimal: cost {ev.cost:g}"
        else:
            msg = f"{out.message}; best cost {ev.cost:g}, lower bound {lb:g}, gap {100 * (gap or 0):.1f}%"
        return Result(
            sequence=out.sequence,
            evaluation=ev,
            planner=self.name,
            success=True,
            message=msg,
            iterations=out.expanded,
            elapsed_s=out.elapsed_s,
            seed=None,
            optimal=out.optimal,
            lower_bound=lb,
            gap=0.0 if out.optimal else gap,
            params=dict(self.params),
            extra={
                "method": method,
                "states_expanded": out.expanded,
                "states_generated": out.generated,
                **({"polish": polish_info} if polish_info is not None else {}),
                **({"runs": runs_info} if runs_info is not None else {}),
            },
        )
