"""Support matrix (seed 002 eq. 9) and stability grades (seed 001 section 2.3), gravity -z.

support[i, j]: 2 fastened, 1 j supports i against gravity, 0 neither.
stability[i, j]: part i resting on j alone: 2 completely (no friction needed),
1 partially (only with friction, mu = Tolerances.friction_mu), 0 unstable.
"""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.extraction.contact import compute_contacts
from asmplan.extraction.support import compute_support, grade
from asmplan.extraction.tolerances import Tolerances
from extraction_shapes import (
    MM,
    block_on_plate,
    bolted_joint,
    box,
    matrix,
    meshes,
    names,
    on_slope,
    pin_between_plates,
    stack_of_three,
)

TOL = 0.02 * MM


def run(config, tols=None):
    ms = meshes(config)
    c = compute_contacts(ms, TOL, tols)
    centres = np.array([m.center_mass for m in ms])
    return compute_support(c, centres, [m.scale for m in ms], [k for _, _, k, _ in config], tols)


def test_block_on_plate():
    cfg = block_on_plate()
    r = run(cfg)
    n = names(cfg)
    assert np.array_equal(r.support, matrix(n, [("block", "plate")], value=1))
    assert np.array_equal(r.stability, matrix(n, [("block", "plate")], value=2))


def test_stack_of_three_blocks():
    cfg = stack_of_three()
    r = run(cfg)
    n = names(cfg)
    pairs = [("middle", "bottom"), ("top", "middle")]
    assert np.array_equal(r.support, matrix(n, pairs, value=1))
    assert np.array_equal(r.stability, matrix(n, pairs, value=2))


def test_thirty_degree_slope_is_partially_stable():
    # The slope supports the block against gravity (its contact normal points
    # 30 degrees off straight down, so support = 1), but only friction keeps it
    # there: tan 30 = 0.58 < mu = 1 -> partially stable.
    cfg = on_slope(30)
    r = run(cfg)
    n = names(cfg)
    assert np.array_equal(r.support, matrix(n, [("block", "wedge")], value=1))
    assert np.array_equal(r.stability, matrix(n, [("block", "wedge")], value=1))


def test_sixty_degree_slope_is_unstable_and_friction_decides():
    cfg = on_slope(60)
    n = names(cfg)
    r = run(cfg)  # tan 60 = 1.73 > mu = 1: it slides off
    assert np.array_equal(r.support, matrix(n, [("block", "wedge")], value=1))
    assert np.array_equal(r.stability, np.zeros((2, 2), dtype=np.int8))
    r = run(cfg, Tolerances(friction_mu=2.0))
    assert r.stability[n.index("block"), n.index("wedge")] == 1


def test_overhanging_block_tips_off():
    cfg = [("bottom", box((-20, -20, 0), (20, 20, 10)), "functional", {}),
           ("over", box((12, -5, 10), (40, 5, 20)), "functional", {}),   # centre x = 26 > 20
           ("ok", box((-20, -5, 10), (-2, 5, 20)), "functional", {})]
    r = run(cfg)
    n = names(cfg)
    assert np.array_equal(r.support, matrix(n, [("over", "bottom"), ("ok", "bottom")], value=1))
    assert np.array_equal(r.stability, matrix(n, [("ok", "bottom")], value=2))


def test_pin_between_plates():
    cfg = pin_between_plates(d=0.5, x_offset=20)
    r = run(cfg)
    n = names(cfg)
    assert np.array_equal(r.support, matrix(n, [("pin", "bottom"), ("top", "pin")], value=1))
    # the pin lies on a flat facet; the top plate balances on a 0.1 mm line 20 mm
    # away from its centre of mass: it tips
    assert np.array_equal(r.stability, matrix(n, [("pin", "bottom")], value=2))


def test_bolted_joint_fastened_pairs_are_special_links():
    cfg = bolted_joint(obstacles=False)
    r = run(cfg)
    n = names(cfg)
    fastened = [("plate_lower", "bolt"), ("plate_lower", "nut"), ("plate_upper", "washer"),
                ("plate_upper", "bolt"), ("washer", "bolt"), ("bolt", "nut")]
    expected = matrix(n, fastened, value=2, symmetric=True)
    expected[n.index("plate_upper"), n.index("plate_lower")] = 1  # plain resting contact
    assert np.array_equal(r.support, expected)
    stab = matrix(n, fastened, value=2, symmetric=True)
    stab[n.index("plate_upper"), n.index("plate_lower")] = 2
    assert np.array_equal(r.stability, stab)


def test_horizontal_shaft_cradled_in_a_bore_is_stable_and_a_vertical_one_falls():
    # normal forces around a bore carry a horizontal shaft without friction;
    # along a vertical bore nothing points down, so nothing holds it
    t = Tolerances()
    ang = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    ring = np.stack([np.cos(ang), np.zeros_like(ang), np.sin(ang)], axis=1) * 0.01
    pts = np.concatenate([ring + [0, y, 0] for y in (-0.02, 0.02)])
    normals = np.concatenate([-ring / 0.01] * 2) * -1  # from the shaft outwards, into the bore
    assert grade(pts, normals, np.zeros(3), 0.05, t)[0] == 2
    vertical = pts[:, [0, 2, 1]]
    vnormals = normals[:, [0, 2, 1]]
    assert grade(vertical, vnormals, np.zeros(3), 0.05, t)[0] == 0
    # unless the CAD says it is an interference fit: friction everywhere holds it
    assert grade(vertical, vnormals, np.zeros(3), 0.05, t, friction_everywhere=True)[0] == 1


def test_support_is_not_symmetric_and_the_diagonal_is_zero():
    r = run(stack_of_three())
    assert r.support[1, 0] == 1 and r.support[0, 1] == 0
    assert not r.support.diagonal().any() and not r.stability.diagonal().any()
    assert ((r.stability > 0) <= (r.support > 0)).all()  # stable only where supported


@pytest.mark.parametrize("angle", [10, 30, 44])
def test_slope_grade_follows_friction_angle(angle):
    # mu = 1 -> friction angle 45 degrees
    r = run(on_slope(angle))
    assert r.stability[1, 0] == 1
