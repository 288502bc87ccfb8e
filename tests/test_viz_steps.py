"""Invariants of the per-step view every output shares (hypothesis over plans and assemblies)."""

from __future__ import annotations

import numpy as np
import viz_boxes as vb
from asmplan.geometry import Assembly, Part
from asmplan.model import AXES, AXIS_VECTORS
from asmplan.plan import Plan, Step
from asmplan.viz.colors import part_colors
from asmplan.viz.steps import ease, step_views
from hypothesis import given, settings
from hypothesis import strategies as st

NAMES = list(vb.BOXES)


@st.composite
def plans(draw):
    order = draw(st.permutations(NAMES))
    dirs = draw(st.lists(st.sampled_from(AXES), min_size=len(order), max_size=len(order)))
    shift = draw(st.tuples(*[st.floats(-5, 5, allow_nan=False)] * 3))
    return Plan([Step(p, d) for p, d in zip(order, dirs, strict=True)], "test", True), np.array(shift)


@settings(max_examples=40, deadline=None)
@given(plans())
def test_exploded_offsets_clear_the_assembly_and_blockers_are_placed(case):
    plan, shift = case
    asm = vb.assembly()
    asm = Assembly([Part(p.name, p.vertices + shift, p.faces, p.kind, p.material) for p in asm.parts])
    model = vb.model()
    views = step_views(plan, asm, model)
    lo, hi = asm.bounds
    assert [v.part for v in views] == plan.sequence
    for v in views:
        vec = np.array(AXIS_VECTORS[v.direction])
        np.testing.assert_allclose(v.vector, vec)
        # against the direction, longer than the assembly is wide that way
        travel = -float(v.offset_m @ vec)
        assert travel > float(np.abs(vec) @ (hi - lo))
        np.testing.assert_allclose(np.cross(v.offset_m, vec), 0.0, atol=1e-12)
        # the moved box does not overlap the assembled box
        plo, phi = asm.part(v.part).bounds + v.offset_m
        assert ((phi <= lo + 1e-9) | (plo >= hi - 1e-9)).any()
        placed = set(plan.sequence[: v.index])
        for d, names in v.blockers.items():
            assert set(names) <= placed
            a = model.direction_index(d)
            for b in names:
                assert model.blocks[a, model.index(v.part), model.index(b)]
        # and every placed blocker is listed
        for j in placed:
            for a, d in enumerate(model.direction_names):
                if model.blocks[a, model.index(v.part), model.index(j)]:
                    assert j in v.blockers.get(d, [])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=2, max_size=20))
def test_ease_is_monotone_from_0_to_1(ts):
    ts = sorted(ts)
    vals = [ease(t) for t in ts]
    assert all(b >= a for a, b in zip(vals, vals[1:], strict=False))
    assert ease(0.0) == 0.0 and ease(1.0) == 1.0 and abs(ease(0.5) - 0.5) < 1e-12


def test_colours_by_kind_material_and_merge_group():
    names = ["a", "b", "c", "d"]
    kinds = ["functional", "fastener", "functional", "functional"]
    mats = ["steel", "steel", "unobtainium", None]
    by_kind = part_colors(names, kinds, mats, "kind")
    assert by_kind[0] == by_kind[2] != by_kind[1]
    by_mat = part_colors(names, kinds, mats, "material")
    assert by_mat[0] == by_mat[1] and len({by_mat[0], by_mat[2], by_mat[3]}) == 3
    merged = part_colors(names, kinds, mats, "kind", merges=[["a", "b"], ["c"], ["c", "d"]])
    assert merged[0] == merged[1] and merged[2] == merged[3] and merged[0] != merged[2]
    assert merged[0] not in by_kind  # a merge group stands out from the kind colours
