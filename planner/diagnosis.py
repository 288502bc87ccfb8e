"""Why no feasible sequence exists, and which parts must go in together.

When no order works, the user needs to know where the search gets stuck and
what to change. :func:`diagnose` explores the reachable placed sets (the same
oracle as the planners), finds the smallest dead end, a placed set from which
no part can be added, and says, for each remaining part, what stops it in
each direction. It also proposes subassemblies: the strongly connected
components of the blocking graph (an edge i -> j when j blocks i in every
direction i may take, so i cannot go in after j, and a cycle means those parts
can only enter together), as non-directional blocking graphs do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .problem import Problem, bits


@dataclass
class DeadEnd:
    """A placed set from which no part can be added."""

    placed: list[str]
    reasons: dict[str, list[str]]  # remaining part -> why it cannot go next


@dataclass
class Diagnosis:
    """The explanation of an infeasible problem.

    dead_end : the smallest reachable placed set with no feasible next part
        (None when even the first part cannot start)
    subassemblies : groups of part names that block each other in a cycle
    start_reasons : part -> why it cannot go first (when nothing can start)
    reachable_sets : how many placed sets the exploration reached
    """

    dead_end: DeadEnd | None
    subassemblies: list[list[str]] = field(default_factory=list)
    start_reasons: dict[str, list[str]] = field(default_factory=dict)
    reachable_sets: int = 0
    complete: bool = True

    def summary(self) -> str:
        """One line for an error message."""
        if self.dead_end is None:
            if self.start_reasons:
                return (
                    "no part can go first ("
                    + "; ".join(
                        f"{k}: {', '.join(v)}" for k, v in list(self.start_reasons.items())[:3]
                    )
                    + ")"
                )
            return "no dead end found within the exploration budget"
        de = self.dead_end
        s = f"after placing {{{', '.join(de.placed)}}} no part can be added"
        first = list(de.reasons.items())[:2]
        if first:
            s += " (" + "; ".join(f"{k}: {' / '.join(v)}" for k, v in first) + ")"
        if self.subassemblies:
            s += "; try subassemblies " + ", ".join(
                "{" + ", ".join(g) + "}" for g in self.subassemblies
            )
        return s

    def lines(self) -> list[str]:
        """A full multi-line explanation."""
        out = [self.summary()]
        if self.dead_end is not None:
            for k, v in self.dead_end.reasons.items():
                out.append(f"  {k}:")
                out.extend(f"    {x}" for x in v)
        return out

    def to_dict(self) -> dict:
        return {
            "dead_end": None
            if self.dead_end is None
            else {"placed": self.dead_end.placed, "reasons": self.dead_end.reasons},
            "subassemblies": self.subassemblies,
            "start_reasons": self.start_reasons,
            "reachable_sets": self.reachable_sets,
            "complete": self.complete,
        }


def blocking_graph_components(problem: Problem) -> list[list[int]]:
    """Strongly connected components (size > 1) of the blocking graph, largest first.

    Edge i -> j when j blocks the insertion of i along every direction i may
    take: i must go in before j. A cycle means no order separates those parts.
    """
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(problem.n))
    for i in range(problem.n):
        common = None
        for a in problem.allowed[i]:
            m = problem.block_mask[a][i]
            common = m if common is None else common & m
        for j in bits(common or 0):
            if j != i:
                g.add_edge(i, j)
    comps = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    comps.sort(key=lambda c: (-len(c), c))
    return comps


def diagnose(problem: Problem, max_states: int = 200_000) -> Diagnosis:
    """Explain why ``problem`` has no feasible sequence (see module docstring)."""
    nm = problem.names
    comps = [[nm[i] for i in c] for c in blocking_graph_components(problem)]
    starts = [i for i, _ in problem.feasible_moves(0)]
    if not starts:
        reasons = {
            nm[i]: problem.why_not(0, i) or ["no allowed direction"] for i in range(problem.n)
        }
        return Diagnosis(None, comps, reasons, 0)
    # breadth first by set size: the first dead end met is a smallest one
    frontier = {1 << i for i in starts}
    seen = len(frontier)
    complete = True
    while frontier:
        nxt: set[int] = set()
        for placed in sorted(frontier):
            moves = problem.feasible_moves(placed)
            if not moves and placed != problem.full:
                rest = bits(problem.full & ~placed)
                reasons = {nm[i]: problem.why_not(placed, i) or ["cannot be added"] for i in rest}
                return Diagnosis(DeadEnd([nm[i] for i in bits(placed)], reasons), comps, {}, seen)
            for i, _ in moves:
                nxt.add(placed | 1 << i)
        seen += len(nxt)
        if seen > max_states:
            complete = False
            break
        frontier = nxt
    return Diagnosis(None, comps, {}, seen, complete)
