"""The compiled A* (planner/compiled.py, numba) against its Python reference: the same bound
at every state, the same moves, the same search (states expanded and generated), the same
optimum as brute force; the fallbacks when numba is absent or fails."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from asmplan.model import Model
from asmplan.planner import Budget, Objective, Problem, solve
from asmplan.planner import compiled as C
from asmplan.planner.bounds import compile_problem
from asmplan.planner.exact import _dive, astar
from asmplan.planner.synthetic import random_model, random_product
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planner_cases import models, optimum

ROOT = Path(__file__).resolve().parent.parent
K = C.kernels()
needs_numba = pytest.mark.skipif(K is None, reason=f"compiled A* unavailable: {C.why_not()}")

OBJECTIVES = [
    Objective(),
    Objective("time", tool_change_s=2.0, reorientation_s=3.0),
    Objective("weighted", {"direction_changes": 1.0, "tool_changes": 0.5, "time": 0.1}),
    Objective("weighted", {"direction_changes": 1.0, "tool_changes": 1.0, "stability": 0.5}),
]


def reachable(p: Problem, limit: int = 400) -> list[int]:
    """Placed sets reachable from the empty set (breadth first, at most ``limit``)."""
    seen, todo = {0}, [0]
    while todo and len(seen) < limit:
        s = todo.pop(0)
        for i, _ in p.feasible_moves(s):
            c = s | 1 << i
            if c not in seen:
                seen.add(c)
                todo.append(c)
    return sorted(seen)


def same_bounds(p: Problem, obj: Objective, sets: list[int]) -> int:
    cp = compile_problem(p, obj)
    P = C.tables(p, cp)
    D, T = len(p.direction_names), len(cp.tool_names)
    checked = 0
    for s in sets:
        assert C.moves(K, P, p.n, s) == p.feasible_moves(s), s
        for d in range(-1, D):
            for t in range(-1, T):
                want = cp.h(s, -1, d, t)
                got = C.bound(K, P, p.n, s, d, t)
                assert got == pytest.approx(want, abs=1e-9) or (got == want == float("inf")), (s, d, t)
                checked += 1
    return checked


def same_dives(p: Problem, obj: Objective, node_limit: int = 200) -> None:
    """exact._dive both ways: eager and lazy bounds, with no incumbent (dead sets remembered)
    and with one (the brute-force-free greedy cost)."""
    cp = compile_problem(p, obj)
    fast = (K, C.tables(p, cp))
    start = (0, -1, -1, -1, 0)
    for lazy in (False, True):
        for bound in (float("inf"), 1e9):
            a = _dive(p, cp, start, 0.0, node_limit, bound, lazy=lazy)
            b = _dive(p, cp, start, 0.0, node_limit, bound, lazy=lazy, fast=fast)
            assert (a is None) == (b is None), (lazy, bound)
            if a is not None:
                assert b[0] == pytest.approx(a[0]) and b[1] == a[1], (lazy, bound)


def same_search(p: Problem, obj: Objective, budget: Budget | None = None):
    a = astar(p, obj, budget, engine="python")
    b = astar(p, obj, budget, engine="compiled")
    assert (b.expanded, b.generated) == (a.expanded, a.generated)
    assert b.cost == pytest.approx(a.cost) and b.optimal == a.optimal
    assert b.lower_bound == pytest.approx(a.lower_bound)
    assert b.sequence == a.sequence and b.directions == a.directions and b.tools == a.tools
    return a, b


@needs_numba
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))))
def test_compiled_bound_moves_and_search_match_python_and_brute_force(p, k):
    obj = OBJECTIVES[k]
    cp = compile_problem(p, obj)
    if C.unsupported(p, cp):
        return
    assert same_bounds(p, obj, reachable(p)) > 0
    same_dives(p, obj)
    best = optimum(p, obj)
    a, b = same_search(p, obj)
    if best == float("inf"):
        assert b.sequence is None
        return
    assert b.optimal and b.cost + obj.constant(p) == pytest.approx(best)


@needs_numba
@pytest.mark.parametrize("n", [12, 30, 40])
def test_compiled_search_is_the_python_search_on_generated_models(n):
    p = Problem.from_model(random_model(n, seed=1))
    a, b = same_search(p, Objective())
    assert b.optimal
    if n == 40:  # the scale table's instance: optimum 27 (docs/planner.md)
        assert (b.cost, b.expanded, b.generated) == (27.0, 8486, 126908)


@needs_numba
def test_compiled_search_on_more_than_64_parts_under_a_state_budget():
    # 70 and 130 parts: bitsets of two and three words; blocking and liaison (random_product)
    for n in (70, 130):
        p = Problem.from_model(random_product(n, seed=1))
        obj = Objective()
        assert same_bounds(p, obj, reachable(p, 60)) > 0
        same_dives(p, obj, 800)
        a, b = same_search(p, obj, Budget(max_states=1000))
        assert b.sequence is not None and p.is_feasible(b.sequence)
        assert not b.optimal and b.lower_bound <= b.cost


@needs_numba
def test_motor_drive_compiled_is_seed_000s_optimum():
    # seed 000 Table 1-2: the proven optimum has 4 direction and 8 tool changes (cost 6.0 at w = 0.5)
    p = Problem.from_model(Model.load(ROOT / "samples" / "motor_drive" / "model.json"))
    o = Objective("weighted", {"direction_changes": 0.5, "tool_changes": 0.5})
    a, b = same_search(p, o)
    r = solve(p, o, "exact", params={"engine": "compiled"})
    assert r.optimal and r.evaluation.cost == pytest.approx(6.0)
    assert (r.evaluation.totals["direction_changes"], r.evaluation.totals["tool_changes"]) == (4, 8)


def test_unsupported_features_say_why():
    p = Problem.from_model(random_model(8, seed=2, task_times=True))
    assert C.unsupported(p, compile_problem(p, Objective())) == ""
    lv = Objective("weighted", {"direction_changes": 1.0, "levels": 1.0})
    assert C.unsupported(p, compile_problem(p, lv)) == "the levels term"
    assert C.use_compiled(p, compile_problem(p, lv), "compiled") is None


def test_engine_option_is_checked():
    from asmplan.errors import OptionError

    p = Problem.from_model(random_model(5, seed=0))
    with pytest.raises(OptionError, match="unknown engine 'fast'"):
        solve(p, Objective(), "exact", params={"engine": "fast"})


def test_failed_compile_falls_back_to_the_python_search(monkeypatch):
    p = Problem.from_model(random_model(25, seed=3))
    want = astar(p, Objective(), engine="python")

    def broken(_K):
        raise RuntimeError("simulated compile failure")

    C.reset()
    monkeypatch.setattr(C, "_selfcheck", broken)
    try:
        assert C.kernels() is None and "simulated compile failure" in C.why_not()
        got = astar(p, Objective(), engine="compiled")
    finally:
        C.reset()
    assert (got.cost, got.sequence, got.expanded) == (want.cost, want.sequence, want.expanded)


@pytest.mark.parametrize("how", ["no numba", "switched off"])
def test_without_numba_the_planner_gives_the_same_plan(how):
    code = (
        "import sys, json\n"
        + ("sys.modules['numba'] = None\n" if how == "no numba" else "")
        + "from asmplan.planner import Objective, Problem, solve, compiled\n"
        "from asmplan.planner.synthetic import random_model\n"
        "p = Problem.from_model(random_model(30, seed=1))\n"
        "r = solve(p, Objective(), 'exact', params={'engine': 'compiled', 'runs': False})\n"
        "print(json.dumps([compiled.kernels() is None, compiled.why_not(), r.sequence, r.evaluation.cost, r.optimal]))\n"
    )
    env = None
    if how == "switched off":
        import os

        env = dict(os.environ, ASMPLAN_COMPILED="0")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    off, why, seq, cost, optimal = json.loads(out.stdout.strip().splitlines()[-1])
    assert off and why
    p = Problem.from_model(random_model(30, seed=1))
    ref = astar(p, Objective(), engine="python")
    assert (seq, cost, optimal) == (ref.sequence, ref.cost, True)


def test_auto_hands_over_to_the_compiled_search_only_when_the_python_one_runs_long(monkeypatch):
    import time

    # the 40-part search takes 0.8-1.3 s in Python: past a hand-over at 0.25 s (the default
    # 1 s is numba's start, which this search may or may not outlast on a given machine)
    monkeypatch.setattr(C, "AUTO_SWITCH_S", 0.25)

    small = Problem.from_model(random_model(12, seed=1))
    big = Problem.from_model(random_model(40, seed=1))
    cpb = compile_problem(big, Objective())
    ref_small = astar(small, Objective(), engine="python")
    ref_big = astar(big, Objective(), engine="python")
    C.reset()  # as in a fresh process: the kernels not loaded yet
    try:
        assert C.use_compiled(big, cpb, "auto") is None and C.may_switch(big, cpb, "auto")
        assert C.switch(time.perf_counter() + 0.2) is None  # too little time left to load them
        got = astar(small, Objective())  # a millisecond: numba never loaded
        assert not C._tried and (got.sequence, got.cost) == (ref_small.sequence, ref_small.cost)
        got = astar(big, Objective())
        if K is not None:  # the bootstrap warmed the cache: handed over, loaded now
            assert C._kernels_mod is K and C.use_compiled(small, cpb, "auto") is K
        assert (got.sequence, got.cost, got.expanded) == (ref_big.sequence, 27.0, ref_big.expanded)
        assert C.use_compiled(big, cpb, "python") is None
    finally:
        C.reset()
        C.kernels()
    np.testing.assert_equal(C.words(1 << 70 | 5, 2), np.array([5, 64], dtype=np.uint64))
    assert C.to_int(C.words(1 << 70 | 5, 2)) == 1 << 70 | 5


def test_no_writable_cache_folder_keeps_the_python_search():
    # every numba cache locator fails its write test (a read-only install, no writable
    # NUMBA_CACHE_DIR or home): the kernels would compile in every process (about a minute), so
    # engine=auto never hands over; the plan is the Python search's
    code = (
        "import json, numba.core.caching as c\n"
        "def ro(self):\n    raise OSError('read-only')\n"
        "c._CacheLocator.ensure_cache_path = ro\n"
        "from asmplan.planner import Objective, Problem, compiled\n"
        "from asmplan.planner.exact import astar\n"
        "from asmplan.planner.synthetic import random_model\n"
        "p = Problem.from_model(random_model(40, seed=1))\n"
        "r = astar(p, Objective())\n"
        "print(json.dumps([compiled.cache_ready(), compiled._tried, r.sequence, r.cost, r.expanded]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    ready, tried, seq, cost, expanded = json.loads(out.stdout.strip().splitlines()[-1])
    assert not ready and not tried
    ref = astar(Problem.from_model(random_model(40, seed=1)), Objective(), engine="python")
    assert (seq, cost, expanded) == (ref.sequence, 27.0, ref.expanded)


def _scorers(p: Problem, obj: Objective):
    from asmplan.planner.fastscore import FastCost

    fc = FastCost(p, obj)
    return fc, C.scorer(fc)


@needs_numba
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models(), st.sampled_from(range(len(OBJECTIVES))), st.integers(0, 2**32 - 1))
def test_compiled_scorer_matches_the_python_fast_cost(p, k, seed):
    obj = OBJECTIVES[k]
    fc, fast = _scorers(p, obj)
    if not fc.ok or C.scorer_unsupported(fc):
        return
    assert fast is not None and fc._compiled is not None
    rng = np.random.default_rng(seed)
    for _ in range(20):  # random orders: mostly infeasible, each step's penalty counted
        seq = [int(x) for x in rng.permutation(p.n)]
        got, want = fast(seq), fc.cost_python(seq)
        assert got[1] == want[1] and got[0] == pytest.approx(want[0], abs=1e-9), seq


@needs_numba
def test_compiled_scorer_on_products_of_several_words_and_the_metaheuristics_unchanged():
    for n in (60, 130):
        p = Problem.from_model(random_product(n, seed=2))
        fc, fast = _scorers(p, Objective())
        g = solve(p, Objective(), "greedy").sequence
        rng = np.random.default_rng(0)
        for seq in [g] + [[int(x) for x in rng.permutation(n)] for _ in range(10)]:
            assert fast(seq) == pytest.approx(fc.cost_python(seq))
        assert fast(g)[1]  # the greedy plan is feasible
    # an iteration budget: the same run whichever scorer counts
    p = Problem.from_model(random_product(40, seed=3))
    runs = []
    for loaded in (True, False):
        saved = C._kernels_mod
        C._kernels_mod = saved if loaded else None
        try:
            r = solve(p, Objective(), "dpso", seed=4, budget=Budget(iterations=15))
        finally:
            C._kernels_mod = saved
        runs.append((r.sequence, r.evaluation.cost, r.history_best))
    assert runs[0] == runs[1]


@needs_numba
def test_compiled_dive_stops_at_its_deadline_like_the_python_one():
    import time

    p = Problem.from_model(random_product(130, seed=1))
    cp = compile_problem(p, Objective())
    fast = (K, C.tables(p, cp))
    start = (0, -1, -1, -1, 0)
    past = time.perf_counter() - 1.0
    for lazy in (False, True):  # the clock is read at the 8th node: both give up there
        assert _dive(p, cp, start, 0.0, 10**6, 1e9, past, lazy) is None
        assert _dive(p, cp, start, 0.0, 10**6, 1e9, past, lazy, fast=fast) is None
    # with time left: a precedence model's dive completes (the blocked product's needs the
    # greedy disassembly: no dive finds one there in 20,000 nodes, either way)
    q = Problem.from_model(random_model(130, seed=1))
    cq = compile_problem(q, Objective())
    soon = time.perf_counter() + 60
    got = _dive(q, cq, start, 0.0, 10**5, float("inf"), soon, True, fast=(K, C.tables(q, cq)))
    want = _dive(q, cq, start, 0.0, 10**5, float("inf"), soon, True)
    assert got is not None and q.is_feasible([i for i, _, _ in got[1]]) and got == want
