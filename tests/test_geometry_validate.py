"""Validation findings and interpenetration volumes on tiny meshes with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.geometry import Assembly, Part, find_interpenetrations, validate
from asmplan.geometry.cleanup import clean_mesh, edge_counts, signed_volume
from asmplan.geometry.tolerances import DEFAULT_TOLERANCES
from hypothesis import given, settings
from hypothesis import strategies as st


def _box_part(name, lo, hi):
    import trimesh

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(hi - lo)
    m.apply_translation((lo + hi) / 2)
    return Part(name, m.vertices, m.faces)


def _codes(findings):
    return sorted(f.code for f in findings)


def test_overlapping_boxes_volume_depth_fraction():
    a = _box_part("a", (0, 0, 0), (0.1, 0.1, 0.1))
    b = _box_part("b", (0.099, 0.02, 0.03), (0.2, 0.07, 0.05))  # overlaps a by a 1 mm slab
    far = _box_part("far", (5, 5, 5), (6, 6, 6))
    (ov,) = find_interpenetrations(Assembly([a, b, far]))
    assert (ov.i, ov.j) == (0, 1)
    v = 0.001 * 0.05 * 0.02
    assert ov.volume_m3 == pytest.approx(v, rel=1e-9)
    # 2V/A of a 1 x 50 x 20 mm slab: 1000/(50 + 1000 + 20) mm; a thin slab's depth is about its thickness
    assert ov.depth_m == pytest.approx(0.001 * 1000 / 1070, rel=1e-9)
    assert ov.fraction == pytest.approx(v / (0.101 * 0.05 * 0.02), rel=1e-9)


def test_touching_boxes_do_not_interpenetrate():
    a = _box_part("a", (0, 0, 0), (1, 1, 1))
    b = _box_part("b", (1, 0, 0), (2, 1, 1))  # shares a face
    c = _box_part("c", (0, 0, 1), (1, 1, 2))
    assert find_interpenetrations(Assembly([a, b, c])) == []
    assert validate(Assembly([a, b, c])) == []


@settings(max_examples=30, deadline=None)
@given(
    st.tuples(*[st.floats(-0.5, 0.5) for _ in range(3)]),
    st.tuples(*[st.floats(0.2, 1.5) for _ in range(3)]),
)
def test_box_overlap_matches_analytic(offset, size):
    a = _box_part("a", (0, 0, 0), (1, 1, 1))
    lo = np.asarray(offset)
    hi = lo + np.asarray(size)
    b = _box_part("b", lo, hi)
    ext = np.clip(np.minimum(hi, 1.0) - np.maximum(lo, 0.0), 0, None)
    expected = float(np.prod(ext))
    found = find_interpenetrations(Assembly([a, b]))
    if expected <= 1e-6 * min(1.0, float(np.prod(size))):
        assert found == [] or found[0].volume_m3 == pytest.approx(expected, abs=1e-9)
    else:
        (ov,) = found
        assert ov.volume_m3 == pytest.approx(expected, rel=1e-7)
        assert ov.depth_m == pytest.approx(float(np.prod(ext) / (ext[0] * ext[1] + ext[1] * ext[2] + ext[0] * ext[2])),
                                           rel=1e-7)


def test_open_sheet_duplicate_names_and_zero_volume():
    box = _box_part("box", (0, 0, 0), (1, 1, 1))
    open_box = Part("open", box.vertices + [3, 0, 0], box.faces[:-2])  # one side missing
    sheet = Part("sheet", [[0, 0, 5], [1, 0, 5], [1, 1, 5], [0, 1, 5]], [[0, 1, 2], [0, 2, 3]])
    twin = _box_part("box", (10, 0, 0), (11, 1, 1))
    findings = validate(Assembly([box, open_box, sheet, twin]))
    assert _codes(findings) == ["duplicate_name", "not_watertight", "not_watertight", "zero_volume"]
    by_code = {f.code: f for f in findings if f.code != "not_watertight"}
    assert by_code["duplicate_name"].parts == ("box",) and by_code["duplicate_name"].value == 2
    assert by_code["zero_volume"].parts == ("sheet",)
    open_finding = next(f for f in findings if f.code == "not_watertight" and f.parts == ("open",))
    assert open_finding.details == {"boundary_edges": 4, "nonmanifold_edges": 0}


def test_interpenetration_skips_open_parts():
    a = _box_part("a", (0, 0, 0), (1, 1, 1))
    b = _box_part("b", (0.5, 0, 0), (1.5, 1, 1))
    b.faces = b.faces[:-1]
    assert find_interpenetrations(Assembly([a, b])) == []


def _soup(part: Part) -> tuple[np.ndarray, np.ndarray]:
    """Every face with its own three vertices, like a seam-split CAD export."""
    v = part.vertices[part.faces].reshape(-1, 3)
    return v, np.arange(len(v)).reshape(-1, 3)


@settings(max_examples=25, deadline=None)
@given(st.integers(8, 48), st.floats(0.001, 0.5), st.booleans())
def test_clean_mesh_closes_seam_split_solids(sections, radius, inside_out):
    import trimesh

    m = trimesh.creation.cylinder(radius, 2 * radius, sections=sections)
    v, f = _soup(Part("c", m.vertices, m.faces))
    # a degenerate face with a repeated vertex, as exporters emit
    f = np.vstack([f, [[0, 0, 1]]])
    if inside_out:
        f = f[:, ::-1]
    assert edge_counts(f)[0] > 0
    v2, f2, rep = clean_mesh(v, f, DEFAULT_TOLERANCES)
    assert rep.watertight and rep.flipped == inside_out
    assert rep.degenerate_faces == 1
    assert len(v2) == len(m.vertices)
    assert signed_volume(v2, f2) == pytest.approx(m.volume, rel=1e-9)


def test_clean_mesh_keeps_zero_area_face_that_closes_a_t_junction():
    # a tetrahedron-like closed fan where edge (0,1) is split at 4 on one side only:
    # the zero-area triangle (0, 4, 1) is what closes it
    v = np.array([[0, 0, 0], [2, 0, 0], [1, 2, 0], [1, 1, 2], [1, 0, 0]], float)
    f = np.array([[0, 2, 1], [0, 4, 3], [4, 1, 3], [1, 2, 3], [2, 0, 3], [0, 1, 4]])
    assert edge_counts(f) == (0, 0)
    _, f2, rep = clean_mesh(v, f, DEFAULT_TOLERANCES)
    assert rep.watertight and len(f2) == 6 and rep.degenerate_faces == 0
