"""The paper-model example in docs/model.md is a valid model file and means what the text says."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from asmplan.model import Model

DOC = Path(__file__).resolve().parents[1] / "docs" / "model.md"


def test_docs_example_loads_and_reads_as_described():
    text = DOC.read_text(encoding="utf-8")
    block = re.search(r"```json\n(.*?)```", text, re.S).group(1)
    m = Model.from_dict(json.loads(block), DOC)
    ix = m.index
    down = m.direction_index("-z")
    assert m.blocks[down, ix("cover"), ix("base")] and m.blocks[down, ix("screw"), ix("cover")]
    assert np.array_equal(m.blocks[m.direction_index("+z")], m.blocks[down].T)
    assert m.liaison[ix("screw"), ix("base")] and m.liaison[ix("base"), ix("screw")]
    assert m.precedence[ix("screw"), ix("cover")]  # the cover goes before the screw
    assert m.support[ix("cover"), ix("base")] == 1 and m.support[ix("screw"), ix("cover")] == 2
    assert m.parts[ix("screw")].kind == "fastener" and m.part_directions == {"cover": ["-z"], "screw": ["-z"]}


def test_every_model_field_is_documented():
    text = DOC.read_text(encoding="utf-8")
    from asmplan.model import PartInfo

    keys = Model(parts=[PartInfo("a")]).to_dict().keys()
    missing = [k for k in keys if f"`{k}`" not in text]
    assert not missing, missing
    part_keys = PartInfo("a").to_dict().keys()
    assert not [k for k in part_keys if f"`{k}`" not in text]
