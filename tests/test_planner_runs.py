"""Run search (planner/runs.py): exact against brute force, its theorem, beam plans at product size."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from asmplan.model import Model, PartInfo, ToolChoice, ToolObstruction
from asmplan.planner import Objective, Problem, ProblemOptions, evaluate
from asmplan.planner.bounds import compile_problem
from asmplan.planner.greedy import disassemble
from asmplan.planner.runs import Tables, applies, beam, changes_cost, search
from asmplan.planner.synthetic import random_product
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planner_cases import optimum

OBJECTIVES = [
    Objective(),
    Objective("weighted", {"direction_changes": 1.0, "tool_changes": 0.0}),
    Objective("weighted", {"direction_changes": 0.0, "tool_changes": 1.0}),
    Objective("weighted", {"direction_changes": 1.0, "tool_changes": 0.5}),
    Objective("seed000"),
]


@st.composite
def monotone_models(draw):
    """Small problems with blocking, precedence, tool access, a base part or none, and tools:
    one or two candidates of three, or none (the part keeps the tool in hand)."""
    n = draw(st.integers(2, 6))
    rnd = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    density = draw(st.sampled_from([0.1, 0.3, 0.5]))
    blocks = np.zeros((6, n, n), dtype=bool)
    for a in (0, 2, 4):
        m = rnd.random((n, n)) < density
        np.fill_diagonal(m, False)
        blocks[a] = m
        blocks[a + 1] = m.T
    prec = rnd.random((n, n)) < draw(st.sampled_from([0.0, 0.15, 0.3]))
    np.fill_diagonal(prec, False)
    names = [f"q{k}" for k in range(n)]
    dn = ["+x", "-x", "+y", "-y", "+z", "-z"]
    dirs = None
    if draw(st.booleans()):
        dirs = {nm: sorted({dn[int(x)] for x in rnd.integers(0, 6, size=2)}) for nm in names}
    tools = {}
    for nm in names:
        k = int(rnd.integers(0, 3))
        tools[nm] = [ToolChoice(t, "tool") for t in rnd.choice(["g1", "g2", "t1"], size=k, replace=False)]
    ta = [ToolObstruction(0, 1, 2)] if n >= 3 and draw(st.booleans()) else []
    m = Model(
        parts=[PartInfo(x) for x in names],
        blocks=blocks,
        precedence=prec,
        part_directions=dirs,
        tool_access=ta,
        base_part=draw(st.sampled_from([None, names[0]])),
        tools=tools,
    )
    return Problem.from_model(m, ProblemOptions(require_tool_access=bool(ta)))


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(monotone_models(), st.sampled_from(range(len(OBJECTIVES))))
def test_run_search_finds_the_brute_force_optimum(p, k):
    obj = OBJECTIVES[k]
    cp = compile_problem(p, obj)
    assert applies(p, obj, cp) is None
    best = optimum(p, obj)
    out = search(p, obj, time.perf_counter() + 60, cp)
    assert out.complete
    if best == math.inf:
        assert out.sequence is None and out.lower_bound == math.inf
        return
    const = obj.constant(p) + sum(cp.own)
    assert out.optimal and p.is_feasible(out.sequence)
    assert out.cost + const == pytest.approx(best)
    assert evaluate(p, obj, out.sequence).cost == pytest.approx(best)
    b = beam(p, obj, 4, time.perf_counter() + 60, cp)
    assert b.sequence is not None and p.is_feasible(b.sequence)
    assert changes_cost(p, obj, b.sequence, cp) == pytest.approx(b.cost)  # the plan costs what the runs say
    assert b.cost + const >= best - 1e-9


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(monotone_models(), st.integers(0, 10_000))
def test_closing_the_labels_of_any_feasible_sequence_removes_everything_for_no_more(p, salt):
    """The module's theorem, checked directly: take a feasible sequence (a random one), read
    its runs' labels in disassembly order, and close each label in turn from the full set."""
    obj = Objective()
    cp = compile_problem(p, obj)
    tb = Tables(p, cp)
    rng = np.random.default_rng(salt)
    g = disassemble(p, jitter=rng)
    if g.sequence is None:
        return
    ev = evaluate(p, obj, g.sequence)
    # the tool in hand at each step (assembly order): a step with no tool keeps the last one,
    # and before the first tool takes the first one (picking a tool up costs nothing)
    used = [t for t in ev.tools if t is not None]
    hand = used[0] if used else None
    held = []
    for t in ev.tools:
        hand = t if t is not None else hand
        held.append(tb.tool_names.index(hand) if hand is not None else 0)
    labels = []
    for a, b in list(zip(ev.directions, held, strict=True))[::-1]:  # disassembly order
        if not labels or labels[-1] != (a, b):
            labels.append((a, b))
    rem = p.full
    for a, b in labels:
        rem = tb.closure(rem, a, b)
    assert rem == 0
    cost = sum(tb.change(*x, *y) for x, y in zip(labels, labels[1:], strict=False))
    assert cost <= changes_cost(p, obj, g.sequence, cp) + 1e-9


def test_run_search_declines_what_it_cannot_model():
    p = Problem.from_model(random_product(12, 3), ProblemOptions(require_liaison=True))
    assert "monotony" in applies(p, Objective())
    q = Problem.from_model(random_product(12, 3))
    assert applies(q, Objective("time")) is None  # constant task times and change seconds
    assert "negative" in applies(q, Objective("weighted", {"direction_changes": -1.0}))


def test_cut_short_the_search_still_proves_a_bound():
    p = Problem.from_model(random_product(40, 1))
    obj = Objective()
    cp = compile_problem(p, obj)
    b = beam(p, obj, 32, time.perf_counter() + 30, cp)
    out = search(p, obj, time.perf_counter() + 30, cp, upper=b.cost, incumbent=b.sequence, max_states=2000)
    assert not out.complete and out.sequence == b.sequence
    # the optimum is 14 (proven by the segment model, bench/optimum.py): the bound stays below it
    assert 0 < out.lower_bound <= 14 <= out.cost


def test_beam_at_product_size_beats_the_greedy_plan_by_far():
    p = Problem.from_model(random_product(300, 1))
    obj = Objective()
    g = disassemble(p, 1.0, 1.0)
    greedy = evaluate(p, obj, g.sequence).cost
    narrow = beam(p, obj, 16, time.perf_counter() + 60)
    out = beam(p, obj, 128, time.perf_counter() + 60)
    assert out.complete and p.is_feasible(out.sequence)
    assert evaluate(p, obj, out.sequence).cost == pytest.approx(out.cost)
    # greedy 131, width 16: 113, width 128: 97 (measured)
    assert out.cost < narrow.cost < greedy and out.cost < 0.8 * greedy


def _run_kernels():
    from asmplan.planner import compiled

    R = compiled.run_kernels()
    if R is None:
        pytest.skip(f"numba kernels unavailable: {compiled.why_not()}")
    return R


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(monotone_models(), st.sampled_from(range(len(OBJECTIVES))))
def test_compiled_run_search_finds_the_python_ones_optimum(p, k):
    _run_kernels()
    obj = OBJECTIVES[k]
    cp = compile_problem(p, obj)
    py = search(p, obj, time.perf_counter() + 60, cp, engine="python")
    co = search(p, obj, time.perf_counter() + 60, cp, engine="compiled")
    assert co.complete and co.optimal == py.optimal
    assert co.cost == pytest.approx(py.cost) and co.lower_bound == pytest.approx(py.lower_bound)
    if py.sequence is None:
        assert co.sequence is None
    else:
        assert p.is_feasible(co.sequence) and changes_cost(p, obj, co.sequence, cp) == pytest.approx(co.cost)


@pytest.mark.parametrize("n", [25, 30])
def test_compiled_run_search_proves_the_products_optimum(n):
    _run_kernels()
    p = Problem.from_model(random_product(n, seed=1))
    obj = Objective()
    cp = compile_problem(p, obj)
    py = search(p, obj, time.perf_counter() + 60, cp, engine="python")
    co = search(p, obj, time.perf_counter() + 60, cp, engine="compiled")
    assert py.optimal and co.optimal and co.cost == py.cost == 10  # both 10 (measured)
    assert p.is_feasible(co.sequence) and evaluate(p, obj, co.sequence).cost == 10
    # the dominance between labels (Python only) prunes a few states more
    assert 0 < py.states <= co.states
    # cut short, the compiled search's bound stays below the optimum
    cut = search(p, obj, time.perf_counter() + 60, cp, max_states=200, engine="compiled")
    assert not cut.complete and cut.lower_bound <= 10 <= cut.cost


@pytest.mark.parametrize(("n", "width"), [(20, 256), (60, 64), (200, 16)])
def test_compiled_beam_is_the_python_beam(n, width):
    """The same states run by run (the same scores, selection and ties): the same plan."""
    _run_kernels()
    p = Problem.from_model(random_product(n, seed=1))
    obj = Objective()
    cp = compile_problem(p, obj)
    py = beam(p, obj, width, time.perf_counter() + 120, cp, engine="python")
    co = beam(p, obj, width, time.perf_counter() + 120, cp, engine="compiled")
    assert co.complete and p.is_feasible(co.sequence)
    assert (co.sequence, co.cost, co.states) == (py.sequence, py.cost, py.states)
    if n == 20:
        assert co.cost == 7  # the proven optimum


def test_lns_proves_a_30_part_product_by_the_run_search():
    """lns runs the A* over runs after its beams (up to runs_search_max_n parts): at 30 parts
    it proves the optimum (10), which the split bound alone does not (8, the A*'s 17/8)."""
    from asmplan.planner import Budget, solve

    p = Problem.from_model(random_product(30, seed=1))
    r = solve(p, Objective(), "lns", seed=0, budget=Budget(time_s=4), params={"exact_share": 0.0})
    assert r.optimal is True and r.evaluation.cost == 10 and r.lower_bound == 10
    assert r.extra["runs"]["search_bound"] == 10 and r.extra["runs"]["search_states"] > 0
    off = solve(p, Objective(), "lns", seed=0, budget=Budget(time_s=2),
                params={"exact_share": 0.0, "runs_search_share": 0.0})
    assert "search_bound" not in off.extra["runs"] and off.lower_bound <= 10 <= off.evaluation.cost
