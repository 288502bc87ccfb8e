"""The four seed metaheuristics: their operators, their papers' numbers, and the exact optimum.

Seed 000 (GA): PMX, swap mutation, roulette wheel, eq. 1 and Table 3's 0.2222.
Seed 001 (SA): acceptance t = e^x, x = (fp - fq)/T; the collect mode against
the exact count (the paper's 352 for its gear assembly).
Seed 002 (DPSO): swap sequences, G_t = t/N.
Seed 003 (ACO): eq. 1 choice probabilities, eq. 2-3 pheromone update, daemon action.
Motor drive (seed 000): every metaheuristic at its default budget reaches
the exact optimum in at least 9 of 10 seeds.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from asmplan.errors import PlanningError
from asmplan.model import Model
from asmplan.planner import Budget, Objective, Problem, evaluate, solve
from asmplan.planner.aco import AntColony, choice_weights, draw_order
from asmplan.planner.counting import count_feasible
from asmplan.planner.dpso import apply_swaps, pull_weights, swaps_between
from asmplan.planner.fastscore import FastCost, fewest_changes
from asmplan.planner.ga import pmx, roulette_weights, swap_mutation
from asmplan.planner.iterative import Frontier, repair, roulette
from asmplan.planner.sa import acceptance
from asmplan.planner.synthetic import random_blocked_model, random_model
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
MOTOR = SAMPLES / "motor_drive" / "model.json"
# seed 000 Table 3, 1-based part numbers
TABLE3 = [1, 2, 3, 7, 11, 5, 8, 4, 9, 12, 6, 10]
FORMS = ["weighted", "seed000", "seed002", "time", "directions", "tools"]


def _feasible_blocked(n: int, start: int) -> Model:
    for seed in range(start, start + 200):
        m = random_blocked_model(n, seed)
        if count_feasible(Problem.from_model(m)) > 0:
            return m
    raise AssertionError("no feasible blocked model generated")


@pytest.fixture(scope="module")
def motor() -> Problem:
    return Problem.from_model(Model.load(MOTOR))


# ---------------------------------------------------------------- GA (seed 000)
def test_pmx_goldberg_example() -> None:
    # the classic PMX worked example: segment 4 5 6 7 kept, clashes mapped 7->5->2, 4->8
    a = [1, 2, 3, 4, 5, 6, 7, 8, 9]
    b = [9, 3, 7, 8, 2, 6, 5, 1, 4]
    assert pmx(a, b, 3, 7) == [9, 3, 2, 4, 5, 6, 7, 1, 8]


@settings(max_examples=50, deadline=None)
@given(st.permutations(list(range(9))), st.permutations(list(range(9))), st.integers(0, 9), st.integers(0, 9))
def test_pmx_child_is_a_permutation_keeping_the_segment(a, b, x, y) -> None:
    lo, hi = min(x, y), max(x, y)
    c = pmx(list(a), list(b), lo, hi)
    assert sorted(c) == list(range(9))
    assert c[lo:hi] == list(a[lo:hi])
    for k in list(range(lo)) + list(range(hi, 9)):
        if b[k] not in a[lo:hi]:
            assert c[k] == b[k]  # genes of the other parent keep their positions where they can


def test_swap_mutation_exchanges_exactly_two_genes() -> None:
    rng = np.random.default_rng(3)
    s = list(range(10))
    m = swap_mutation(s, rng)
    diff = [k for k in range(10) if m[k] != s[k]]
    assert len(diff) == 2 and sorted(m) == s and m[diff[0]] == s[diff[1]]


def test_roulette_wheel_frequencies_follow_the_weights() -> None:
    w = np.array([1.0, 2.0, 3.0, 4.0])
    idx = roulette(w, 40_000, np.random.default_rng(0))
    freq = np.bincount(idx, minlength=4) / 40_000
    assert np.allclose(freq, w / w.sum(), atol=0.01)


def test_eq1_table3_fitness_is_the_roulette_weight(motor: Problem) -> None:
    """Table 3: [1 2 3 7 11 5 8 4 9 12 6 10], 4 direction and 9 tool changes, FF 0.2222."""
    obj = Objective(form="seed000")
    ev = evaluate(motor, obj, [k - 1 for k in TABLE3])
    assert ev.feasible
    assert (ev.totals["direction_changes"], ev.totals["tool_changes"]) == (4, 9)
    assert ev.cost == pytest.approx(0.5 * 4 + 0.5 * 9 - 2)
    w = roulette_weights(obj, np.array([ev.cost]), offset=2.0)
    assert w[0] == pytest.approx(0.2222, abs=5e-5)
    assert w[0] == pytest.approx(ev.fitness)
    # other forms: the same shape 1/(cost + 2)
    assert roulette_weights(Objective(), np.array([6.5]), 2.0)[0] == pytest.approx(1 / 8.5)


def test_ga_convergence_graph_fig7(motor: Problem) -> None:
    """Fig. 7: best and mean fitness per generation; the mean rises towards the best."""
    r = solve(motor, Objective(form="seed000"), "ga", seed=5, params={"generations": 30})
    assert len(r.history_best) == len(r.history_mean) == 30
    assert all(b2 <= b1 for b1, b2 in zip(r.history_best, r.history_best[1:], strict=False))
    assert r.history_mean[-1] < r.history_mean[0]  # the population improves
    assert r.history_mean[-1] - r.history_best[-1] < r.history_mean[0] - r.history_best[0]
    # the same graph in eq. 1's own units (FF, higher is better), as Fig. 7 plots it
    ff_best = r.extra["history_best_fitness"]
    assert ff_best == pytest.approx([1 / c for c in r.history_best])
    assert r.extra["history_mean_fitness"][-1] > r.extra["history_mean_fitness"][0]
    # the paper's GA answer (cost 4.5, FF 0.2222) is beaten: the optimum is 4.0 (FF 0.25)
    assert r.evaluation.cost == pytest.approx(4.0) and r.evaluation.fitness == pytest.approx(0.25)


def test_ga_parameters_from_the_cli_as_strings(motor: Problem) -> None:
    r = solve(motor, Objective(), "ga", seed=1, params={"generations": "7", "crossover": "0.8", "repair": "true"})
    assert r.iterations == 7 and r.params["crossover"] == 0.8 and r.params["repair"] is True
    with pytest.raises(PlanningError, match="valid: .*generations"):
        solve(motor, Objective(), "ga", params={"generatoins": 5})
    with pytest.raises(PlanningError, match="not a int"):
        solve(motor, Objective(), "ga", params={"generations": "many"})


# ---------------------------------------------------------------- SA (seed 001)
def test_sa_acceptance_eq1_eq2() -> None:
    assert acceptance(5.0, 4.0, 10.0) == 1.0  # better: always
    assert acceptance(5.0, 5.0, 10.0) == 1.0
    assert acceptance(5.0, 7.0, 10.0) == pytest.approx(math.exp(-0.2))  # x = (fp - fq)/T
    assert acceptance(5.0, 7.0, 0.5) == pytest.approx(math.exp(-4.0))  # colder: rarer


def test_sa_cooling_schedule_levels(motor: Problem) -> None:
    # 5 -> 0.01 at rate 0.9 takes ceil(log(0.002)/log(0.9)) + 1 = 60 levels of 20 moves
    r = solve(motor, Objective(), "sa", seed=0)
    assert r.iterations == 60 == math.ceil(math.log(0.01 / 5) / math.log(0.9)) + 1
    assert r.extra["evaluations"] <= 60 * 20 + 1


def test_sa_collect_mode_meets_every_feasible_sequence_of_the_motor_drive(motor: Problem) -> None:
    exact = count_feasible(motor)
    assert exact == 180
    r = solve(motor, Objective(), "sa", seed=0, params={"collect": True, "t_max": 50.0, "moves": 200})
    seqs = r.params["collected_sequences"]
    assert r.params["collected"] == len(seqs) == len({tuple(s) for s in seqs})
    assert all(motor.is_feasible(s) for s in seqs)
    assert r.params["collected"] == exact  # all 180 met


def _gear9_model() -> Model:
    path = SAMPLES / "gear9" / "model.json"
    if path.exists():
        return Model.load(path)
    try:  # the DFA tests' once-per-run extraction, so the suite extracts gear9 once
        from dfa_gear9 import gear9_model
    except ImportError:
        from asmplan.extraction import extract
        from asmplan.geometry import load_assembly

        return extract(load_assembly(SAMPLES / "gear9" / "gear9.usda"))
    return gear9_model()


def test_sa_collect_on_the_gear9_sample_against_the_exact_count_and_the_papers_352() -> None:
    """Seed 001 reports 352 feasible sequences for its gear assembly; the geometry allows 28.

    With the shaft as base, bearing 2, gear 3, bearing 4, gear 5, disc 7 and nut 8
    slide on from +y in that order only and disc 6, nut 9 from -y in that order:
    the feasible sequences are the C(8, 2) = 28 interleavings of the two stacks.
    352 cannot come from this assembly; SA's collect mode meets all 28.
    """
    problem = Problem.from_model(_gear9_model())
    exact = count_feasible(problem)
    assert exact == math.comb(8, 2) == 28
    assert exact != 352
    r = solve(problem, Objective(), "sa", seed=0, params={"collect": True, "t_max": 50.0, "moves": 100})
    assert r.params["collected"] == exact
    assert all(problem.is_feasible(s) for s in r.params["collected_sequences"])


# ---------------------------------------------------------------- DPSO (seed 002)
@settings(max_examples=50, deadline=None)
@given(st.permutations(list(range(8))), st.permutations(list(range(8))))
def test_swap_sequence_turns_one_sequence_into_the_other(a, b) -> None:
    sw = swaps_between(a, b)
    assert apply_swaps(b, sw) == list(a)
    assert len(sw) <= 7


def test_dpso_gt_moves_pull_from_global_to_own_best() -> None:
    N = 60
    early, late = pull_weights(1 / N), pull_weights(N / N)
    assert early == pytest.approx((1 / 60, 59 / 60))  # toward P_g at first
    assert late == pytest.approx((1.0, 0.0))  # toward P_b at the end
    assert pull_weights(0.3, improved=False) == (1.0, 1.0)  # Hong Yu's original


def test_dpso_on_eq11(motor: Problem) -> None:
    obj = Objective(form="seed002")
    r = solve(motor, obj, "dpso", seed=2)
    ev = evaluate(motor, obj, r.sequence)
    n = motor.n
    t = ev.totals
    # eq. 11 with unit weights: f = (n - vp) + (2n - vs) + vd + vt
    assert ev.cost == pytest.approx((n - t["v_p"]) + (2 * n - t["v_s"]) + t["direction_changes"] + t["tool_changes"])
    assert r.evaluation.cost == pytest.approx(solve(motor, obj, "exact").evaluation.cost)


# ---------------------------------------------------------------- ACO (seed 003)
def test_aco_choice_probabilities_eq1() -> None:
    tau = np.array([1.0, 2.0, 0.5])
    d = np.array([0.0, 1.0, 3.0])
    w = choice_weights(tau, d, alpha=1.0, beta=2.0)
    assert w == pytest.approx([1.0, 2.0 / 4.0, 0.5 / 16.0])
    rng = np.random.default_rng(1)
    first = np.bincount([draw_order(w, rng)[0] for _ in range(20_000)], minlength=3) / 20_000
    assert np.allclose(first, w / w.sum(), atol=0.012)


def test_aco_pheromone_update_eq2_eq3_and_daemon(motor: Problem) -> None:
    from asmplan.planner.iterative import Scored

    aco = AntColony(rho=0.25, q=2.0, tau0=1.0, elite=1, daemon=3.0)
    aco.tau = np.ones((motor.n + 1, motor.n))

    class R:
        params = aco.params
        problem = motor

    a = Scored(tuple(k - 1 for k in TABLE3), 4.0, 0.25, True)
    b = Scored(tuple(range(motor.n)), 9.0, 1 / 9, False)
    aco.deposit(R, [a, b])
    nest = motor.n
    # arc nest -> part 0 used by both ants; the better (a) is the elite ant
    expect = 0.75 * 1.0 + 2.0 / 5.0 + 2.0 / 10.0 + 3.0 * 2.0 / 5.0
    assert aco.tau[nest, 0] == pytest.approx(expect)
    # arc 0 -> 1 used by both; arc 1 -> 2 used by both; arc 2 -> 6 only by a
    assert aco.tau[2, 6] == pytest.approx(0.75 + 2.0 / 5.0 + 3.0 * 2.0 / 5.0)
    assert aco.tau[5, 3] == pytest.approx(0.75)  # unused arc: evaporation only


def test_aco_on_the_seed003_task_problem() -> None:
    """Seed 003 section III, five tasks: the ants respect the stated dependencies."""
    problem = Problem.from_model(Model.load(SAMPLES / "gearbox_tasks" / "model.json"))
    obj = Objective(form="time")
    r = solve(problem, obj, "aco", seed=0)
    opt = solve(problem, obj, "exact")
    assert r.success and r.sequence == opt.sequence
    assert r.evaluation.cost == pytest.approx(opt.evaluation.cost)


# ---------------------------------------------------------------- the optimum
@pytest.mark.parametrize("planner", ["ga", "sa", "dpso", "aco"])
def test_motor_drive_default_budget_reaches_the_exact_optimum_9_of_10(motor: Problem, planner: str) -> None:
    obj = Objective(form="seed000")  # w_x = w_y = 0.5, as in Table 3
    opt = solve(motor, obj, "exact")
    assert opt.optimal and opt.evaluation.cost == pytest.approx(4.0)
    hits = sum(
        abs(solve(motor, obj, planner, seed=s).evaluation.cost - opt.evaluation.cost) < 1e-9 for s in range(10)
    )
    assert hits >= 9, f"{planner} reached the optimum in {hits} of 10 seeds"


def test_a_harder_problem_shows_the_gap() -> None:
    """20 generated parts: every heuristic stays within 25 % of the proven optimum at defaults."""
    problem = Problem.from_model(random_model(20, seed=1))
    obj = Objective()
    opt = solve(problem, obj, "exact")
    assert opt.optimal
    for planner in ("ga", "sa", "dpso", "aco"):
        r = solve(problem, obj, planner, seed=0)
        assert r.evaluation.cost >= opt.evaluation.cost
        assert r.evaluation.cost <= 1.25 * opt.evaluation.cost, planner


# ---------------------------------------------------------------- shared machinery
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(2, 10), seed=st.integers(0, 5000), form=st.sampled_from(FORMS), k=st.integers(0, 2**31))
def test_fast_cost_equals_evaluate(n, seed, form, k) -> None:
    rng = np.random.default_rng(k)
    # with task times, or timed by each fastener's tool (per-tool fastening times)
    for m in (random_model(n, seed=seed, task_times=bool(seed % 2)), random_blocked_model(max(n, 4), seed)):
        m.extra["setup_times_s"] = [[m.parts[0].name, m.parts[-1].name, 5.0]]
        problem = Problem.from_model(m)
        obj = Objective(form=form, tool_change_s=1.5, reorientation_s=0.5)
        fc = FastCost(problem, obj)
        assert fc.ok
        for _ in range(5):
            seq = [int(x) for x in rng.permutation(problem.n)]
            if rng.random() < 0.5:
                seq = repair(problem, seq) or seq
            ev = evaluate(problem, obj, seq)
            cost, feasible = fc.cost(seq)
            assert feasible == ev.feasible
            assert cost == pytest.approx(ev.cost, rel=1e-12, abs=1e-12)


def test_fewest_changes_greedy() -> None:
    f = frozenset
    assert fewest_changes([f("ab"), f("b"), f("bc"), f("c"), f("a")]) == 2
    assert fewest_changes([f("a"), None, f("a")]) == 0  # a part without tools keeps the tool
    assert fewest_changes([f("a"), None, f("b")], none_restarts=True) == 0  # no direction: free restart


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(3, 9), seed=st.integers(0, 5000), k=st.integers(0, 2**31))
def test_frontier_matches_feasible_moves(n, seed, k) -> None:
    rng = np.random.default_rng(k)
    for m in (random_model(n, seed=seed), random_blocked_model(n, seed)):
        problem = Problem.from_model(m)
        fr = Frontier(problem)
        moves = fr.start()
        placed = 0
        assert moves == dict(problem.feasible_moves(0))
        for _ in range(n - 1):
            if not moves:
                break
            p = list(moves)[int(rng.integers(0, len(moves)))]
            moves = fr.child(moves, placed, p)
            placed |= 1 << p
            assert moves == dict(problem.feasible_moves(placed))


def test_repair_keeps_feasible_sequences_and_fixes_others(motor: Problem) -> None:
    paper = [k - 1 for k in TABLE3]
    assert repair(motor, paper) == paper
    bad = list(reversed(paper))
    fixed = repair(motor, bad)
    assert fixed is not None and motor.is_feasible(fixed) and sorted(fixed) == sorted(bad)
    problem = Problem.from_model(_feasible_blocked(6, 0))
    assert problem.is_feasible(repair(problem, list(range(6))))


def test_evaluation_budget_stops_the_run(motor: Problem) -> None:
    r = solve(motor, Objective(), "sa", seed=0, budget=Budget(evaluations=150))
    assert 150 <= r.extra["evaluations"] <= 150 + 20  # stops after the level that crossed it
    r = solve(motor, Objective(), "ga", seed=0, budget=Budget(iterations=3))
    assert r.iterations == 3


def _cover_model(n_inner: int, n_free: int) -> Model:
    """A base, a cover that traps ``n_inner`` inner parts once placed (all go in along -z), free parts."""
    from asmplan.model import PartInfo

    names = ["base", "cover"] + [f"inner{k}" for k in range(n_inner)] + [f"free{k}" for k in range(n_free)]
    n = len(names)
    blocks = np.zeros((6, n, n), dtype=bool)
    for i in range(2, 2 + n_inner):
        blocks[4, i, 1] = True  # inner part moving +z hits the cover
    blocks[5] = blocks[4].T
    return Model(
        parts=[PartInfo(x) for x in names],
        blocks=blocks,
        part_directions={x: ["-z"] for x in names},
        base_part="base",
    )


def test_construction_turns_back_from_a_placed_set_that_traps_a_part() -> None:
    """Placing the cover early dooms the inner parts; without turning back at once, a
    depth-first construction would exhaust every order of the free parts first."""
    from asmplan.planner.iterative import random_feasible

    problem = Problem.from_model(_cover_model(3, 30))
    fr = Frontier(problem)
    assert fr.dooms(1 << 0, 1)  # cover right after the base: inner parts lost
    assert not fr.dooms(1 << 0, 2)
    for seed in range(10):
        seq = random_feasible(problem, np.random.default_rng(seed), max_nodes=3 * problem.n, frontier=fr)
        assert seq is not None and problem.is_feasible(seq)
        assert seq.index(1) > max(seq.index(k) for k in (2, 3, 4))
