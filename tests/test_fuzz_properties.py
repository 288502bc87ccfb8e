"""Hypothesis-generated model, plan and sidecar files (issue 17): whatever a field holds, reading
the file either works or raises the one-line input error naming the file; nothing else escapes
(no KeyError, IndexError, OverflowError, RecursionError), and what is accepted is sane."""

from __future__ import annotations

import json
import math

import viz_boxes as vb
from asmplan.errors import InputError
from asmplan.geometry.sidecar import read_sidecar
from asmplan.model import Model
from asmplan.plan import Plan
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=5), inner, max_size=4)),
                      max_leaves=12)


def _paths(doc, prefix=()):
    """Every (path, value) in a JSON document."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for k, v in enumerate(doc):
            yield from _paths(v, (*prefix, k))


def _replace(doc, path, value):
    doc = json.loads(json.dumps(doc))
    if not path:
        return value
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


MODEL = json.loads(json.dumps(vb.model().to_dict()))
MODEL_PATHS = [p for p in _paths(MODEL) if p[:1] != ("schema",)]
PLAN = json.loads(json.dumps(vb.plan().to_dict()))
PLAN_PATHS = [p for p in _paths(PLAN) if p[:1] != ("schema",)]


@SETTINGS
@given(path=st.sampled_from(MODEL_PATHS), value=values)
def test_model_file_with_any_field_replaced(tmp_path, path, value):
    f = tmp_path / "model.json"
    f.write_text(json.dumps(_replace(MODEL, path, value)))
    try:
        m = Model.load(f)
    except InputError as err:
        assert str(err).startswith(f"{f}: ")
        return
    # accepted: every part index is in range, every mass finite and positive
    for p in m.parts:
        assert p.mass_kg is None or (math.isfinite(p.mass_kg) and p.mass_kg > 0)
        assert p.kind in ("functional", "fastener", "subassembly")
    for t in m.tool_access:
        assert all(0 <= x < m.n for x in (t.fastener, t.joined, t.obstructs))
    m.save(tmp_path / "again.json")  # and it writes back (no NaN reaching the JSON writer)


@SETTINGS
@given(path=st.sampled_from(PLAN_PATHS), value=values)
# found by this test: a plan whose objective held {"": Infinity} (Python's JSON reader takes
# it) was read, then could not be written back ("Out of range float values")
@example(path=("objective",), value={"": math.inf})
def test_plan_file_with_any_field_replaced(tmp_path, path, value):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(_replace(PLAN, path, value)))
    try:
        p = Plan.load(f)
    except InputError as err:
        assert str(err).startswith(f"{f}: ")
        return
    assert len(set(p.sequence)) == len(p.sequence)
    assert all(math.isfinite(s.time_s) and s.time_s >= 0 for s in p.steps)
    p.save(tmp_path / "again.json")


toml_keys = st.sampled_from(["name", "units", "meters_per_unit", "up", "base_part", "kind", "material", "mass_kg",
                             "fastened_to", "number", "moves_relative_to", "fastener", "other"])
toml_scalars = st.one_of(st.booleans(), st.integers(-(2**63), 2**63 - 1), st.floats(allow_nan=True),
                         st.text(alphabet="abcxyz+-_ 0123456789.", max_size=8))
toml_values = st.one_of(toml_scalars, st.lists(toml_scalars, max_size=3),
                        st.dictionaries(st.sampled_from(["type", "size"]), toml_scalars, max_size=2))


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"


@SETTINGS
@given(assembly=st.dictionaries(toml_keys, toml_values, max_size=4),
       part=st.dictionaries(toml_keys, toml_values, max_size=4))
def test_sidecar_with_any_values(tmp_path, assembly, part):
    f = tmp_path / "assembly.toml"
    text = "[assembly]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in assembly.items())
    text += "[parts.p]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in part.items())
    f.write_text(text)
    try:
        sc = read_sidecar(f)
    except InputError as err:
        assert str(err).startswith(f"{f}: ")
        return
    assert sc.meters_per_unit is None or (math.isfinite(sc.meters_per_unit) and sc.meters_per_unit > 0)
    spec = sc.parts["p"]
    assert spec.kind in (None, "functional", "fastener")
    assert spec.mass_kg is None or (math.isfinite(spec.mass_kg) and spec.mass_kg > 0)
