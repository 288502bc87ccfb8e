"""The evaluator's cost, computed fast, for the metaheuristics' inner loops.

:func:`asmplan.planner.objective.evaluate` explains a score step by step and
runs a Viterbi over (direction, tool in hand) states, which costs O(n D T)
``step_terms`` calls per sequence (tens of milliseconds at 200 parts). The
metaheuristics score tens of thousands of sequences, and need only the number.

The cost separates: the only terms that depend on the choice of direction and
tool are ``W_d * direction changes`` and ``W_t * tool changes + w_time *
(each step's time with its tool)`` (with ``W_d = w_direction_changes + w_time
* reorientation_s`` and likewise for tools), and the two chains are
independent. The fewest direction changes along a chain of option sets is
found greedily: keep the intersection of the options while it is not empty,
count a change and restart when it empties (a step with no direction
restarts the chain for free). The tool chain, whose steps may also differ in
time by tool, is a small dynamic programme over the tool in hand (a part
with no tool leaves the tool in hand). Everything else (set-up times,
support, auxiliary-resource changes, infeasible steps) depends on the
sequence alone.

:class:`FastCost` checks itself against ``evaluate`` on construction and
declines (``ok`` false) for negative change weights, where the greedy minimum
is not the evaluator's minimum, and with consecutive interference (a step's feasibility
then depends on the previous direction); the caller then uses ``evaluate``.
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
        # per part: [(tool, w_time * that step's time)], or None for a part without tools
        self.tool_opts: list[list[tuple[str, float]] | None] = []
        self.untooled_time: list[float] = []
        for i, cands in enumerate(problem.tool_candidates):
            self.untooled_time.append(self.w_time * _step_time(problem, i, None))
            if cands:
                self.tool_opts.append([(t, self.w_time * _step_time(problem, i, t)) for t in cands])
            else:
                self.tool_opts.append(None)
        self.allowed = [frozenset(a) for a in problem.allowed]
        self.sv = None if problem.support_value is None else np.asarray(problem.support_value, dtype=float)
        # consecutive interference: a step's feasibility depends on the previous step's
        # direction, which this count does not follow (evaluate's Viterbi does)
        self.ok = self.w_dir >= 0 and self.w_tool >= 0 and not problem.consecutive
        # the same cost compiled (planner/compiled.py), when its kernels are loaded already
        self._compiled = None
        if self.ok:
            from .compiled import scorer

            self._compiled = scorer(self)
            rng = check_rng or np.random.default_rng(0)
            self.ok = self._self_check(rng)
            if not self.ok and self._compiled is not None:
                self._compiled = None  # the compiled count disagrees: the Python one, checked again
                self.ok = self._self_check(rng)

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
        if self._compiled is not None:
            return self._compiled(sequence)
        return self.cost_python(sequence)

    def cost_python(self, sequence: Sequence[int]) -> tuple[float, bool]:
        """:meth:`cost` in Python (the reference of the compiled scorer)."""
        p = self.problem
        seq = [int(x) for x in sequence]
        placed = 0
        d_opts: list[frozenset | None] = []
        n_inf = 0
        rest = 0.0
        prev = -1
        setup = p.setup_s
        for i in seq:
            dirs = p.feasible_directions(placed, i)
            if dirs:
                d_opts.append(frozenset(dirs))
            else:
                n_inf += 1
                d_opts.append(self.allowed[i] or None)
            if self.w_time and prev >= 0 and setup:
                rest += self.w_time * setup.get((prev, i), 0.0)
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
        tools = self.tool_chain(seq)
        total = self.w_dir * dc + tools + rest + self.w_feas * n_inf + self.constant
        return total, n_inf == 0

    def tool_chain(self, seq: Sequence[int]) -> float:
        """Least ``W_t * tool changes + w_time * step times`` over the tools of each step."""
        w_tool = self.w_tool
        state: dict[str | None, float] = {None: 0.0}  # tool in hand -> least cost so far
        for i in seq:
            opts = self.tool_opts[i]
            if opts is None:  # no tool: the tool in hand stays, the part's own time is paid
                u = self.untooled_time[i]
                state = {t: c + u for t, c in state.items()}
                continue
            if None in state:  # nothing in hand yet: no change to pay
                c0 = state[None]
                state = {t: c0 + u for t, u in opts}
                continue
            best = min(state.values()) + w_tool
            state = {t: min(state.get(t, best), best) + u for t, u in opts}
        return min(state.values())


def _step_time(problem: Problem, part: int, tool: str | None) -> float:
    """``problem.step_time`` where the problem has it (seconds for ``part`` with ``tool``)."""
    fn = getattr(problem, "step_time", None)
    return float(fn(part, tool)) if fn is not None else float(problem.task_time_s[part])
