"""Exact planner: A* / branch and bound over placed sets, with a proven optimum or a gap.

A search state is ``(S, last part, last direction, tool in hand)``: ``S`` the
placed set as a bitset, the last part only when the objective has
task-to-task setup times (seed 003). Every objective of :mod:`.objective` is
a sum of step costs, so the best path from the empty set to the full set is
the optimum. The heuristic is a consistent lower bound on the cost still to
come (so the reduced step costs are non-negative and the first goal popped is
optimal, even with seed 002's negative stability credits):

- per remaining part: its least possible own cost (task time, minimum setup
  time into it, its largest possible stability credit);
- direction changes: parts with a single allowed direction force their
  directions; every forced direction not yet in hand costs one change
  (one fewer before the first step);
- tool changes: a family of part classes with pairwise disjoint candidate
  sets, each still to be served, costs one change each, the same way.

A greedy dive first gives an incumbent; children whose bound reaches it are
pruned (branch and bound). States dominated by a cheaper state of the same
placed set (cheaper by more than one direction and one tool change) are
dropped. Under a state or time budget the search stops with the best
sequence known, the smallest bound on the open list as a proven lower bound,
and the gap between them.
"""

from __future__ import annotations

import heapq
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InfeasibleError, PlanningError
from .base import Budget, Planner, Result, register
from .objective import Objective, evaluate
from .problem import Problem

log = logging.getLogger(__name__)

EPS = 1e-9  # costs are sums of a few floats; ties closer than this are equal


@dataclass
class Compiled:
    """Per-part tables of one (problem, objective) pair for fast step costs and bounds."""

    n: int
    cd: float  # cost of one direction change (weight + reorientation time)
    ct: float  # cost of one tool change
    wr: float
    wtime: float
    ws: float
    uses_setup: bool
    tool_names: list[str]
    tools: list[list[int]]  # per part: candidate tool indices ([-1]: none)
    tool_mask: list[int]  # per part: bitmask over tool indices (0: none)
    tool_extra: list[list[float]]  # per part and candidate: time cost above the least
    own: list[float]  # per part: direction/tool-independent time cost
    supp: list[list[tuple[int, int]]]  # per part: (j, s_ij != 0)
    base_lb: list[float]  # per part: lower bound on its step cost (setup excluded)
    setup_lb: list[float]  # per part: least setup time cost into it
    dir_opts: list[list[tuple[int, int]]]  # per part: (direction bit, mask of parts blocking it)
    monotone: bool  # blocking only grows with the placed set (no auxiliary resources)
    tool_block: list[int] | None  # per part: parts that would obstruct its fastening tool
    aux: list[tuple[int, int]]  # (part bit, release mask)
    setup: dict[tuple[int, int], float] = field(default_factory=dict)
    dir_order: list[int] = field(default_factory=list)  # parts, fewest allowed directions first
    tool_order: list[int] = field(default_factory=list)  # tooled parts, fewest candidates first
    want_d: bool = True
    dir_masks: list[int] = field(default_factory=list)  # per part: allowed directions as bits
    dir_chains: list[list[int]] = field(default_factory=list)  # precedence chains (see _chains)
    tool_chains: list[list[int]] = field(default_factory=list)
    dir_chain_masks: list[int] = field(default_factory=list)
    tool_chain_masks: list[int] = field(default_factory=list)
    incremental: bool = False  # direction sets are static: bounds update from the parent's
    obstructs_tool: list[int] = field(default_factory=list)  # per part: fasteners it would obstruct
    cache: dict[int, tuple | None] = field(default_factory=dict)
    moves_cache: dict[int, list[tuple[int, list[int]]]] = field(default_factory=dict)
    cache_limit: int = 4_000_000

    def aux_state(self, placed: int) -> int:
        out = 0
        for k, (pbit, rel) in enumerate(self.aux):
            if placed & pbit and rel & ~placed:
                out |= 1 << k
        return out

    def set_info(self, placed: int) -> tuple | None:
        """Bound data of a placed set (cached): static sum, direction and tool families.

        Returns None for a dead end (a remaining part can never go in).
        """
        info = self.cache.get(placed, False)
        if info is not False:
            return info
        lb = 0.0
        kd = ud = kt = ut = fdm = ftm = 0
        mono = self.monotone
        tb = self.tool_block
        for i in self.dir_order:
            if placed >> i & 1:
                continue
            lb += self.base_lb[i]
            if tb is not None and tb[i] & placed:
                info = None  # its fastening tool can never get in again
                break
            if self.want_d:
                m = 0
                for bit, bm in self.dir_opts[i]:
                    if not bm & placed:
                        m |= bit
                if not m and mono:
                    info = None
                    break
                if m and not m & ud:
                    ud |= m
                    kd += 1
                    fdm |= 1 << i
        else:
            if self.ct > 0:
                kt, ut, ftm = self._tool_family(placed)
            dch = (
                [_chain_count(c, self.dir_masks, placed) for c in self.dir_chains]
                if self.cd > 0
                else []
            )
            tch = (
                [_chain_count(c, self.tool_mask, placed) for c in self.tool_chains]
                if self.ct > 0
                else []
            )
            info = (lb, kd, ud, kt, ut, dch, tch, fdm, ftm)
        if len(self.cache) < self.cache_limit:
            self.cache[placed] = info
        return info

    def _tool_family(self, placed: int) -> tuple[int, int, int]:
        kt = ut = ftm = 0
        for i in self.tool_order:
            if not placed >> i & 1:
                m = self.tool_mask[i]
                if not m & ut:
                    ut |= m
                    kt += 1
                    ftm |= 1 << i
        return kt, ut, ftm

    def child_info(self, parent: int, part: int) -> tuple | None:
        """:meth:`set_info` of ``parent | part`` updated from the parent's, when that is exact.

        With static direction sets (no blocking, no resources) the greedy
        families only change when ``part`` was a member, and a chain's count
        only when ``part`` is on it; everything else carries over.
        """
        child = parent | 1 << part
        info = self.cache.get(child, False)
        if info is not False:
            return info
        pinfo = self.cache.get(parent, False)
        if not self.incremental or not pinfo:
            return self.set_info(child)
        lb, kd, ud, kt, ut, dch, tch, fdm, ftm = pinfo
        if self.obstructs_tool[part] & ~child:
            info = None  # it now sits in a remaining fastener's tool volume
        else:
            lb -= self.base_lb[part]
            if fdm >> part & 1:
                kd = ud = fdm = 0
                for i in self.dir_order:
                    if not child >> i & 1:
                        m = self.dir_masks[i]
                        if not m & ud:
                            ud |= m
                            kd += 1
                            fdm |= 1 << i
            if self.ct > 0 and ftm >> part & 1:
                kt, ut, ftm = self._tool_family(child)
            if dch:
                dch = [
                    _chain_count(c, self.dir_masks, child) if cm >> part & 1 else old
                    for c, cm, old in zip(self.dir_chains, self.dir_chain_masks, dch, strict=True)
                ]
            if tch:
                tch = [
                    _chain_count(c, self.tool_mask, child) if cm >> part & 1 else old
                    for c, cm, old in zip(self.tool_chains, self.tool_chain_masks, tch, strict=True)
                ]
            info = (lb, kd, ud, kt, ut, dch, tch, fdm, ftm)
        if len(self.cache) < self.cache_limit:
            self.cache[child] = info
        return info

    def h(self, placed: int, lp: int, d: int, t: int, parent: int = -1) -> float:
        """Lower bound on the cost still to come from state (placed, last part, d, t).

        Per remaining part its least own cost; then, for direction changes, a
        family of remaining parts whose still-open direction sets are pairwise
        disjoint needs that many distinct directions (one fewer if the one in
        hand serves a member, or before the first step); the same for tools.
        Without auxiliary resources blocking only grows, so a remaining part
        with no open direction left makes the state a dead end (infinite bound).
        """
        if parent >= 0:
            info = self.child_info(parent, (placed & ~parent).bit_length() - 1)
        else:
            info = self.set_info(placed)
        if info is None:
            return math.inf
        lb, kd, ud, kt, ut, dch, tch, _, _ = info
        if self.uses_setup:
            rest = [i for i in range(self.n) if not placed >> i & 1]
            lb += sum(self.setup_lb[i] for i in rest)
            if lp < 0 and rest:
                lb -= max(self.setup_lb[i] for i in rest)  # the first part placed pays no setup
        if kd or dch:
            v = kd - 1 if d < 0 or ud >> d & 1 else kd
            for cnt, first in dch:
                w = cnt + (1 if d >= 0 and first and not first >> d & 1 else 0)
                if w > v:
                    v = w
            lb += self.cd * max(v, 0)
        if kt or tch:
            v = kt - 1 if t < 0 or ut >> t & 1 else kt
            for cnt, first in tch:
                w = cnt + (1 if t >= 0 and first and not first >> t & 1 else 0)
                if w > v:
                    v = w
            lb += self.ct * max(v, 0)
        return lb


def _chain_count(chain: list[int], masks: list[int], placed: int) -> tuple[int, int]:
    """Changes needed to serve the unplaced parts of a precedence chain in order.

    Greedy: keep the items common to consecutive parts; when none is left, one
    change. Returns (changes, item set of the first unplaced part). The parts of
    a chain are placed in chain order, so these changes happen between them and
    one more is needed before the first when the item in hand does not serve it.
    """
    inter = -1
    cnt = 0
    first = 0
    for p in chain:
        if placed >> p & 1:
            continue
        m = masks[p]
        if not first:
            first = m
        x = inter & m
        if x:
            inter = x
        else:
            cnt += 1
            inter = m
    return cnt, first


def _chains(masks: list[int], pred: list[int], k: int = 8) -> list[list[int]]:
    """Up to ``k`` precedence chains with the most forced changes of item (tool or direction).

    Longest path over the transitive precedence order, an edge counting 1 when
    the two parts share no item. Empty when the precedence has a cycle.
    """
    n = len(masks)
    indeg = [bin(pred[i]).count("1") for i in range(n)]
    succ: list[list[int]] = [[] for _ in range(n)]
    for i in range(n):
        for j in range(n):
            if pred[i] >> j & 1:
                succ[j].append(i)
    order = [i for i in range(n) if indeg[i] == 0]
    for i in order:
        for s in succ[i]:
            indeg[s] -= 1
            if indeg[s] == 0:
                order.append(s)
    if len(order) < n:
        return []
    anc = [0] * n
    for i in order:
        m = 0
        for j in range(n):
            if pred[i] >> j & 1:
                m |= anc[j] | 1 << j
        anc[i] = m
    best = [-1] * n
    par = [-1] * n
    for i in order:
        if not masks[i]:
            continue
        best[i] = 0
        a = anc[i]
        while a:
            low = a & -a
            j = low.bit_length() - 1
            a ^= low
            if best[j] >= 0:
                v = best[j] + (0 if masks[j] & masks[i] else 1)
                if v > best[i]:
                    best[i], par[i] = v, j
    out = []
    for e in sorted(range(n), key=lambda i: (-best[i], i))[:k]:
        if best[e] <= 0:
            break
        c = [e]
        while par[c[-1]] >= 0:
            c.append(par[c[-1]])
        out.append(c[::-1])
    return out


def compile_problem(problem: Problem, objective: Objective) -> Compiled:
    w = objective.weights
    wtime = float(w["time"])
    cd = float(w["direction_changes"]) + wtime * objective.reorientation_s
    ct = float(w["tool_changes"]) + wtime * objective.tool_change_s
    wr = float(w["resource_changes"])
    ws = float(w["stability"])
    names: list[str] = []
    for c in problem.tool_candidates:
        for x in c:
            if x not in names:
                names.append(x)
    tools = [[names.index(x) for x in c] or [-1] for c in problem.tool_candidates]
    tool_mask = [sum(1 << k for k in ts if k >= 0) for ts in tools]
    # extra time of each candidate tool over the part's least time, aligned with ``tools``
    tool_extra = [
        [
            wtime * (problem.step_time(i, names[k]) - float(problem.task_time_s[i]))
            if k >= 0
            else 0.0
            for k in tools[i]
        ]
        for i in range(problem.n)
    ]
    n = problem.n
    setup = dict(problem.setup_s) if objective.uses_setup(problem) else {}
    own = [wtime * float(problem.task_time_s[i]) for i in range(n)]
    sv = problem.support_value if problem.support_value is not None else np.zeros((n, n), int)
    supp = [[(j, int(sv[i, j])) for j in range(n) if j != i and sv[i, j]] for i in range(n)]
    base_lb, setup_lb = [], []
    for i in range(n):
        lb = own[i]
        credit = sum(s for _, s in supp[i])
        if ws > 0:
            lb -= ws * credit
        lb += min(0.0, cd) + min(0.0, ct) + min(0.0, wr)
        base_lb.append(lb)
        sl = 0.0
        if setup and wtime > 0:
            sl = wtime * min([setup.get((j, i), 0.0) for j in range(n) if j != i] or [0.0])
        setup_lb.append(sl)
    dir_opts = []
    for i in range(n):
        opts = []
        for a in problem.allowed[i]:
            m = problem.block_mask[a][i]
            if problem.grasp_block is not None:
                m |= problem.grasp_block[a][i]
            opts.append((1 << a, m))
        dir_opts.append(opts)
    aux = [(1 << r.part, r.release_mask) for r in problem.aux]
    dir_masks = [sum(1 << a for a in al) for al in problem.allowed]
    # the base part goes first whatever precedence says, so its own predecessors are void
    pred = list(problem.pred_mask)
    if problem.base is not None:
        pred[problem.base] = 0
    dir_chains = _chains(dir_masks, pred) if cd > 0 else []
    tool_chains = _chains(tool_mask, pred) if ct > 0 else []
    static = not problem.aux and all(m == 0 for opts in dir_opts for _, m in opts)
    obstructs_tool = [0] * n
    for j, m in enumerate(problem.tool_block_mask or []):
        for k in range(n):
            if m >> k & 1:
                obstructs_tool[k] |= 1 << j
    return Compiled(
        n=n,
        cd=cd,
        ct=ct,
        wr=wr,
        wtime=wtime,
        ws=ws,
        uses_setup=bool(setup),
        tool_names=names,
        tools=tools,
        tool_mask=tool_mask,
        tool_extra=tool_extra,
        own=own,
        supp=supp,
        base_lb=base_lb,
        setup_lb=setup_lb,
        dir_opts=dir_opts,
        monotone=not problem.aux,
        tool_block=problem.tool_block_mask,
        dir_order=sorted(range(n), key=lambda i: (len(problem.allowed[i]), i)),
        tool_order=sorted(
            (i for i in range(n) if tool_mask[i]), key=lambda i: (tool_mask[i].bit_count(), i)
        ),
        want_d=cd > 0 or not problem.aux,
        dir_masks=dir_masks,
        dir_chains=dir_chains,
        tool_chains=tool_chains,
        dir_chain_masks=[sum(1 << i for i in c) for c in dir_chains],
        tool_chain_masks=[sum(1 << i for i in c) for c in tool_chains],
        incremental=static,
        obstructs_tool=obstructs_tool,
        aux=aux,
        setup=setup,
    )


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


def _children(problem: Problem, cp: Compiled, placed: int, lp: int, d: int, t: int):
    """Yield (step cost, part, direction, tool index chosen, tool state after) for every move."""
    aux_before = cp.aux_state(placed) if cp.aux and cp.wr else 0
    moves = cp.moves_cache.get(placed)
    if moves is None:
        moves = problem.feasible_moves(placed)
        if len(cp.moves_cache) < cp.cache_limit:
            cp.moves_cache[placed] = moves
    for i, dirs in moves:
        base = cp.own[i]
        if cp.ws and placed:
            base -= cp.ws * sum(s for j, s in cp.supp[i] if placed >> j & 1)
        if cp.aux and cp.wr and cp.aux_state(placed | 1 << i) != aux_before:
            base += cp.wr
        if cp.uses_setup and lp >= 0:
            base += cp.wtime * cp.setup.get((lp, i), 0.0)
        for a in dirs:
            c1 = base + (cp.cd if d >= 0 and a != d else 0.0)
            for tt, xt in zip(cp.tools[i], cp.tool_extra[i], strict=True):
                if tt < 0:
                    yield c1, i, a, -1, t
                else:
                    yield c1 + xt + (cp.ct if t >= 0 and tt != t else 0.0), i, a, tt, tt


def _dive(
    problem: Problem,
    cp: Compiled,
    start,
    g0: float,
    node_limit: int,
    bound: float = math.inf,
    deadline: float | None = None,
):
    """Depth-first completion from ``start``, cheapest bound first: (cost, path) or None."""
    full = problem.full

    def ordered(state, g):
        placed, lp, d, t = state
        ch = []
        for c, i, a, tt, ts in _children(problem, cp, placed, lp, d, t):
            f = g + c + cp.h(placed | 1 << i, i, a, ts, placed)
            if f < bound - EPS:
                ch.append((f, c, i, a, tt, ts))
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
            if path:
                path.pop()
            continue
        nodes += 1
        if nodes > node_limit or (
            deadline is not None and nodes % 64 == 0 and time.perf_counter() > deadline
        ):
            return None
        _, c, i, a, tt, ts = nxt
        child = (state[0] | 1 << i, i if cp.uses_setup else -1, a, ts)
        path.append((i, a, tt))
        stack.append((child, g + c, ordered(child, g + c)))
    return None


def _dominated(
    labels: dict[tuple[int, int], float], d: int, t: int, g: float, cd: float, ct: float
) -> bool:
    """Whether a kept label of the same placed set is at least as good as (d, t, g).

    A label (d', t', g') can copy any continuation of (d, t), paying at most
    one direction change and one tool change more, so it dominates when
    ``g' + cd [d' != d] + ct [t' != t] <= g``.
    """
    for (d2, t2), g2 in labels.items():
        if g2 + (cd if d2 != d else 0.0) + (ct if t2 != t else 0.0) <= g + EPS:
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


def astar(
    problem: Problem,
    objective: Objective,
    budget: Budget | None = None,
    dive_nodes: int = 20000,
    use_dominance: bool = True,
    final_dives: int = 20,
) -> SearchOutcome:
    """Cheapest feasible sequence by A* with branch-and-bound pruning (see module docstring)."""
    budget = budget or Budget()
    t0 = time.perf_counter()
    cp = compile_problem(problem, objective)
    full = problem.full
    start = (0, -1, -1, -1)
    max_states = budget.max_states if budget.max_states is not None else 2_000_000
    deadline = None if budget.time_s is None else t0 + budget.time_s

    best_cost = math.inf
    best_path: list[tuple[int, int, int]] | None = None
    dive = _dive(problem, cp, start, 0.0, dive_nodes, deadline=deadline)
    if dive is not None:
        best_cost, best_path = dive

    g_best: dict[tuple[int, int, int, int], float] = {start: 0.0}
    parent: dict[tuple[int, int, int, int], tuple] = {start: (None, -1, -1, -1)}
    # per (placed set, last part): (direction, tool) -> cost of the labels kept
    set_labels: dict[tuple[int, int], dict[tuple[int, int], float]] = {}
    cd, ct = cp.cd, cp.ct
    dominate = use_dominance and cd >= 0 and ct >= 0
    h0 = cp.h(0, -1, -1, -1)
    heap: list[tuple[float, int, int, float, tuple[int, int, int, int]]] = [(h0, 0, 0, 0.0, start)]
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
        placed, lp, d, t = state
        if placed == full:
            goal_state = state
            best_cost = g
            break
        expanded += 1
        if expanded % 64 == 0:
            if len(g_best) > max_states:
                stopped = f"state budget of {max_states} states reached"
            elif deadline is not None and time.perf_counter() > deadline:
                stopped = f"time budget of {budget.time_s:g} s reached"
            if stopped:
                heapq.heappush(heap, (f, negdepth, 0, g, state))
                break
        for c, i, a, tt, ts in _children(problem, cp, placed, lp, d, t):
            generated += 1
            g2 = g + c
            child_placed = placed | 1 << i
            key = (child_placed, i if cp.uses_setup else -1, a, ts)
            old = g_best.get(key)
            if old is not None and old <= g2 + EPS:
                continue
            labels = None
            if dominate:
                sk = (child_placed, key[1])
                labels = set_labels.get(sk)
                if labels is not None and _dominated(labels, a, ts, g2, cd, ct):
                    continue
            f2 = g2 + cp.h(child_placed, key[1], a, ts, placed)
            if f2 >= best_cost - EPS:
                continue
            if dominate:
                if labels is None:
                    labels = set_labels[sk] = {}
                labels[(a, ts)] = g2
            g_best[key] = g2
            parent[key] = (state, i, a, tt)
            counter += 1
            heapq.heappush(heap, (f2, negdepth - 1, counter, g2, key))

    if stopped and heap:
        # improve the incumbent: dive from the most promising open states
        tried = 0
        # a tenth of the time budget (at least half a second) for these dives
        extra_deadline = None
        if budget.time_s is not None:
            extra_deadline = time.perf_counter() + max(0.5, 0.1 * budget.time_s)
        for f, _, _, g, state in heapq.nsmallest(4 * final_dives, heap):
            if tried >= final_dives or f >= best_cost - EPS:
                break
            if g > g_best.get(state, math.inf) + EPS:
                continue
            tried += 1
            if extra_deadline is not None and time.perf_counter() > extra_deadline:
                break
            got = _dive(
                problem,
                cp,
                state,
                g,
                max(200, dive_nodes // final_dives),
                best_cost,
                extra_deadline,
            )
            if got is not None and got[0] < best_cost - EPS:
                best_cost, best_path = got[0], _path_to(parent, state) + got[1]

    elapsed = time.perf_counter() - t0
    if goal_state is not None:
        path: list[tuple[int, int, int]] | None = _path_to(parent, goal_state)
        optimal, lb = True, best_cost
    else:
        path = best_path
        if stopped:
            lb = min(best_cost, min((e[0] for e in heap), default=best_cost))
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
    dive_nodes: int = 20000,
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
    deadline = None if budget.time_s is None else t0 + budget.time_s
    best_cost = math.inf
    best_path = None
    dive = _dive(problem, cp, (0, -1, -1, -1), 0.0, dive_nodes, deadline=deadline)
    if dive is not None:
        best_cost, best_path = dive
    cd, ct = max(cp.cd, 0.0), max(cp.ct, 0.0)
    Label = tuple[int, int, int]
    layer: dict[int, dict[Label, tuple[float, tuple | None]]] = {0: {(-1, -1, -1): (0.0, None)}}
    layers = [layer]
    total = 1
    expanded = generated = 0
    stopped = ""
    lb_cut = math.inf  # smallest bound among labels pruned by the budget
    for _k in range(n):
        nxt: dict[int, dict[Label, tuple[float, tuple | None]]] = {}
        for placed, labels in layer.items():
            expanded += 1
            if expanded % 64 == 0 and deadline is not None and time.perf_counter() > deadline:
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
                nlp = i if cp.uses_setup else -1
                for (lp, d, t), (g, _) in labels.items():
                    b0 = g + base
                    if cp.uses_setup and lp >= 0:
                        b0 += cp.wtime * cp.setup.get((lp, i), 0.0)
                    for a in dirs:
                        c1 = b0 + (cp.cd if d >= 0 and a != d else 0.0)
                        for tt, xt in zip(cp.tools[i], cp.tool_extra[i], strict=True):
                            if tt < 0:
                                g2, ts = c1, t
                            else:
                                g2, ts = c1 + xt + (cp.ct if t >= 0 and tt != t else 0.0), tt
                            generated += 1
                            key = (nlp, a, ts)
                            old = box.get(key)
                            if old is None or g2 < old[0] - EPS:
                                box[key] = (g2, (placed, (lp, d, t), i, a, tt))
        # prune: bound against the incumbent, then dominance within a set
        for child in list(nxt):
            box = nxt[child]
            keep = {}
            for key, val in sorted(box.items(), key=lambda kv: kv[1][0]):
                f = val[0] + cp.h(child, key[0], key[1], key[2])
                if f >= best_cost - EPS:
                    continue
                if use_dominance and any(
                    v[0] + (cd if k[1] != key[1] else 0.0) + (ct if k[2] != key[2] else 0.0)
                    <= val[0] + EPS
                    and k[0] == key[0]
                    for k, v in keep.items()
                ):
                    continue
                keep[key] = val
            if keep:
                nxt[child] = keep
            else:
                del nxt[child]
        if stopped:
            # mid-layer: every complete sequence passes through a label of this layer
            for child, box in layer.items():
                for key, (g, _) in box.items():
                    lb_cut = min(lb_cut, g + cp.h(child, key[0], key[1], key[2]))
            break
        total += sum(len(b) for b in nxt.values())
        layer = nxt
        layers.append(layer)
        if not layer:
            break
        if total > max_states:
            stopped = f"state budget of {max_states} states reached"
        elif deadline is not None and time.perf_counter() > deadline:
            stopped = f"time budget of {budget.time_s:g} s reached"
        if stopped and _k < n - 1:
            for child, box in layer.items():
                for key, (g, _) in box.items():
                    lb_cut = min(lb_cut, g + cp.h(child, key[0], key[1], key[2]))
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


METHODS = ("astar", "dp")


@register("exact")
class ExactPlanner(Planner):
    """A* / branch and bound: proven optimum, or best found with lower bound and gap."""

    description = (
        "A* with a consistent bound and branch and bound over placed sets (proves optimality)"
    )
    defaults = {
        "method": "astar",
        "dive_nodes": 20000,
        "dominance": True,
        "max_states": 2_000_000,
        "final_dives": 20,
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
            raise PlanningError(f"exact: unknown method {method!r}; valid: {', '.join(METHODS)}")
        if method == "dp":
            out = layered_dp(
                problem,
                objective,
                b,
                int(self.params["dive_nodes"]),
                bool(self.params["dominance"]),
            )
        else:
            out = astar(
                problem,
                objective,
                b,
                int(self.params["dive_nodes"]),
                bool(self.params["dominance"]),
                int(self.params["final_dives"]),
            )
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
            gap = max(0.0, (ev.cost - lb) / max(abs(ev.cost), 1.0))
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
            },
        )
