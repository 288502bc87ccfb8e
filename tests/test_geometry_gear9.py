"""The gear sample read from .usda and from .glb gives the same assembly (issue 2, done-when)."""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.geometry import load_assembly, part_stats

GEAR9 = ["shaft_1", "bearing_2", "gear_3", "bearing_4", "gear_5", "disc_6", "disc_7", "nut_8", "nut_9"]


@pytest.fixture(scope="module")
def both(samples_dir):
    d = samples_dir / "gear9"
    return load_assembly(d / "gear9.usda"), load_assembly(d / "gear9.glb")


def test_same_nine_parts(both):
    usd, glb = both
    assert usd.names == glb.names == GEAR9
    assert usd.name == glb.name == "gear9"
    assert usd.base_part == glb.base_part == "shaft_1"
    assert [p.kind for p in usd.parts] == [p.kind for p in glb.parts]
    assert [p.kind for p in usd.parts].count("fastener") == 2
    assert [p.material for p in usd.parts] == [p.material for p in glb.parts]
    # seed 001 assumption: parts 2 and 3 share one material
    assert usd.part("bearing_2").material == usd.part("gear_3").material
    assert [p.attributes for p in usd.parts] == [p.attributes for p in glb.parts]
    assert usd.findings == [] and glb.findings == []


def test_same_volumes_and_bounds(both):
    usd, glb = both
    for a, b in zip(usd.parts, glb.parts, strict=True):
        sa, sb = part_stats(a), part_stats(b)
        assert sa.watertight and sb.watertight
        assert sa.volume_m3 > 0
        assert sb.volume_m3 == pytest.approx(sa.volume_m3, rel=1e-6), a.name
        np.testing.assert_allclose(sb.bounds, sa.bounds, rtol=0, atol=1e-9)
    # in metres, not millimetres: the shaft is about a tenth of a metre long, 30 mm across
    shaft = np.ptp(usd.part("shaft_1").vertices, axis=0)
    assert 0.05 < shaft.max() < 0.3
    np.testing.assert_allclose(np.sort(shaft)[:2], [0.030, 0.030], atol=1e-3)
