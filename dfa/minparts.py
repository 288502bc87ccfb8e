"""Theoretical minimum part count (Boothroyd-Dewhurst) and the design-efficiency index.

In assembly order, each part after the first is asked the three questions of
Boothroyd and Dewhurst's DFA method; it is essential (counts towards the
theoretical minimum) when any answer is yes for every already-assembled part
it could be combined with:

1. Does it move relative to the parts already assembled? (model/sidecar
   ``moves_relative_to``; geometry only with ``infer_rotation``)
2. Must it be of a different material? (taken as yes when its material
   differs; a sidecar ``essential`` attribute overrides the verdict)
3. Must it be separate so that other parts can be assembled or taken apart?
   (answered from the geometry: the model with the two parts merged
   (:func:`asmplan.dfa.merge_model`) has no feasible sequence)

"Could be combined with" means: already assembled and touching it. Separate
fasteners are theoretical candidates for elimination in the method, so they
are reported as such, not counted, unless marked ``essential = true``.

Design-efficiency index: ``3 s x N_min / t_total`` (3 s: the ideal handling and
insertion time of a part), from the model's task times, the tools' times or a
total given by the caller (a plan's assembly time).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..merge_rule import DfaOptions, pair_facts
from ..model import Model
from .merge import any_feasible, assemblability_options, merge_model

IDEAL_PART_TIME_S = 3.0  # Boothroyd-Dewhurst: ideal time to handle and insert one part

# seconds per part one question 3 takes at least (the merged model, its Problem and a greedy
# disassembly: 0.75 s at 8,000 parts); under a deadline it is asked only when that much is left
PAIR_S_PER_PART = 1e-4


@dataclass
class PartVerdict:
    """The three answers for one part and the verdict.

    moves, material, separate : the answers (True yes, False no, None unknown)
        for the best combination partner; None for the first part
    merge_with : the already-assembled part it could be combined with, if any
    eliminate : a fastener, theoretically eliminable
    """

    name: str
    essential: bool
    moves: bool | None = None
    material: bool | None = None
    separate: bool | None = None
    merge_with: str | None = None
    eliminate: bool = False
    reasons: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "essential": self.essential,
            "moves": self.moves,
            "material": self.material,
            "separate": self.separate,
            "merge_with": self.merge_with,
            "eliminate": self.eliminate,
            "reasons": self.reasons,
        }


@dataclass
class PartCountReport:
    """Minimum part count of a design, its candidates, and its design efficiency."""

    n_parts: int
    theoretical_minimum: int
    sequence: list[str]
    verdicts: list[PartVerdict]
    assembly_time_s: float | None
    time_source: str
    design_efficiency: float | None
    assumptions: list[str] = field(default_factory=list)

    @property
    def merge_candidates(self) -> list[tuple[str, str]]:
        return [(v.merge_with, v.name) for v in self.verdicts if not v.essential and v.merge_with]

    @property
    def eliminate_candidates(self) -> list[str]:
        return [v.name for v in self.verdicts if v.eliminate]

    def to_dict(self) -> dict[str, Any]:
        return {
            "n_parts": self.n_parts,
            "theoretical_minimum": self.theoretical_minimum,
            "sequence": self.sequence,
            "verdicts": [v.to_dict() for v in self.verdicts],
            "merge_candidates": [list(x) for x in self.merge_candidates],
            "eliminate_candidates": self.eliminate_candidates,
            "assembly_time_s": self.assembly_time_s,
            "time_source": self.time_source,
            "design_efficiency": self.design_efficiency,
            "assumptions": self.assumptions,
        }


def assembly_time(model: Model) -> tuple[float | None, str]:
    """Total assembly time of ``model`` and where it came from (task times, else tools)."""
    if model.task_times_s and all(p.name in model.task_times_s for p in model.parts):
        return float(sum(model.task_times_s[p.name] for p in model.parts)), "model task times"
    if model.tools:
        times = []
        for p in model.parts:
            ch = [c.time_s for c in model.tools.get(p.name, []) if c.time_s is not None]
            if ch:
                times.append(min(ch))
        if times and len(times) == model.n:
            return float(sum(times)), "tool/gripper times (fastest choice per part)"
        if times:
            return None, f"tool times for only {len(times)} of {model.n} parts"
    return None, "no task or tool times in the model"


def _truthy(v: Any) -> bool | None:
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.lower() in ("true", "yes", "1", "false", "no", "0"):
        return v.lower() in ("true", "yes", "1")
    return None


def minimum_parts(
    model: Model,
    sequence: Sequence[int | str] | str | None = None,
    *,
    options: DfaOptions | None = None,
    total_time_s: float | None = None,
    problem_options=None,
    max_states: int = 200_000,
    problem=None,
    facts=None,
    deadline: float | None = None,
) -> PartCountReport:
    """Answer the three questions per part in assembly order; the theoretical minimum count.

    sequence : assembly order (see :func:`asmplan.dfa.parse_sequence`); None
        takes a feasible sequence found by depth-first search
    total_time_s : assembly time to use for the design efficiency (a plan's);
        None takes the model's task or tool times
    max_states : placed sets the question-3 search may visit per pair before
        answering "unknown" (counted as yes, and reported)
    problem, facts : the model's Problem and :func:`.pair_facts` when the caller has them
        (``dfa_report``: built once for the levels); the problem is used when it was built
        with the assemblability options (``problem_options``, resolved), else one is built
    deadline : a ``time.perf_counter()`` value: question 3 (a search over a merged design per
        pair) is asked only while the longest one so far (at first :data:`PAIR_S_PER_PART`
        times n) still fits before it, and a search stops at it; the answer is then
        "unknown", counted as yes and reported, as when ``max_states`` runs out
    """
    import time

    from ..planner import Problem
    from .levels import parse_sequence

    opt = options or DfaOptions()
    problem_options = assemblability_options(problem_options)
    if problem is None or problem.model is not model or problem.options != problem_options.resolved(model):
        problem = Problem.from_model(model, problem_options)
    assumptions: list[str] = []
    if sequence is None:
        ok, seq = any_feasible(problem, max_states=max_states)
        if not ok:
            seq = list(range(model.n))
            assumptions.append("no feasible sequence found: parts are taken in model order")
        else:
            assumptions.append("assembly order: first feasible sequence by depth-first search")
    else:
        seq = parse_sequence(model, sequence)
    if facts is None or facts.tables_of not in (None, (opt.infer_rotation, opt.tolerances)):
        facts = pair_facts(model, opt)
    else:
        facts = facts.for_options(opt)
    assumptions.extend(facts.assumptions)
    late: list[str] = []  # parts whose question 3 the deadline left unasked
    pair_s = PAIR_S_PER_PART * model.n  # one question 3 (merge, build, search): the longest seen
    names = model.names
    pos = {q: k for k, q in enumerate(seq)}
    verdicts: list[PartVerdict] = []
    feasible_cache: dict[tuple[int, int], bool | None] = {}
    for k, p in enumerate(seq):
        part = model.parts[p]
        override = _truthy(part.attributes.get("essential"))
        if k == 0:
            verdicts.append(PartVerdict(names[p], True, reasons=["first part (base): always counts"]))
            continue
        # the assembled parts touching p, in assembly order (from p's contact row: a scan of
        # the whole prefix per part was quadratic, 9 s at 8,000 parts)
        touching = sorted((q for q in facts.touching(p) if pos.get(q, k) < k), key=pos.__getitem__)
        best: PartVerdict | None = None
        for q in touching:
            moves = facts.moves[p, q]
            same = facts.same_material[p, q]
            material = None if same is None else not same
            key = (min(p, q), max(p, q))
            if part.kind == "fastener" and override is not True:
                separate = None  # the verdict is elimination whatever the answer: not worth a search
            else:
                if key not in feasible_cache and deadline is not None and time.perf_counter() + pair_s > deadline:
                    late.append(names[p])  # no time left for one more merged design's search
                    fz = None
                else:
                    if key not in feasible_cache:
                        t_pair = time.perf_counter()
                        merged = merge_model(model, [[q, p]])
                        feasible_cache[key] = ans = any_feasible(Problem.from_model(merged, problem_options),
                                                                 max_states=max_states, deadline=deadline)[0]
                        if ans is None and deadline is not None and time.perf_counter() > deadline:
                            late.append(names[p])
                        pair_s = max(pair_s, time.perf_counter() - t_pair)
                    fz = feasible_cache[key]
                separate = None if fz is None else not fz
            answers = (moves, material, separate)
            v = PartVerdict(names[p], any(a is not False for a in answers), moves, material, separate,
                            merge_with=names[q])
            v.reasons = [
                f"moves relative to {names[q]}: {_yn(moves)}",
                f"must differ in material from {names[q]}: {_yn(material)}",
                f"must stay separate from {names[q]} for assembly: {_yn(separate)}",
            ]
            if best is None or (best.essential and not v.essential):
                best = v
        if best is None:
            best = PartVerdict(names[p], True, reasons=["touches no part assembled before it: nothing to combine it with"])
        if best.essential:
            best.merge_with = None
        if part.kind == "fastener" and override is not True:
            best.essential = False
            best.eliminate = True
            best.merge_with = None
            best.reasons.append("separate fastener: a theoretical candidate for elimination (Boothroyd-Dewhurst)")
        if override is not None:
            best.essential = override
            best.reasons.append(f"sidecar says essential = {str(override).lower()}")
            if override:
                best.eliminate = False
                best.merge_with = None
        if any(x is None for x in (best.moves, best.material, best.separate)) and best.merge_with is None \
                and not best.eliminate and touching:
            assumptions.append(f"{names[p]}: an unknown answer counts as yes (kept as essential)")
        verdicts.append(best)
    if late:
        assumptions.append(f"time budget spent: question 3 not asked for {len(set(late))} part(s) "
                           f"({', '.join(sorted(set(late))[:10])}{', ...' if len(set(late)) > 10 else ''}): "
                           "unknown, counted as yes")
    n_min = sum(1 for v in verdicts if v.essential)
    if total_time_s is not None:
        t, src = float(total_time_s), "given"
    else:
        t, src = assembly_time(model)
    de = IDEAL_PART_TIME_S * n_min / t if t else None
    return PartCountReport(
        n_parts=model.n, theoretical_minimum=n_min, sequence=[names[i] for i in seq],
        verdicts=verdicts, assembly_time_s=t, time_source=src, design_efficiency=de, assumptions=assumptions,
    )


def _yn(v: bool | None) -> str:
    return "unknown" if v is None else ("yes" if v else "no")
