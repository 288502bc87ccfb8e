"""The evaluator's cost, computed fast, for the metaheuristics' inner loops.

:func:`asmplan.planner.objective.evaluate` explains a score step by step and
runs a Viterbi over (direction, tool in hand) states, which costs O(n D T)
``step_terms`` calls per sequence (tens of milliseconds at 200 parts). The
metaheuristics score tens of thousands of sequences, and need only the number.

The cost separates: the only terms that depend on the choice of direction and
tool are ``W_d * direction changes + W_t * tool changes`` (with ``W_d =
w_direction_changes + w_time * reorientation_s`` and likewise for tools), and
the two chains are independent. The fewest changes along a chain of option
sets is found greedily: keep the intersection of the options while it is not
empty, count a change and restart when it empties (a step with no direction
restarts the chain for free, a part with no tool leaves the tool in hand).
Everything else (task and set-up times, support, auxiliary-resource changes,
infeasible steps) depends on the sequence alone.

:class:`FastCost` checks itself against ``evaluate`` on construction and
declines (``ok`` false) for negative change weights, where the greedy minimum
is not the evaluator's minimum; the caller then uses ``evaluate``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from .objective import Objective, evaluate
from .problem import Problem

log = logging.getLogger(__name__)

#: relative tolerance of the self-check against ``evaluate``
SELF_CHECK_RTOL = 1e-9


def fewest_changes(options: Sequence[frozenset | None], none_restarts: bool = False) -> int:
    """Fewest changes along a chain of option sets.

    ``options[k]`` is the set of choices at step k; the count is the number of
    times consecutive chosen values must differ. A ``None`` step is skipped
    (the tool stays in hand), or, with ``none_restarts``, starts a new chain
    for free (a part with no direction at all).
    """
    changes = 0
    cur: frozenset | None = None
    for opts in options:
        if opts is None:
            if none_restarts:
                cur = None
            continue
        if cur is None:
            cur = opts
            continue
        inter = cur & opts
        if inter:
            cur = inter
        else:
            changes += 1
            cur = opts
    return changes


class FastCost:
    """``cost(sequence) -> (cost, feasible)`` equal to ``evaluate(...).cost`` and ``.feasible``."""

    def __init__(self, problem: Problem, objective: Objective, check_rng: np.random.Generator | None = None):
        self.problem = problem
        self.objective = objective
        w = objective.weights
        self.w_dir = float(w["direction_changes"]) + float(w["time"]) * objective.reorientation_s
        self.w_tool = float(w["tool_changes"]) + float(w["time"]) * objective.tool_change_s
        self.w_res = float(w["resource_changes"])
        self.w_time = float(w["time"])
        self.w_stab = float(w["stability"])
        self.w_feas = float(w["feasibility"])
        self.constant = float(objective.constant(problem))
        self.tools = [frozenset(t) if t else None for t in problem.tool_candidates]
        self.allowed = [frozenset(a) for a in problem.allowed]
        self.sv = None if problem.support_value is None else np.asarray(problem.support_value, dtype=float)
        self.ok = self.w_dir >= 0 and self.w_tool >= 0
        if self.ok:
            self.ok = self._self_check(check_rng or np.random.default_rng(0))

    def _self_check(self, rng: np.random.Generator) -> bool:
        n = self.problem.n
        # evaluate costs tens of ms at 200 parts: fewer trials on big problems
        trials = [list(range(n))] + [[int(x) for x in rng.permutation(n)] for _ in range(2 if n <= 60 else 0)]
        for seq in trials:
            ev = evaluate(self.problem, self.objective, seq)
            cost, feasible = self.cost(seq)
            if feasible != ev.feasible or abs(cost - ev.cost) > SELF_CHECK_RTOL * max(1.0, abs(ev.cost)):
                log.warning(
                    "fast cost disagrees with evaluate (%r vs %r); using evaluate", cost, ev.cost
                )
                return False
        return True

    def cost(self, sequence: Sequence[int]) -> tuple[float, bool]:
        p = self.problem
        seq = [int(x) for x in sequence]
        placed = 0
        d_opts: list[frozenset | None] = []
        n_inf = 0
        rest = 0.0
        prev = -1
        setup = p.setup_s
        task = p.task_time_s
        for i in seq:
            dirs = p.feasible_directions(placed, i)
            if dirs:
                d_opts.append(frozenset(dirs))
            else:
                n_inf += 1
                d_opts.append(self.allowed[i] or None)
            if self.w_time:
                t = float(task[i])
                if prev >= 0 and setup:
                    t += setup.get((prev, i), 0.0)
                rest += self.w_time * t
            if self.w_res and p.aux:
                before = {r.name for r in p.aux_present(placed)}
                after = {r.name for r in p.aux_present(placed | 1 << i)}
                if before != after:
                    rest += self.w_res
            placed |= 1 << i
            prev = i
        if self.w_stab and self.sv is not None and len(seq) > 1:
            m = self.sv[np.ix_(seq, seq)]
            rest -= self.w_stab * float(np.tril(m, -1).sum())
        dc = fewest_changes(d_opts, none_restarts=True) if self.w_dir else 0
        tc = fewest_changes([self.tools[i] for i in seq]) if self.w_tool else 0
        total = self.w_dir * dc + self.w_tool * tc + rest + self.w_feas * n_inf + self.constant
        return total, n_inf == 0
