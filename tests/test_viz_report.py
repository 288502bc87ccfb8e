"""The report: sequence table, matrices (dense and listed), HTML twin, convergence plot."""

from __future__ import annotations

import numpy as np
import viz_boxes as vb
from asmplan.model import Model, PartInfo
from asmplan.viz.report import (
    DENSE_MATRIX_MAX_PARTS,
    build_report,
    plot_convergence,
    render_html,
    render_markdown,
    write_report,
)


def test_sequence_table_rows_follow_the_plan():
    md = render_markdown(build_report(vb.model(), [vb.plan()], assembly=vb.assembly()))
    assert "| 3 | side | functional | -x | parallel_gripper | gripper | 2.5 | yes |  | -x: block; -z: base |" in md
    assert "| 4 | bolt | fastener | -z | hex_key_5 | tool | 6 | yes | yes | -z: base, block |" in md


def test_blocking_matrix_is_the_model_matrix():
    m = vb.model()
    md = render_markdown(build_report(m, [vb.plan()]))
    section = md.split("### Blocking along -x")[1].split("###")[0]
    rows = [r for r in section.splitlines() if r.startswith("| ") and not r.startswith(("| part", "| ---"))]
    a = m.direction_index("-x")
    assert len(rows) == m.n and m.blocks[a].any()
    for i, row in enumerate(rows):
        cells = [c.strip() for c in row.strip("|").split("|")][1:]
        assert cells == ["1" if v else "." for v in m.blocks[a, i]], row


def test_large_matrices_are_listed_as_pairs():
    n = DENSE_MATRIX_MAX_PARTS + 1
    m = Model(parts=[PartInfo(f"p{k}") for k in range(n)])
    m.liaison = np.zeros((n, n), dtype=bool)
    m.liaison[0, 5] = m.liaison[5, 0] = True
    plan = vb.plan()
    for s, name in zip(plan.steps, ["p0", "p5", "p1", "p2"], strict=True):
        s.part = name
    md = render_markdown(build_report(m, [plan]))
    part = md.split("### Liaison (i touches j)")[1]
    assert "2 true entries" in part and "- p0 <- p5" in part and "- p5 <- p0" in part


def test_html_escapes_and_matches_markdown(tmp_path):
    m = vb.model()
    m.name = "<b>box & co</b>"
    files = write_report(tmp_path / "report.md", m, [vb.plan()], assembly=vb.assembly())
    html = files.html.read_text()
    assert "&lt;b&gt;box &amp; co&lt;/b&gt;" in html and "<b>box & co</b>" not in html
    assert html.count("<tr>") == render_markdown(build_report(m, [vb.plan()], assembly=vb.assembly())).count("\n| ") - (
        render_markdown(build_report(m, [vb.plan()], assembly=vb.assembly())).count("\n| ---")
    )


def test_convergence_png(tmp_path):
    png = plot_convergence([vb.plan("ga"), vb.plan("sa")], tmp_path / "c.png")
    assert png.read_bytes()[:4] == b"\x89PNG"
    exact = vb.plan("exact")
    exact.history = {}
    assert plot_convergence([exact], tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


def test_merges_are_reported():
    md = render_markdown(build_report(vb.model(), [vb.plan(merges=[["block", "bolt"]])]))
    assert "## Design for assembly" in md and "- block, bolt" in md
    html = render_html(build_report(vb.model(), [vb.plan(merges=[["block", "bolt"]])]))
    assert "<li>block, bolt</li>" in html
