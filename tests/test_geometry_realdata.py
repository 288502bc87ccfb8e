"""The shared real CAD: AS1 (STEP, 18 parts) and the IndustReal/NIST gears (OBJ folder, 4 parts).

Expected figures were measured once with this loader and checked for plausibility
against the parts' nominal shapes (e.g. the AS1 plate is 180 x 150 x 20 mm).
"""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.geometry import find_interpenetrations, load_assembly, part_stats

AS1_NAMES = [
    "nut", "nut_2", "rod", "bolt", "nut_3", "bolt_2", "nut_4", "bolt_3", "nut_5", "l-bracket",
    "plate", "bolt_4", "nut_6", "bolt_5", "nut_7", "bolt_6", "nut_8", "l-bracket_2",
]
# product -> (volume mm^3, bounding-box size mm) measured from the tessellation
AS1_PRODUCTS = {
    "plate": (530585.8, (180.0, 150.0, 20.0)),
    "l-bracket": (96861.5, (50.0, 100.0, 60.0)),
    "rod": (15692.3, (200.0, 10.0, 10.0)),
    "bolt": (3197.16, (15.0, 15.0, 37.0)),
    "nut": (664.64, None),  # rod nuts and bolt nuts lie in different orientations
}


@pytest.fixture(scope="module")
def as1(realdata_dir):
    return load_assembly(realdata_dir / "as1" / "as1-oc-214.stp")


@pytest.fixture(scope="module")
def gears(realdata_dir):
    return load_assembly(realdata_dir / "industreal_gears")


def test_as1_parts_named_by_step_product(as1):
    assert as1.names == AS1_NAMES
    assert as1.name == "as1"
    assert as1.metadata["format"] == "step"
    assert {p.attributes["product"] for p in as1.parts} == set(AS1_PRODUCTS)
    assert [p.name for p in as1.parts if p.kind == "fastener"] == [
        n for n in AS1_NAMES if n.startswith(("bolt", "nut"))
    ]
    # the instance path in the STEP assembly tree is kept
    assert as1.part("bolt_4").source.endswith("as1/l-bracket-assembly_2/nut-bolt-assembly_1/bolt_1")


def test_as1_in_metres_z_up_and_closed(as1):
    np.testing.assert_allclose(as1.bounds, [[-0.010, 0.0, -0.004], [0.190, 0.150, 0.080]], atol=1e-6)
    for p in as1.parts:
        s = part_stats(p)
        assert s.watertight, p.name
        volume, size = AS1_PRODUCTS[p.attributes["product"]]
        assert s.volume_m3 * 1e9 == pytest.approx(volume, rel=1e-4), p.name
        if size is not None:
            np.testing.assert_allclose(np.ptp(p.vertices, axis=0) * 1e3, size, atol=0.02)
    # gravity -z: the plate lies under the brackets, the bolts' nuts hang below the plate
    assert as1.part("plate").bounds[1, 2] == pytest.approx(0.020, abs=1e-6)
    assert as1.part("l-bracket").bounds[0, 2] == pytest.approx(0.020, abs=1e-6)
    assert as1.part("nut_3").bounds[1, 2] == pytest.approx(0.0, abs=1e-6)


def test_as1_bolts_overlap_their_holes(as1):
    """Tessellated bolts overlap coincident holes by 0.04-0.44 mm^3, about a micrometre deep."""
    overlaps = find_interpenetrations(as1)
    by_pair = {frozenset((as1.parts[o.i].name, as1.parts[o.j].name)): o for o in overlaps}
    assert len(overlaps) == 22
    for k in ("", "_2", "_3", "_4", "_5", "_6"):
        bolt = f"bolt{k}"
        assert by_pair[frozenset((bolt, "plate"))].volume_m3 * 1e9 == pytest.approx(0.4408, abs=2e-3)
        bracket = "l-bracket" if k in ("", "_2", "_3") else "l-bracket_2"
        assert by_pair[frozenset((bolt, bracket))].volume_m3 * 1e9 == pytest.approx(0.1076, abs=2e-3)
    for o in overlaps:
        assert 1e-7 < o.depth_m < 3e-6
        assert 0 < o.fraction < 2e-4
    # the findings on load say the same
    found = [f for f in as1.findings if f.code == "interpenetration"]
    assert len(found) == 22
    assert {f.code for f in as1.findings} == {"interpenetration", "kind_from_name"}


GEAR_VOLUMES_MM3 = {"gear_base": 59383.4, "gear_large": 36028.1, "gear_medium": 17842.0, "gear_small": 3474.59}


def test_gears_folder(gears):
    assert gears.names == ["gear_base", "gear_large", "gear_medium", "gear_small"]
    np.testing.assert_allclose(gears.part("gear_base").bounds * 1e3, [[-75, -37.5, 0], [75, 37.5, 25]], atol=1e-3)
    np.testing.assert_allclose(gears.part("gear_small").bounds * 1e3, [[39.7524, -10.9976, 5], [61.7476, 10.9976, 25]], atol=1e-3)
    for name, vol in GEAR_VOLUMES_MM3.items():
        assert part_stats(gears.part(name)).volume_m3 * 1e9 == pytest.approx(vol, rel=1e-4)
    assert not [f for f in gears.findings if f.code == "interpenetration"]


def test_gears_seams_merged_and_slivers_dropped(gears):
    """The OBJ exports split every seam and carry zero-area slivers.

    After merging, dropping every zero-area face (trimesh's usual repair) leaves
    the medium gear open; keeping the few zero-area faces that close T-junctions
    (2 in the medium and small gears) makes all four closed solids.
    """
    dropped = {f.parts[0]: f.value for f in gears.findings if f.code == "degenerate_faces" and "dropped" in f.message}
    assert dropped == {"gear_large": 234, "gear_medium": 94, "gear_small": 8}
    kept = {f.parts[0]: f.value for f in gears.findings if f.code == "degenerate_faces" and "dropped" not in f.message}
    assert kept == {"gear_medium": 2, "gear_small": 2}
    assert all(part_stats(p).watertight for p in gears.parts)
    assert [part_stats(p).triangles for p in gears.parts] == [4992, 50332, 35118, 20524]


def test_medium_gear_opens_if_every_zero_area_face_goes(gears):
    from asmplan.geometry.cleanup import edge_counts, face_areas

    p = gears.part("gear_medium")
    areas = face_areas(p.vertices, p.faces)
    diag = np.linalg.norm(np.ptp(p.vertices, axis=0))
    boundary, _ = edge_counts(p.faces[areas > 1e-14 * diag * diag])
    assert boundary > 0
