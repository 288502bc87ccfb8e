"""The catalogue and rules files: defaults load, users can extend them, and a malformed
file is a CatalogueError naming the file and the line (one-line CLI error, non-zero exit)."""

from __future__ import annotations

import pytest
from asmplan.cli.main import main
from asmplan.errors import CatalogueError
from asmplan.model import Model, PartInfo
from asmplan.tooling import (
    default_catalogue_path,
    default_rules_path,
    load_catalogue,
    load_rules,
    select_tools,
)
from hypothesis import given, settings
from hypothesis import strategies as st

TOOL = '''[[tool]]
number = 1
name = "t1"
type = "slotted_screw_driver"
assembly_type = "manual"
actuation_type = "manual"
size_1 = 0.6
size_2 = 0.4
'''


def test_default_catalogue_has_the_seed_examples():
    cat = load_catalogue()
    by_number = {t.number: t for t in cat.tools}
    # seed 000 Fig. 3
    assert (by_number[1].type, by_number[1].size_1, by_number[1].size_2) == ("slotted_screw_driver", 0.6, 0.4)
    assert (by_number[16].type, by_number[16].size_1) == ("allen_key", 1.5)
    assert (by_number[41].type, by_number[41].size_1) == ("open_end_wrench", 6)
    assert (by_number[66].type, by_number[66].size_1) == ("adjustable_wrench", 13)
    t81 = by_number[81]
    assert (t81.assembly_type, t81.actuation_type, t81.min_torque, t81.max_torque) == ("manual", "automatic", 0.05, 0.3)
    types = {t.type for t in cat.tools}
    assert {"slotted_screw_driver", "phillips_screw_driver", "allen_key", "open_end_wrench",
            "adjustable_wrench", "hammer", "press", "glue_gun"} <= types
    grippers = {g.name: g for g in cat.grippers}
    assert set(grippers) == {"2_finger_adaptive_gripper", "2_finger_parallel_gripper", "3_finger_adaptive_gripper"}
    assert (grippers["3_finger_adaptive_gripper"].fingers, grippers["2_finger_parallel_gripper"].adaptability) == (3, "parallel")


def test_default_rules_load():
    r = load_rules()
    assert r.path == default_rules_path() and default_catalogue_path().name == "catalogue.toml"
    assert {c.name for c in r.tool_checks} == {"torque_in_range", "assembly_method"}
    assert "tool_selection_1" in {t.name for t in r.time_rules}
    assert r.densities["aluminium"] == 2700


def test_user_extends_catalogue_and_rules(tmp_path):
    cat = tmp_path / "cat.toml"
    cat.write_text(default_catalogue_path().read_text() + '''
[[tool]]
number = 200
name = "torx_t20"
type = "torx_screw_driver"
assembly_type = "manual"
actuation_type = "manual"
size_1 = 20
max_torque = 6
''')
    rules = tmp_path / "rules.toml"
    rules.write_text(default_rules_path().read_text() + '''
[[tool_rule]]
name = "torx_screw"
when = { type = "screw", head_type = "torx" }
tool_type = "torx_screw_driver"
match = [{ part = "head_size_1", op = "==", tool = "size_1" }]
''')
    part = PartInfo("s", kind="fastener", attributes={"type": "screw", "head_type": "Torx", "head_size_1": 20})
    sel = select_tools(Model(parts=[part]), cat, rules)
    assert sel.part("s").names == ["torx_screw_driver"]
    assert sel.part("s").choices[0].rule == "torx_screw"


def _catalogue_error(tmp_path, text, loader=load_catalogue) -> CatalogueError:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(CatalogueError) as info:
        loader(path)
    assert str(path) in str(info.value)
    return info.value


@pytest.mark.parametrize(
    ("text", "line", "problem"),
    [
        (TOOL + "max_torque = = 3\n", 9, "invalid TOML"),
        (TOOL + "max_torqe = 3\n", 9, "unknown field 'max_torqe'"),
        (TOOL + TOOL.replace('name = "t1"', 'name = "t2"').replace("size_1 = 0.6", 'size_1 = "big"'), 15,
         "field 'size_1' must be int or float"),
        (TOOL.replace('"manual"\nactuation', '"by hand"\nactuation'), 5, "assembly_type must be one of manual, robotic"),
        (TOOL + TOOL, 11, "name 't1' is used twice"),
        (TOOL + TOOL.replace('"t1"', '"t2"'), 10, "number 1 is used twice"),
        (TOOL.replace('number = 1\n', ''), 1, "missing required field 'number'"),
        ('[[gripper]]\nname = "g"\nshape_handling = []\nmax_opening = 10\ngripping_force = 5\n', 3,
         "shape_handling must be a non-empty list"),
        ('tool = 3\n', 1, "'tool' must be written as [[tool]] tables"),
    ],
)
def test_malformed_catalogue_names_file_and_line(tmp_path, text, line, problem):
    err = _catalogue_error(tmp_path, text)
    assert err.line == line, str(err)
    assert f"bad.toml:{line}: " in str(err)
    assert problem in str(err)


RULE = '''[settings]
assembly_method = "manual"

[[tool_rule]]
name = "r1"
when = { type = "screw" }
tool_type = "slotted_screw_driver"
match = [{ part = "head_size_1", op = "==", tool = "size_1" }]
'''


@pytest.mark.parametrize(
    ("text", "line", "problem"),
    [
        (RULE.replace('op = "=="', 'op = "=~"'), 8, "unknown op '=~'"),
        (RULE.replace("when = { type", "when = { type = { about = 3 }, kind"), 6, "unknown operator 'about'"),
        (RULE.replace('tool_type = "slotted_screw_driver"\n', ''), 4, "missing required field 'tool_type'"),
        (RULE + '\n[[time_rule]]\nname = "t"\ntime_s = "slow"\n', 12, "field 'time_s' must be int or float"),
        (RULE + '\n[[time_rule]]\nname = "r1"\ntime_s = 1\n', 11, "rule name 'r1' is used twice"),
        (RULE.replace('[settings]', '[setings]'), 1, "unknown top-level entry 'setings'"),
        (RULE + '\n[densities]\nsteel = -1\n', 11, "steel must be a positive number"),
        (RULE + '[[tool_rule]\n', 9, "invalid TOML"),
    ],
)
def test_malformed_rules_names_file_and_line(tmp_path, text, line, problem):
    err = _catalogue_error(tmp_path, text, load_rules)
    assert err.line == line, str(err)
    assert problem in str(err)


def test_missing_file(tmp_path):
    with pytest.raises(CatalogueError, match="nope.toml: file not found"):
        load_catalogue(tmp_path / "nope.toml")


def test_cli_one_line_error_and_exit_code(tmp_path, samples_dir, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(TOOL + "max_torqe = 3\n")
    out = tmp_path / "model.json"
    with pytest.raises(SystemExit) as info:
        main(["tools", str(samples_dir / "motor_drive" / "parts.toml"), "--catalogue", str(bad), "-o", str(out)])
    assert info.value.code != 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"error: {bad}:9: [[tool]] #1: unknown field 'max_torqe'")
    assert not out.exists()  # no half-written output


_EDITS = st.lists(
    st.tuples(st.sampled_from(["delete", "swap", "char"]), st.integers(0, 10_000), st.sampled_from(
        ['"', "=", "[", "]", "-1", "true", "x", "{", ",", "[[tool]]", "0", '"hex"', "3.5", "[]"])),
    min_size=1, max_size=4)


def _mutate(text: str, edits) -> str:
    lines = text.splitlines()
    for kind, pos, token in edits:
        k = pos % len(lines)
        if kind == "delete":
            del lines[k]
        elif kind == "swap":
            j = (k + 1) % len(lines)
            lines[k], lines[j] = lines[j], lines[k]
        else:
            line = lines[k]
            c = pos % (len(line) + 1)
            lines[k] = line[:c] + token + line[c + 1:]
    return "\n".join(lines) + "\n"


@settings(max_examples=40, deadline=None)
@given(_EDITS, st.booleans())
def test_any_mangled_file_loads_or_fails_with_a_catalogue_error(tmp_path_factory, edits, is_catalogue):
    source = default_catalogue_path() if is_catalogue else default_rules_path()
    loader = load_catalogue if is_catalogue else load_rules
    path = tmp_path_factory.mktemp("fuzz") / "mangled.toml"
    path.write_text(_mutate(source.read_text(), edits))
    try:
        loader(path)
    except CatalogueError as err:
        assert str(err).startswith(str(path))
        assert "\n" not in str(err)
