"""What a planner reports beyond the sequence reaches the plan file (and survives a round trip)."""

from __future__ import annotations

from pathlib import Path

from asmplan.model import Model
from asmplan.plan import Plan
from asmplan.planner import Budget, Objective, Problem, solve

MOTOR = Path(__file__).resolve().parent.parent / "samples" / "motor_drive" / "model.json"


def test_sa_collected_count_and_exact_state_counts_reach_plan_json(tmp_path):
    problem = Problem.from_model(Model.load(MOTOR))
    objective = Objective(form="seed000", weights={"direction_changes": 0.5, "tool_changes": 0.5})

    sa = solve(problem, objective, "sa", Budget(iterations=30), seed=3, params={"collect": True})
    sa.to_plan(problem, objective).save(tmp_path / "sa.json")
    back = Plan.load(tmp_path / "sa.json")
    assert back.extra["collected"] == sa.extra["collected"] > 0
    assert back.extra["evaluations"] > 0
    assert back.extra["params"]["collect"] is True

    exact = solve(problem, objective, "exact")
    plan = exact.to_plan(problem, objective)
    assert plan.extra["states_expanded"] == exact.extra["states_expanded"] > 0
