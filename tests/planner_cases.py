"""Shared by the planner tests: small random models (a hypothesis strategy) and the brute-force
optimum that bounds and exact engines are compared against."""

from __future__ import annotations

import itertools

import numpy as np
from asmplan.model import Model, PartInfo, ToolChoice, ToolObstruction
from asmplan.planner import Objective, Problem, ProblemOptions, evaluate
from hypothesis import strategies as st


def optimum(p: Problem, obj: Objective) -> float:
    """The least cost over every feasible permutation (inf when none is feasible)."""
    best = float("inf")
    for perm in itertools.permutations(range(p.n)):
        if p.is_feasible(perm):
            best = min(best, evaluate(p, obj, list(perm)).cost)
    return best


@st.composite
def models(draw, no_direction: bool = False):
    """Random small problems; ``no_direction``: one part's direction list is empty."""
    n = draw(st.integers(2, 6))
    rnd = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    density = draw(st.sampled_from([0.1, 0.3, 0.5]))
    blocks = np.zeros((6, n, n), dtype=bool)
    for a in (0, 2, 4):
        m = rnd.random((n, n)) < density
        np.fill_diagonal(m, False)
        blocks[a] = m
        blocks[a + 1] = m.T
    prec = rnd.random((n, n)) < draw(st.sampled_from([0.0, 0.15, 0.3]))
    np.fill_diagonal(prec, False)
    lia = rnd.random((n, n)) < 0.5
    lia = lia | lia.T
    np.fill_diagonal(lia, False)
    sup = (rnd.random((n, n)) < 0.4).astype(np.int8)
    np.fill_diagonal(sup, 0)
    names = [f"q{k}" for k in range(n)]
    dirs = None
    if draw(st.booleans()):
        dn = ["+x", "-x", "+y", "-y", "+z", "-z"]
        dirs = {nm: sorted({dn[int(x)] for x in rnd.integers(0, 6, size=2)}) for nm in names}
    if no_direction:
        dirs = dirs or {nm: list(["+x", "-x", "+y", "-y", "+z", "-z"]) for nm in names}
        dirs[names[draw(st.integers(0, n - 1))]] = []
    ta = []
    if n >= 3 and draw(st.booleans()):
        ta = [ToolObstruction(0, 1, 2)]
    m = Model(
        parts=[PartInfo(x) for x in names],
        blocks=blocks,
        precedence=prec,
        liaison=lia,
        support=sup,
        part_directions=dirs,
        tool_access=ta,
        base_part=draw(st.sampled_from([None, names[0]])),
        tools={x: [ToolChoice(["g1", "g2"][int(rnd.integers(0, 2))], "gripper")] for x in names},
    )
    opt = ProblemOptions(
        require_liaison=draw(st.booleans()),
        require_stability=draw(st.booleans()),
        require_tool_access=bool(ta),
    )
    return Problem.from_model(m, opt)
