"""Open (non-watertight) parts: repaired where possible, else a shell or a hull, never silent.

The peg-in-a-blind-hole matrices (test_extraction_blocking.PEG) must survive
every way its peg is broken, and the model must say how the peg was judged.
"""

from __future__ import annotations

from pathlib import Path

import blocking_cases as bc
import numpy as np
import pytest
from asmplan.extraction.blocking import compute_blocking
from asmplan.extraction.prepare import prepare_part, prepare_parts
from asmplan.extraction.tolerances import Tolerances
from asmplan.geometry.assembly import Assembly, Part
from asmplan.model import AXES, axis_directions

PEG = np.array(
    [
        [[0, 1], [1, 0]],  # +x   order: block, peg
        [[0, 1], [1, 0]],  # -x
        [[0, 1], [1, 0]],  # +y
        [[0, 1], [1, 0]],  # -y
        [[0, 1], [0, 0]],  # +z
        [[0, 0], [1, 0]],  # -z
    ],
    dtype=bool,
)


def _peg_with(peg: Part) -> Assembly:
    asm = bc.peg_in_blind_hole()
    return Assembly([asm.parts[0], peg], name="broken_peg")


def _top_cap_removed() -> Part:
    peg = bc.peg_in_blind_hole().parts[1]
    tri = peg.vertices[peg.faces]
    top = np.all(np.isclose(tri[:, :, 2], 30e-3), axis=1)
    assert top.sum() >= 3
    return Part("peg", peg.vertices, peg.faces[~top])


def _judge(asm: Assembly, tol: Tolerances, method: str = "raycast"):
    parts = prepare_parts(asm, tol)
    return parts, compute_blocking(parts, axis_directions(), tol, method=method)


def test_missing_cap_is_filled_and_recorded() -> None:
    parts, r = _judge(_peg_with(_top_cap_removed()), Tolerances())
    peg = parts[1]
    assert peg.watertight and peg.approximation == "repaired"
    assert any("filled 1 hole" in s for s in peg.repairs)
    # the filled cap restores the cylinder's volume exactly (a fan over a flat loop)
    whole = prepare_parts(bc.peg_in_blind_hole(), Tolerances())[1]
    assert peg.volume_m3 == pytest.approx(whole.volume_m3, rel=1e-9)
    assert np.array_equal(r.blocks, PEG)
    assert any(n.startswith("peg: judged after repair") for n in r.notes)


@pytest.mark.parametrize("method", ["raycast", "sweep"])
def test_unfillable_hole_judged_as_shell(method: str) -> None:
    tol = Tolerances(hole_fill_max_edges=4)  # the 24-edge cap loop is now too big to fill
    parts, r = _judge(_peg_with(_top_cap_removed()), tol, method)
    assert parts[1].approximation == "shell" and not parts[1].watertight
    assert np.array_equal(r.blocks, PEG), [
        AXES[a] for a in range(6) if not np.array_equal(r.blocks[a], PEG[a])
    ]
    assert any(n.startswith("peg: judged as shell") for n in r.notes)


def test_unfillable_hole_judged_by_hull_when_asked() -> None:
    tol = Tolerances(hole_fill_max_edges=4, open_part_fallback="convex_hull")
    parts, r = _judge(_peg_with(_top_cap_removed()), tol)
    assert parts[1].approximation == "convex_hull" and parts[1].watertight
    assert np.array_equal(r.blocks, PEG)
    with pytest.raises(ValueError, match="shell"):
        prepare_parts(bc.peg_in_blind_hole(), Tolerances(open_part_fallback="guess"))


def test_split_seams_are_merged() -> None:
    # every face with its own vertex copies, offset by rounding noise (1e-10 m)
    peg = bc.peg_in_blind_hole().parts[1]
    rng = np.random.default_rng(0)
    soup = peg.vertices[peg.faces.ravel()] + rng.normal(scale=1e-10, size=(peg.faces.size, 3))
    part = Part("peg", soup, np.arange(len(soup)).reshape(-1, 3))
    prep = prepare_part(part, 1, Tolerances())
    assert prep.watertight and prep.approximation == "repaired"
    assert len(prep.mesh.vertices) == len(np.unique(peg.vertices, axis=0))
    _, r = _judge(_peg_with(part), Tolerances())
    assert np.array_equal(r.blocks, PEG)


def test_inside_out_part_is_reoriented() -> None:
    peg = bc.peg_in_blind_hole().parts[1]
    part = Part("peg", peg.vertices, peg.faces[:, ::-1])
    prep = prepare_part(part, 1, Tolerances())
    assert prep.approximation == "repaired" and prep.volume_m3 > 0
    assert "re-oriented faces outward" in prep.repairs
    _, r = _judge(_peg_with(part), Tolerances())
    assert np.array_equal(r.blocks, PEG)


def test_t_junction_is_closed_by_splitting() -> None:
    # a box whose top face is split at a vertex on its diagonal, but not its
    # neighbour: the CAD T-junction that leaves a zero-area "hole"
    box = bc.box((0, 0, 0), (10, 10, 10))
    v = np.asarray(box.vertices)
    f = [[int(x) for x in t] for t in box.faces]
    top = [k for k, t in enumerate(f) if np.allclose(v[t][:, 2], 10.0)]
    assert len(top) == 2
    t = f[top[0]]
    a, b = (x for x in t if x in f[top[1]])
    if t[(t.index(a) + 1) % 3] != b:
        a, b = b, a  # so that the face runs a -> b
    c = next(x for x in t if x not in (a, b))
    mid = len(v)
    faces = [u for k, u in enumerate(f) if k != top[0]] + [[a, mid, c], [mid, b, c]]
    part = Part("box", np.vstack([v, (v[a] + v[b]) / 2]), np.array(faces))
    assert not part.to_trimesh().is_watertight
    prep = prepare_part(part, 0, Tolerances())
    assert prep.watertight and prep.approximation == "repaired"
    assert prep.volume_m3 == pytest.approx(1000.0, rel=1e-9)


def test_part_without_faces_is_an_error() -> None:
    with pytest.raises(ValueError, match="no non-degenerate faces"):
        prepare_part(Part("flat", np.zeros((3, 3)), np.array([[0, 1, 2]])), 0, Tolerances())


def _gears() -> Assembly:
    import trimesh

    root = Path(__file__).resolve().parents[2] / "shared" / "realdata" / "industreal_gears"
    if not root.exists():
        pytest.skip(f"shared real data not found at {root}")
    parts = []
    for name in ("gear_base", "gear_large", "gear_medium", "gear_small"):
        m = trimesh.load(root / f"{name}.obj", force="mesh", process=False)
        parts.append(Part(name, np.asarray(m.vertices), np.asarray(m.faces)))
    return Assembly(parts, name="industreal_gears")


def test_industreal_gears_close_and_slide_off_their_shafts() -> None:
    # real CAD OBJ: split seams, sub-micron near-duplicates and a T-junction in the
    # medium gear; every part closes, and each gear leaves its shaft upwards
    asm = _gears()
    parts, r = _judge(asm, Tolerances())
    assert [p.watertight for p in parts] == [True] * 4
    assert [p.approximation for p in parts] == [None, "repaired", "repaired", "repaired"]
    assert any("filled 1 hole" in s for s in parts[2].repairs)
    up, down = AXES.index("+z"), AXES.index("-z")
    for g in (1, 2, 3):
        assert not r.blocks[up, g].any(), asm.names[g]  # free to lift off
        assert r.blocks[down, g].tolist() == [True, False, False, False]  # only the base is below
    assert r.blocks[up, 0].tolist() == [False, True, True, True]
    # large and medium gears mesh: their teeth block each other across the mesh line
    x = AXES.index("+x")
    assert r.blocks[x, 1, 2] and r.blocks[AXES.index("-x"), 2, 1]
    # the small and large gears do not touch: nothing between them along y
    assert not r.blocks[AXES.index("+y"), 1, 3] and not r.blocks[AXES.index("+y"), 3, 1]
