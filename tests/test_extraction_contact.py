"""Liaison matrix, contact areas and normals (extraction/contact.py) on hand-built configurations.

Each configuration states its full expected liaison matrix; the property tests
check, over random placements of boxes and cylinders, that contact is
symmetric and found exactly when fcl's surface distance is within tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from asmplan.extraction.contact import broad_phase, compute_contacts, fcl_distance, fcl_object
from asmplan.extraction.tolerances import Tolerances
from extraction_shapes import (
    MM,
    block_on_plate,
    bolted_joint,
    matrix,
    meshes,
    names,
    on_slope,
    pin_between_plates,
    stack_of_three,
)
from hypothesis import given, settings
from hypothesis import strategies as st

TOL = 0.02 * MM  # 20 micrometres


def run(config, tol=TOL):
    return compute_contacts(meshes(config), tol, Tolerances())


def test_block_on_plate_area_and_normal():
    cfg = block_on_plate()
    r = run(cfg)
    assert np.array_equal(r.liaison, matrix(names(cfg), [("plate", "block")], symmetric=True, dtype=bool))
    p = r.patch(0, 1)
    assert p.area_m2 == pytest.approx(40 * 40 * MM**2, rel=1e-6)  # the block's whole underside
    assert np.allclose(p.cluster_normals, [[0, 0, 1]])  # from the plate (i=0) up into the block


def test_stack_of_three_blocks():
    cfg = stack_of_three()
    r = run(cfg)
    expected = matrix(names(cfg), [("bottom", "middle"), ("middle", "top")], symmetric=True, dtype=bool)
    assert np.array_equal(r.liaison, expected)
    assert r.patch(0, 1).area_m2 == pytest.approx(1600 * MM**2, rel=1e-6)
    assert r.patch(1, 2).area_m2 == pytest.approx(400 * MM**2, rel=1e-6)
    assert r.patch(0, 2) is None


def test_far_apart_pairs_never_reach_the_narrow_phase():
    cfg = stack_of_three()
    b = np.array([m.bounds for m in meshes(cfg)])
    assert broad_phase(b, TOL) == [(0, 1), (1, 2)]  # bottom and top boxes are 10 mm apart


def test_half_millimetre_pin_between_plates_is_found():
    cfg = pin_between_plates(d=0.5)
    r = run(cfg)
    expected = matrix(names(cfg), [("bottom", "pin"), ("pin", "top")], symmetric=True, dtype=bool)
    assert np.array_equal(r.liaison, expected)
    # the pin's flat facet (0.5 sin(pi/16) mm wide, 80 mm long); the facets beside
    # it are 22.5 degrees off, beyond the 14 degrees that count as facing
    facet = 0.5 * np.sin(np.pi / 16) * 80
    for k in ((0, 1), (1, 2)):
        assert r.patches[k].area_m2 == pytest.approx(facet * MM**2, rel=0.01)
        assert np.allclose(r.patches[k].cluster_normals[0], [0, 0, 1], atol=1e-9)


def test_gap_just_beyond_tolerance_is_no_contact():
    a = trimesh.creation.box((0.01, 0.01, 0.01))
    b = a.copy()
    b.apply_translation((0.01 + 1.5 * TOL, 0, 0))
    assert not compute_contacts([a, b], TOL).liaison.any()
    b.apply_translation((-TOL, 0, 0))  # now 0.5 tol apart
    r = compute_contacts([a, b], TOL)
    assert r.liaison[0, 1] and r.patch(0, 1).distance_m == pytest.approx(0.5 * TOL, rel=1e-6)
    assert np.allclose(r.patch(0, 1).cluster_normals[0], [1, 0, 0])


def test_slope_contact_normal_is_the_slope_normal():
    r = run(on_slope(30))
    p = r.patch(0, 1)
    assert r.liaison[0, 1]
    assert p.area_m2 == pytest.approx(400 * MM**2, rel=1e-6)
    a = np.radians(30)
    assert np.allclose(p.cluster_normals[0], [-np.sin(a), 0, np.cos(a)], atol=1e-6)


def test_bolted_joint_liaison_and_areas():
    cfg = bolted_joint()
    r = run(cfg)
    n = names(cfg)
    expected = matrix(
        n,
        [("plate_lower", "plate_upper"), ("plate_lower", "bolt"), ("plate_lower", "nut"),
         ("plate_upper", "washer"), ("plate_upper", "bolt"), ("washer", "bolt"), ("bolt", "nut")],
        symmetric=True,
        dtype=bool,
    )
    assert np.array_equal(r.liaison, expected)
    # shank in a zero-clearance hole: the 32-gon's lateral area over the 10 mm plate
    shank = 32 * 2 * 5 * np.sin(np.pi / 32) * 10
    assert r.patch(n.index("plate_lower"), n.index("bolt")).area_m2 == pytest.approx(shank * MM**2, rel=0.02)
    # the plates' faces minus the hole
    hole = 32 / 2 * 25 * np.sin(2 * np.pi / 32)
    assert r.patch(0, 1).area_m2 == pytest.approx((3600 - hole) * MM**2, rel=0.02)
    # the radial normals of the shank contact are perpendicular to the bolt axis
    assert np.abs(r.patch(0, n.index("bolt")).cluster_normals[:, 2]).max() < 1e-6


def _placed(kind, size, centre, angle):
    if kind == "box":
        m = trimesh.creation.box(size)
    else:
        m = trimesh.creation.cylinder(radius=size[0] / 2, height=size[2], sections=12)
    m.apply_transform(trimesh.transformations.rotation_matrix(angle, (0, 0, 1)))
    m.apply_translation(centre)
    return m


@settings(max_examples=25, deadline=None)
@given(
    sizes=st.lists(st.tuples(*[st.floats(0.005, 0.03)] * 3), min_size=2, max_size=2),
    gap=st.floats(-0.5, 2.0),
    dy=st.floats(-0.02, 0.02),
    dz=st.floats(-0.02, 0.02),
)
def test_axis_aligned_boxes_touch_iff_the_analytic_gap_is_within_tolerance(sizes, gap, dy, dz):
    a = trimesh.creation.box(sizes[0])
    b = trimesh.creation.box(sizes[1])
    off = np.array([(sizes[0][0] + sizes[1][0]) / 2 + gap * TOL, dy, dz])
    b.apply_translation(off)
    # separation per axis of two axis-aligned boxes, hence their distance
    half = (np.array(sizes[0]) + np.array(sizes[1])) / 2
    d = float(np.linalg.norm(np.maximum(np.abs(off) - half, 0.0)))
    if abs(d - TOL) < 1e-9:
        return  # on the tolerance itself: floating point decides
    r = compute_contacts([a, b], TOL)
    assert r.liaison[0, 1] == r.liaison[1, 0] == (d <= TOL)


@settings(max_examples=25, deadline=None)
@given(
    parts=st.lists(
        st.tuples(
            st.sampled_from(["box", "cylinder"]),
            st.tuples(*[st.floats(0.004, 0.02)] * 3),
            st.tuples(*[st.floats(-0.015, 0.015)] * 3),
            st.floats(0, np.pi),
        ),
        min_size=2,
        max_size=4,
    )
)
def test_random_boxes_and_cylinders_contact_is_symmetric_and_matches_fcl(parts):
    ms = [_placed(*p) for p in parts]
    r = compute_contacts(ms, TOL)
    assert np.array_equal(r.liaison, r.liaison.T) and not r.liaison.diagonal().any()
    for i in range(len(ms)):
        for j in range(i + 1, len(ms)):
            d, _, _ = fcl_distance(fcl_object(ms[i]), fcl_object(ms[j]))
            assert r.liaison[i, j] == (d <= TOL), (i, j, d)
    for p in r.patches.values():
        assert p.area_m2 >= 0
        assert np.allclose(np.linalg.norm(p.cluster_normals, axis=1), 1.0)


def test_open_shell_with_flipped_faces_still_gives_area_and_normal():
    # the block exported open (no top face) and inside out: judged as a shell
    cfg = block_on_plate()
    plate, block = meshes(cfg)
    up = block.face_normals[:, 2] > 0.5
    shell = trimesh.Trimesh(block.vertices, block.faces[~up][:, ::-1], process=False)
    assert not shell.is_watertight
    r = compute_contacts([plate, shell], TOL, shells=[1])
    assert r.liaison[0, 1]
    assert r.patch(0, 1).area_m2 == pytest.approx(1600 * MM**2, rel=1e-6)
    assert np.allclose(r.patch(0, 1).cluster_normals[0], [0, 0, 1])
    # judged as if closed, the flipped faces look like they face away: no patch area
    assert compute_contacts([plate, shell], TOL).patch(0, 1).area_m2 == 0.0
