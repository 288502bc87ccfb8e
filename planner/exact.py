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

from ..errors import InfeasibleError
from .base import Budget, Planner, Result, register
from .objective import Objective, evaluate
from .problem import Problem, bits

log = logging.getLogger(__name__)

EPS = 1e-9  # costs are sums of a few floats; ties closer than this are equal


@dataclass
class Compiled:
    """Per-part tables of one (problem, objective) pair for fast step costs."""

    cd: float  # cost of one direction change (weight + reorientation time)
    ct: float  # cost of one tool change
    wr: float
    wtime: float
    ws: float
    uses_setup: bool
    tool_names: list[str]
    tools: list[list[int]]  # per part: candidate tool indices ([-1]: none)
    own: list[float]  # per part: direction/tool-independent time cost
    supp: list[list[tuple[int, int]]]  # per part: (j, s_ij != 0)
    base_lb: list[float]  # per part: lower bound on its step cost
    forced: list[int]  # per direction: mask of parts forced to it
    classes: list[tuple[int, frozenset[int]]]  # (mask of parts, tool set), pairwise disjoint
    aux: list[tuple[int, int]]  # (part bit, release mask)
    setup: dict[tuple[int, int], float] = field(default_factory=dict)

    def aux_state(self, placed: int) -> int:
        out = 0
        for k, (pbit, rel) in enumerate(self.aux):
            if placed & pbit and rel & ~placed:
                out |= 1 << k
        return out

    def h(self, rest: int, d: int, t: int) -> float:
        """Lower bound on the cost of placing the parts of ``rest`` from state (d, t)."""
        lb = 0.0
        for i in bits(rest):
            lb += self.base_lb[i]
        if self.cd > 0:
            k = 0
            have = False
            for a, m in enumerate(self.forced):
                if m & rest:
                    k += 1
                    have = have or a == d
            if k:
                lb += self.cd * (k - 1 if d < 0 or have else k)
        if self.ct > 0 and self.classes:
            k = 0
            have = False
            for m, ts in self.classes:
                if m & rest:
                    k += 1
                    have = have or t in ts
            if k:
                lb += self.ct * (k - 1 if t < 0 or have else k)
        return lb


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
    n = problem.n
    setup = dict(problem.setup_s) if objective.uses_setup(problem) else {}
    own = [wtime * float(problem.task_time_s[i]) for i in range(n)]
    sv = problem.support_value if problem.support_value is not None else np.zeros((n, n), int)
    supp = [[(j, int(sv[i, j])) for j in range(n) if j != i and sv[i, j]] for i in range(n)]
    base_lb = []
    for i in range(n):
        lb = own[i]
        if setup:
            lb += wtime * min(
                [setup.get((j, i), 0.0) for j in range(n) if j != i] or [0.0]
            )  # minimum setup into i
        credit = sum(s for _, s in supp[i])
        lb -= ws * credit if ws > 0 else 0.0
        lb += min(0.0, cd) + min(0.0, ct) + min(0.0, wr)
        base_lb.append(lb)
    forced = [0] * len(problem.direction_names)
    for i, al in enumerate(problem.allowed):
        if len(al) == 1:
            forced[al[0]] |= 1 << i
    groups: dict[frozenset[int], int] = {}
    for i, ts in enumerate(tools):
        if ts != [-1]:
            key = frozenset(ts)
            groups[key] = groups.get(key, 0) | 1 << i
    classes: list[tuple[int, frozenset[int]]] = []
    used: set[int] = set()
    for key in sorted(groups, key=lambda s: (len(s), sorted(s))):
        if not (key & used):
            classes.append((groups[key], key))
            used |= key
    aux = [(1 << r.part, r.release_mask) for r in problem.aux]
    return Compiled(
        cd,
        ct,
        wr,
        wtime,
        ws,
        bool(setup),
        names,
        tools,
        own,
        supp,
        base_lb,
        forced,
        classes,
        aux,
        setup,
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
    for i, dirs in problem.feasible_moves(placed):
        base = cp.own[i]
        if cp.ws and placed:
            base -= cp.ws * sum(s for j, s in cp.supp[i] if placed >> j & 1)
        if cp.aux and cp.wr and cp.aux_state(placed | 1 << i) != aux_before:
            base += cp.wr
        if cp.uses_setup and lp >= 0:
            base += cp.wtime * cp.setup.get((lp, i), 0.0)
        for a in dirs:
            c1 = base + (cp.cd if d >= 0 and a != d else 0.0)
            for tt in cp.tools[i]:
                if tt < 0:
                    yield c1, i, a, -1, t
                else:
                    yield c1 + (cp.ct if t >= 0 and tt != t else 0.0), i, a, tt, tt


def _dive(problem: Problem, cp: Compiled, start, g0: float, node_limit: int):
    """Greedy depth-first completion from ``start``: (cost, path) or None."""
    full = problem.full
    nodes = 0
    # stack of (state, g, iterator over sorted children, path)
    placed0, lp0, d0, t0 = start

    def ordered(state, g):
        placed, lp, d, t = state
        rest = full & ~placed
        ch = []
        for c, i, a, tt, ts in _children(problem, cp, placed, lp, d, t):
            nrest = rest & ~(1 << i)
            ch.append((g + c + cp.h(nrest, a, ts), c, i, a, tt, ts))
        ch.sort(key=lambda x: (x[0], x[2], x[3]))
        return iter(ch)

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
        if nodes > node_limit:
            return None
        _, c, i, a, tt, ts = nxt
        placed = state[0] | 1 << i
        child = (placed, i if cp.uses_setup else -1, a, ts)
        path.append((i, a, tt))
        stack.append((child, g + c, ordered(child, g + c)))
    return None


def astar(
    problem: Problem,
    objective: Objective,
    budget: Budget | None = None,
    dive_nodes: int = 20000,
    use_dominance: bool = True,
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
    dive = _dive(problem, cp, start, 0.0, dive_nodes)
    if dive is not None:
        best_cost, best_path = dive

    g_best: dict[tuple[int, int, int, int], float] = {start: 0.0}
    parent: dict[tuple[int, int, int, int], tuple] = {start: (None, -1, -1, -1)}
    set_best: dict[tuple[int, int], float] = {}
    slack = max(cp.cd, 0.0) + max(cp.ct, 0.0)
    h0 = cp.h(full, -1, -1)
    heap: list[tuple[float, int, int, tuple[int, int, int, int]]] = [(h0, 0, 0, start)]
    counter = 0
    expanded = 0
    generated = 0
    stopped = ""
    goal_state = None
    while heap:
        f, negdepth, _, state = heapq.heappop(heap)
        g = g_best.get(state)
        if g is None or f - cp.h(full & ~state[0], state[2], state[3]) > g + EPS:
            continue  # stale entry
        if f >= best_cost - EPS:
            # nothing left can beat the incumbent: it is optimal
            heap.clear()
            break
        placed, lp, d, t = state
        if placed == full:
            goal_state = state
            best_cost = g
            break
        expanded += 1
        if expanded % 512 == 0:
            if len(g_best) > max_states:
                stopped = f"state budget of {max_states} states reached"
            elif deadline is not None and time.perf_counter() > deadline:
                stopped = f"time budget of {budget.time_s:g} s reached"
            if stopped:
                heapq.heappush(heap, (f, negdepth, 0, state))
                break
        rest = full & ~placed
        for c, i, a, tt, ts in _children(problem, cp, placed, lp, d, t):
            generated += 1
            g2 = g + c
            child_placed = placed | 1 << i
            key = (child_placed, i if cp.uses_setup else -1, a, ts)
            old = g_best.get(key)
            if old is not None and old <= g2 + EPS:
                continue
            f2 = g2 + cp.h(rest & ~(1 << i), a, ts)
            if f2 >= best_cost - EPS:
                continue
            if use_dominance and slack >= 0:
                sk = (child_placed, key[1])
                sb = set_best.get(sk)
                if sb is not None and g2 >= sb + slack + EPS:
                    continue
                if sb is None or g2 < sb:
                    set_best[sk] = g2
            g_best[key] = g2
            parent[key] = (state, i, a, tt)
            counter += 1
            heapq.heappush(heap, (f2, negdepth - 1, counter, key))

    elapsed = time.perf_counter() - t0
    path: list[tuple[int, int, int]] | None
    if goal_state is not None:
        path = []
        s = goal_state
        while parent[s][0] is not None:
            prev, i, a, tt = parent[s]
            path.append((i, a, tt))
            s = prev
        path.reverse()
        optimal, lb = True, best_cost
    else:
        path = best_path
        if stopped:
            lb = min(best_cost, heap[0][0]) if heap else best_cost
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


@register("exact")
class ExactPlanner(Planner):
    """A* / branch and bound: proven optimum, or best found with lower bound and gap."""

    description = (
        "A* with a consistent bound and branch and bound over placed sets (proves optimality)"
    )
    defaults = {"dive_nodes": 20000, "dominance": True, "max_states": 2_000_000}

    def solve(
        self, problem: Problem, objective: Objective, budget: Budget, rng: np.random.Generator
    ) -> Result:
        b = Budget(
            time_s=budget.time_s,
            iterations=budget.iterations,
            evaluations=budget.evaluations,
            max_states=budget.max_states or int(self.params["max_states"]),
        )
        out = astar(
            problem, objective, b, int(self.params["dive_nodes"]), bool(self.params["dominance"])
        )
        if out.sequence is None:
            if out.message:
                raise InfeasibleError(
                    f"exact planner: {out.message} before any feasible sequence was found"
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
            extra={"states_expanded": out.expanded, "states_generated": out.generated},
        )
