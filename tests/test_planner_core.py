"""Planner core: the feasibility oracle and the seeds' objectives, on the papers' worked examples."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest
from asmplan.errors import PlanningError
from asmplan.model import AXES, Model, PartInfo, Resource, ToolChoice
from asmplan.planner import Objective, Problem, ProblemOptions, evaluate

PAPER_000 = [1, 2, 3, 7, 11, 5, 8, 4, 9, 12, 6, 10]  # seed 000 Table 3, 1-based part numbers


def _load(samples_dir, name) -> Model:
    return Model.load(samples_dir / name / "model.json")


def _idx(numbers):
    return [k - 1 for k in numbers]


# ---------------------------------------------------------------- seed 000
def test_motor_drive_model_file_is_generated_by_the_script(samples_dir, tmp_path):
    spec = importlib.util.spec_from_file_location("mk", samples_dir / "make_paper_models.py")
    mk = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mk)
    mk.motor_drive().save(tmp_path / "m.json")
    assert json.loads((tmp_path / "m.json").read_text()) == json.loads(
        (samples_dir / "motor_drive" / "model.json").read_text()
    )


def test_motor_drive_matches_table1_and_table2(samples_dir):
    m = _load(samples_dir, "motor_drive")
    assert m.names[:4] == ["base", "bushing_1", "motor", "end_plate"]
    assert [p.attributes["number"] for p in m.parts] == list(range(1, 13))
    # Table 1 row 4 (end plate): parts 1 2 3 5 7 8 11 precede it
    assert (np.flatnonzero(m.precedence[3]) + 1).tolist() == [1, 2, 3, 5, 7, 8, 11]
    # row 10 (cover screw): everything but itself
    assert (np.flatnonzero(m.precedence[9]) + 1).tolist() == [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12]
    # last row of Table 1: one direction per part
    assert [m.part_directions[n][0] for n in m.names] == [
        "-z", "-z", "-z", "-z", "-z", "+z", "-z", "+x", "-z", "-y", "-z", "-z"
    ]  # fmt: skip
    p = Problem.from_model(m)
    assert p.base == 0
    assert p.tool_candidates[10] == ["open_end_wrench", "adjustable_wrench"]
    assert p.task_time_s.tolist() == [0, 0, 0, 0, 0, 0, 12, 5, 8, 10.5, 0, 12]


def test_paper_sequence_is_feasible_and_scores_table3(samples_dir):
    p = Problem.from_model(_load(samples_dir, "motor_drive"))
    seq = _idx(PAPER_000)
    assert p.is_feasible(seq)
    ev = evaluate(p, Objective("seed000"), seq)
    assert ev.totals["direction_changes"] == 4  # Table 3: orientation changes 4
    assert ev.totals["tool_changes"] == 9  # Table 3: tool changes 9
    # Table 3: FF 0.2222 with w_x = w_y = 0.5 = 1/(0.5*4 + 0.5*9 - 2): eq. 1's
    # "penalty" acts as a feasibility index of 2 for a feasible sequence
    assert ev.fitness == pytest.approx(1 / (0.5 * 4 + 0.5 * 9 - 2))
    assert round(ev.fitness, 4) == 0.2222
    assert ev.cost == pytest.approx(4.5)
    w = evaluate(p, Objective("weighted", {"direction_changes": 0.5, "tool_changes": 0.5}), seq)
    assert w.cost == pytest.approx(6.5)
    # the cover (+z) and cover screw (-y) are the last two direction changes
    assert [p.direction_names[d] for d in ev.directions[-2:]] == ["+z", "-y"]


def test_seed000_infeasible_sequences_are_penalised_not_rejected(samples_dir):
    p = Problem.from_model(_load(samples_dir, "motor_drive"))
    seq = _idx(PAPER_000)
    bad = seq[:]
    bad[1], bad[-1] = bad[-1], bad[1]  # cover screw second: needs nearly everything first
    assert p.first_infeasible(bad) == 1
    o = Objective("seed000")
    good_ev, bad_ev = evaluate(p, o, seq), evaluate(p, o, bad)
    assert not bad_ev.feasible and bad_ev.n_infeasible >= 1
    assert bad_ev.fitness < good_ev.fitness
    assert any("precedence" in w for w in bad_ev.steps[1].why)


# ---------------------------------------------------------------- seed 003
def test_gearbox_tasks_dependencies_contradict_table5(samples_dir):
    m = _load(samples_dir, "gearbox_tasks")
    p = Problem.from_model(m)
    from asmplan.planner.counting import enumerate_feasible

    # section III: "1 > 2, 1 > 3, 1 > 5, 2 > 3, 3 > 4, 4 > 5" is a chain: one order only
    assert list(enumerate_feasible(p)) == [[0, 1, 2, 3, 4]]
    # Table 5's "optimised" sequence [2 1 3 4 5] breaks "1 > 2" at its first step
    t5 = _idx([2, 1, 3, 4, 5])
    assert not p.is_feasible(t5) and p.first_infeasible(t5) == 0
    assert p.why_not(0, 1) == ["must follow P01"]
    # Table 4's eleven "feasible" sequences: only the first respects the stated dependencies
    table4 = [
        [1, 2, 3, 4, 5], [1, 3, 2, 4, 5], [1, 5, 4, 3, 2], [2, 1, 3, 4, 5], [2, 3, 1, 4, 5],
        [3, 1, 2, 4, 5], [3, 2, 1, 4, 5], [4, 3, 5, 1, 2], [4, 5, 3, 1, 2], [4, 5, 3, 2, 1],
        [5, 1, 4, 3, 2],
    ]  # fmt: skip
    assert [s for s in table4 if p.is_feasible(_idx(s))] == [[1, 2, 3, 4, 5]]


def test_gearbox_tasks_times(samples_dir):
    p = Problem.from_model(_load(samples_dir, "gearbox_tasks"))
    # task times are the sums of the work elements listed in section III
    assert p.task_time_s.tolist() == [12, 22, 49, 52, 13]
    ev = evaluate(p, Objective("time"), [0, 1, 2, 3, 4])
    # 148 s of tasks + the stated task-to-task times 10 + 7 + 8 + 7 = 32 s
    assert ev.totals["time_s"] == pytest.approx(148 + 32)
    # Table 5: "time saved 13 s, 10.65 %" is 13 of the 122 s the five stated
    # transition times add up to (a closed tour 1-2-3-4-5-1); the 109 s claimed
    # for [2 1 3 4 5] needs 2->1 and 1->3 times the paper never gives
    assert sum(p.setup_s.values()) == 122
    assert int(13 / 122 * 10000) / 100 == 10.65
    assert (1, 0) not in p.setup_s and (0, 2) not in p.setup_s


# ---------------------------------------------------------------- seed 002
def _fixture_model() -> Model:
    """Base 0 held by auxiliary fixture at0 until part 1 (its only neighbour) is in.

    at0 obstructs part 2 moving down (-z), so 2 cannot be inserted along +z...
    and it obstructs 2 moving up (+z), so 2 cannot come down (-z) either.
    """
    n = 3
    liaison = np.zeros((n, n), dtype=bool)
    liaison[0, 1] = liaison[1, 0] = True
    liaison[1, 2] = liaison[2, 1] = True
    return Model(
        parts=[PartInfo(f"p{k}") for k in range(n)],
        blocks=np.zeros((6, n, n), dtype=bool),
        liaison=liaison,
        base_part="p0",
        part_directions={"p0": ["-z"], "p1": ["-z"], "p2": ["-z"]},
        resources=[
            Resource("t0", "grasp", 0),
            Resource("t1", "grasp", 1),
            Resource("t2", "grasp", 2),
            Resource("at0", "auxiliary", 0, obstructs={"+z": [2], "-z": [2]}),
        ],
    )


def test_auxiliary_resource_stays_and_blocks_a_later_part():
    m = _fixture_model()
    p = Problem.from_model(m)
    # at0 is in place after p0 and stays while p1 (connected to p0) is missing
    assert [r.name for r in p.aux_present(0b001)] == ["at0"]
    assert p.feasible_directions(0b001, 2) == []
    assert p.blockers(0b001, 2, AXES.index("-z")) == ["at0 (auxiliary resource of p0)"]
    assert not p.is_feasible([0, 2, 1])
    # once p1 is placed every part connected to p0 is in: at0 leaves, p2 may go in
    assert p.aux_present(0b011) == []
    assert p.feasible_directions(0b011, 2) == [AXES.index("-z")]
    assert p.is_feasible([0, 1, 2])
    # without resources the same model allows both orders
    q = Problem.from_model(m, ProblemOptions(use_resources=False))
    assert q.is_feasible([0, 2, 1])
    # grasp resources are the tools when tooling gave none; at0 leaving is a resource change
    assert p.tool_candidates == [["t0"], ["t1"], ["t2"]]
    ev = evaluate(p, Objective("weighted", {"resource_changes": 1.0}), [0, 1, 2])
    assert [s.terms["resource_changes"] for s in ev.steps] == [1, 1, 0]


def test_grasp_resource_blocked_by_a_placed_part():
    n = 2
    m = Model(
        parts=[PartInfo("a"), PartInfo("b")],
        blocks=np.zeros((6, n, n), dtype=bool),
        part_directions={"a": ["-z"], "b": ["-z"]},
        resources=[Resource("gb", "grasp", 1, blocked_by={"+z": [0]})],
    )
    p = Problem.from_model(m)
    # b's gripper comes down with b; withdrawing it (+z) would hit a: b must go first
    assert not p.is_feasible([0, 1]) and p.is_feasible([1, 0])
    assert p.blockers(0b01, 1, AXES.index("-z")) == ["a (blocks the gripper)"]


def test_seed002_table1_and_table2_counts():
    """Seed 002 Tables 1-2: v_d and v_t from the listed directions and tools."""
    n = 12
    m = Model(parts=[PartInfo(str(k + 1)) for k in range(n)])
    p = Problem.from_model(m)
    o = Objective("seed002")
    t1_seq = _idx([1, 2, 4, 5, 3, 6, 10, 7, 8, 11, 12, 9])
    t1_dir = ["-z"] * 5 + ["+z", "+z"] + ["-z"] * 5
    t1_tools = ["T1"] * 5 + ["T2"] * 7
    ev = evaluate(p, o, t1_seq, t1_dir, t1_tools)
    assert (ev.totals["direction_changes"], ev.totals["tool_changes"]) == (2, 1)  # vd=2, vt=1
    t2_seq = _idx([6, 10, 1, 2, 4, 5, 3, 7, 8, 11, 12, 9])
    ev2 = evaluate(p, o, t2_seq, ["-z"] * 12, ["T2", "T2"] + ["T1"] * 5 + ["T2"] * 5)
    assert (ev2.totals["direction_changes"], ev2.totals["tool_changes"]) == (0, 2)  # vd=0, vt=2
    # eq. 11 with unit weights and no support data: (n - vp) + (2n - vs) + vd + vt
    assert ev2.cost == pytest.approx(0 + 24 + 0 + 2)


def test_seed002_stability_value_eq10():
    n = 3
    support = np.zeros((n, n), dtype=np.int8)
    support[1, 0] = 1  # 0 supports 1
    support[2, 1] = 2  # 2 fastened to 1
    m = Model(parts=[PartInfo(f"p{k}") for k in range(n)], support=support)
    p = Problem.from_model(m)
    o = Objective("seed002")
    assert evaluate(p, o, [0, 1, 2]).totals["v_s"] == 3
    assert evaluate(p, o, [2, 1, 0]).totals["v_s"] == 0  # s_ij counted only for j placed before i
    assert evaluate(p, o, [0, 1, 2]).cost == pytest.approx(2 * n - 3)


# ------------------------------------------------------ oracle semantics
def _stack() -> Model:
    n = 2
    blocks = np.zeros((6, n, n), dtype=bool)
    blocks[AXES.index("-z"), 1, 0] = True  # 0 stops 1 moving down: 1 rests on 0
    blocks[AXES.index("+z"), 0, 1] = True
    return Model(parts=[PartInfo("bottom"), PartInfo("top")], blocks=blocks)


def test_insertion_is_disassembly_reversed():
    p = Problem.from_model(_stack())
    mz, pz = AXES.index("-z"), AXES.index("+z")
    # top comes down onto bottom: withdrawing it upwards is free
    assert mz in p.feasible_directions(0b01, 1)
    # bottom cannot come down onto a placed top (withdrawing it up hits top) but can come up
    d = p.feasible_directions(0b10, 0)
    assert mz not in d and pz in d
    assert p.blockers(0b10, 0, mz) == ["top"]


def test_liaison_stability_and_tool_access_predicates():
    n = 3
    liaison = np.zeros((n, n), dtype=bool)
    liaison[0, 1] = liaison[1, 0] = True
    support = np.zeros((n, n), dtype=np.int8)
    support[1, 0] = 1
    from asmplan.model import ToolObstruction

    m = Model(
        parts=[PartInfo("a"), PartInfo("b"), PartInfo("screw", kind="fastener")],
        blocks=np.zeros((6, n, n), dtype=bool),
        liaison=liaison,
        support=support,
        tool_access=[
            ToolObstruction(2, 0, 1)
        ],  # b is in the way of the driver fastening screw to a
    )
    free = Problem.from_model(m)
    assert free.is_feasible([0, 2, 1]) and free.is_feasible([0, 1, 2])
    lia = Problem.from_model(m, ProblemOptions(require_liaison=True))
    assert not lia.is_feasible([0, 2, 1])  # the screw touches nothing (no liaison data for it)
    assert lia.why_not(0b001, 2) == ["liaison: touches no placed part"]
    stab = Problem.from_model(m, ProblemOptions(require_stability=True))
    assert stab.is_feasible([0, 1, 2]) is False  # nothing supports the screw
    assert stab.feasible_directions(0b001, 1)  # a supports b
    tool = Problem.from_model(m, ProblemOptions(require_tool_access=True))
    assert tool.is_feasible([0, 2, 1]) and not tool.is_feasible([0, 1, 2])
    assert "tool access: b in the tool's way" in tool.why_not(0b011, 2)


def test_missing_data_and_bad_names_are_planning_errors():
    m = Model(parts=[PartInfo("a"), PartInfo("b")])
    with pytest.raises(PlanningError, match="no liaison matrix"):
        Problem.from_model(m, ProblemOptions(require_liaison=True))
    with pytest.raises(PlanningError, match="no part named 'zz'"):
        Problem.from_model(m, ProblemOptions(base="zz"))
    with pytest.raises(PlanningError, match="valid forms: weighted"):
        Objective("nope")
    with pytest.raises(PlanningError, match="valid terms"):
        Objective("weighted", {"speed": 1})
    p = Problem.from_model(m)
    with pytest.raises(PlanningError, match="each of the 2 parts once"):
        evaluate(p, Objective(), [0, 0])


def test_viterbi_picks_the_shared_gripper():
    m = Model(
        parts=[PartInfo("a"), PartInfo("b"), PartInfo("c")],
        tools={
            "a": [ToolChoice("g1", "gripper"), ToolChoice("g2", "gripper")],
            "b": [ToolChoice("g3", "gripper"), ToolChoice("g2", "gripper")],
            "c": [ToolChoice("g2", "gripper"), ToolChoice("g1", "gripper")],
        },
    )
    p = Problem.from_model(m)
    ev = evaluate(p, Objective("tools"), [0, 1, 2])
    assert ev.tools == ["g2", "g2", "g2"] and ev.totals["tool_changes"] == 0
    fixed = evaluate(p, Objective("tools"), [0, 1, 2], tools=["g1", None, None])
    assert fixed.tools[0] == "g1" and fixed.totals["tool_changes"] == 1
    lines = ev.explain()
    assert len(lines) == 4 and "tool changes 0" in lines[-1]


def test_time_objective_uses_each_tools_own_fastening_time():
    m = Model(
        parts=[PartInfo("plate"), PartInfo("bolt", kind="fastener")],
        tools={
            "plate": [ToolChoice("gripper", "gripper")],
            "bolt": [ToolChoice("hand_wrench", "tool", 9.0), ToolChoice("nutrunner", "tool", 4.0)],
        },
        task_times_s={"plate": 3.0},
    )
    p = Problem.from_model(m)
    assert p.step_time(1, "hand_wrench") == 9.0 and p.step_time(1, "nutrunner") == 4.0
    assert p.step_time(0, "gripper") == 3.0 and p.task_time_s[1] == 4.0
    ev = evaluate(p, Objective("time", tool_change_s=2.0), [0, 1])
    assert ev.tools == ["gripper", "nutrunner"] and ev.totals["time_s"] == pytest.approx(3 + 4 + 2)
    slow = evaluate(p, Objective("time"), [0, 1], tools=[None, "hand_wrench"])
    assert slow.totals["time_s"] == pytest.approx(12.0)


def test_objective_defaults_merge_and_hash():
    o = Objective("seed000")
    assert o.weights["direction_changes"] == 0.5 and o.weights["tool_changes"] == 0.5
    w = Objective("weighted", {"tool_changes": 0.25})
    assert w.weights["direction_changes"] == 1.0 and w.weights["tool_changes"] == 0.25
    assert {w: 1}[Objective("weighted", {"tool_changes": 0.25})] == 1
    assert w.to_dict()["weights"] == {
        "direction_changes": 1.0,
        "tool_changes": 0.25,
        "feasibility": 100.0,
    }
