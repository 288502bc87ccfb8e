"""Planner registry, budgets and results: the one signature every planner shares.

A planner is a class registered by name (``@register("exact")``) with a
``defaults`` dict of its parameters (the papers' values where they give them)
and a ``solve(problem, objective, budget, rng) -> Result`` method. Modules are
imported lazily by :func:`load_planners`, so a missing optional planner module
never breaks the others.
"""

from __future__ import annotations

import importlib
import json
import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from ..errors import InfeasibleError, OptionError
from ..plan import Plan, Step
from .objective import Evaluation, Objective
from .problem import Problem

log = logging.getLogger(__name__)

PLANNER_MODULES: tuple[str, ...] = ("exact", "greedy", "lns", "ga", "sa", "dpso", "aco")


@dataclass
class Budget:
    """Limits on a planner run; None means no limit of that kind."""

    time_s: float | None = None
    iterations: int | None = None
    evaluations: int | None = None
    max_states: int | None = None
    # ``time.perf_counter()`` when the command started planning: then ``time_s`` is the whole
    # planning time from that moment (the Problem build, the infeasibility check, the search,
    # the answer's final evaluation and its plan), not the search's alone (see :func:`solve`)
    started: float | None = None


# Time kept back per part, under a time budget, for what follows the search: the answer's full
# evaluation, its plan (``to_plan``), the support notes and the write (measured on
# bench/budgets.py's typed-in models: 0.35 s at 8,000 parts and 0.08 s at 1,500 on the shared
# 2-core machine, about twice that under load; 0.8 s at 8,000 parts, 0.005 s at 50)
FINISH_S_PER_PART = 1e-4


# What a planner other than the greedy spends before it can search, per part (its scorer,
# bounds, frontier and first solutions, which no deadline stops): measured at 8,000 parts on
# the loaded 2-core machine, 0.9-1.8 s. With less than that left, only the greedy answer fits.
SETUP_S_PER_PART = 2e-4


def finish_reserve(problem: Problem) -> float:
    """Seconds kept back from a budget for the answer's evaluation and plan (linear in n)."""
    return FINISH_S_PER_PART * problem.n


def relative_gap(cost: float, lower_bound: float) -> float:
    """The optimality gap a plan states: how far its cost may lie above the optimum, as a share
    of the cost (of 1 when the cost is smaller than 1); 0 when the bound meets the cost."""
    return max(0.0, (cost - lower_bound) / max(abs(cost), 1.0))


@dataclass
class Result:
    """A planner's answer: the best sequence, its evaluation and how it was found.

    optimal : True when proven optimal, False when proven not, None when unknown
    lower_bound, gap : proven lower bound on the cost and (cost - bound) / max(|cost|, 1)
    history_best, history_mean : per iteration best and mean cost (metaheuristics)
    initial_best_cost : best cost of the initial population / first iteration
    """

    sequence: list[int]
    evaluation: Evaluation
    planner: str
    success: bool
    message: str
    iterations: int
    elapsed_s: float
    seed: int | None
    history_best: list[float] = field(default_factory=list)
    history_mean: list[float] = field(default_factory=list)
    optimal: bool | None = None
    lower_bound: float | None = None
    gap: float | None = None
    params: dict = field(default_factory=dict)
    initial_best_cost: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_plan(self, problem: Problem, objective: Objective) -> Plan:
        """The plan file's in-memory form (``asmplan.plan/1``)."""
        ev = self.evaluation
        steps = []
        before = 0  # the parts placed before this step (built up: a mask per step was quadratic)
        for k, s in enumerate(ev.steps):
            dname = (
                problem.direction_names[s.direction]
                if 0 <= s.direction < len(problem.direction_names)
                else ""
            )
            costs = {
                "cost": s.cost,
                "direction_change": s.terms["direction_changes"],
                "tool_change": s.terms["tool_changes"],
                "resource_change": s.terms["resource_changes"],
                "time_s": s.terms["time"],
                "support": s.terms["support"],
                "infeasible": s.terms["feasibility"],
            }
            why = list(s.why)
            if s.terms["direction_changes"]:
                why.append("direction change")
            if s.terms["tool_changes"]:
                why.append(f"tool change to {s.tool}")
            others = [
                problem.direction_names[a]
                for a in problem.feasible_directions(before, s.part)
                if a != s.direction
            ]
            if s.feasible and others:
                why.append("could also go along " + " ".join(others))
            present = [r.name for r in problem.aux_present(before | 1 << s.part)]
            if present:
                why.append("auxiliary resources in place: " + ", ".join(present))
            steps.append(
                Step(
                    part=s.name,
                    direction=dname,
                    tool=s.tool,
                    time_s=s.terms["time"],
                    direction_change=bool(s.terms["direction_changes"]),
                    tool_change=bool(s.terms["tool_changes"]),
                    costs=costs,
                    why=why,
                )
            )
            if k < len(ev.sequence):
                before |= 1 << ev.sequence[k]
        totals = {k: float(v) for k, v in ev.totals.items() if math.isfinite(v)}
        extra = dict(self.extra)
        extra["params"] = {k: v for k, v in self.params.items() if _jsonable(v)}
        if self.initial_best_cost is not None:
            extra["initial_best_cost"] = self.initial_best_cost
        return Plan(
            steps=steps,
            planner=self.planner,
            feasible=ev.feasible,
            objective=objective.to_dict(),
            totals=totals,
            optimal=self.optimal,
            lower_bound=_finite(self.lower_bound),
            gap=_finite(self.gap),
            iterations=self.iterations,
            elapsed_s=self.elapsed_s,
            seed=self.seed,
            history={
                "best": [float(x) for x in self.history_best],
                "mean": [float(x) for x in self.history_mean],
            },
            message=self.message,
            model=problem.name or None,
            extra={k: v for k, v in extra.items() if _json_ok(v)},
        )


def _mask(seq: list[int], k: int) -> int:
    m = 0
    for i in seq[:k]:
        m |= 1 << i
    return m


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _json_ok(v: Any) -> bool:
    """Whether ``v`` can go into the plan JSON as it is (finite numbers, plain containers)."""
    try:
        json.dumps(v, allow_nan=False)
    except (TypeError, ValueError):
        return False
    return True


def _jsonable(v: Any) -> bool:
    return isinstance(v, (int, float, str, bool, type(None))) and not (
        isinstance(v, float) and not math.isfinite(v)
    )


class Planner:
    """Base class: ``name``, ``defaults`` and ``solve``; ``__init__`` checks the parameters."""

    name: ClassVar[str] = ""
    defaults: ClassVar[dict[str, Any]] = {}
    description: ClassVar[str] = ""

    def __init__(self, **params: Any) -> None:
        bad = [k for k in params if k not in self.defaults]
        if bad:
            valid = ", ".join(f"{k}={v!r}" for k, v in self.defaults.items()) or "(none)"
            raise OptionError(
                f"planner {self.name!r} has no parameter(s) {', '.join(bad)}; valid: {valid}"
            )
        self.params: dict[str, Any] = {**self.defaults, **params}

    def solve(
        self, problem: Problem, objective: Objective, budget: Budget, rng: np.random.Generator
    ) -> Result:
        raise NotImplementedError


PLANNERS: dict[str, type[Planner]] = {}


def register(name: str) -> Callable[[type[Planner]], type[Planner]]:
    """Class decorator adding a planner to :data:`PLANNERS` under ``name``."""

    def deco(cls: type[Planner]) -> type[Planner]:
        cls.name = name
        PLANNERS[name] = cls
        return cls

    return deco


def load_planners() -> dict[str, type[Planner]]:
    """Import every planner module that exists; return the registry."""
    for mod in PLANNER_MODULES:
        full = f"{__package__}.{mod}"
        try:
            importlib.import_module(full)
        except ModuleNotFoundError as err:
            if err.name != full:
                raise
    return PLANNERS


def get_planner(name: str) -> type[Planner]:
    """The planner class registered as ``name``; PlanningError listing the valid names."""
    load_planners()
    if name not in PLANNERS:
        raise OptionError(
            f"unknown planner {name!r}; valid planners: {', '.join(sorted(PLANNERS))}"
        )
    return PLANNERS[name]


def solve(
    problem: Problem,
    objective: Objective,
    planner: str = "exact",
    budget: Budget | None = None,
    seed: int | None = None,
    params: Mapping[str, Any] | None = None,
) -> Result:
    """Run the planner named ``planner`` on ``problem`` under ``objective``.

    Every planner first gets :func:`.interlock.prove_infeasible`: when
    interlocked groups or precedence cycles forbid every linear order, it
    raises :class:`InfeasibleError` with that proof as its ``diagnosis``
    at once, instead of searching.

    ``budget.time_s`` counts from ``budget.started`` when it is set (the caller's start: the
    CLI's is after the file's load, so the Problem build is inside), else from this call:
    either way the planner gets what is left after the set-up (the Problem build, the
    infeasibility check) less :func:`finish_reserve` (the answer's evaluation and
    ``to_plan``); when too little is left for the planner's own set-up
    (:data:`SETUP_S_PER_PART`) and a search, the answer is the greedy disassembly
    (hurried, the best plan there is time for), not searched further and not proven
    (:func:`out_of_time`). A time budget must be finite and above 0 (OptionError).
    """
    entered = time.perf_counter()
    budget = budget or Budget()
    check_budget(budget)
    cls = get_planner(planner)
    inst = cls(**dict(params or {}))
    check_feasible(problem)
    rng = np.random.default_rng(seed)
    if budget.time_s is not None:
        spent = time.perf_counter() - (entered if budget.started is None else budget.started)
        left = budget.time_s - spent - finish_reserve(problem)
        if left < search_need(problem, planner, budget.time_s):
            result = out_of_time(problem, objective, planner, budget.time_s, spent, left)
            result.seed = seed
            result.params = dict(inst.params)
            return result
        budget = Budget(time_s=left, iterations=budget.iterations, evaluations=budget.evaluations,
                        max_states=budget.max_states)
    result = inst.solve(problem, objective, budget, rng)
    result.seed = seed
    if not result.params:
        result.params = dict(inst.params)
    return result


# below this share of the budget left for the search, the greedy answer is all there is time for
MIN_SEARCH_SHARE = 0.05


def search_need(problem: Problem, planner: str, budget_s: float) -> float:
    """Seconds a planner needs past the set-up and the finish reserve to search at all under a
    ``budget_s`` budget: a share of it, and for a planner other than the greedy its own set-up
    (:data:`SETUP_S_PER_PART`); with less, :func:`solve` hands back the greedy answer."""
    return MIN_SEARCH_SHARE * budget_s + (0.0 if planner == "greedy" else SETUP_S_PER_PART * problem.n)


def searches_in(problem: Problem, planner: str, seconds: float) -> bool:
    """Whether ``planner`` given ``seconds`` from now would search, not fall back to the greedy
    answer (see :func:`solve`): how ``run --planner auto`` skips the planners whose share
    could only repeat the greedy answer."""
    return seconds - finish_reserve(problem) >= search_need(problem, planner, seconds)


def check_budget(budget: Budget) -> None:
    """OptionError unless the budget's time is usable: finite and above 0 (a NaN time hung the
    GA; an infinite one never ends), and a finite start."""
    t = budget.time_s
    if t is not None and not (isinstance(t, (int, float, np.floating, np.integer)) and math.isfinite(t) and t > 0):
        raise OptionError(f"time budget must be a finite number of seconds above 0, got {t!r}")
    if budget.started is not None and not math.isfinite(budget.started):
        raise OptionError(f"budget start must be a time.perf_counter() value, got {budget.started!r}")


def out_of_time(problem: Problem, objective: Objective, planner: str, budget_s: float, spent: float,
                left: float | None = None) -> Result:
    """The budget left no time to search: the greedy disassembly in what is ``left`` (at least
    2 % of the budget), ranked until the deadline would pass and unranked after it (on a
    monotone problem: never stuck), with no bound (there was no time to compute one) and
    ``optimal`` None (not proven)."""
    from .greedy import GreedyPlanner

    t0 = time.perf_counter()
    own = max(0.05 * budget_s if left is None else left, 0.02 * budget_s, 1e-3)
    r = GreedyPlanner(bound=False).solve(problem, objective, Budget(time_s=own), np.random.default_rng(0))
    r.planner = planner
    r.optimal = None
    r.lower_bound = r.gap = None
    r.message = (f"time budget of {budget_s:g} s: {spent:.2f} s went to the set-up (problem, infeasibility "
                 f"check) and about {finish_reserve(problem):.2f} s is kept for the answer's evaluation, too little "
                 f"for the {planner} planner's set-up and search: the greedy disassembly's cost {r.evaluation.cost:g}, "
                 "not proven optimal, no lower bound")
    r.extra = {**r.extra, "fallback": "greedy", "setup_s": spent}
    r.elapsed_s = time.perf_counter() - t0
    return r


def check_feasible(problem: Problem) -> None:
    """Raise :class:`InfeasibleError` (diagnosis: an :class:`.interlock.Infeasibility`) when
    no linear sequence can exist (polynomial: no search; computed once per problem)."""
    from .interlock import prove_infeasible

    if not problem._infeasibility:
        problem._infeasibility.append(prove_infeasible(problem))
    proof = problem._infeasibility[0]
    if proof is not None:
        raise InfeasibleError(proof.summary(), proof)


def plan_model(
    model: Any,
    objective: Objective | None = None,
    planner: str = "exact",
    budget: Budget | None = None,
    seed: int | None = None,
    params: Mapping[str, Any] | None = None,
    options: Any = None,
    problem: Problem | None = None,
) -> tuple[Result, Plan]:
    """Model in, plan out: build the problem (unless given), solve it, and make the plan file
    object. The time budget counts from ``budget.started`` when set, else from this call: the
    build is inside it (see :func:`solve`)."""
    objective = objective or Objective()
    if budget is not None and budget.time_s is not None and budget.started is None:
        check_budget(budget)
        budget = replace(budget, started=time.perf_counter())
    if problem is None:
        problem = Problem.from_model(model, options)
    result = solve(problem, objective, planner, budget, seed, params)
    plan = result.to_plan(problem, objective)
    plan.model = model.name or model.source or None
    return result, plan
