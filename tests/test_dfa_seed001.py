"""Seed 001 (Bala Murali et al.) section 5, Tables 2-4, on the gear sample's extracted model.

The model comes from ``asmplan.extraction.extract`` on ``samples/gear9/gear9.usda``
(liaison and six-direction blocking from the meshes); materials and relative
motion from its sidecar, which encodes the paper's assumptions 1 (parts 2 and
3 one material) and 2 (part 2 does not move relative to part 3).

Where the paper's tables disagree with its own rule, the tests below say so
explicitly (``PAPER_ERRORS``): direction strings with seven entries for eight
insertions, Table 2 row 6's string and row 9's +y for parts 2 and 3 (repeated
in Table 3 row 6 and Table 4 row 9), Table 3 row 3's and several Table 4
strings, and Table 3 listing only the seven sequences that reach 6 levels.
"""

from __future__ import annotations

import re

import pytest
from asmplan.dfa import DfaOptions, fewest_levels, reduce_levels
from asmplan.planner import Problem
from dfa_gear9 import gear9_model, seq_indices

# Table 2: S.No -> (assembly sequence, direction string, direction changes), verbatim
TABLE2 = {
    1: ("1-2-3-4-5-6-7-9-8", "4-4-4-4-3-4-3-4", 4),
    2: ("1-2-3-4-6-5-7-9-8", "4-4-4-3-4-3-4", 4),
    3: ("1-2-3-4-6-5-9-7-8", "4-4-4-3-4-3-4-4", 4),
    4: ("1-2-3-4-5-6-7-8-9", "4-4-4-4-3-4-3", 3),
    5: ("1-2-3-4-5-7-6-8-9", "4-4-4-3-4-4-3", 3),
    6: ("1-2-3-4-6-5-7-8-9", "4-4-4-4-3-4-3-4", 3),
    7: ("1-2-3-4-5-6-9-7-8", "4-4-4-4-3-3-4-4", 2),
    8: ("1-2-3-4-5-7-6-9-8", "4-4-4-4-3-3-4", 2),
    9: ("1-2-3-6-4-5-7-8-9", "3-3-3-4-4-4-3", 2),
    10: ("1-2-3-4-5-7-8-6-9", "4-4-4-4-4-3-3", 1),
}
# Table 3 (case 1): S.No -> (grouped sequence, grouped directions incl. the base's, levels)
TABLE3 = {
    1: ("1-(2-3)-(4-5)-6-7-9-8", "4-(4-4)-(4-4)-3-4-3-4", 6),
    2: ("1-(2-3)-(4-5)-6-7-8-9", "4-(4-4)-(4-4)-3-4-4-3", 6),
    3: ("1-(2-3)-(4-5)-7-6-8-9", "4-(4-4)-(4-4)-3-4-3-4", 6),
    4: ("1-(2-3)-(4-5)-6-9-7-8", "4-(4-4)-(4-4)-3-3-4-4", 6),
    5: ("1-(2-3)-(4-5)-7-6-9-8", "4-(4-4)-(4-4)-4-3-3-4", 6),
    6: ("1-(2-3)-6-(4-5)-7-8-9", "3-(3-3)-3-(4-4)-4-4-3", 6),
    7: ("1-(2-3)-(4-5)-7-8-6-9", "4-(4-4)-(4-4)-4-4-3-3", 6),
}
# Table 4 (case 2)
TABLE4 = {
    1: ("1-(2-3)-4-5-6-7-9-8", "4-(4-4)-4-4-3-4-3-4", 7),
    2: ("1-(2-3)-4-6-5-7-9-8", "4-(4-4)-4-3-4-4-3-4", 7),
    3: ("1-(2-3)-4-6-5-9-7-8", "4-(4-4)-4-3-4-3-4-4", 7),
    4: ("1-(2-3)-4-5-6-7-8-9", "4-(4-4)-4-4-3-4-4-3", 7),
    5: ("1-(2-3)-4-5-7-6-8-9", "4-(4-4)-4-3-4-4-3", 7),
    6: ("1-(2-3)-4-6-5-7-8-9", "4-(4-4)-4-4-3-4-3-4", 7),
    7: ("1-(2-3)-4-5-6-9-7-8", "4-(4-4)-4-4-3-3-4-4", 7),
    8: ("1-(2-3)-4-5-7-6-9-8", "4-(4-4)-4-4-3-3-4", 7),
    9: ("1-(2-3)-6-4-5-7-8-9", "3-(3-3)-3-4-4-4-3", 7),
    10: ("1-(2-3)-4-5-7-8-6-9", "4-(4-4)-4-4-4-3-3", 7),
}
# Where the paper contradicts its own rule or its other tables (each asserted below)
PAPER_ERRORS = {
    "table2_short_strings": {2, 4, 5, 8, 9, 10},  # 7 directions for 8 insertions
    "table2_wrong_strings": {6, 9},  # full-length or not, not the geometry's directions
    "table2_wrong_counts": {9},  # stated direction changes differ from the geometry's
    "table3_wrong_strings": {3, 6},
    "table4_wrong_strings": {5, 6, 8, 9, 10},
}


def plain(seq: str) -> str:
    return re.sub(r"[()]", "", seq)


def drop_base(dirs: str) -> str:
    """Tables 3-4 give the base part a direction too; Table 2 and we do not."""
    return dirs.split("-", 1)[1] if not dirs.startswith("(") else dirs


def changes(dir_string: str) -> int:
    d = plain(dir_string).split("-")
    return sum(1 for a, b in zip(d, d[1:], strict=False) if a != b)


@pytest.fixture(scope="module")
def model():
    return gear9_model()


@pytest.fixture(scope="module")
def reductions(model):
    problem = Problem.from_model(model)
    return {
        case: {k: reduce_levels(model, seq_indices(model, s), case=case, problem=problem)
               for k, (s, _, _) in TABLE2.items()}
        for case in (1, 2)
    }


def test_extracted_liaison_is_fig1(model):
    """The liaison the DFA rule reads: shaft with all, and 2-3, 3-4, 4-5, 7-8, 6-9."""
    num = {k: int(p.attributes["number"]) for k, p in enumerate(model.parts)}
    pairs = {tuple(sorted((num[i], num[j]))) for i in range(model.n) for j in range(model.n)
             if i < j and model.liaison[i, j]}
    assert pairs == {(1, k) for k in range(2, 10)} | {(2, 3), (3, 4), (4, 5), (7, 8), (6, 9)}


def test_table2_sequences_feasible_with_the_geometrys_directions(model, reductions):
    """Every Table 2 sequence is feasible; each insertion has exactly one feasible direction."""
    problem = Problem.from_model(model)
    for k, (s, paper_dirs, paper_dc) in TABLE2.items():
        seq = seq_indices(model, s)
        assert problem.is_feasible(seq), k
        placed = 1 << seq[0]
        for i in seq[1:]:
            assert len(problem.feasible_directions(placed, i)) == 1, (k, model.names[i])
            placed |= 1 << i
        red = reductions[1][k]
        ours = red.direction_string().replace("(", "").replace(")", "")
        # the dominant pattern: 2, 3, 4, 5, 7, 8 along -y (4); 6, 9 along +y (3)
        expect = "-".join("3" if t in ("6", "9") else "4" for t in s.split("-")[1:])
        assert ours == expect, k
        if k in PAPER_ERRORS["table2_short_strings"]:
            assert len(paper_dirs.split("-")) == 7, k  # paper error: one direction missing
        elif k in PAPER_ERRORS["table2_wrong_strings"]:
            assert paper_dirs != ours, k
        else:
            assert paper_dirs == ours, k
        if k in PAPER_ERRORS["table2_wrong_counts"]:
            # row 9's string puts parts 2 and 3 along +y, unlike the nine other rows; with the
            # geometry's -y the sequence has 3 changes, not 2
            assert paper_dirs.startswith("3-3") and red.direction_changes == 3 and paper_dc == 2
        else:
            assert red.direction_changes == paper_dc, k
    # row 6's own string has 4 changes although the row states 3 (the geometry gives 3)
    assert changes(TABLE2[6][1]) == 4 and TABLE2[6][2] == 3


def test_case1_six_levels_exactly_for_table3s_sequences(reductions):
    """Case 1 (contact + same direction), disjoint pairs, nuts not merged: Table 3.

    Table 3 lists seven of Table 2's ten sequences, each at 6 levels with the
    groups (2-3) and (4-5). The other three (rows 2, 3 and 6, where part 6
    sits between 4 and 5) keep only (2-3): 7 levels; the paper leaves them out
    of its "optimum" table rather than saying so.
    """
    red = reductions[1]
    table3_by_plain = {plain(s): (s, dirs, lv) for s, dirs, lv in TABLE3.values()}
    assert set(table3_by_plain) == {TABLE2[k][0] for k in red if red[k].levels == 6}
    for k, r in red.items():
        s = TABLE2[k][0]
        assert r.levels_before == 8
        if s in table3_by_plain:
            grouped, _, levels = table3_by_plain[s]
            assert r.notation() == grouped, k
            assert r.levels == levels == 6, k
        else:
            assert k in (2, 3, 6)
            assert r.levels == 7 and r.notation().startswith("1-(2-3)-4-6-5"), k
    assert min(r.levels for r in red.values()) == 6  # "The optimum levels obtained ... are six"


def test_case2_seven_levels_for_all_ten(reductions):
    """Case 2 (also same material, no relative motion): only (2-3) merges, Table 4 row by row."""
    for k, r in reductions[2].items():
        grouped, _, levels = TABLE4[k]
        assert plain(grouped) == TABLE2[k][0]
        assert r.notation() == grouped, k
        assert r.levels == levels == 7, k
    # (4-5) is refused for both of the paper's reasons, which the sidecar states
    reasons = " ".join(" ".join(m.reasons) for m in reductions[2][1].rejected
                       if (m.first, m.second) == ("bearing_4", "gear_5"))
    assert "different materials" in reasons and "moves relative to" in reasons


def test_table3_and_4_direction_strings(reductions):
    """Grouped direction strings against Tables 3 and 4 (base entry dropped)."""
    for table, case, errors in ((TABLE3, 1, "table3_wrong_strings"), (TABLE4, 2, "table4_wrong_strings")):
        wrong = set()
        for row, (grouped, dirs, _) in table.items():
            k = next(k for k, v in TABLE2.items() if v[0] == plain(grouped))
            if reductions[case][k].direction_string() != drop_base(dirs):
                wrong.add(row)
        assert wrong == PAPER_ERRORS[errors], (table is TABLE3, wrong)
    # Table 3 row 6 / Table 4 row 9 repeat Table 2 row 9's +y for parts 2 and 3
    assert TABLE3[6][1].startswith("3-(3-3)") and TABLE4[9][1].startswith("3-(3-3)")


def test_nuts_are_not_merged_or_table3_would_go_below_six(model):
    """Seed 001 never merges a nut although 7-8 and 6-9 touch and share a direction.

    Allowing fasteners to merge gives rows 4, 7, 8, 9 and 10 fewer than the six
    levels Table 3 reports, so the paper's rule must leave fasteners apart.
    """
    opt = DfaOptions(case=1, merge_fasteners=True)
    got = [reduce_levels(model, seq_indices(model, s), options=opt).levels for s, _, _ in TABLE2.values()]
    assert got == [6, 7, 6, 5, 6, 6, 4, 5, 5, 4]


def test_pairs_not_chains(model):
    """The tables group (2-3) and (4-5), never 2-3-4-5 though 3 and 4 touch and share -y."""
    s = seq_indices(model, TABLE2[1][0])
    chains = reduce_levels(model, s, options=DfaOptions(case=1, grouping="chains"))
    assert chains.notation() == "1-(2-3-4-5)-6-7-9-8" and chains.levels == 5
    pairs = reduce_levels(model, s, options=DfaOptions(case=1, grouping="pairs"))
    assert pairs.notation() == "1-(2-3)-(4-5)-6-7-9-8" and pairs.levels == 6
    # case 2 chains: 3-4 differ in material and motion, so the chain stops at (2-3)
    c2 = reduce_levels(model, s, options=DfaOptions(case=2, grouping="chains"))
    assert c2.notation() == "1-(2-3)-4-5-6-7-9-8" and c2.levels == 7


@pytest.mark.parametrize(
    ("case", "grouping", "levels"), [(1, "pairs", 6), (2, "pairs", 7), (1, "chains", 5), (2, "chains", 7)]
)
def test_fewest_levels_over_all_feasible_sequences(model, case, grouping, levels):
    """Section 4's objective over all feasible sequences: case 1 six, case 2 seven (pairs)."""
    res = fewest_levels(model, DfaOptions(case=case, grouping=grouping))
    assert res.optimal
    assert res.best.levels == levels
    problem = Problem.from_model(model)
    assert problem.is_feasible([model.names.index(x) for x in res.best.sequence])
    # no Table 2 sequence does better than the search
    for s, _, _ in TABLE2.values():
        r = reduce_levels(model, seq_indices(model, s), options=DfaOptions(case=case, grouping=grouping))
        assert r.levels >= res.best.levels


def test_feasible_sequence_count_differs_from_the_papers_352(model):
    """Section 5: "SA technique generates 352 feasible assembly sequences".

    On a geometry that reproduces Table 2, each side of the collar is a forced
    stack (2-3-4-5-7-8 on +y, 6-9 on -y), so the feasible sequences are the
    interleavings of the two: C(8, 2) = 28. The paper's 352 cannot come from
    interference matrices consistent with its own Table 2 rows, all of which
    start 1-2-3 and keep 2 < 3 < 4 < 5 < 7 < 8 and 6 < 9.
    """
    import math
    from functools import cache

    problem = Problem.from_model(model)

    @cache
    def count(mask: int) -> int:
        if mask == problem.full:
            return 1
        return sum(count(mask | 1 << i) for i, _ in problem.feasible_moves(mask))

    assert count(0) == math.comb(8, 2) == 28
    for s, _, _ in TABLE2.values():
        t = s.split("-")
        stack = [x for x in t if x in "234578"]
        assert stack == ["2", "3", "4", "5", "7", "8"] and t.index("6") < t.index("9")


def test_table2_row6s_own_directions_are_infeasible_on_the_geometry(model):
    """Feeding Table 2 row 6's direction string: part 6 along -y would pass through the collar."""
    s, dirs, _ = TABLE2[6]
    r = reduce_levels(model, seq_indices(model, s), dirs, case=1)
    assert not r.feasible
    assert r.sequence[r.infeasible_at] == "disc_6"
    ok = reduce_levels(model, seq_indices(model, TABLE2[1][0]), TABLE2[1][1], case=1)
    assert ok.feasible and ok.levels == 6
