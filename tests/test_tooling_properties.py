"""Invariants of the selection, checked against an independent oracle (hypothesis).

The oracle restates the shipped rules for screws and hex fasteners in plain Python
over the shipped catalogue; the engine, reading the same rules from TOML, must agree
entry by entry. Adding a tool to the shop never takes a choice away.
"""

from __future__ import annotations

import dataclasses

from asmplan.model import Model, PartInfo
from asmplan.tooling import Tool, load_catalogue, load_rules, select_tools
from hypothesis import given, settings
from hypothesis import strategies as st

CAT = load_catalogue()
RULES = load_rules()
HEADS = ["slotted", "phillips", "hexagonal_slot", "hex", "torx"]
SIZES = sorted({t.size_1 for t in CAT.tools if t.size_1 is not None} | {0.7, 2.0, 9.0})
SIZES_2 = sorted({t.size_2 for t in CAT.tools if t.size_2 is not None} | {0.45})


def _torque_ok(t: Tool, torque: float | None) -> bool:
    return torque is None or t.max_torque == 0 or t.min_torque - 0.01 <= torque <= t.max_torque + 0.01


def oracle(ftype: str, head: str, h1: float, h2: float, torque: float | None, method: str) -> set[str]:
    """Catalogue entries the shipped rules should accept, written out by hand."""
    out = set()
    for t in CAT.tools:
        if t.assembly_type != method or not _torque_ok(t, torque):
            continue
        eq1 = t.size_1 is not None and abs(t.size_1 - h1) <= 0.01
        hex_types = ("bolt", "nut", "standoff", "screw")
        if head == "slotted" and ftype in ("screw", "bolt") and t.type == "slotted_screw_driver":
            ok = eq1 and t.size_2 is not None and abs(t.size_2 - h2) <= 0.01
        elif head == "phillips" and ftype in ("screw", "bolt") and t.type == "phillips_screw_driver":
            ok = eq1
        elif head == "hexagonal_slot" and ftype != "standoff" and t.type == "allen_key":
            ok = eq1
        elif head == "hex" and ftype in hex_types and t.type == "open_end_wrench":
            ok = eq1
        elif head == "hex" and ftype in ("bolt", "nut", "screw") and t.type == "nut_runner":
            ok = eq1
        elif head == "hex" and ftype in hex_types and t.type == "adjustable_wrench":
            ok = (t.size_2 or 0) - 0.01 <= h1 <= t.size_1 + 0.01
        else:
            ok = False
        if ok:
            out.add(t.name)
    return out


fasteners = st.tuples(
    st.sampled_from(["screw", "set_screw", "bolt", "standoff"]),
    st.sampled_from(HEADS),
    st.sampled_from(SIZES),
    st.sampled_from(SIZES_2),
    st.one_of(st.none(), st.floats(0.0, 200.0)),
    st.sampled_from(["manual", "robotic"]),
)


def _model(ftype, head, h1, h2, torque, method) -> Model:
    attrs = {"type": ftype, "head_type": head, "head_size_1": h1, "head_size_2": h2, "assembly_method": method}
    if torque is not None:
        attrs["torque_required"] = torque
    return Model(parts=[PartInfo("f", kind="fastener", attributes=attrs)])


@settings(max_examples=50, deadline=None)
@given(fasteners)
def test_engine_agrees_with_the_oracle(case):
    sel = select_tools(_model(*case), CAT, RULES)
    ps = sel.part("f")
    got = {name for names in ps.entries.values() for name in names}
    assert got == oracle(*case)
    # families are the catalogue types of the entries; nothing fits <=> a no_tool finding
    assert {c.name for c in ps.choices} == {t.type for t in CAT.tools if t.name in got}
    assert (not got) == any(f.code == "no_tool" for f in sel.findings)


@settings(max_examples=25, deadline=None)
@given(fasteners, st.sampled_from(sorted({t.type for t in CAT.tools})), st.sampled_from(SIZES),
       st.floats(0.0, 50.0))
def test_adding_a_tool_never_removes_a_choice(case, ttype, size, max_torque):
    before = select_tools(_model(*case), CAT, RULES).part("f")
    extra = Tool(number=999, name="extra_tool", type=ttype, size_1=size, size_2=size, max_torque=max_torque)
    bigger = dataclasses.replace(CAT, tools=[*CAT.tools, extra])
    after = select_tools(_model(*case), bigger, RULES).part("f")
    for fam, names in before.entries.items():
        assert set(names) <= set(after.entries.get(fam, []))


def test_oracle_is_not_vacuous():
    assert oracle("screw", "slotted", 0.6, 0.4, 0.2, "manual") == {"slotted_screw_driver1", "powered_slotted_screw_driver1"}
    assert oracle("screw", "slotted", 0.6, 0.4, 0.4, "manual") == {"slotted_screw_driver1"}
    assert oracle("nut", "hex", 10.0, 0.4, 5.0, "robotic") == {"robotic_nut_runner10"}
