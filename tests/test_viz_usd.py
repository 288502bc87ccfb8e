"""The animated USD, opened with usd-core: each part's transform at its step's time."""

from __future__ import annotations

import numpy as np
import pytest
import viz_boxes as vb
from asmplan.viz import write_animated_usd
from asmplan.viz.steps import VizOptions, step_views
from asmplan.viz.usd_anim import step_times


@pytest.fixture(scope="module")
def animated(tmp_path_factory):
    from pxr import Usd

    out = tmp_path_factory.mktemp("usd") / "animated.usda"
    res = write_animated_usd(out, vb.assembly(), vb.plan(), model=vb.model())
    return out, res, Usd.Stage.Open(str(out))


def world_translation(prim, time) -> np.ndarray:
    from pxr import Usd, UsdGeom

    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(code)
    return np.array(m.ExtractTranslation())


def test_stage_timing(animated):
    out, res, stage = animated
    f = VizOptions().frames_per_step
    assert stage.GetStartTimeCode() == 0.0
    assert stage.GetEndTimeCode() == 4 * f == res.end_time
    assert stage.GetTimeCodesPerSecond() == VizOptions().frames_per_second
    assert not list(out.parent.glob(".animated*")), "temporary file left behind"


def test_each_part_in_place_from_its_step_and_exploded_before(animated):
    _, res, stage = animated
    f = VizOptions().frames_per_step
    for sv in step_views(vb.plan(), vb.assembly(), vb.model()):
        prim = stage.GetPrimAtPath(res.prims[sv.part])
        assert prim.GetAttribute("asmplan:name").Get() == sv.part
        start, end = step_times(sv.index + 1, f)
        # in place at the end of its step and ever after
        for t in (end, end + 1, stage.GetEndTimeCode()):
            np.testing.assert_allclose(world_translation(prim, t), 0.0, atol=1e-9)
        # exploded (against its direction) from the start until its step begins
        for t in (0.0, start):
            np.testing.assert_allclose(world_translation(prim, t), sv.offset_m, atol=1e-9)
        # half-way through its step it is half-way along its travel (cosine ease)
        np.testing.assert_allclose(world_translation(prim, (start + end) / 2), sv.offset_m / 2, atol=1e-9)
        # ignoring time, the product is assembled
        np.testing.assert_allclose(world_translation(prim, None), 0.0, atol=1e-12)


def test_part_attributes_match_the_plan(animated):
    _, res, stage = animated
    plan = vb.plan()
    for k, step in enumerate(plan.steps):
        prim = stage.GetPrimAtPath(res.prims[step.part])
        assert prim.GetAttribute("asmplan:step").Get() == k + 1
        assert prim.GetAttribute("asmplan:direction").Get() == step.direction
        assert prim.GetAttribute("asmplan:tool").Get() == step.tool
        assert prim.GetAttribute("asmplan:merge_group").Get() == -1


def test_merge_groups_are_attributes(tmp_path):
    from pxr import Usd

    out = tmp_path / "m.usda"
    res = write_animated_usd(out, vb.assembly(), vb.plan(merges=[["side"], ["block", "bolt"]]))
    stage = Usd.Stage.Open(str(out))
    groups = {n: stage.GetPrimAtPath(p).GetAttribute("asmplan:merge_group").Get() for n, p in res.prims.items()}
    assert groups == {"base": -1, "block": 1, "side": -1, "bolt": 1}


def test_mesh_points_are_the_assembly(animated):
    from pxr import UsdGeom

    _, res, stage = animated
    for part in vb.assembly().parts:
        prim = stage.GetPrimAtPath(res.prims[part.name])
        meshes = [p for p in prim.GetChildren() if p.IsA(UsdGeom.Mesh)]
        pts = np.array(UsdGeom.Mesh(meshes[0]).GetPointsAttr().Get())
        np.testing.assert_allclose(np.sort(pts, axis=0), np.sort(part.vertices, axis=0), atol=1e-6)


def test_loads_back_assembled(animated):
    """The geometry reader sees the assembled product (the default time code)."""
    from asmplan.geometry import load_assembly

    out, _, _ = animated
    back = load_assembly(out)
    for part in vb.assembly().parts:
        np.testing.assert_allclose(back.part(part.name).bounds, part.bounds, atol=1e-6)
