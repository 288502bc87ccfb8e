"""Blocking on the shared real CAD assemblies (used as exported, not cleaned)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from asmplan.extraction.blocking import compute_blocking
from asmplan.extraction.prepare import prepare_parts
from asmplan.extraction.tolerances import Tolerances
from asmplan.model import AXES, axis_directions


@lru_cache(maxsize=1)
def _as1(path: str):
    from asmplan.geometry import load_assembly

    asm = load_assembly(path)
    parts = prepare_parts(asm, Tolerances())
    return asm, parts, compute_blocking(parts, axis_directions(), Tolerances())


def test_as1_bolts_and_nuts(realdata_dir) -> None:
    # AS1: six bolts down through an L-bracket and the plate, nuts underneath,
    # a rod with two nuts across the top. Bolts overlap their holes by
    # 0.1-0.4 mm^3 of tessellation: that must not lock them.
    asm, parts, r = _as1(str(realdata_dir / "as1" / "as1-oc-214.stp"))
    names = asm.names
    assert all(p.watertight for p in parts)
    up, down = AXES.index("+z"), AXES.index("-z")
    bolts = [k for k, n in enumerate(names) if n.startswith("bolt")]
    nuts = [k for k, n in enumerate(names) if n.startswith("nut")]
    assert len(bolts) == 6
    centre = {k: parts[k].bounds.mean(axis=0)[:2] for k in range(len(parts))}
    rod = names.index("rod")
    for b in bolts:
        nut = min(nuts, key=lambda k: float(np.linalg.norm(centre[k] - centre[b])))
        blockers_up = {names[j] for j in np.nonzero(r.blocks[up, b])[0]}
        blockers_down = {names[j] for j in np.nonzero(r.blocks[down, b])[0]}
        # a bolt leaves upwards, head first: only the rod passing over some heads is in the way
        assert blockers_up <= {"rod"}, (names[b], blockers_up)
        # it cannot go down: its nut, the plate and its bracket are under the head
        assert names[nut] in blockers_down and "plate" in blockers_down, (names[b], blockers_down)
        assert any(n.startswith("l-bracket") for n in blockers_down)
        # its nut comes off downwards, freely
        assert not r.blocks[down, nut].any(), names[nut]
        # sideways the bolt is held by what it passes through
        for a in range(4):
            assert r.blocks[a, b, nut] and r.blocks[a, b, names.index("plate")]
    # the rod slides out of its brackets and (unthreaded) nuts along its own axis,
    # and is held across it by both brackets and both nuts
    assert not r.blocks[AXES.index("+x"), rod].any() and not r.blocks[AXES.index("-x"), rod].any()
    held = {"l-bracket", "l-bracket_2", "nut", "nut_2"}
    for a in range(2, 6):
        got = {names[j] for j in np.nonzero(r.blocks[a, rod])[0]}
        # along z, globally, also whatever lies under (plate, bolt heads) or over it
        assert got == held if a < 4 else got >= held, (AXES[a], got)
    assert "plate" in {names[j] for j in np.nonzero(r.blocks[down, rod])[0]}
    # tessellation overlaps are found but far below the lenient threshold
    assert all(f < 0.01 for f in r.overlap_fraction.values())
    assert r.ignored_pairs == []
