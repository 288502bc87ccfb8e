"""DFA's shared set-up (issue 17, budgets on 8,000 parts): one Problem and one pair_facts per
report, the link tested over the touching pairs only. Every shared or sparse object must give
what the old per-call, dense computation gave: the same link cells, facts, assumptions, levels
and verdicts. How long it takes is measured by ``bench/budgets.py --dfa``, never asserted here.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from asmplan.dfa import DfaOptions, fewest_levels, minimum_parts, reduce_levels
from asmplan.dfa.merge import any_feasible, merge_model
from asmplan.dfa.report import dfa_report
from asmplan.errors import OptionError
from asmplan.merge_rule import (
    PairFacts,
    TriState,
    link_matrix,
    link_ok,
    merge_links,
    pair_facts,
    true_pairs,
)
from asmplan.planner import Problem
from asmplan.planner.base import Budget, plan_model, solve
from asmplan.planner.objective import Objective
from asmplan.planner.synthetic import random_model


def designed(n: int, seed: int, *, symmetric: bool = True, motion: bool = True):
    """A typed-in model with contacts (the precedence, plus random pairs), materials (some
    unknown) and, with ``motion``, sidecar motion facts (some naming unknown parts)."""
    rng = np.random.default_rng(seed)
    m = random_model(n, seed, fastener_share=0.15)
    pred = np.asarray(m.precedence, dtype=bool)
    extra = rng.random((n, n)) < 3.0 / n
    contact = pred | extra
    np.fill_diagonal(contact, False)
    m.liaison = (contact | contact.T) if symmetric else contact
    for k, p in enumerate(m.parts):
        if rng.random() < 0.8:
            p.material = ["steel", "aluminium", "brass"][int(rng.integers(0, 3)) if k % 4 else 0]
        if motion and rng.random() < 0.25:
            names = [m.names[int(x)] for x in rng.integers(0, n, 2)]
            p.attributes["moves_relative_to"] = names + (["ghost"] if k % 7 == 0 else [])
    return m


def old_moves(model) -> list[list[bool | None]]:
    """The sidecar's motion facts as the rule states them, pair by pair (the old loop)."""
    n, names = model.n, model.names
    declared = [None if p.attributes.get("moves_relative_to") is None
                else {str(x) for x in p.attributes["moves_relative_to"]} for p in model.parts]
    out: list[list[bool | None]] = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            di, dj = declared[i], declared[j]
            if (di is not None and names[j] in di) or (dj is not None and names[i] in dj):
                out[i][j] = True
            elif di is not None or dj is not None:
                out[i][j] = False
    return out


def test_true_pairs_is_nonzero():
    rng = np.random.default_rng(0)
    for shape in [(1, 1), (3, 5), (7, 7), (13, 11), (64, 64), (65, 3)]:
        for density in (0.0, 0.05, 0.5, 1.0):
            a = rng.random(shape) < density
            i, j = true_pairs(a)
            ei, ej = np.nonzero(a)
            assert i.tolist() == ei.tolist() and j.tolist() == ej.tolist()


@pytest.mark.parametrize("seed", range(6))
def test_pair_facts_match_the_pairwise_rule(seed):
    m = designed(40, seed, symmetric=seed % 2 == 0)
    f = pair_facts(m, DfaOptions(case=2))
    want = old_moves(m)
    n = m.n
    got = [[f.moves[i, j] for j in range(n)] for i in range(n)]
    assert got == want
    mats = [p.material for p in m.parts]
    for i in range(n):
        for j in range(n):
            same = None if mats[i] is None or mats[j] is None else mats[i] == mats[j]
            assert f.same_material[i, j] == same
            if want[i][j] is not None:
                assert f.motion_source[i, j] == "sidecar"
            else:
                assert (i, j) not in f.motion_source
        assert f.touching(i) == np.flatnonzero(m.liaison[i]).tolist()
    ci, cj = f.contact_pairs()
    assert list(zip(ci.tolist(), cj.tolist(), strict=True)) == [tuple(x) for x in np.argwhere(np.triu(m.liaison, 1))]
    # the unknown-motion note lists the touching pairs i < j with unknown motion, in row order
    unknown = [f"{m.names[i]}/{m.names[j]}" for i, j in np.argwhere(np.triu(m.liaison, 1)) if want[i][j] is None]
    note = [a for a in f.assumptions if a.startswith("relative motion unknown")]
    assert (note[0].split("pair(s) ")[1].split(":")[0].split(", ") if note else []) == unknown


def test_unknown_tables_are_views_until_written():
    t = TriState.unknown(5)
    assert t[1, 2] is None and not t.codes.flags.writeable
    t[1, 2] = True
    assert t[1, 2] is True and t[2, 1] is None and t.codes.flags.writeable


@pytest.mark.parametrize("seed", range(8))
def test_sparse_link_equals_the_dense_matrix(seed):
    m = designed(35, seed, symmetric=seed % 3 != 0)
    for opt in (DfaOptions(case=1), DfaOptions(case=2), DfaOptions(case=2, unknown_motion="allow"),
                DfaOptions(case=2, unknown_material="allow", merge_fasteners=True)):
        f = pair_facts(m, opt)
        link, compat = merge_links(f, opt)
        dense = link_matrix(f, opt)
        assert (link.toarray() == dense).all()
        for i in range(m.n):
            assert link.neighbours(i) == np.flatnonzero(dense[i]).tolist()
        ok = link_ok(f, opt, require_contact=False)
        assert [[compat[i, j] for j in range(m.n)] for i in range(m.n)] == ok.tolist()


def test_sparse_link_on_facts_made_by_hand():
    """Facts given as (n, n) object arrays (not tri-states) give the same link."""
    m = designed(20, 3)
    opt = DfaOptions(case=2, unknown_motion="allow")
    f = pair_facts(m, opt)
    n = m.n
    obj_same = np.array([[f.same_material[i, j] for j in range(n)] for i in range(n)], dtype=object)
    obj_moves = np.array([[f.moves[i, j] for j in range(n)] for i in range(n)], dtype=object)
    hand = PairFacts(names=f.names, contact=f.contact, same_material=obj_same, moves=obj_moves, kinds=f.kinds,
                     base=f.base)
    link, compat = merge_links(hand, opt)
    assert (link.toarray() == link_matrix(f, opt)).all()
    assert [[compat[i, j] for j in range(n)] for i in range(n)] == link_ok(f, opt, require_contact=False).tolist()


def test_facts_for_another_case_are_that_case_facts():
    m = designed(30, 5)
    one = pair_facts(m, DfaOptions(case=1))
    for opt in (DfaOptions(case=2), DfaOptions(case=2, unknown_material="allow", unknown_motion="allow"),
                DfaOptions(case=1, grouping="chains")):
        direct = pair_facts(m, opt)
        shared = one.for_options(opt)
        assert shared.assumptions == direct.assumptions
        assert (shared.moves.codes == direct.moves.codes).all()
        assert (shared.same_material.codes == direct.same_material.codes).all()
    with pytest.raises(ValueError):
        one.for_options(DfaOptions(infer_rotation=True))


@pytest.mark.parametrize("grouping", ["pairs", "chains"])
def test_report_with_shared_objects_equals_each_part_alone(grouping):
    """dfa_report (one Problem, one pair_facts for both cases and the part count) answers what
    fewest_levels, reduce_levels and minimum_parts give when each builds its own."""
    m = designed(14, 1)  # merges in both cases, a minimum part count below 14
    opt = DfaOptions(case=1, grouping=grouping)
    rep = dfa_report(m, cases=[1, 2], options=opt)
    for c in (1, 2):
        alone = fewest_levels(m, DfaOptions(case=c, grouping=grouping))
        assert rep.fewest[c].to_dict() == alone.to_dict()
    seq = rep.fewest[1].best.sequence
    assert rep.parts.to_dict() == minimum_parts(m, seq, options=opt).to_dict()
    given = ["-".join(seq), "-".join(reversed(seq))]
    rep2 = dfa_report(m, cases=[2, 1], sequences=given, options=DfaOptions(case=2, grouping=grouping))
    for c in (1, 2):
        for k, s in enumerate(given):
            alone = reduce_levels(m, s, options=DfaOptions(case=c, grouping=grouping))
            assert rep2.sequences[c][k].to_dict() == alone.to_dict()
    assert rep2.parts.to_dict() == minimum_parts(m, given[0], options=DfaOptions(case=2, grouping=grouping)).to_dict()


def test_fewest_levels_takes_the_callers_problem_and_facts():
    m = designed(12, 4)
    p = Problem.from_model(m)
    facts = pair_facts(m, DfaOptions(case=1))
    for c in (1, 2):
        opt = DfaOptions(case=c)
        assert fewest_levels(m, opt, problem=p, facts=facts).to_dict() == fewest_levels(m, opt).to_dict()


def test_minimum_parts_under_a_spent_deadline_leaves_question_3_unknown():
    """Past its deadline the third question is not asked: unknown, counted as yes (every part
    essential here: no fasteners, no overrides), and said so; the same order is kept."""
    m = designed(12, 6, motion=False)
    for p in m.parts:
        p.kind = "functional"
    free = minimum_parts(m, None)
    assert any(v.separate is not None for v in free.verdicts)  # the free run asked question 3
    late = minimum_parts(m, free.sequence, deadline=time.perf_counter() - 1.0)
    assert late.sequence == free.sequence
    assert all(v.separate is None and v.essential for v in late.verdicts)
    assert late.theoretical_minimum == m.n >= free.theoretical_minimum
    assert any(x.startswith("time budget spent: question 3 not asked") for x in late.assumptions)


def test_any_feasible_stops_at_its_deadline():
    m = designed(30, 1)
    p = Problem.from_model(m)
    assert any_feasible(p)[0] is True
    assert any_feasible(p, deadline=time.perf_counter() - 1.0) == (None, [])


def test_merged_grades_take_the_members_largest():
    rng = np.random.default_rng(3)
    for t in range(10):
        m = random_model(12, t)
        m.support = rng.integers(0, 3, (12, 12)).astype(np.int8)
        np.fill_diagonal(m.support, 0)
        group = sorted(int(x) for x in rng.choice(12, 3, replace=False))
        out = merge_model(m, [group])
        new = [k for k in range(12) if k not in group[1:]]
        to = {k: new.index(group[0] if k in group else k) for k in range(12)}
        want = np.zeros((10, 10), dtype=np.int8)
        for i in range(12):
            for j in range(12):
                if to[i] != to[j]:
                    want[to[i], to[j]] = max(want[to[i], to[j]], m.support[i, j])
        assert (out.support == want).all()


def test_dfa_report_on_1500_parts_under_a_budget_is_honest():
    """A 1,500-part model with contacts and materials under a short budget: each case's answer
    is a whole feasible sequence whose merges are linked pairs along one direction, not called
    optimal; the part count's answers are those facts."""
    m = designed(1500, 0, motion=False)
    p = Problem.from_model(m)
    rep = dfa_report(m, cases=[1, 2], options=DfaOptions(case=1), budget_s=1.0)
    for c in (1, 2):
        opt = DfaOptions(case=c)
        f = rep.fewest[c]
        best = f.best
        seq = [m.index(x) for x in best.sequence]
        assert sorted(seq) == list(range(1500)) and p.is_feasible(seq)
        assert f.optimal is False and "not proven optimal" in f.message
        link = link_matrix(pair_facts(m, opt), opt)
        merged = [d for d in best.links if d.merged]
        assert best.levels == 1499 - len(merged)
        dirs = dict(zip(best.sequence, best.directions, strict=True))
        for d in merged:
            assert link[m.index(d.first), m.index(d.second)] and dirs[d.first] == dirs[d.second]
    facts = pair_facts(m, DfaOptions(case=1))
    for v in rep.parts.verdicts[1:]:
        if v.merge_with is not None:
            i, j = m.index(v.name), m.index(v.merge_with)
            assert facts.contact[i, j] and v.moves is facts.moves[i, j]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), 0.0, -1.0])
def test_a_bad_time_budget_is_refused(bad):
    m = random_model(6, 0)
    p = Problem.from_model(m)
    with pytest.raises(OptionError, match="finite number of seconds above 0"):
        solve(p, Objective(), "greedy", Budget(time_s=bad))
    with pytest.raises(OptionError, match="finite number of seconds above 0"):
        plan_model(m, Objective(), "ga", Budget(time_s=bad))


def test_the_api_budget_counts_from_the_call():
    """solve() without ``started`` counts from its call, the same way as the CLI: on a 1,500-part
    model a budget below what the answer's evaluation and the planner's set-up take gets the
    greedy answer with honest fields; a small model with time enough gets the planner's own
    search."""
    m = random_model(1500, 0, task_times=True)
    p = Problem.from_model(m)
    short = solve(p, Objective(), "lns", Budget(time_s=0.05), seed=0)
    assert short.extra.get("fallback") == "greedy" and short.optimal is None and short.lower_bound is None
    assert sorted(short.sequence) == list(range(1500)) and p.is_feasible(short.sequence)
    small = random_model(10, 3)
    q = Problem.from_model(small)
    r = solve(q, Objective(), "exact", Budget(time_s=20.0), seed=0)
    assert "fallback" not in r.extra and r.optimal is True
