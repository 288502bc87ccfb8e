"""Mechanical feasibility / tool access (seed 001 section 2.4) on a bolted joint.

Bolt + washer through two plates, nut underneath; a cover above the head and
a floor under the nut lie inside the tool volumes, a post beside the head does
not. ``tool_access`` holds (fastener, joined part, obstructing part) triples.
"""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.extraction.contact import compute_contacts
from asmplan.extraction.toolaccess import (
    ToolDefaults,
    axis_profile,
    compute_tool_access,
    head_side,
    looks_like_fastener,
)
from asmplan.model import Model, PartInfo
from extraction_shapes import MM, bolted_joint, meshes, names, zcyl

TOL = 0.02 * MM


def run(cfg, **kw):
    ms = meshes(cfg)
    c = compute_contacts(ms, TOL)
    kinds = [k for _, _, k, _ in cfg]
    attrs = [a for _, _, _, a in cfg]
    return compute_tool_access(ms, names(cfg), kinds, attrs, c, **kw)


def triples(res, n):
    return sorted((n[t.fastener], n[t.joined], n[t.obstructs]) for t in res.tool_access)


def test_bolted_joint_full_tool_access():
    cfg = bolted_joint()
    n = names(cfg)
    res = run(cfg)
    bolt_joined = ["nut", "plate_lower", "plate_upper", "washer"]
    nut_joined = ["bolt", "plate_lower"]
    expected = sorted([("bolt", j, "cover") for j in bolt_joined] + [("nut", j, "floor") for j in nut_joined])
    assert triples(res, n) == expected
    assert res.findings == []
    # the washer is placed, not driven: no tool volume
    assert sorted(n[k] for k in res.volumes) == ["bolt", "nut"]
    bolt, nut = res.volumes[n.index("bolt")], res.volumes[n.index("nut")]
    assert bolt.side == "head" and np.allclose(bolt.direction, [0, 0, 1])
    # starts just above the head's underside (z = 22 mm), beyond what it bears on
    assert 22 * MM < bolt.start_m[2] < 24 * MM
    assert bolt.radius_m == pytest.approx(1.25 * 8 * MM, rel=1e-3)  # 1.25 x head radius (a socket)
    assert nut.side == "free_face" and np.allclose(nut.direction, [0, 0, -1])
    assert -1 * MM < nut.start_m[2] < 0  # the socket covers the nut from its top face


def test_dense_view_of_the_model():
    cfg = bolted_joint()
    n = names(cfg)
    res = run(cfg)
    m = Model(parts=[PartInfo(x) for x in n], tool_access=res.tool_access)
    dense = m.mechanical()
    assert dense.shape == (8, 8, 8)
    assert dense[n.index("bolt"), n.index("plate_upper"), n.index("cover")]
    assert not dense[n.index("bolt"), n.index("plate_upper"), n.index("post")]
    assert dense.sum() == 6


def test_a_chosen_tool_size_replaces_the_default():
    cfg = bolted_joint()
    n = names(cfg)
    # a 25 mm-long tool stops short of the cover at z = 60 mm
    res = run(cfg, tool_sizes={"bolt": (0.012, 0.025)})
    assert all(n[t.fastener] == "nut" for t in res.tool_access)
    assert res.volumes[n.index("bolt")].sized_by == "tooling"
    # a tool wide enough to reach the post beside the head
    res = run(cfg, tool_sizes={"bolt": (0.032, 0.1)})
    assert ("bolt", "plate_upper", "post") in triples(res, n)


def test_fastener_recognised_from_its_shape():
    cfg = bolted_joint(declared=False)
    n = names(cfg)
    res = run(cfg)
    assert [n[k] for k in res.recognised] == ["bolt"]  # the nut and washer have no head
    assert [f.code for f in res.findings] == ["fastener_recognised"]
    assert sorted({x[0] for x in triples(res, n)}) == ["bolt"]
    res = run(cfg, recognise=False)
    assert res.recognised == [] and res.tool_access == []


def test_head_profile_and_axis():
    cfg = bolted_joint()
    bolt = meshes(cfg)[names(cfg).index("bolt")]
    p = axis_profile(bolt)
    assert abs(p.axis[2]) == pytest.approx(1.0)
    sign, edge = head_side(p, ToolDefaults().head_ratio)
    z_edge = p.centre[2] + p.axis[2] * edge
    assert z_edge == pytest.approx(22 * MM, abs=0.2 * MM) and sign * p.axis[2] > 0
    assert looks_like_fastener(bolt, 1.3)
    assert not looks_like_fastener(zcyl(5, 0, 40), 1.3)  # a plain pin has no head


@pytest.mark.parametrize("d", [(0, 0, 1), (0, 0, -1), (0, 1e-10, -1), (1, 0, 0), (0.6, 0, -0.8)])
def test_tool_cylinder_rotation_takes_z_to_the_axis(d):
    from asmplan.extraction.toolaccess import _rotation_to

    d = np.asarray(d, float) / np.linalg.norm(d)
    r = _rotation_to(d)
    assert np.allclose(r @ [0, 0, 1], d) and np.allclose(r.T @ r, np.eye(3))
