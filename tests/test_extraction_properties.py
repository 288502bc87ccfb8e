"""Properties of blocking over random placements of boxes and cylinders (hypothesis).

Placements sit on a millimetre grid, so parts touch exactly (faces in contact
along and across each axis), overlap by whole millimetres, or keep clear:
the cases that break naive methods arise by themselves.
"""

from __future__ import annotations

import blocking_cases as bc
import numpy as np
from asmplan.extraction.blocking import compute_blocking
from asmplan.extraction.prepare import prepare_parts
from asmplan.extraction.tolerances import Tolerances
from asmplan.geometry.assembly import Assembly, Part
from asmplan.model import Direction, axis_directions
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

TOL = Tolerances()
SETTINGS = settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)


@st.composite
def solids(draw):
    """One box ``("box", lo, size)`` or cylinder ``("cyl", axis, r, centre, length)``, mm."""
    if draw(st.booleans()):
        lo = tuple(draw(st.integers(0, 8)) for _ in range(3))
        size = tuple(draw(st.integers(1, 5)) for _ in range(3))
        return ("box", lo, size)
    axis = draw(st.sampled_from("xyz"))
    c = tuple(draw(st.integers(0, 8)) for _ in range(3))
    return ("cyl", axis, draw(st.integers(1, 3)), c, draw(st.integers(1, 6)))


def build(specs) -> Assembly:
    meshes = {}
    for k, s in enumerate(specs):
        if s[0] == "box":
            lo = np.asarray(s[1], dtype=float)
            meshes[f"p{k}"] = bc.box(lo, lo + np.asarray(s[2], dtype=float))
        else:
            _, axis, r, c, length = s
            m = bc.cyl(r, -length / 2, length / 2, sections=16, axis=axis)
            m.apply_translation(np.asarray(c, dtype=float))
            meshes[f"p{k}"] = m
    return bc.assembly(meshes, "random")


def assemblies():
    return st.lists(solids(), min_size=2, max_size=4).map(build)


def _blocks(asm: Assembly, method: str = "raycast", dirs: list[Direction] | None = None):
    parts = prepare_parts(asm, TOL)
    return compute_blocking(parts, dirs or axis_directions(), TOL, method=method)


def _moved(asm: Assembly, transform: np.ndarray) -> Assembly:
    import trimesh

    return Assembly(
        [Part(p.name, trimesh.transform_points(p.vertices, transform), p.faces) for p in asm.parts],
        name=asm.name,
    )


@SETTINGS
@given(assemblies())
def test_methods_agree_and_opposites_transpose(asm: Assembly) -> None:
    a = _blocks(asm, "raycast")
    b = _blocks(asm, "sweep")
    for k in range(0, 6, 2):
        assert np.array_equal(a.blocks[k + 1], a.blocks[k].T)
        assert np.array_equal(b.blocks[k + 1], b.blocks[k].T)
    assert np.array_equal(a.strict_blocks, b.strict_blocks), (
        f"raycast {np.argwhere(a.strict_blocks).tolist()} vs sweep {np.argwhere(b.strict_blocks).tolist()}"
    )
    assert not a.blocks[:, np.arange(len(asm.parts)), np.arange(len(asm.parts))].any()


@SETTINGS
@given(
    assemblies(),
    st.tuples(*[st.floats(-500.0, 500.0, allow_nan=False) for _ in range(3)]),
)
def test_translation_changes_nothing(asm: Assembly, shift_mm) -> None:
    t = np.eye(4)
    t[:3, 3] = np.asarray(shift_mm) * 1e-3
    assert np.array_equal(_blocks(asm).blocks, _blocks(_moved(asm, t)).blocks)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(
    assemblies(),
    st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False) for _ in range(3)]).filter(
        lambda v: np.linalg.norm(v) > 0.1
    ),
    st.floats(0.1, 3.0),
)
def test_rotating_assembly_and_directions_together_changes_nothing(
    asm: Assembly, axis, angle
) -> None:
    # arbitrary (non-axis) directions: the rotated assembly judged along the
    # rotated axes gives the axis-aligned answer
    import trimesh

    rot = trimesh.transformations.rotation_matrix(angle, axis)
    dirs = [
        Direction(f"r{d.name}", tuple(rot[:3, :3] @ np.asarray(d.vector)))
        for d in axis_directions()
    ]
    assert np.array_equal(_blocks(asm).blocks, _blocks(_moved(asm, rot), dirs=dirs).blocks)
