"""Certified lower bounds (relax.lower_bound, the set-up bound) and the LNS planner against brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from asmplan.model import Model, PartInfo, ToolChoice
from asmplan.planner import Budget, Objective, Problem, evaluate, solve
from asmplan.planner.bounds import compile_problem
from asmplan.planner.relax import lower_bound
from asmplan.planner.synthetic import random_product
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planner_cases import models, optimum

OBJECTIVES = [
    Objective(),
    Objective("time", tool_change_s=2.0, reorientation_s=3.0),
    Objective("weighted", {"direction_changes": 1.0, "tool_changes": 0.5, "time": 0.1}),
]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_relaxation_bound_never_exceeds_the_brute_force_optimum(p, k):
    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    lb = lower_bound(p, obj)
    if best == float("inf"):
        return  # an infinite bound is allowed (and proves infeasibility) only here
    assert lb <= best + 1e-9
    r = solve(p, obj, "lns")
    assert r.evaluation.feasible and p.is_feasible(r.sequence)
    assert r.lower_bound <= best + 1e-9 <= r.evaluation.cost + 1e-9
    assert r.gap == pytest.approx((r.evaluation.cost - r.lower_bound) / max(abs(r.evaluation.cost), 1.0))


def _setup_model(n: int, seed: int, prec: float) -> Model:
    rng = np.random.default_rng(seed)
    names = [f"t{i}" for i in range(n)]
    pm = np.tril(rng.random((n, n)) < prec, -1)
    return Model(
        parts=[PartInfo(x) for x in names],
        precedence=pm,
        task_times_s={x: float(rng.integers(1, 5)) for x in names},
        tools={x: [ToolChoice(["a", "b"][int(rng.integers(0, 2))], "tool")] for x in names},
        extra={
            "setup_times_s": [
                [names[i], names[j], float(rng.integers(0, 30)) / 10]
                for i in range(n)
                for j in range(n)
                if i != j and rng.random() < 0.9
            ]
        },
    )


@pytest.mark.parametrize("seed", range(4))
def test_setup_bound_at_every_state_never_exceeds_the_best_completion(seed):
    """The sequence-dependent bound (least entries, least exits, assignment relaxation)
    from every reachable (placed, last part) state against the brute-force best completion."""
    p = Problem.from_model(_setup_model(6, seed, 0.2))
    obj = Objective("time", tool_change_s=1.0)
    cp = compile_problem(p, obj)
    assert cp.uses_setup
    checked = 0
    for perm in itertools.permutations(range(p.n)):
        if not p.is_feasible(perm):
            continue
        for k in range(p.n):
            placed = sum(1 << i for i in perm[:k])
            lp = perm[k - 1] if k else -1
            rest = [i for i in range(p.n) if not placed >> i & 1]
            # best set-up time to finish from lp through every remaining part, in any order
            best = min(
                sum(p.setup_s.get((a, b), 0.0) for a, b in itertools.pairwise(([lp] if lp >= 0 else []) + list(q)))
                for q in itertools.permutations(rest)
            )
            assert cp.setup_bound(placed, lp) <= best + 1e-9
            checked += 1
    assert checked > 0
    # and the exact planner's proven optimum is the brute force's
    r = solve(p, obj, "exact")
    assert r.optimal and r.evaluation.cost == pytest.approx(optimum(p, obj))


def test_setup_time_instance_is_proven_by_the_sequence_dependent_bound():
    """21 tasks, every ordered pair with its own set-up time, no interference: the
    assignment relaxation closes the gap (the least entries alone left 0.2 % after 30 s)."""
    rng = np.random.default_rng(0)
    names = [f"t{i}" for i in range(21)]
    setup = [[a, b, float(rng.integers(1, 10)) / 10] for a in names for b in names if a != b]
    m = Model(
        parts=[PartInfo(x) for x in names],
        task_times_s={x: float(rng.integers(1, 5)) for x in names},
        extra={"setup_times_s": setup},
    )
    p = Problem.from_model(m)
    costs = []
    for method in ("dp", "astar"):
        r = solve(p, Objective("time"), "exact", params={"method": method}, budget=Budget(max_states=100_000))
        assert r.optimal is True and r.gap == 0.0
        assert r.lower_bound == pytest.approx(r.evaluation.cost)
        assert r.extra["states_expanded"] <= 1  # proven at the root
        costs.append(r.evaluation.cost)
    assert costs[0] == pytest.approx(costs[1])


def test_lns_improves_the_greedy_plan_and_states_its_gap():
    p = Problem.from_model(random_product(80, 4))
    obj = Objective()
    g = solve(p, obj, "greedy")
    # the windows and relax.py's bound alone (CP-SAT's bounds: tests/test_planner_cpsat.py)
    r = solve(p, obj, "lns", params={"exact_share": 0.0, "max_window": 7, "cpsat_share": 0.0})
    assert r.evaluation.feasible and p.is_feasible(r.sequence)
    assert r.evaluation.cost <= g.evaluation.cost
    assert r.lower_bound == pytest.approx(g.lower_bound)
    assert 0.0 <= r.gap < 1.0 and r.extra["windows"] > 0


def test_lns_anneal_moves_blocks_far_and_keeps_the_plan_feasible():
    """lns's annealing (long block moves the windows cannot make) from the greedy plan of a
    40-part product: a feasible plan, cheaper than the greedy's (20) and the windows' alone."""
    from asmplan.planner.greedy import disassemble
    from asmplan.planner.lns import anneal, improve

    p = Problem.from_model(random_product(40, seed=1))
    obj = Objective()
    g = disassemble(p, 1.0, 1.0).sequence
    s = anneal(p, obj, g, float("inf"), np.random.default_rng(0), max_moves=10000)
    assert p.is_feasible(s) and sorted(s) == list(range(40))
    again = anneal(p, obj, g, float("inf"), np.random.default_rng(0), max_moves=10000)
    assert again == s  # moves counted, not timed: the same rng, the same plan
    cost = evaluate(p, obj, s).cost
    windows_only = evaluate(p, obj, improve(p, obj, g)[0]).cost
    assert cost < evaluate(p, obj, g).cost
    assert cost < windows_only
    assert cost >= 14  # the proven optimum (bench/optimum.py: the run relaxation in 88 s)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_lns_under_a_time_budget_stays_feasible_and_bounded(p, k):
    """Under a time budget lns also runs SA and the restarts (and, asked, its annealing)."""
    params = {"exact_share": 0.0, "anneal_share": 0.3 if k == 0 else 0.0}
    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    if best == float("inf"):
        return
    r = solve(p, obj, "lns", budget=Budget(time_s=0.4), params=params)
    assert r.evaluation.feasible and p.is_feasible(r.sequence)
    assert r.lower_bound <= best + 1e-9 <= r.evaluation.cost + 1e-9


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_a_feasible_plan_never_has_a_step_without_a_direction(p, k):
    """The chain and family bounds (bounds.py) and the fast scorer skip a part with no
    direction, where the evaluation restarts the direction count (a step with direction
    -1 changes nothing, nor does the next one). That is sound because such a step only
    occurs in an infeasible sequence: every step of a feasible one goes in along a
    direction, so the bound is of the same count the plan pays."""
    import itertools

    obj = OBJECTIVES[k]
    for perm in itertools.permutations(range(p.n)):
        if p.is_feasible(perm):
            ev = evaluate(p, obj, list(perm))
            assert ev.feasible and all(d >= 0 for d in ev.directions)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(no_direction=True), st.sampled_from(range(len(OBJECTIVES))))
def test_a_part_with_no_direction_is_proven_infeasible(p, k):
    """A part whose direction list is empty can never go in: brute force finds no sequence,
    the bound is infinite (a proof), and the greedy and lns say infeasible, never a plan
    whose count the reset made cheaper than the bound."""
    from asmplan.errors import InfeasibleError

    obj = OBJECTIVES[k]
    assert optimum(p, obj) == float("inf")
    assert lower_bound(p, obj) == float("inf")
    for planner in ("greedy", "lns"):
        with pytest.raises(InfeasibleError):
            solve(p, obj, planner)
