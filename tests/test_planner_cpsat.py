"""The CP-SAT engine (exact planner, method=cpsat) against brute force and the A*."""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.errors import InfeasibleError, PlanningError
from asmplan.model import Model, PartInfo, ToolChoice
from asmplan.planner import Budget, Objective, Problem, evaluate, solve
from asmplan.planner.bounds import compile_problem
from asmplan.planner.cpsat import (
    plan_cpsat,
    segment_deepening,
    segment_search,
    solve_cpsat,
    split_bound,
    supports,
)
from asmplan.planner.greedy import disassemble
from asmplan.planner.synthetic import random_model, random_product
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planner_cases import models, optimum

pytest.importorskip("ortools.sat.python.cp_model")  # imported here: the first import (seconds under load) would eat the first example's budget

OBJECTIVES = [
    Objective(),
    Objective("time", tool_change_s=2.0, reorientation_s=3.0),
    Objective("weighted", {"direction_changes": 1.0, "tool_changes": 0.5}),
]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_cpsat_optimum_and_bound_equal_the_brute_force_optimum(p, k):
    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    out = solve_cpsat(p, obj, time_s=5.0, workers=1)
    assert out.exact_model  # no gravity, no auxiliary resources: every predicate is modelled
    if best == float("inf"):
        assert out.sequence is None and out.lower_bound == float("inf")
        return
    assert out.optimal, out.status
    assert p.is_feasible(out.sequence)
    assert out.cost == pytest.approx(best)
    assert out.lower_bound == pytest.approx(best)
    # the model's own cost of its sequence is the evaluator's (which may only choose better)
    assert evaluate(p, obj, out.sequence, out.directions, out.tools).cost == pytest.approx(best)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_run_relaxation_bound_never_exceeds_the_brute_force_optimum(p, k):
    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    g = disassemble(p)
    if best == float("inf"):
        assert g.sequence is None
        return
    out = segment_search(p, obj, 5.0, g.sequence)
    assert out.lower_bound <= best + 1e-9
    if out.status == "OPTIMAL" and out.sequence is not None:
        # a solution whose segments linearise is a feasible plan no cheaper than the optimum
        assert p.is_feasible(out.sequence)
        assert evaluate(p, obj, out.sequence).cost >= best - 1e-9


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from([0, 1]))
def test_split_bound_never_exceeds_the_brute_force_optimum(p, k):
    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    g = disassemble(p)
    if best == float("inf"):
        return
    lb, how = split_bound(p, obj, compile_problem(p, obj), g.sequence, 5.0, float("inf"), np.random.default_rng(0))
    assert lb <= best + 1e-9
    # each term alone is proven on these sizes (on the run relaxation, which may be below
    # the term's own optimum: the order inside a segment is free)
    # (the deepening's status: its last model optimal, every fewer segments refuted, or the
    # cheap bound already at the hint's cost)
    assert all(how[t].startswith(("OPTIMAL", "refuted", "at the hint")) for t in ("direction_changes", "tool_changes")), how
    only_d = Objective(obj.form, {**obj.weights, "tool_changes": 0.0}, 0.0, obj.reorientation_s)
    only_t = Objective(obj.form, {**obj.weights, "direction_changes": 0.0}, obj.tool_change_s, 0.0)
    base = obj.constant(p) + float(p.task_time_s.sum()) * obj.w("time")
    separate = optimum(p, only_d) + optimum(p, only_t) - base
    assert lb <= separate + 1e-9 <= best + 2e-9


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from([0, 1]), st.sampled_from([0, 10**6]))
def test_split_bound_falls_back_to_each_terms_cheap_bound(p, k, cells):
    # max_cells 0: the run relaxation models neither term, so each term is its cheap bound
    # alone (relax.lower_bound of that term's objective); with the models, never less
    from asmplan.planner.relax import lower_bound

    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    if best == float("inf"):
        return
    g = disassemble(p)
    lb, how = split_bound(p, obj, compile_problem(p, obj), g.sequence, 5.0, float("inf"),
                          np.random.default_rng(0), max_cells=cells)
    assert lb <= best + 1e-9
    assert lb >= lower_bound(p, obj) - 1e-9
    if cells == 0:
        assert how["direction_changes"] == how["tool_changes"] == "not modelled"
        only_d = Objective(obj.form, {**obj.weights, "tool_changes": 0.0}, 0.0, obj.reorientation_s)
        only_t = Objective(obj.form, {**obj.weights, "direction_changes": 0.0}, obj.tool_change_s, 0.0)
        base = obj.constant(p) + sum(compile_problem(p, obj).own)
        assert lb == pytest.approx(lower_bound(p, only_d) + lower_bound(p, only_t) - base)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_a_run_relaxation_of_fewer_segments_still_bounds_the_brute_force_optimum(p, k):
    """segment_search with K segments (below the hint's): min(model bound, K * unit) bounds
    every sequence, and no solution proves K * unit, for every K."""
    obj = OBJECTIVES[k]
    best = optimum(p, obj)
    g = disassemble(p)
    if best == float("inf"):
        return
    cp = compile_problem(p, obj)
    if supports(p, obj, cp) is not None:
        return
    const = obj.constant(p) + sum(cp.own)
    unit = min(c for c in (cp.cd, cp.ct) if c > 0)
    full = round((evaluate(p, obj, g.sequence).cost - const) / unit) + 1
    # the fewest segments a solution needs: the optimising model, the refutation (which also
    # caps the cost at (K - 1) x unit when every change cost is a multiple of unit)
    fewest: dict[bool, int | None] = {False: None, True: None}
    for K in range(1, full + 1):
        for refute in (False, True):
            out = segment_search(p, obj, 5.0, g.sequence, cp, segments=K, refute=refute)
            assert out.lower_bound <= best + 1e-9, (K, refute, out)
            if out.status == "INFEASIBLE":
                assert out.lower_bound == pytest.approx(const + K * unit)
                assert fewest[refute] is None  # more segments never lose a solution
            elif fewest[refute] is None and out.status in ("OPTIMAL", "FEASIBLE"):
                fewest[refute] = K
    assert (fewest[True] or full) >= (fewest[False] or full)
    fewest = fewest[False]
    deep = segment_deepening(p, obj, 5.0, g.sequence, cp)
    assert deep.lower_bound <= best + 1e-9
    # on these sizes the deepening proves the relaxation's optimum, never less than the floor
    # every refutation proved
    assert deep.lower_bound >= const + ((fewest or full) - 1) * unit - 1e-9
    if deep.sequence is not None and p.is_feasible(deep.sequence):
        assert evaluate(p, obj, deep.sequence).cost >= best - 1e-9


@pytest.mark.parametrize("seed", [1, 4])  # (seeds whose A* proofs take seconds, not ten)
def test_deepening_bounds_stay_below_the_astar_optimum_at_20_parts(seed):
    p = Problem.from_model(random_product(20, seed=seed))
    obj = Objective()
    a = solve(p, obj, "exact", budget=Budget(time_s=60))
    assert a.optimal
    cp = compile_problem(p, obj)
    g = disassemble(p)
    sb, how = split_bound(p, obj, cp, g.sequence, 2.0, float("inf"), np.random.default_rng(seed))
    assert sb <= a.evaluation.cost + 1e-9
    deep = segment_deepening(p, obj, 3.0, g.sequence, cp, lower=sb, term_counts=how["counts"])
    assert sb - 1e-9 <= deep.lower_bound <= a.evaluation.cost + 1e-9
    for term in ("direction_changes", "tool_changes"):  # each term alone too
        w = {"tool_changes": 0.0} if term == "direction_changes" else {"direction_changes": 0.0}
        o1 = Objective("weighted", w)
        d1 = segment_deepening(p, o1, 2.0, g.sequence)
        assert d1.lower_bound <= solve(p, o1, "exact", budget=Budget(time_s=60)).evaluation.cost + 1e-9


def test_run_relaxation_proves_the_20_part_product():
    p = Problem.from_model(random_product(20, seed=1))
    g = disassemble(p)
    out = segment_search(p, Objective(), 60.0, g.sequence)
    assert out.status == "OPTIMAL"
    # the relaxation's optimum linearises into a feasible plan of that cost: proven optimal
    # (the A* proves the same 7 in about 9 s; the greedy plan costs 10)
    assert p.is_feasible(out.sequence)
    assert evaluate(p, Objective(), out.sequence).cost == pytest.approx(out.lower_bound)
    assert out.lower_bound < evaluate(p, Objective(), g.sequence).cost


@pytest.mark.parametrize("n,seed", [(9, 0), (10, 3), (11, 5), (12, 7)])
def test_cpsat_agrees_with_the_astar_on_generated_products(n, seed):
    p = Problem.from_model(random_product(n, seed=seed))
    obj = Objective()
    a = solve(p, obj, "exact", budget=Budget(time_s=60))
    c = solve(p, obj, "exact", params={"method": "cpsat"}, budget=Budget(time_s=20))
    assert a.optimal and c.optimal
    assert c.evaluation.cost == pytest.approx(a.evaluation.cost)
    assert p.is_feasible(c.sequence)
    assert c.lower_bound == pytest.approx(a.evaluation.cost)


@pytest.mark.parametrize("n,seed", [(10, 1), (14, 2)])
def test_cpsat_agrees_with_the_astar_on_precedence_models_with_task_times(n, seed):
    p = Problem.from_model(random_model(n, seed=seed, task_times=True))
    obj = Objective("time", tool_change_s=4.0, reorientation_s=2.0)
    a = solve(p, obj, "exact", budget=Budget(time_s=60))
    c = solve(p, obj, "exact", params={"method": "cpsat"}, budget=Budget(time_s=20))
    assert a.optimal and c.optimal
    assert c.evaluation.cost == pytest.approx(a.evaluation.cost)


def test_cpsat_refuses_terms_it_does_not_model():
    p = Problem.from_model(random_product(6, seed=0))
    assert supports(p, Objective()) is None
    why = supports(p, Objective("seed002"))
    assert why is not None and "stability" in why
    with pytest.raises(PlanningError, match="stability"):
        solve(p, Objective("seed002"), "exact", params={"method": "cpsat"}, budget=Budget(time_s=2))


def test_cpsat_base_part_with_predecessors_is_infeasible():
    names = ["a", "b", "c"]
    prec = np.zeros((3, 3), dtype=bool)
    prec[0, 1] = True  # the base a needs b first
    m = Model(
        parts=[PartInfo(x) for x in names],
        precedence=prec,
        base_part="a",
        tools={x: [ToolChoice("g", "gripper")] for x in names},
    )
    p = Problem.from_model(m)
    out = solve_cpsat(p, Objective(), time_s=2.0)
    assert out.sequence is None and out.lower_bound == float("inf")
    with pytest.raises(InfeasibleError):
        solve(p, Objective(), "exact", params={"method": "cpsat"}, budget=Budget(time_s=2))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lns_cpsat_bounds_stay_below_the_astar_optimum(seed):
    # without its exact phases (the A* and the A* over runs) lns bounds by the split bound and
    # the run relaxation alone
    p = Problem.from_model(random_product(12, seed=seed))
    obj = Objective()
    a = solve(p, obj, "exact", budget=Budget(time_s=60))
    assert a.optimal
    r = solve(p, obj, "lns", params={"exact_share": 0.0, "runs_search_share": 0.0}, budget=Budget(time_s=3))
    assert "cpsat_split" in r.extra
    assert r.lower_bound <= a.evaluation.cost + 1e-9 <= r.evaluation.cost + 1e-9
    assert p.is_feasible(r.sequence)
    # the relaxation bound alone (relax.py) is weaker than what lns reports, or equal
    from asmplan.planner.relax import lower_bound

    assert r.lower_bound >= lower_bound(p, obj) - 1e-9


def test_cpsat_on_a_large_model_under_a_short_budget_hands_back_the_greedy_plan():
    """Issue 17: `plan --param method=cpsat --budget-s 2` on 1,500 parts ended with "no feasible
    sequence found within the budget" (exit 1): the greedy start got 10 % of the budget and gave
    up. On a monotone problem it now goes on hurried, so the plan is the greedy one, feasible,
    with the cheap bound below it and not said to be optimal."""
    problem = Problem.from_model(random_model(1500, 0, task_times=True))
    objective = Objective()
    r = plan_cpsat(problem, objective, Budget(time_s=0.2), np.random.default_rng(0), {})
    assert r.sequence is not None and problem.is_feasible(r.sequence)
    cost = evaluate(problem, objective, r.sequence).cost
    assert r.evaluation.cost == cost and r.optimal is False
    assert 0 < r.lower_bound < cost and r.gap == pytest.approx((cost - r.lower_bound) / cost)
