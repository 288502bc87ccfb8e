"""Extraction on the seed 001 gear sample (Fig. 1), checked part by part.

Liaison: the structure Fig. 1 implies (the shaft touches every part; the
stack bearing 2 - gear 3 - bearing 4 - gear 5 on one side of the collar,
disc 7 - nut 8 on a step beyond it, disc 6 - nut 9 on the other). Insertion directions: Table 2 rows
1, 3 and 7 (the rows whose direction strings are complete and consistent),
seed numbering 3 = +y, 4 = -y: parts slide along the shaft axis.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from asmplan.extraction import extract
from asmplan.geometry import load_assembly
from asmplan.model import AXES

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "gear9" / "gear9.usda"
SEED_DIR = {"3": "+y", "4": "-y"}
# gear 5 and disc 7 are 1 mm apart (disc 7 sits on a d 18 step; samples/gear9/README.md)
EXPECTED_LIAISON = {(1, k) for k in range(2, 10)} | {(2, 3), (3, 4), (4, 5), (7, 8), (6, 9)}
TABLE2 = {  # row: (sequence, directions of parts 2..9 in sequence order)
    1: ("1-2-3-4-5-6-7-9-8", "4-4-4-4-3-4-3-4"),
    3: ("1-2-3-4-6-5-9-7-8", "4-4-4-3-4-3-4-4"),
    7: ("1-2-3-4-5-6-9-7-8", "4-4-4-4-3-3-4-4"),
}


@pytest.fixture(scope="module")
def model():
    return extract(load_assembly(SAMPLE))


def number(model, k: int) -> int:
    return int(model.parts[k].attributes["number"])


def test_liaison_is_fig1_structure(model):
    got = {tuple(sorted((number(model, i), number(model, j)))) for i, j in np.argwhere(np.triu(model.liaison))}
    assert got == EXPECTED_LIAISON


def test_contacts_on_the_shaft_are_bores_and_faces_between_neighbours(model):
    shaft = model.index("shaft_1")
    for c in model.contacts:
        normals = np.asarray(c.normals)
        radial = np.abs(normals[:, 1]) < 1e-6
        axial = np.isclose(np.abs(normals[:, 1]), 1.0)
        assert (radial | axial).all() and c.area_m2 > 0
        other = model.names[c.i if c.j == shaft else c.j]
        if shaft not in (c.i, c.j):
            # neighbours along the shaft press face to face: normals along y only
            assert axial.all(), (model.names[c.i], model.names[c.j])
        elif other in ("bearing_2", "disc_6"):
            assert radial.any() and axial.any(), other  # on the journal and against the collar
        elif other in ("gear_3", "bearing_4", "gear_5"):
            assert radial.all(), other  # bored onto the shaft only
        else:
            assert radial.any(), other


@pytest.mark.parametrize("row", sorted(TABLE2))
def test_table2_insertion_directions(model, row):
    seq, dirs = TABLE2[row]
    order = [int(x) for x in seq.split("-")]
    by_number = {number(model, k): k for k in range(model.n)}
    placed = [by_number[order[0]]]
    for num, code in zip(order[1:], dirs.split("-"), strict=True):
        k = by_number[num]
        feasible = []
        for a in AXES:
            # inserting along a needs no placed part blocking k along -a
            back = model.direction_index("+" + a[1] if a[0] == "-" else "-" + a[1])
            if not model.blocks[back, k, placed].any():
                feasible.append(a)
        assert feasible == [SEED_DIR[code]], (row, num, feasible)
        placed.append(k)


def test_support_and_fastening(model):
    ix = model.index
    s = model.support
    # nuts are fasteners: special links with what they clamp and sit on
    for nut, others in (("nut_8", ("shaft_1", "disc_7")), ("nut_9", ("shaft_1", "disc_6"))):
        for o in others:
            assert s[ix(nut), ix(o)] == 2 and s[ix(o), ix(nut)] == 2
    # bored parts hang on the horizontal shaft (it supports them), stably
    for p in ("bearing_2", "gear_3", "bearing_4", "gear_5", "disc_6", "disc_7"):
        assert s[ix(p), ix("shaft_1")] == 1 and model.stability[ix(p), ix("shaft_1")] == 2
    # face-to-face neighbours along y do not hold each other up
    assert s[ix("gear_3"), ix("bearing_2")] == 0 and model.stability[ix("gear_3"), ix("bearing_2")] == 0


def test_nut_tool_volumes_point_away_along_the_shaft(model):
    vols = model.extra["tool_volumes"]
    assert sorted(vols) == ["nut_8", "nut_9"]
    assert np.allclose(vols["nut_8"]["direction"], [0, 1, 0], atol=1e-6)
    assert np.allclose(vols["nut_9"]["direction"], [0, -1, 0], atol=1e-6)
    assert model.tool_access == []  # nothing sits beyond the nuts
