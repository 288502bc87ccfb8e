"""The exact planner's polish: beyond the A*'s reach, under a time budget, lns improves its plan.

The A* is stopped by a state budget here (deterministic: the same states whatever the load),
so the polish always runs, and its time budget stays short.
"""

from __future__ import annotations

import re

import pytest
from asmplan.errors import OptionError
from asmplan.model import Model
from asmplan.planner import Budget, Objective, Problem, evaluate, solve
from asmplan.planner.exact import astar
from asmplan.planner.synthetic import random_product


@pytest.fixture(scope="module")
def product60() -> Problem:
    return Problem.from_model(random_product(60, seed=1))


def test_polish_beats_the_a_star_incumbent_and_the_greedy(product60):
    p, o = product60, Objective()
    budget = Budget(time_s=3.0, max_states=20_000)
    alone = astar(p, o, Budget(time_s=3.0, max_states=20_000))
    assert not alone.optimal
    incumbent = evaluate(p, o, alone.sequence, alone.directions, alone.tools).cost
    greedy = solve(p, o, "greedy").evaluation.cost
    # (the run search off: the A* then lns; test_exact_runs_first_then_a_star_keeps_the_better_of_both)
    r = solve(p, o, "exact", budget, seed=0, params={"runs": False})
    assert p.is_feasible(r.sequence) and r.evaluation.feasible
    assert r.evaluation.cost <= incumbent + 1e-9 and r.evaluation.cost <= greedy + 1e-9
    # lns's windows do better than the A*'s dives here (42 before)
    assert r.evaluation.cost < incumbent - 1e-9
    assert r.extra["polish"]["kept"] == "lns" and r.extra["polish"]["astar_cost"] == incumbent
    # the bound: the larger of the two proofs, never above the plan; gap and optimal honest
    assert alone.lower_bound - 1e-9 <= r.lower_bound <= r.evaluation.cost + 1e-9
    assert r.gap == pytest.approx((r.evaluation.cost - r.lower_bound) / max(abs(r.evaluation.cost), 1.0))
    assert r.optimal is (r.lower_bound >= r.evaluation.cost - 1e-9)
    assert "then lns" in r.message


def test_polish_false_gives_the_a_star_answer(product60):
    p, o = product60, Objective()
    alone = astar(p, o, Budget(time_s=2.0, max_states=20_000))
    # (the run search off: this is the A*'s own answer; tests/test_planner_runs.py has the run search's)
    r = solve(p, o, "exact", Budget(time_s=2.0, max_states=20_000), params={"polish": False, "runs": False})
    assert r.sequence == alone.sequence
    assert r.evaluation.cost == pytest.approx(alone.cost)
    assert r.lower_bound == pytest.approx(alone.lower_bound)
    assert r.optimal is False and "polish" not in r.extra and "lns" not in r.message
    # a state budget alone: the A* as before, no polish
    states = solve(p, o, "exact", Budget(max_states=20_000), params={"runs": False})
    assert "polish" not in states.extra and states.optimal is False
    assert states.sequence == astar(p, o, Budget(max_states=20_000)).sequence
    with pytest.raises(OptionError, match="polish must be true or false"):
        solve(p, o, "exact", Budget(time_s=1.0), params={"polish": "yes"})
    with pytest.raises(OptionError, match="polish_at"):
        solve(p, o, "exact", Budget(time_s=1.0), params={"polish_at": 0})


def test_polished_bound_never_exceeds_the_proven_optimum():
    # 20 parts: the A* proves it without a budget; stopped after 50 states it does not
    p, o = Problem.from_model(random_product(20, seed=1)), Objective()
    best = solve(p, o, "exact")
    assert best.optimal is True and "polish" not in best.extra
    r = solve(p, o, "exact", Budget(time_s=1.5, max_states=50), seed=0)
    assert "polish" in r.extra
    assert r.lower_bound <= best.evaluation.cost + 1e-9 <= r.evaluation.cost + 1e-9
    assert r.optimal is (r.lower_bound >= r.evaluation.cost - 1e-9)
    if r.optimal:
        assert r.evaluation.cost == pytest.approx(best.evaluation.cost)


def test_a_proven_small_model_is_unchanged(samples_dir):
    m = Model.load(samples_dir / "motor_drive" / "model.json")
    p = Problem.from_model(m)
    o = Objective("weighted", {"direction_changes": 0.5, "tool_changes": 0.5})
    old = solve(p, o, "exact", Budget(time_s=5.0), params={"polish": False})
    new = solve(p, o, "exact", Budget(time_s=5.0))
    assert old.optimal is True and new.optimal is True and "polish" not in new.extra
    assert new.sequence == old.sequence and new.evaluation.cost == old.evaluation.cost == 6.0
    assert new.lower_bound == old.lower_bound and new.message == old.message


def test_exact_runs_search_takes_the_a_stars_place_then_lns_polishes(product60):
    """Where the run search applies it runs in the A*'s place (to polish_at of a time budget);
    unproven, lns polishes its plan, and the answer is the cheaper plan with the larger bound."""
    p, o = product60, Objective()
    r = solve(p, o, "exact", Budget(time_s=3.0, max_states=20_000), seed=0)
    runs, pol = r.extra["runs"], r.extra["polish"]
    assert runs["proven"] is False and 0 < runs["states"] <= 20_000  # the state budget caps it too
    assert p.is_feasible(r.sequence) and r.evaluation.feasible
    assert pol["runs_cost"] == runs["cost"] < 42  # the greedy's plan (the A*'s incumbent) costs 42
    assert r.evaluation.cost == min(runs["cost"], pol["lns_cost"])
    assert runs["kept"] is (pol["kept"] == "runs") and pol["kept"] in ("runs", "lns")
    assert re.match(r"run search stopped after \d+ states at polish_at of the budget, then lns", r.message)
    assert 0 < r.lower_bound <= r.evaluation.cost and r.optimal is False
    # without a time budget: the run search for runs_s, then the A* as before, the better kept
    q = solve(p, o, "exact", Budget(max_states=3_000), params={"runs_s": 1.0})
    assert q.extra["runs"]["states"] <= 3_000 and "polish" not in q.extra
    assert q.evaluation.cost == min(q.extra["runs"]["cost"], 42)
    assert q.message.startswith("run search stopped after")
