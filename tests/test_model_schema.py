"""The model and plan files round-trip, and their conventions are enforced on load."""

from __future__ import annotations

import json

import numpy as np
import pytest
from asmplan.errors import ModelError
from asmplan.model import AXES, Model, PartInfo, parse_direction
from asmplan.plan import Plan, Step


def _model(n=3):
    blocks = np.zeros((6, n, n), dtype=bool)
    blocks[AXES.index("-z"), 1, 0] = True  # part 0 stops part 1 moving down
    blocks[AXES.index("+z"), 0, 1] = True  # ... so part 1 stops part 0 moving up
    liaison = np.zeros((n, n), dtype=bool)
    liaison[0, 1] = liaison[1, 0] = True
    prec = np.zeros((n, n), dtype=bool)
    prec[2, 0] = True
    return Model(
        parts=[PartInfo(f"p{k}") for k in range(n)],
        liaison=liaison,
        blocks=blocks,
        precedence=prec,
        base_part="p0",
        part_directions={"p2": ["-z"]},
    )


def test_round_trip(tmp_path):
    m = _model()
    path = tmp_path / "m.json"
    m.save(path)
    back = Model.load(path)
    assert back.names == ["p0", "p1", "p2"]
    assert np.array_equal(back.blocks, m.blocks)
    assert np.array_equal(back.liaison, m.liaison)
    assert np.array_equal(back.precedence, m.precedence)
    assert back.base_part == "p0" and back.part_directions == {"p2": ["-z"]}
    data = json.loads(path.read_text())
    assert data["blocks"]["-z"] == [[1, 0]] and data["blocks"]["+z"] == [[0, 1]]


def test_blocks_must_be_transposes(tmp_path):
    m = _model()
    m.blocks[AXES.index("+z"), 0, 1] = False
    with pytest.raises(ModelError, match=r"blocks\[-z\] is not the transpose of blocks\[\+z\]"):
        m.save(tmp_path / "bad.json")
    assert not (tmp_path / "bad.json").exists()


def test_wrong_schema_and_bad_json(tmp_path):
    p = tmp_path / "x.json"
    p.write_text('{"schema": "other"}')
    with pytest.raises(ModelError, match="x.json: not an asmplan model"):
        Model.load(p)
    p.write_text('{"schema": ')
    with pytest.raises(ModelError, match="invalid JSON at line 1"):
        Model.load(p)


def test_parse_direction_accepts_seed001_numbers():
    assert [parse_direction(k) for k in range(1, 7)] == list(AXES)
    assert parse_direction("Z-") == "-z" and parse_direction("x") == "+x"
    with pytest.raises(ValueError, match="unknown direction"):
        parse_direction("up")


def test_plan_round_trip(tmp_path):
    plan = Plan(steps=[Step("p0", "-z"), Step("p1", "-z", tool="gripper", time_s=2.0)], planner="exact", feasible=True, optimal=True, totals={"direction_changes": 0.0})
    plan.save(tmp_path / "plan.json")
    back = Plan.load(tmp_path / "plan.json")
    assert back.sequence == ["p0", "p1"] and back.steps[1].tool == "gripper" and back.optimal is True
