"""One loop for every iterative planner (GA, SA, DPSO, ACO): setup, step, history.

pymoo's ``Algorithm`` shape: :meth:`IterativePlanner.solve` calls
:meth:`~IterativePlanner.setup` once (which returns the initial solutions),
then :meth:`~IterativePlanner.step` until the budget is spent, recording after
every step the best cost found so far and the mean cost of the solutions that
step produced. A subclass overrides only ``setup`` and ``step`` (and, if it
likes, ``iterations_default``).

Everything is scored by :func:`asmplan.planner.objective.evaluate` (the
:class:`Scorer` below memoises it), so a planner's cost is the evaluator's
cost, infeasible sequences included (penalised). Costs are "lower is better";
the history is recorded in cost, and also in the paper's fitness form.

Shared construction helpers live here too: :func:`construct` builds a feasible
sequence by depth-first search over placed sets (bitmasks) with a dead-end
memo, with the order of trial given by a callable: uniformly random (the
feasible random initial population of seed 000), by a priority sequence (the
order-preserving repair), or by weights (an ant's choice, seed 003).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..errors import OptionError, PlanningError
from .base import Budget, Planner, Result
from .fastscore import FastCost
from .objective import Evaluation, Objective, evaluate
from .problem import Problem

log = logging.getLogger(__name__)

#: iteration limit meaning "until the time or evaluation budget is spent"
UNLIMITED = 2**62
#: expansions allowed to the final search for a feasible answer (the dead-end
#: memo makes it exhaustive on small problems; on big infeasible ones it must stop)
FINAL_SEARCH_NODES = 200_000
#: share of a time budget the final repair may take after the budget ends
#: (every planner must end within 10 % of ``--budget-s``)
FINISH_SHARE = 0.04

#: a callable giving the order in which to try the feasible next parts:
#: ``order(placed, sequence_so_far, moves) -> list of part ids``
#: where an iterative planner starts: the paper's random feasible sequences, or
#: (one of them) the constructive planner's greedy disassembly
STARTS = ("random", "greedy")

OrderFn = Callable[[int, list[int], list[tuple[int, list[int]]]], list[int]]


# ---------------------------------------------------------------------------
# scoring
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Scored:
    """A sequence with the evaluator's cost (lower is better) and fitness (paper's form)."""

    sequence: tuple[int, ...]
    cost: float
    fitness: float
    feasible: bool


class Scorer:
    """Memoised evaluator cost; counts the distinct sequences it scored.

    Uses :class:`~asmplan.planner.fastscore.FastCost` (the same number as
    :func:`evaluate`, checked on construction) unless that declines, then
    ``evaluate`` itself. Only the numbers are kept, so that tens of thousands
    of sequences of a 200-part problem stay small.
    """

    def __init__(self, problem: Problem, objective: Objective, fast: bool = True):
        self.problem = problem
        self.objective = objective
        self.cache: dict[tuple[int, ...], Scored] = {}
        self.evaluations = 0
        fc = FastCost(problem, objective) if fast else None
        self.fast = fc if fc is not None and fc.ok else None

    def __call__(self, sequence: Sequence[int]) -> Scored:
        key = tuple(int(p) for p in sequence)
        hit = self.cache.get(key)
        if hit is not None:
            return hit
        if self.fast is not None:
            cost, feasible = self.fast.cost(key)
        else:
            ev = evaluate(self.problem, self.objective, list(key))
            cost, feasible = float(ev.cost), bool(ev.feasible)
        self.evaluations += 1
        s = Scored(key, cost, float(self.objective.fitness(cost)), feasible)
        self.cache[key] = s
        return s

    def evaluation(self, sequence: Sequence[int]) -> Evaluation:
        """The full evaluation (directions, tools, steps) of one sequence."""
        return evaluate(self.problem, self.objective, [int(p) for p in sequence])


def rank(s: Scored) -> tuple[bool, float]:
    """Sort key of the answer: feasible first, then by cost."""
    return (not s.feasible, s.cost)


# ---------------------------------------------------------------------------
# feasible construction, repair
# ---------------------------------------------------------------------------
class Frontier:
    """``problem.feasible_moves`` kept up to date part by part (same answers, faster).

    Adding part p can change whether part i may go next only when p is in
    one of i's masks (precedence, OR groups, liaison, support, tool access, blocking,
    grasp blocking), or when the set of auxiliary resources present changes;
    only those parts are re-tested. ``tests/test_planner_optimisers.py``
    checks it against ``feasible_moves``.
    """

    def __init__(self, problem: Problem):
        self.problem = problem
        n = problem.n
        rel = [problem.related_mask(i) for i in range(n)]
        dep = [0] * n  # dep[p]: parts whose feasibility may change when p is added
        for i, m in enumerate(rel):
            rest = m
            while rest:
                low = rest & -rest
                dep[low.bit_length() - 1] |= 1 << i
                rest ^= low
        self.dependents = dep
        self.has_aux = bool(problem.aux)
        # what can only get worse as parts are added: blocking by placed parts
        # (geometry, grasp) per allowed direction, and tool obstruction
        D = len(problem.block_mask)
        self.lasting = [
            [
                problem.block_mask[a][i] | (problem.grasp_block[a][i] if problem.grasp_block is not None else 0)
                for a in problem.allowed[i]
            ]
            for i in range(n)
        ] if D else [[] for _ in range(n)]
        self.tool_lasting = problem.tool_block_mask

    def dooms(self, placed: int, part: int) -> bool:
        """Whether adding ``part`` leaves some other part that can never go in.

        A part is lost for good once placed parts block it along every
        direction it may take (or sit in its tool's way): parts never leave,
        so no later step can free it. Checking only the parts that ``part``
        can block keeps this cheap; it lets the depth-first construction turn
        back at once instead of exhausting a hopeless subtree.
        """
        new_placed = placed | (1 << part)
        rest = self.dependents[part] & ~new_placed
        tb = self.tool_lasting
        while rest:
            low = rest & -rest
            i = low.bit_length() - 1
            rest ^= low
            if tb is not None and tb[i] & new_placed:
                return True
            masks = self.lasting[i]
            if masks and all(m & new_placed for m in masks):
                return True
        return False

    def start(self) -> dict[int, list[int]]:
        return dict(self.problem.feasible_moves(0))

    def child(self, moves: dict[int, list[int]], placed: int, part: int) -> dict[int, list[int]]:
        """The moves after adding ``part`` to ``placed``, given ``moves`` at ``placed``."""
        p = self.problem
        new_placed = placed | (1 << part)
        if placed == 0 or (
            self.has_aux
            and {r.name for r in p.aux_present(placed)} != {r.name for r in p.aux_present(new_placed)}
        ):
            return dict(p.feasible_moves(new_placed))
        dep = self.dependents[part]
        out = {i: d for i, d in moves.items() if i != part and not (dep >> i & 1)}
        rest = dep & ~new_placed
        while rest:
            low = rest & -rest
            i = low.bit_length() - 1
            rest ^= low
            dirs = p.feasible_directions(new_placed, i)
            if dirs:
                out[i] = dirs
        return dict(sorted(out.items()))


def construct(
    problem: Problem,
    order: OrderFn,
    max_nodes: int | None = None,
    frontier: Frontier | None = None,
    deadline: float | None = None,
) -> list[int] | None:
    """A feasible sequence by depth-first search, trying moves in ``order``'s order.

    Backtracks out of dead ends (a placed set from which no part can be added)
    and remembers them, so no placed set is expanded twice. With the model's
    consecutive interference a next part must be one the rule allows right after
    the last part (along one of that part's feasible directions), and the states
    remembered are (placed set, last part). Returns None when
    no feasible sequence exists, or ``max_nodes`` expansions or the
    ``deadline`` (``time.perf_counter()`` value) came first.
    """
    n = problem.n
    full = (1 << n) - 1
    frontier = frontier if frontier is not None else Frontier(problem)
    consec = bool(problem.consecutive)
    dead: set = set()  # dead placed sets (with consecutive interference: (set, last part))
    seq: list[int] = []
    placed = 0
    moves = frontier.start()
    stack = [(iter(order(placed, seq, list(moves.items()))), moves)]
    nodes = 1
    while stack:
        nxt = None
        last = seq[-1] if consec and seq else -1
        # consecutive interference: p may come next when the rule allows it after the last part
        # along one of the directions that part could take (the evaluation picks that one)
        last_dirs = stack[-2][1][last] if last >= 0 else ()
        for p in stack[-1][0]:
            child = placed | (1 << p)
            if ((child, p) if consec else child) in dead:
                continue
            if last >= 0 and not any(problem.follows(last, d, p) for d in last_dirs):
                continue
            if frontier.dooms(placed, p):
                dead.add((child, p) if consec else child)
                continue
            nxt = p
            break
        if nxt is None:
            dead.add((placed, last) if consec else placed)
            stack.pop()
            if seq:
                placed &= ~(1 << seq.pop())
            continue
        moves = frontier.child(stack[-1][1], placed, nxt)
        seq.append(nxt)
        placed |= 1 << nxt
        if placed == full:
            return seq
        nodes += 1
        if max_nodes is not None and nodes > max_nodes:
            return None
        if deadline is not None and nodes % 4 == 0 and time.perf_counter() > deadline:
            return None
        stack.append((iter(order(placed, seq, list(moves.items()))), moves))
    return None


def random_order(rng: np.random.Generator) -> OrderFn:
    """Try the feasible next parts in uniformly random order."""

    def order(placed: int, seq: list[int], moves: list[tuple[int, list[int]]]) -> list[int]:
        parts = [p for p, _ in moves]
        return [parts[k] for k in rng.permutation(len(parts))]

    return order


def priority_order(sequence: Sequence[int]) -> OrderFn:
    """Try the feasible next parts in the order they appear in ``sequence``."""
    rank = {int(p): k for k, p in enumerate(sequence)}

    def order(placed: int, seq: list[int], moves: list[tuple[int, list[int]]]) -> list[int]:
        return sorted((p for p, _ in moves), key=rank.__getitem__)

    return order


def random_feasible(
    problem: Problem,
    rng: np.random.Generator,
    max_nodes: int | None = None,
    frontier: Frontier | None = None,
    deadline: float | None = None,
) -> list[int] | None:
    """A random feasible sequence: each next part drawn uniformly among the feasible ones."""
    return construct(problem, random_order(rng), max_nodes, frontier, deadline)


def repair(
    problem: Problem,
    sequence: Sequence[int],
    max_nodes: int | None = None,
    frontier: Frontier | None = None,
    deadline: float | None = None,
) -> list[int] | None:
    """The feasible sequence closest in order to ``sequence``.

    Places, at every step, the earliest part of ``sequence`` that can be added
    now (a feasible sequence comes back unchanged), backtracking only out of
    dead ends.
    """
    return construct(problem, priority_order(sequence), max_nodes, frontier, deadline)


def keeps_rules(problem: Problem, sequence: Sequence[int]) -> bool:
    """Whether ``sequence`` is feasible, the model's consecutive interference included: each
    step feasible on its placed set, and each next part allowed after the previous one along
    some direction that part can take (the rule does not depend on the next's direction)."""
    if not problem.consecutive:
        return problem.is_feasible(list(sequence))
    placed, prev, prev_dirs = 0, -1, ()
    for i in problem.check_sequence(sequence):
        dirs = problem.feasible_directions(placed, i)
        if not dirs or (prev >= 0 and not any(problem.follows(prev, d, i) for d in prev_dirs)):
            return False
        placed, prev, prev_dirs = placed | 1 << i, i, dirs
    return True


def greedy_sequence(run: Run, deadline: float | None = None) -> list[int] | None:
    """The constructive planner's feasible sequence (greedy disassembly), or None.

    Weighted to keep the objective's direction and tool in hand; bounded by
    ``deadline``, else by the run's time budget.
    """
    from .greedy import disassemble

    o = run.objective
    w = o.weights
    cd = float(w["direction_changes"]) + float(w["time"]) * o.reorientation_s
    ct = float(w["tool_changes"]) + float(w["time"]) * o.tool_change_s
    if deadline is None:
        deadline = run.deadline
    # monotone: always worth finishing (unranked once late)
    out = disassemble(run.problem, max(cd, 0.0), max(ct, 0.0), FINAL_SEARCH_NODES, deadline, finish=True)
    return out.sequence


def initial_population(run: Run, make: Callable[[], Scored], size: int, least: int = 1) -> list[Scored]:
    """``size`` scored starts from ``make()``; once the time budget is spent (after ``least``),
    the rest repeat the ones made (scoring one start costs 0.2 s at 8,000 parts: a population
    of 40 took 8 s of a 2 s budget)."""
    out: list[Scored] = []
    for _ in range(size):
        if len(out) >= least and run.late():
            break
        out.append(make())
    return out + [out[k % len(out)] for k in range(len(out), size)]


def random_permutation(n: int, rng: np.random.Generator) -> list[int]:
    return [int(p) for p in rng.permutation(n)]


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------
def coerce_params(name: str, defaults: dict[str, Any], params: dict[str, Any]) -> dict[str, Any]:
    """Defaults overridden by ``params``, each converted to its default's type.

    The CLI passes ``--param generations=200`` as strings; an unknown name or a
    value of the wrong kind is a :class:`PlanningError` listing what is valid.
    """
    out = dict(defaults)
    for key, value in (params or {}).items():
        if key not in defaults:
            raise OptionError(
                f"planner {name!r} has no parameter {key!r}; valid: {', '.join(sorted(defaults))}"
            )
        ref = defaults[key]
        try:
            if isinstance(ref, bool):
                if isinstance(value, str):
                    low = value.strip().lower()
                    if low not in ("1", "0", "true", "false", "yes", "no", "on", "off"):
                        raise ValueError(value)
                    value = low in ("1", "true", "yes", "on")
                out[key] = bool(value)
            elif isinstance(ref, int):
                f = float(value)
                if f != int(f):
                    raise ValueError(value)
                out[key] = int(f)
            elif isinstance(ref, float):
                out[key] = float(value)
            elif ref is None:
                out[key] = None if value in (None, "none", "None", "") else float(value)
            else:
                out[key] = type(ref)(value)
        except (TypeError, ValueError):
            raise OptionError(
                f"planner {name!r}: parameter {key}={value!r} is not a {type(ref).__name__}"
            ) from None
    return out


# ---------------------------------------------------------------------------
# the loop
# ---------------------------------------------------------------------------
@dataclass
class Run:
    """What one solve carries between steps (the loop's state, not the algorithm's)."""

    problem: Problem
    objective: Objective
    budget: Budget
    rng: np.random.Generator
    params: dict[str, Any]
    score: Scorer
    max_iterations: int
    frontier: Frontier | None = None
    started: float = field(default_factory=time.perf_counter)
    iteration: int = 0
    best: Scored | None = None
    initial_best: Scored | None = None
    history_best: list[float] = field(default_factory=list)
    history_mean: list[float] = field(default_factory=list)
    history_best_fitness: list[float] = field(default_factory=list)
    history_mean_fitness: list[float] = field(default_factory=list)
    greedy_started: bool = False
    forward_failed: bool = False  # a random forward construction met only dead ends
    reserve_s: float = 0.0  # time kept back from the budget for the final evaluation
    step_s: float = 0.0  # the last iteration's wall time: the next one starts only if it fits

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    @property
    def deadline(self) -> float | None:
        """When the time budget ends (a ``time.perf_counter()`` value), or None."""
        t = self.budget.time_s
        return None if t is None else self.started + t

    def late(self) -> bool:
        """Whether the time budget is spent (False without one)."""
        d = self.deadline
        return d is not None and time.perf_counter() > d

    def grace(self, share: float = FINISH_SHARE) -> float | None:
        """The deadline plus ``share`` of the budget: for making the final answer feasible."""
        t = self.budget.time_s
        return None if t is None else self.started + t * (1.0 + share)

    def offer(self, scored: Sequence[Scored]) -> None:
        """Keep the best of ``scored`` if it beats the best so far (ties keep the older).

        Feasible beats infeasible whatever the costs: under a weak penalty
        (seed 002's ``w_p (n - v_p)``) an infeasible sequence may cost less
        than every feasible one, and the search may follow it, but the answer
        must be feasible when one was found.
        """
        for s in scored:
            if self.best is None or rank(s) < rank(self.best):
                self.best = s

    def progress(self) -> float:
        """Fraction of the budget spent, 0..1 (iterations, time or evaluations, whichever is ahead)."""
        b = self.budget
        f = self.iteration / self.max_iterations if self.max_iterations < UNLIMITED else 0.0
        if b.time_s is not None and b.time_s > 0:
            f = max(f, self.elapsed() / b.time_s)
        if b.evaluations is not None and b.evaluations > 0:
            f = max(f, self.score.evaluations / b.evaluations)
        return min(1.0, f)

    def done(self) -> bool:
        b = self.budget
        if self.iteration >= self.max_iterations:
            return True
        if b.time_s is not None and self.elapsed() + self.step_s >= b.time_s - self.reserve_s:
            return True  # (an iteration is not stopped midway: a GA generation at 1,500 parts is 0.4 s)
        return b.evaluations is not None and self.score.evaluations >= b.evaluations

    def record(self, scored: Sequence[Scored]) -> None:
        self.offer(scored)
        assert self.best is not None
        self.history_best.append(self.best.cost)
        self.history_best_fitness.append(self.best.fitness)
        if scored:
            self.history_mean.append(float(np.mean([s.cost for s in scored])))
            self.history_mean_fitness.append(float(np.mean([s.fitness for s in scored])))
        else:
            self.history_mean.append(self.best.cost)
            self.history_mean_fitness.append(self.best.fitness)


class IterativePlanner(Planner):
    """Base of the metaheuristics: override :meth:`setup` and :meth:`step`.

    ``iterations_param`` names the parameter that fixes the number of
    iterations (generations for the GA); ``Budget.iterations``, when given,
    replaces it. ``repair`` (a parameter of every subclass) turns on the
    order-preserving repair of every candidate; off, the papers' penalty
    fitness alone steers the search, and only the final answer is repaired
    (see :meth:`finish`).
    """

    name: ClassVar[str] = "iterative"
    defaults: ClassVar[dict[str, Any]] = {}
    iterations_param: ClassVar[str] = "iterations"

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.params = coerce_params(self.name, self.defaults, params)
        self.explicit = frozenset(params)
        start = self.params.get("start", "random")
        if start not in STARTS:
            raise PlanningError(
                f"{self.name}: unknown start {start!r}; valid: {', '.join(STARTS)}"
            )

    def iterations_limit(self, params: dict[str, Any]) -> int:
        """Number of iterations when the budget does not fix it."""
        return int(params[self.iterations_param])

    def max_iterations(self, budget: Budget, params: dict[str, Any]) -> int:
        """``Budget.iterations``; else the iteration parameter if it was given; else,
        under a time or evaluation budget, as many as that budget allows; else the default."""
        if budget.iterations is not None:
            return int(budget.iterations)
        if self.iterations_param in self.explicit:
            return self.iterations_limit(params)
        if budget.time_s is not None or budget.evaluations is not None:
            return UNLIMITED
        return self.iterations_limit(params)

    # -- subclass hooks -------------------------------------------------
    def setup(self, run: Run) -> list[Scored]:
        """Build and score the initial solutions; return them."""
        raise NotImplementedError

    def step(self, run: Run) -> list[Scored]:
        """One iteration; return the solutions it scored (for the mean in the history)."""
        raise NotImplementedError

    # -- shared helpers ---------------------------------------------------
    def initial_sequence(self, run: Run) -> list[int]:
        """A random feasible sequence (a random permutation if none can be built).

        Drawn forward, each next part uniformly among those that can go next
        (seed 000); once such a draw has met only dead ends (within its node
        bound) the rest are random greedy disassemblies (:mod:`.greedy`).

        With ``start=greedy`` the first one asked for is the constructive
        planner's (:func:`.greedy.disassemble`) instead, when it finds one; the
        others stay random, so a population keeps the paper's diversity.
        """
        if run.params.get("start") == "greedy" and not run.greedy_started:
            run.greedy_started = True
            seq = greedy_sequence(run)
            if seq is not None:
                return seq
        seq = None
        if run.deadline is not None and time.perf_counter() > run.deadline:
            return random_permutation(run.problem.n, run.rng)  # the budget is spent
        if not run.forward_failed:
            dl = run.deadline
            if dl is not None:  # a draw lost in dead ends must not eat the budget
                dl = min(dl, time.perf_counter() + 0.05 * run.budget.time_s)
            seq = random_feasible(run.problem, run.rng, self._max_nodes(run), run.frontier, dl)
            run.forward_failed = seq is None
        if seq is None:
            # the forward draw meets dead ends here: a random greedy disassembly instead
            # (as random, and never stuck while only monotone predicates apply)
            from .greedy import disassemble

            out = disassemble(run.problem, max_nodes=FINAL_SEARCH_NODES, deadline=run.deadline, rng=run.rng)
            seq = out.sequence
        return seq if seq is not None else random_permutation(run.problem.n, run.rng)

    def candidate(self, run: Run, sequence: Sequence[int]) -> Scored:
        """Score a candidate, repairing it first when the ``repair`` parameter is on
        (and the time budget is not spent: the repair stops at its end)."""
        if run.params.get("repair") and not run.late() and not keeps_rules(run.problem, sequence):
            fixed = repair(run.problem, sequence, self._max_nodes(run), run.frontier, run.deadline)
            if fixed is not None:
                sequence = fixed
        return run.score(sequence)

    @staticmethod
    def _max_nodes(run: Run) -> int:
        # dead-end search is exponential in the worst case; bound it per call
        return max(1000, 50 * run.problem.n)

    # -- the loop -----------------------------------------------------------
    def solve(
        self,
        problem: Problem,
        objective: Objective,
        budget: Budget | None = None,
        rng: np.random.Generator | None = None,
    ) -> Result:
        budget = budget if budget is not None else Budget()
        rng = rng if rng is not None else np.random.default_rng()
        t0 = time.perf_counter()  # the budget counts the scorer's set-up too
        params = dict(self.params)
        max_it = self.max_iterations(budget, params)
        run = Run(
            problem, objective, budget, rng, params, Scorer(problem, objective), max_it,
            Frontier(problem), started=t0,
        )  # fmt: skip
        initial = self.setup(run)
        if not initial:
            raise PlanningError(f"{self.name}: setup produced no initial solution")
        run.offer(initial)
        run.initial_best = run.best
        if budget.time_s is not None and run.elapsed() < 0.5 * budget.time_s:
            # keep back the time the answer's full evaluation takes (timed once here)
            t1 = time.perf_counter()
            run.score.evaluation(run.best.sequence)
            run.reserve_s = min(time.perf_counter() - t1, 0.5 * budget.time_s)
        while not run.done():
            t_step = time.perf_counter()
            scored = self.step(run)
            run.iteration += 1
            run.record(scored)
            run.step_s = time.perf_counter() - t_step
        return self.finish(run)

    def finish(self, run: Run) -> Result:
        """The best sequence found, made feasible if it is not (documented fallback).

        If the best sequence is infeasible, it is repaired (order-preserving);
        if repair fails, a feasible sequence is searched for from scratch. The
        fallback is reported in ``message`` and is used only if the problem
        has a feasible sequence at all.
        """
        assert run.best is not None
        problem = run.problem
        best = run.best
        message = f"{run.iteration} iterations, {run.score.evaluations} evaluations"
        if not best.feasible:
            # under a time budget the repair and the searches get a small grace
            # (FINISH_SHARE); the greedy disassembly is O(n^2) tests when monotone
            grace = run.grace()
            fixed = (
                repair(problem, best.sequence, FINAL_SEARCH_NODES, run.frontier, run.grace(0.01))
                or greedy_sequence(run, grace)
                or construct(problem, random_order(run.rng), FINAL_SEARCH_NODES, run.frontier, grace)
            )
            if fixed is not None:
                repaired = run.score(fixed)
                message += (
                    f"; best sequence found was infeasible (cost {best.cost:g}), "
                    + (f"repaired to a feasible one (cost {repaired.cost:g})" if repaired.feasible else
                       f"repaired, still infeasible (cost {repaired.cost:g})")
                )
                best = repaired
            else:
                message += (
                    "; no feasible sequence found within the search bound (the problem may "
                    "have none: the exact planner's diagnosis says why)"
                )
        ev = run.score.evaluation(best.sequence)
        init = run.initial_best
        return Result(
            sequence=list(best.sequence),
            evaluation=ev,
            planner=self.name,
            success=bool(ev.feasible),
            message=message,
            iterations=run.iteration,
            elapsed_s=run.elapsed(),
            seed=None,
            history_best=run.history_best,
            history_mean=run.history_mean,
            params=dict(run.params),
            initial_best_cost=None if init is None else init.cost,
            extra=self._extra(run),
        )

    @staticmethod
    def _extra(run: Run) -> dict[str, Any]:
        """Counters, and the history in the paper's own fitness form (seed 000 Fig. 7's FF)."""
        out: dict[str, Any] = {"evaluations": run.score.evaluations, "fast_cost": run.score.fast is not None}
        fb, fm = run.history_best_fitness, run.history_mean_fitness
        if all(math.isfinite(x) for x in fb + fm):  # FF is infinite where eq. 1's denominator is <= 0
            out["history_best_fitness"] = list(fb)
            out["history_mean_fitness"] = list(fm)
        return out


def roulette(weights: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` indices drawn with probability proportional to ``weights`` (roulette wheel).

    One random number per spin, looked up in the cumulative ranges (seed 000
    section 2.2.1).
    """
    w = np.asarray(weights, dtype=float)
    if not np.all(np.isfinite(w)) or w.sum() <= 0:
        w = np.ones_like(w)
    edges = np.cumsum(w)
    return np.minimum(np.searchsorted(edges, rng.random(k) * edges[-1], side="right"), len(w) - 1)


def positive_fitness(costs: np.ndarray, offset: float) -> np.ndarray:
    """Seed 000 eq. 1's shape, ``1 / (cost + offset)``, for roulette weights.

    When some ``cost + offset`` is not positive (eq. 1 has no meaning there),
    all are shifted so that the smallest is 1.
    """
    d = np.asarray(costs, dtype=float) + offset
    lo = float(d.min())
    if lo <= 0.0:
        d = d - lo + 1.0
    return 1.0 / d
