"""Invariants of level reduction on random small models (hypothesis).

The random models have random liaison, materials, motion and one or two
allowed directions per part (no blocking, so every order with the base first
is feasible): small enough to check the search against brute force.
"""

from __future__ import annotations

import itertools

import numpy as np
from asmplan.dfa import DfaOptions, fewest_levels, merge_model, reduce_levels
from asmplan.model import Model, PartInfo
from hypothesis import given, settings
from hypothesis import strategies as st


@st.composite
def models(draw):
    n = draw(st.integers(3, 6))
    names = [f"p{k}" for k in range(n)]
    upper = draw(st.lists(st.booleans(), min_size=n * (n - 1) // 2, max_size=n * (n - 1) // 2))
    liaison = np.zeros((n, n), dtype=bool)
    for (i, j), v in zip(itertools.combinations(range(n), 2), upper, strict=True):
        liaison[i, j] = liaison[j, i] = v
    parts = []
    part_dirs = {}
    for k in range(n):
        moves = draw(st.lists(st.sampled_from(names), max_size=2, unique=True))
        attrs = {"moves_relative_to": [m for m in moves if m != names[k]]}
        parts.append(PartInfo(
            name=names[k],
            kind=draw(st.sampled_from(["functional", "functional", "fastener"])) if k else "functional",
            material=draw(st.sampled_from(["steel", "brass"])),
            attributes=attrs,
        ))
        part_dirs[names[k]] = draw(st.sampled_from([["-y"], ["+y"], ["-y", "+y"]]))
    blocks = np.zeros((6, n, n), dtype=bool)
    return Model(parts=parts, liaison=liaison, blocks=blocks, part_directions=part_dirs, base_part="p0")


OPTIONS = [DfaOptions(case=c, grouping=g) for c in (1, 2) for g in ("pairs", "chains")]


@settings(max_examples=30, deadline=None)
@given(models(), st.randoms(use_true_random=False))
def test_levels_count_merges_and_merges_follow_the_rule(model, rnd):
    rest = list(range(1, model.n))
    rnd.shuffle(rest)
    seq = [0, *rest]
    by_case = {}
    for opt in OPTIONS:
        r = reduce_levels(model, seq, options=opt)
        assert r.feasible
        assert r.levels == r.levels_before - len(r.merges) == model.n - 1 - len(r.merges)
        assert sum(len(g) for g in r.groups) == model.n and r.groups[0] == ["p0"]
        dirs = dict(zip(r.sequence, r.directions, strict=True))
        for m in r.merges:
            i, j = model.index(m.first), model.index(m.second)
            assert model.liaison[i, j]
            assert dirs[m.first] == dirs[m.second] is not None
            assert "fastener" not in (model.parts[i].kind, model.parts[j].kind)
            if opt.case == 2:
                assert model.parts[i].material == model.parts[j].material
        if opt.grouping == "pairs":
            assert max(len(g) for g in r.groups) <= 2
        by_case[(opt.case, opt.grouping)] = r.levels
    for g in ("pairs", "chains"):
        assert by_case[(1, g)] <= by_case[(2, g)]  # case 2 only adds conditions
    for c in (1, 2):
        assert by_case[(c, "chains")] <= by_case[(c, "pairs")]  # pairs are chains of two


@settings(max_examples=25, deadline=None)
@given(models())
def test_fewest_levels_is_the_brute_force_minimum(model):
    for opt in OPTIONS:
        best = fewest_levels(model, opt)
        assert best.optimal
        brute = min(
            reduce_levels(model, [0, *perm], options=opt).levels
            for perm in itertools.permutations(range(1, model.n))
        )
        assert best.best.levels == brute, opt


@settings(max_examples=25, deadline=None)
@given(models())
def test_merge_model_keeps_the_conventions(model):
    merged = merge_model(model, [["p1", "p2"]])
    merged.validate()  # blocks[-d] is blocks[d] transposed, shapes, base part
    assert merged.n == model.n - 1
    k = merged.index("p1+p2")
    others = [x for x in range(model.n) if x not in (1, 2)]
    for o in others:
        b = merged.index(model.names[o])
        assert merged.liaison[k, b] == (model.liaison[1, o] or model.liaison[2, o])


@st.composite
def blocked_models(draw):
    n = draw(st.integers(2, 6))
    half = draw(st.lists(st.booleans(), min_size=3 * n * n, max_size=3 * n * n))
    blocks = np.zeros((6, n, n), dtype=bool)
    for a in range(3):  # +x, +y, +z drawn; -x, -y, -z are their transposes
        m = np.array(half[a * n * n:(a + 1) * n * n]).reshape(n, n)
        np.fill_diagonal(m, False)
        blocks[2 * a] = m
        blocks[2 * a + 1] = m.T
    parts = [PartInfo(name=f"p{k}") for k in range(n)]
    base = draw(st.sampled_from([None, "p0"]))
    return Model(parts=parts, blocks=blocks, base_part=base)


@settings(max_examples=50, deadline=None)
@given(blocked_models())
def test_greedy_disassembly_decides_feasibility_like_exhaustive_search(model):
    from functools import cache

    from asmplan.dfa import any_feasible
    from asmplan.planner import Problem

    problem = Problem.from_model(model)

    @cache
    def completes(mask: int) -> bool:
        return mask == problem.full or any(completes(mask | 1 << i) for i, _ in problem.feasible_moves(mask))

    ok, seq = any_feasible(problem)
    assert ok == completes(0)
    if ok:
        assert problem.is_feasible(seq)
