"""``--directions auto``: directions the geometry suggests, and blocking along them."""

from __future__ import annotations

import blocking_cases as bc
import numpy as np
import pytest
from asmplan.extraction.blocking import compute_blocking
from asmplan.extraction.directions import direction_name, explain_directions, suggest_directions
from asmplan.extraction.prepare import prepare_parts
from asmplan.extraction.tolerances import Tolerances
from asmplan.geometry.assembly import Assembly, Part
from asmplan.model import AXES, Contact, Direction, Model, PartInfo

TOL = Tolerances()
A = np.radians(bc.SLOPE_DEG)
NORMAL = np.array([-np.sin(A), 0.0, np.cos(A)])  # out of the 30-degree slope
TANGENT = np.array([np.cos(A), 0.0, np.sin(A)])  # up the slope


def _index(dirs: list[Direction], v: np.ndarray) -> int:
    vec = np.array([d.vector for d in dirs])
    k = int(np.argmin(np.linalg.norm(vec - v, axis=1)))
    assert np.linalg.norm(vec[k] - v) < 1e-9, f"{v} not among {[d.name for d in dirs]}"
    return k


def test_slope_suggests_its_normal_and_tangent() -> None:
    parts = prepare_parts(bc.slope(), TOL)
    dirs = suggest_directions(parts)
    assert [d.name for d in dirs[:6]] == list(AXES)
    for v in (NORMAL, -NORMAL, TANGENT, -TANGENT):
        _index(dirs, v)
    # opposite pairs, unit vectors, unique names
    vec = np.array([d.vector for d in dirs])
    assert np.allclose(np.linalg.norm(vec, axis=1), 1.0)
    assert len({d.name for d in dirs}) == len(dirs)
    for k in range(6, len(dirs), 2):
        assert np.allclose(vec[k], -vec[k + 1])
    m = Model([PartInfo(p.name) for p in parts], directions=dirs)
    assert (m.opposite() >= 0).all()
    assert _index(dirs, TANGENT) != _index(dirs, NORMAL)
    assert direction_name(TANGENT) == "(0.866,0,0.5)"


def test_blocking_along_the_slope() -> None:
    parts = prepare_parts(bc.slope(), TOL)
    dirs = suggest_directions(parts)
    r = compute_blocking(parts, dirs, TOL)
    wedge, cube = 0, 1
    # lifting off the slope is free; pressing into it is blocked
    assert not r.blocks[_index(dirs, NORMAL), cube].any()
    assert r.blocks[_index(dirs, -NORMAL), cube].tolist() == [True, False]
    # sliding along the slope, either way, is free: the contact faces are parallel
    assert not r.blocks[_index(dirs, TANGENT), cube].any()
    assert not r.blocks[_index(dirs, -TANGENT), cube].any()
    # and the wedge, seen from the cube, is the transpose
    assert r.blocks[_index(dirs, NORMAL), wedge].tolist() == [False, True]
    # the sweep method agrees along every suggested direction
    s = compute_blocking(parts, dirs, TOL, method="sweep")
    assert np.array_equal(r.blocks, s.blocks)


def test_contact_normals_are_suggested() -> None:
    parts = prepare_parts(bc.block_on_plate(), TOL)
    v = np.array([1.0, 2.0, 2.0]) / 3.0
    dirs = suggest_directions(parts, [Contact(0, 1, area_m2=1.0, normals=np.array([v]))])
    _index(dirs, v)
    _index(dirs, -v)
    why = dict(
        (n, w) for n, _x, w in explain_directions(parts, [Contact(0, 1, 1.0, np.array([v]))])
    )
    assert why[direction_name(v)].startswith("contact normal")
    # an axis-aligned assembly with no contact suggests nothing beyond the axes
    assert [d.name for d in suggest_directions(parts)] == list(AXES)


def _rotated(asm: Assembly, rot: np.ndarray) -> Assembly:
    import trimesh

    return Assembly(
        [Part(p.name, trimesh.transform_points(p.vertices, rot), p.faces) for p in asm.parts],
        name=asm.name,
    )


@pytest.mark.parametrize("case", ["bolted_stack", "peg_in_blind_hole"])
def test_bolt_at_45_degrees_keeps_its_axis(case: str) -> None:
    import trimesh

    rot = trimesh.transformations.rotation_matrix(np.pi / 4, [1, 0, 0])
    asm = getattr(bc, case)()
    parts = prepare_parts(_rotated(asm, rot), TOL)
    dirs = suggest_directions(parts)
    axis = rot[:3, :3] @ np.array([0.0, 0.0, 1.0])  # the bolt's (peg's) axis, now at 45 degrees
    why = {n: w for n, _x, w in explain_directions(parts)}
    assert any(
        "cylinder axis" in w or "principal axis" in w
        for n, w in why.items()
        if n == direction_name(-axis) or n == direction_name(axis)
    )
    up, down = _index(dirs, axis), _index(dirs, -axis)
    r = compute_blocking(parts, dirs, TOL)
    flat = compute_blocking(
        prepare_parts(asm, TOL), [Direction("+z", (0, 0, 1)), Direction("-z", (0, 0, -1))], TOL
    )
    # along the tilted axis the answer is the upright one along z
    assert np.array_equal(r.blocks[up], flat.blocks[0])
    assert np.array_equal(r.blocks[down], flat.blocks[1])


def test_cylinder_axis_found_off_axis() -> None:
    import trimesh

    rot = trimesh.transformations.rotation_matrix(0.6, [1.0, 0.3, 0.0])
    parts = prepare_parts(_rotated(bc.peg_in_blind_hole(), rot), TOL)
    axis = rot[:3, :3] @ np.array([0.0, 0.0, 1.0])
    from asmplan.extraction.directions import _cylinder_axes

    for p in parts:  # the peg, and the blind hole in the block
        found = _cylinder_axes(p)
        assert found, p.name
        assert abs(float(found[0][0] @ axis)) == pytest.approx(1.0, abs=1e-9)
        assert "cylinder axis" in found[0][2]
