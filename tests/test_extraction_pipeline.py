"""extract(assembly, options, progress) -> Model on hand-built assemblies.

The bolted joint gives every matrix at once: liaison, support (fastened = 2),
stability, tool access, and the blocking of the head-side cover; the model
round-trips through its JSON file.
"""

from __future__ import annotations

import numpy as np
import pytest
from asmplan.errors import InputError
from asmplan.extraction import ExtractOptions, extract
from asmplan.model import Model
from extraction_shapes import MM, block_on_plate, bolted_joint, box, matrix, names, to_assembly


@pytest.fixture(scope="module")
def joint():
    cfg = bolted_joint()
    asm = to_assembly(cfg, "joint")
    asm.base_part = "plate_lower"
    seen = []
    model = extract(asm, ExtractOptions(contact_tol_mm=0.02), progress=lambda s, f: seen.append((s, f)))
    return cfg, model, seen


def test_joint_matrices(joint):
    cfg, m, _ = joint
    n = names(cfg)
    assert m.names == n and m.base_part == "plate_lower"
    contacts = [("plate_lower", "plate_upper"), ("plate_lower", "bolt"), ("plate_lower", "nut"),
                ("plate_upper", "washer"), ("plate_upper", "bolt"), ("washer", "bolt"), ("bolt", "nut")]
    assert np.array_equal(m.liaison, matrix(n, contacts, symmetric=True, dtype=bool))
    fastened = [p for p in contacts if p != ("plate_lower", "plate_upper")]
    sup = matrix(n, fastened, value=2, symmetric=True)
    sup[n.index("plate_upper"), n.index("plate_lower")] = 1
    assert np.array_equal(m.support, sup)
    trip = sorted((n[t.fastener], n[t.joined], n[t.obstructs]) for t in m.tool_access)
    assert trip == sorted([("bolt", j, "cover") for j in ("nut", "plate_lower", "plate_upper", "washer")]
                          + [("nut", j, "floor") for j in ("bolt", "plate_lower")])
    # the bolt leaves upwards only, and the cover is then in the way
    up, down = m.direction_index("+z"), m.direction_index("-z")
    assert m.blocks[up, n.index("bolt"), n.index("cover")]
    assert m.blocks[down, n.index("bolt"), n.index("plate_upper")]  # the head sits on it
    assert not m.blocks[up, n.index("bolt"), n.index("plate_lower")]  # the shank slides out


def test_joint_parts_and_provenance(joint):
    cfg, m, _ = joint
    bolt = m.parts[m.index("bolt")]
    assert bolt.kind == "fastener" and bolt.attributes["fastener"]["type"] == "bolt"
    gon = 16 * np.sin(np.pi / 16)  # area of the 32-gon of unit radius
    assert bolt.volume_m3 == pytest.approx(gon * (25 * 47 + 64 * 7) * MM**3, rel=1e-6)  # shank + head
    assert bolt.bounds_m[1][2] == pytest.approx(29 * MM)
    p = m.provenance
    assert p["contact_tol_m"] == pytest.approx(0.02 * MM)
    assert set(p["timings_s"]) == {"prepare", "contacts", "overlaps", "blocking", "support", "tools"}
    assert {"numpy", "trimesh", "python-fcl"} <= set(p["software"])
    assert p["methods"]["blocking"] == "raycast"
    assert p["tolerances"]["contact_m"] == pytest.approx(0.02 * MM)


def test_progress_is_monotone_and_finishes(joint):
    _, _, seen = joint
    fractions = [f for _, f in seen]
    assert fractions == sorted(fractions) and fractions[-1] == pytest.approx(1.0)
    assert [s for s, _ in seen][-1] == "tools" or {"prepare", "contacts", "blocking"} <= {s for s, _ in seen}


def test_model_file_round_trip(joint, tmp_path):
    _, m, _ = joint
    path = tmp_path / "joint.model.json"
    m.save(path)
    back = Model.load(path)
    for field in ("liaison", "blocks", "support", "stability"):
        assert np.array_equal(getattr(back, field), getattr(m, field)), field
    assert [t.to_list() for t in back.tool_access] == [t.to_list() for t in m.tool_access]
    assert len(back.contacts) == len(m.contacts)
    assert back.contacts[0].area_m2 == pytest.approx(m.contacts[0].area_m2)
    assert back.extra["tool_volumes"].keys() == m.extra["tool_volumes"].keys()


def test_bad_options_name_the_choices():
    asm = to_assembly(block_on_plate())
    with pytest.raises(InputError, match="strict, lenient"):
        extract(asm, ExtractOptions(overlap_policy="loose"))
    with pytest.raises(InputError, match="axes, auto"):
        extract(asm, ExtractOptions(directions="all"))


def test_heavy_overlap_is_reported_and_lenient_ignores_its_blocking():
    # a peg modelled 40 % into its block (a press fit modelled solid)
    cfg = [("block", box((0, 0, 0), (20, 20, 20)), "functional", {}),
           ("peg", box((5, 5, 12), (15, 15, 32)), "functional", {})]
    asm = to_assembly(cfg)
    strict = extract(asm, ExtractOptions(overlap_policy="strict"))
    lenient = extract(asm, ExtractOptions(overlap_policy="lenient"))
    assert len(strict.overlaps) == 1 and strict.overlaps[0].fraction == pytest.approx(0.4, rel=0.02)
    assert strict.extra["ignored_pairs"] == [[0, 1]] == lenient.extra["ignored_pairs"]
    assert any("overlap" in f.message for f in strict.findings)
    assert strict.blocks[:, 1, 0].any() and not lenient.blocks[:, 1, 0].any()
    # strict: the peg still comes out upwards, judged on its free material
    assert not strict.blocks[strict.direction_index("+z"), 1, 0]
    assert strict.liaison[0, 1] and strict.contacts[0].distance_m < 0


def test_strict_interlock_that_lenient_frees_is_a_finding():
    from types import SimpleNamespace

    from asmplan.extraction.pipeline import _interlock_findings, interlocked_pairs

    strict = np.zeros((6, 3, 3), dtype=bool)
    strict[:, 0, 1] = strict[:, 1, 0] = True  # screw and hole: nothing separates them
    strict[:, 1, 2] = strict[:, 2, 1] = True  # a genuinely captive pair (no overlap)
    assert interlocked_pairs(strict) == [(0, 1), (1, 2)]
    res = SimpleNamespace(strict_blocks=strict, ignored_pairs=[(0, 1)])
    found = _interlock_findings(["screw", "block", "cage"], res, "strict")
    assert [(f.code, f.parts) for f in found] == [
        ("strict_interlock", ("screw", "block")),
        ("interlock", ("block", "cage")),
    ]
    assert "--overlap-policy lenient frees them" in found[0].message
    found = _interlock_findings(["screw", "block", "cage"], res, "lenient")
    assert "the lenient policy in use frees them" in found[0].message


def test_sidecar_task_times_become_the_models_task_times():
    """Per-part ``task_time_s`` (seed 003 Table 2 in the gearbox sidecar) reaches ``model.task_times_s``."""
    config = block_on_plate()
    config[1][3]["task_time_s"] = 4.5
    m = extract(to_assembly(config))
    assert m.task_times_s == {"block": 4.5}

    config[1][3]["task_time_s"] = "soon"
    with pytest.raises(InputError, match="block: task_time_s must be a number of seconds >= 0, not 'soon'"):
        extract(to_assembly(config))
