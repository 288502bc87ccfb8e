"""Anytime planner: large-neighbourhood search with exact windows, and a certified gap.

Start from the constructive plan (:mod:`.greedy`), or, on small problems, from
the exact planner's best sequence after a share of the budget (when it
proves the optimum that is the answer). Then, repeatedly, take a window of
``w`` consecutive steps and re-order its parts optimally by dynamic
programming over the subsets of the window (labels: last part when set-up
times apply, direction, tool in hand; a label is dropped when another of the
same subset is cheaper by at least one direction and one tool change),
keeping the prefix's state at its start and paying the transition into the
unchanged suffix at its end. Every placed set outside the window is
unchanged, so the suffix stays feasible under every predicate (they all
depend on the placed set only). A window is replaced when it gets cheaper.
Sweeps slide the window by half its width; a sweep with no improvement
widens it (up to ``max_window``); the search ends when the widest sweep
finds nothing. Then (``restarts``) greedy plans with their ties broken at
random are improved the same way until the time budget ends (or the bound is
met); without a time budget the search ends when the first plan's windows do.

Step costs are the exact planner's (:func:`.exact._children` arithmetic on
:class:`.bounds.Compiled`); the answer is scored by :func:`.objective.evaluate`
(which may only choose directions and tools better). The plan carries the
best proven lower bound (:func:`.relax.lower_bound`, and the exact planner's
when it ran) and the gap to it. The ``levels`` term is not windowed (its
merge context spans windows): there the answer is the start plan.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InfeasibleError, PlanningError
from .base import Budget, Planner, Result, register, relative_gap
from .bounds import Compiled, compile_problem
from .objective import Evaluation, Objective, evaluate
from .problem import Problem

EPS = 1e-9


def step_cost(cp: Compiled, placed: int, lp: int, d: int, t: int, i: int, a: int, k: int) -> tuple[float, int]:
    """Cost of inserting ``i`` along ``a`` with its ``k``-th candidate tool, from state
    (placed, last part, direction, tool index); and the tool index in hand after."""
    c = cp.own[i]
    if cp.ws and placed:
        c -= cp.ws * sum(s for j, s in cp.supp[i] if placed >> j & 1)
    if cp.aux and cp.wr and cp.aux_state(placed | 1 << i) != cp.aux_state(placed):
        c += cp.wr
    if cp.uses_setup and lp >= 0:
        c += cp.wtime * cp.setup.get((lp, i), 0.0)
    if d >= 0 and a != d:
        c += cp.cd
    tt = cp.tools[i][k]
    if tt < 0:
        return c, t
    c += cp.tool_extra[i][k] + (cp.ct if t >= 0 and tt != t else 0.0)
    return c, tt


def path_cost(cp: Compiled, seq: list[int], dirs: list[int], tk: list[int]) -> list[float]:
    """Per-step costs of a sequence with its directions and tool choices (candidate indices)."""
    out = []
    placed, lp, d, t = 0, -1, -1, -1
    for i, a, k in zip(seq, dirs, tk, strict=True):
        c, t = step_cost(cp, placed, lp, d, t, i, a, k)
        out.append(c)
        placed |= 1 << i
        lp, d = i, a
    return out


def window_dp(
    problem: Problem,
    cp: Compiled,
    placed: int,
    state: tuple[int, int, int],
    parts: list[int],
    after: tuple[int, int, int] | None,
    deadline: float | None = None,
) -> tuple[float, list[tuple[int, int, int]]] | None:
    """The cheapest order of ``parts`` inserted into ``placed`` from ``state`` (last part,
    direction, tool index), plus the transition into ``after`` (the next step's part,
    direction, tool candidate index; None at the end). Returns (cost, [(part, dir, k)]).
    With consecutive interference every step, the first after ``state`` and the step into
    ``after`` included, must be one the rule allows after the previous part and direction."""
    cd, ct = max(cp.cd, 0.0), max(cp.ct, 0.0)
    layer: dict[int, dict[tuple[int, int, int], tuple[float, tuple | None]]] = {
        placed: {state: (0.0, None)}
    }
    layers = [layer]
    for _ in parts:
        nxt: dict[int, dict[tuple[int, int, int], tuple[float, tuple | None]]] = {}
        for S, labels in layer.items():
            for i in parts:
                if S >> i & 1:
                    continue
                dirs = problem.feasible_directions(S, i)
                if not dirs:
                    continue
                child = S | 1 << i
                box = nxt.setdefault(child, {})
                for (lp, d, t), (g, _) in labels.items():
                    if cp.consec and not problem.follows(lp, d, i):
                        continue  # consecutive interference with the part just placed along d
                    for a in dirs:
                        for k in range(len(cp.tools[i])):
                            c, t2 = step_cost(cp, S, lp, d, t, i, a, k)
                            key = (i, a, t2)
                            g2 = g + c
                            old = box.get(key)
                            if old is None or g2 < old[0] - EPS:
                                box[key] = (g2, (S, (lp, d, t), i, a, k))
        # dominance within a set (the last part matters only with set-up times)
        for child, box in nxt.items():
            keep: dict = {}
            for key, val in sorted(box.items(), key=lambda kv: kv[1][0]):
                if any(
                    v[0] + (cd if k2[1] != key[1] else 0.0) + (ct if k2[2] != key[2] else 0.0)
                    <= val[0] + EPS
                    and (not cp.uses_setup or k2[0] == key[0])
                    and (not cp.consec or k2[:2] == key[:2])  # the next move depends on both
                    for k2, v in keep.items()
                ):
                    continue
                keep[key] = val
            nxt[child] = keep
        if not nxt:
            return None
        layer = nxt
        layers.append(layer)
        if deadline is not None and time.perf_counter() > deadline:
            return None
    full = placed
    for i in parts:
        full |= 1 << i
    final = layer.get(full)
    if not final:
        return None
    best, best_key = math.inf, None
    for key, (g, _) in final.items():
        extra = 0.0
        if after is not None:
            s, a_s, k_s = after
            lp, d, t = key
            if cp.consec and not problem.follows(lp, d, s):
                continue  # the unchanged suffix's first part may not follow this window's end
            if cp.uses_setup:
                extra += cp.wtime * cp.setup.get((lp, s), 0.0)
            if a_s != d:
                extra += cp.cd
            tt = cp.tools[s][k_s]
            if tt >= 0 and t >= 0 and tt != t:
                extra += cp.ct
        if g + extra < best - EPS:
            best, best_key = g + extra, key
    path = []
    S, key = full, best_key
    for k in range(len(parts), 0, -1):
        _, back = layers[k][S][key]
        S, key, i, a, kk = back
        path.append((i, a, kk))
    path.reverse()
    return best, path


def _tool_state(cp: Compiled, seq: list[int], tk: list[int], upto: int) -> int:
    """Tool index in hand after the first ``upto`` steps."""
    t = -1
    for i, k in zip(seq[:upto], tk[:upto], strict=True):
        tt = cp.tools[i][k]
        if tt >= 0:
            t = tt
    return t


def _next_tool_step(cp: Compiled, seq: list[int], tk: list[int], start: int) -> int:
    for p in range(start, len(seq)):
        if cp.tools[seq[p]][tk[p]] >= 0:
            return p
    return -1


def improve(
    problem: Problem,
    objective: Objective,
    sequence: list[int],
    deadline: float | None = None,
    window: int = 6,
    max_window: int = 9,
    cp: Compiled | None = None,
) -> tuple[list[int], int]:
    """Large-neighbourhood search from a feasible ``sequence`` (see module docstring).

    Returns (the best sequence, windows re-optimised)."""
    cp = cp or compile_problem(problem, objective)
    ev = evaluate(problem, objective, sequence)
    seq = list(ev.sequence)
    dirs = list(ev.directions)
    index = {x: k for k, x in enumerate(cp.tool_names)}
    tk = [cp.tools[i].index(index[t]) if t is not None else 0 for i, t in zip(seq, ev.tools, strict=True)]
    n = len(seq)
    costs = path_cost(cp, seq, dirs, tk)
    windows = 0
    w = min(window, n)
    while w >= 2:
        improved = False
        starts = list(range(0, max(n - w, 0) + 1, max(1, w // 2)))
        if starts[-1] != n - w:
            starts.append(n - w)
        for k in starts:
            if deadline is not None and time.perf_counter() > deadline:
                return seq, windows
            placed = 0
            for i in seq[:k]:
                placed |= 1 << i
            state = (seq[k - 1] if k else -1, dirs[k - 1] if k else -1, _tool_state(cp, seq, tk, k))
            e = k + w
            after = (seq[e], dirs[e], tk[e]) if e < n else None
            old = sum(costs[k:e])
            if e < n:
                # the transition into the suffix: the next step, and the next tool step
                old += costs[e] - _own_part(cp, placed | _mask(seq[k:e]), seq[e], dirs[e], tk[e])
            windows += 1
            got = window_dp(problem, cp, placed, state, seq[k:e], after, deadline)
            if got is None or got[0] >= old - 1e-7:
                continue
            cand_seq = seq[:k] + [p[0] for p in got[1]] + seq[e:]
            cand_dirs = dirs[:k] + [p[1] for p in got[1]] + dirs[e:]
            cand_tk = tk[:k] + [p[2] for p in got[1]] + tk[e:]
            cand_costs = path_cost(cp, cand_seq, cand_dirs, cand_tk)
            if sum(cand_costs) < sum(costs) - 1e-7:
                seq, dirs, tk, costs = cand_seq, cand_dirs, cand_tk, cand_costs
                improved = True
        if not improved:
            if w >= min(max_window, n):
                break
            w += 1
    return seq, windows


def _annealed(problem: Problem, objective: Objective, seconds: float, end: float,
              rng: np.random.Generator) -> list[int] | None:
    """The SA planner's sequence under ``seconds`` (None: not feasible, or no time)."""
    from .base import solve as run

    secs = min(seconds, end - time.perf_counter() - 0.1)
    if secs < 0.2:
        return None
    try:
        r = run(problem, objective, "sa", Budget(time_s=secs), seed=int(rng.integers(0, 2**31)))
    except PlanningError:
        return None
    return list(r.sequence) if r.evaluation.feasible else None


def anneal(problem: Problem, objective: Objective, sequence: list[int], deadline: float,
           rng: np.random.Generator, t_start: float = 1.0, t_end: float = 0.05,
           max_moves: int | None = None) -> list[int]:
    """Annealing from a good plan (lns's own move, not seed 001's SA as published).

    Neighbours: a block of 1-4 consecutive steps moved elsewhere (long moves the windows
    cannot make: a run of one direction and tool joining another far away); only feasible
    neighbours are scored (the fast scorer, :class:`.fastscore.FastCost`); Metropolis
    acceptance at a temperature falling geometrically from ``t_start`` to ``t_end`` (in
    cost units) as the deadline nears (or, with ``max_moves``, as the moves run out: the
    same rng then gives the same answer), so it starts near the plan and ends a descent.
    Returns the best sequence met (``sequence`` itself when the scorer declines)."""
    from .fastscore import FastCost

    fc = FastCost(problem, objective)
    if not fc.ok or len(sequence) < 3:
        return list(sequence)
    cur = list(sequence)
    cc, _ = fc.cost(cur)
    best, bc = cur, cc
    n = len(cur)
    t0 = time.perf_counter()
    span = max(deadline - t0, 1e-9)
    moves = 0
    while True:
        now = time.perf_counter()
        if now >= deadline or max_moves is not None and moves >= max_moves:
            break
        moves += 1
        frac = moves / max_moves if max_moves is not None else (now - t0) / span
        temp = t_start * (t_end / t_start) ** min(frac, 1.0)
        length = 1 + int(rng.integers(0, 4))
        i = int(rng.integers(0, n - length + 1))
        block = cur[i:i + length]
        rest = cur[:i] + cur[i + length:]
        j = int(rng.integers(0, len(rest) + 1))
        if j == i:
            continue
        q = rest[:j] + block + rest[j:]
        if not problem.is_feasible(q):
            continue
        qc, _ = fc.cost(q)
        if qc <= cc or rng.random() < math.exp((cc - qc) / temp):
            cur, cc = q, qc
            if qc < bc - EPS:
                best, bc = q, qc
    return best


def _cpsat_models(problem: Problem, objective: Objective, cp: Compiled) -> bool:
    """Whether OR-Tools is installed and its run relaxation models ``objective``."""
    try:  # the first import takes most of a second: before the phases share the budget
        from ortools.sat.python import cp_model  # noqa: F401
    except ImportError:
        return False
    from .cpsat import supports

    return supports(problem, objective, cp) is None


def _mask(parts: list[int]) -> int:
    m = 0
    for i in parts:
        m |= 1 << i
    return m


def _own_part(cp: Compiled, placed: int, i: int, a: int, k: int) -> float:
    """The part of step ``i``'s cost that does not depend on the state before it."""
    c = cp.own[i]
    if cp.ws and placed:
        c -= cp.ws * sum(s for j, s in cp.supp[i] if placed >> j & 1)
    if cp.aux and cp.wr and cp.aux_state(placed | 1 << i) != cp.aux_state(placed):
        c += cp.wr
    if cp.tools[i][k] >= 0:
        c += cp.tool_extra[i][k]
    return c


@register("lns")
class LargeNeighbourhoodSearch(Planner):
    """Constructive start, exact windows, certified lower bound and gap."""

    description = (
        "anytime: greedy (or exact, small problems) start, windows re-ordered exactly by DP,"
        " certified lower bound and gap"
    )
    defaults = {
        "window": 6,
        "max_window": 9,
        "exact_share": 0.15,  # share of the budget the exact planner gets first (0: none)
        "exact_max_n": 30,  # ... on problems of at most this many parts
        "time_s": 10.0,  # budget when none is given
        "restarts": True,  # then greedy plans with random tie-breaks, improved, until the budget ends
        "cpsat_share": 0.5,  # share of the budget for CP-SAT on the run relaxation (0: no CP-SAT)
        "cpsat_max_cells": 3_000,  # ... when parts x segments is at most this
        "cpsat_split_cells": 30_000,  # the same for each change term alone (the split bound)
        "sa_share": 0.25,  # share of the budget for simulated annealing (seed 001), polished
        "sa_max_n": 80,  # ... on problems of at most this many parts
        "anneal_share": 0.0,  # share of the budget for lns's own annealing from the best plan (0: off)
        "anneal_max_n": 100,  # ... on problems of at most this many parts (then in the restarts)
        "runs_share": 0.35,  # share of the budget for beams over runs (runs.py; monotone problems, change costs)
        "runs_search_share": 0.25,  # then the A* over runs from the best plan, for its bound (and proof)
        "runs_search_max_n": 50,  # ... on problems of at most this many parts (beyond, its bound is the weaker)
    }

    def solve(
        self, problem: Problem, objective: Objective, budget: Budget, rng: np.random.Generator
    ) -> Result:
        from .exact import astar
        from .greedy import disassemble
        from .relax import lower_bound

        t0 = time.perf_counter()
        p = self.params
        total = budget.time_s if budget.time_s is not None else float(p["time_s"])
        end = t0 + total
        cp = compile_problem(problem, objective)
        const = objective.constant(problem)
        const_all = const + sum(cp.own)  # what no order changes: plans' costs less it are the runs'
        start = None
        extra: dict = {}
        first_s = None
        # on a monotone problem the greedy always finishes: unranked past half the budget
        g = disassemble(problem, max(cp.cd, 0.0), max(cp.ct, 0.0), 200_000, end,
                        hurry_at=t0 + 0.5 * total, finish=True)
        if g.sequence is not None:
            start = g.sequence
            first_s = time.perf_counter() - t0
        elif g.complete and g.monotone:
            from .diagnosis import diagnose

            diag = diagnose(problem)
            raise InfeasibleError("no feasible sequence: " + diag.summary(), diag)
        lb = lower_bound(problem, objective, cp, deadline=end)
        share = float(p["exact_share"])
        if share > 0 and problem.n <= int(p["exact_max_n"]):
            out = astar(problem, objective, Budget(time_s=share * total, max_states=budget.max_states))
            if out.sequence is not None:
                lb = max(lb, out.lower_bound + const)
                extra["exact_states"] = out.expanded
                ev = evaluate(problem, objective, out.sequence, out.directions, out.tools)
                if start is None or ev.cost < evaluate(problem, objective, start).cost:
                    start = out.sequence
                if first_s is None:
                    first_s = time.perf_counter() - t0
        if start is None and lb == math.inf:
            # the bound proves it (e.g. a part with no direction it may take, under liaison
            # or support, where the greedy's dead end alone proves nothing)
            from .diagnosis import diagnose

            diag = diagnose(problem)
            raise InfeasibleError("no feasible sequence: " + diag.summary(), diag)
        if start is None:
            raise PlanningError(
                "lns: no feasible sequence found within the budget; raise it or try the exact planner"
            )
        windows = restarts = 0
        ev = evaluate(problem, objective, start)
        cshare = float(p["cpsat_share"])
        # a CP-SAT model of this plan has at least min(direction, tool changes) + 1 segments per
        # part (cpsat.segment_search): past the cell caps none is built, so OR-Tools is not even
        # imported (its import took 1-2.4 s of a 2 s budget at 1,500 parts)
        fewest = min(ev.totals.get("direction_changes", 0.0), ev.totals.get("tool_changes", 0.0)) + 1
        fits = problem.n * fewest <= max(int(p["cpsat_split_cells"]), int(p["cpsat_max_cells"]))
        use_cp = cshare > 0 and fits and _cpsat_models(problem, objective, cp)
        how: dict = {}

        def windowed(seq: list[int], until: float) -> tuple[list[int], Evaluation]:
            """``seq`` with its windows re-optimised until ``until``, and its evaluation."""
            nonlocal windows
            seq, w = improve(problem, objective, seq, until, int(p["window"]), int(p["max_window"]), cp)
            windows += w
            return seq, evaluate(problem, objective, seq)

        rshare = float(p["runs_share"])
        beams, tables = 0, None  # (the restarts' beam width and tables, where runs apply)
        if rshare > 0 and ev.cost > lb + 1e-9:
            from .runs import Tables, applies, widening

            if applies(problem, objective, cp) is None:
                # plans a run at a time: far better starts than the greedy's at 100-500 parts
                r0 = time.perf_counter()
                tables = Tables(problem, cp)  # for the beams, the search and the restarts
                # (where the A* over runs follows, the beams stop at width 512: it needs the time)
                small = problem.n <= int(p["runs_search_max_n"]) and float(p["runs_search_share"]) > 0
                got, width = widening(problem, objective, min(end, r0 + rshare * total), cp,
                                      ev.cost - const_all + 1e-9, rng, most=512 if small else 1 << 16,
                                      tables=tables)
                extra["runs"] = {"width": width, "s": round(time.perf_counter() - r0, 3),
                                 "cost": got.cost + const_all if got is not None else None}
                if got is not None:
                    ev2 = evaluate(problem, objective, got.sequence)
                    if ev2.feasible and ev2.cost < ev.cost - 1e-9:
                        start, ev = got.sequence, ev2
                beams = width  # the restarts are beams of this width with jittered scores
                sshare = float(p["runs_search_share"])
                if sshare > 0 and problem.n <= int(p["runs_search_max_n"]) and ev.cost > lb + 1e-9:
                    # exact where it applies: its smallest open bound is proven (40 parts: 13, the
                    # optimum 14, where the split bound proves 8-12), and it may prove the plan
                    from .runs import search

                    s0 = time.perf_counter()
                    out = search(problem, objective, min(end, s0 + sshare * total), cp, tables,
                                 upper=ev.cost - const_all, incumbent=list(start))
                    extra["runs"].update(search_s=round(time.perf_counter() - s0, 3), search_states=out.states,
                                         search_bound=out.lower_bound + const_all)
                    lb = max(lb, out.lower_bound + const_all)
                    if out.sequence is not None and out.cost + const_all < ev.cost - 1e-9:
                        ev2 = evaluate(problem, objective, out.sequence)
                        if ev2.feasible and ev2.cost < ev.cost - 1e-9:
                            start, ev = out.sequence, ev2
        if cp.rule is None:
            now = time.perf_counter()
            # (a beam's plan gains little from the windows: 0.1 of the rest then, leaving the
            # split bound its time)
            first_end = now + ((0.1 if extra.get("runs") else 0.2) if use_cp else 1.0) * (end - now)
            start, ev = windowed(start, first_end)
            if use_cp and ev.cost > lb + 1e-9:
                from .cpsat import split_bound

                # each change term alone is quick to prove; their sum bounds the whole
                sb, how = split_bound(problem, objective, cp, start, 0.3 * total, end - 0.05, rng,
                                      int(p["cpsat_split_cells"]))
                extra["cpsat_split"] = {k: v for k, v in how.items() if k != "counts"}
                lb = max(lb, sb)
            timed = budget.time_s is not None
            annealing = timed and float(p["anneal_share"]) > 0 and problem.n <= int(p["anneal_max_n"])
            if timed and float(p["sa_share"]) > 0 and problem.n <= int(p["sa_max_n"]) and ev.cost > lb + 1e-9:
                # simulated annealing (seed 001's, as published) finds better orders than the
                # windows on mid-sized products; its plan is polished by the windows
                s2 = _annealed(problem, objective, float(p["sa_share"]) * total, end, rng)
                if s2 is not None:
                    polish = min(end, time.perf_counter() + 0.1 * total)
                    s2, ev2 = windowed(s2, polish)
                    extra["sa_cost"] = ev2.cost
                    if ev2.feasible and ev2.cost < ev.cost - 1e-9:
                        start, ev = s2, ev2
            if annealing and ev.cost > lb + 1e-9:
                # long moves from the best plan, polished by the windows (a 36-cost 60-part plan:
                # 27 in 3 s; after SA it found nothing SA had not, so anneal_share is 0 by default)
                a_end = min(end - 0.05, time.perf_counter() + float(p["anneal_share"]) * total)
                s2 = anneal(problem, objective, start, a_end, rng)
                s2, ev2 = windowed(s2, min(end, time.perf_counter() + 0.05 * total))
                extra["anneal_cost"] = ev2.cost
                if ev2.feasible and ev2.cost < ev.cost - 1e-9:
                    start, ev = s2, ev2
            if use_cp and ev.cost > lb + 1e-9:
                from .cpsat import segment_search

                secs = min(cshare * total, end - time.perf_counter() - 0.05)
                got = None
                if ev.cost > lb + 1e-9 and secs > 0.2:
                    # the plan-sized model: its solutions are plans, and at 40-60 parts it proves
                    # more than the deepening in the same seconds (40 parts: 9-12 against 8-10)
                    got = segment_search(problem, objective, secs, start, cp, int(rng.integers(0, 2**31)),
                                         int(p["cpsat_max_cells"]), term_counts=how.get("counts"))
                if got is not None and got.status != "not modelled":
                    extra["cpsat"] = {"status": got.status, "s": round(got.elapsed_s, 3),
                                      "bound": got.lower_bound if math.isfinite(got.lower_bound) else None}
                    lb = max(lb, got.lower_bound)
                    if got.sequence is not None and problem.is_feasible(got.sequence):
                        s2, w2 = improve(
                            problem, objective, got.sequence, end, int(p["window"]), int(p["max_window"]), cp
                        )
                        windows += w2
                        ev2 = evaluate(problem, objective, s2)
                        if ev2.feasible and ev2.cost < ev.cost - 1e-9:
                            start, ev = s2, ev2
            # iterated: greedy plans with their ties broken at random, each improved the same way
            # (only under a time budget: without one the search ends when the windows do)
            restart = p["restarts"] and budget.time_s is not None
            while restart and time.perf_counter() < end and ev.cost > lb + 1e-9:
                if restarts % 2 and problem.n <= int(p["anneal_max_n"]) and float(p["anneal_share"]) > 0:
                    # every other restart anneals from the best plan instead
                    s2 = anneal(problem, objective, start, min(end, time.perf_counter() + 0.15 * total), rng)
                elif beams and restarts % 2 == 0:
                    # every other restart a beam over runs, its scores jittered by up to 1 change
                    from .runs import beam

                    got = beam(problem, objective, beams, end, cp, tables, upper=math.inf, rng=rng,
                               rate=(ev.cost - const_all) / problem.n, noise=min(cp.cd, cp.ct) or 1.0)
                    if got.sequence is None:
                        break
                    s2 = got.sequence
                else:
                    g2 = disassemble(problem, max(cp.cd, 0.0), max(cp.ct, 0.0), 200_000, end, jitter=rng)
                    if g2.sequence is None:
                        break
                    s2 = g2.sequence
                s2, ev2 = windowed(s2, end)
                restarts += 1
                if ev2.feasible and ev2.cost < ev.cost - 1e-9:
                    start, ev = s2, ev2
        gap = None
        optimal = None
        if math.isfinite(lb):
            lb = min(lb, ev.cost)
            gap = relative_gap(ev.cost, lb)
            optimal = True if gap <= 1e-12 else None
        msg = f"cost {ev.cost:g}, lower bound {lb:g}, gap {100 * (gap or 0):.1f}%"
        if optimal:
            msg = f"proven optimal: cost {ev.cost:g}"
        extra.update({"windows": windows, "restarts": restarts, "first_feasible_s": first_s})
        return Result(
            sequence=list(ev.sequence),
            evaluation=ev,
            planner=self.name,
            success=bool(ev.feasible),
            message=msg,
            iterations=windows,
            elapsed_s=time.perf_counter() - t0,
            seed=None,
            optimal=optimal,
            lower_bound=lb,
            gap=0.0 if optimal else gap,
            params=dict(p),
            extra=extra,
        )
