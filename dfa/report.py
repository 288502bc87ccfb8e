"""One DFA report of a design: levels per sequence and case, fewest levels, minimum part count."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..merge_rule import DfaOptions, pair_facts
from ..model import Model
from .levels import FINISH_S_PER_PART, FewestLevels, LevelReduction, fewest_levels, reduce_levels
from .minparts import PartCountReport, minimum_parts


@dataclass
class DfaReport:
    """Everything ``asmplan dfa`` shows.

    sequences : per case, the level reduction of each given sequence
    fewest : per case, the best over all feasible sequences (when no sequence was given)
    """

    model_name: str
    n_parts: int
    cases: list[int]
    options: DfaOptions
    sequences: dict[int, list[LevelReduction]] = field(default_factory=dict)
    fewest: dict[int, FewestLevels] = field(default_factory=dict)
    parts: PartCountReport | None = None
    times: Any = None  # DfaTimes along the first sequence, when the geometry is at hand

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model_name,
            "n_parts": self.n_parts,
            "options": self.options.to_dict(),
            "cases": {
                str(c): {
                    "sequences": [r.to_dict() for r in self.sequences.get(c, [])],
                    "fewest": None if c not in self.fewest else self.fewest[c].to_dict(),
                }
                for c in self.cases
            },
            "minimum_parts": None if self.parts is None else self.parts.to_dict(),
            "times": None if self.times is None else self.times.to_dict(),
        }


def load_model(path: str | Path, extract_options=None, progress=None) -> Model:
    """A model from a model JSON file, or by extraction from any assembly file the readers take."""
    return load_design(path, extract_options, progress)[0]


def load_design(path: str | Path, extract_options=None, progress=None):
    """(model, assembly): the assembly is None for a model JSON file."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        return Model.load(path), None
    from ..extraction import extract
    from ..geometry import load_assembly

    asm = load_assembly(path)
    return extract(asm, extract_options, progress=progress), asm


# seconds per part kept back from the report's budget for the minimum part count after the
# searches and the command's output (measured at 8,000 parts with the Problem and the pair
# facts shared: 0.15-0.2 s, and 0.1-0.15 s for the JSON; scaled like the searches' reserve)
REPORT_S_PER_PART = 6e-5


def dfa_report(
    model: Model,
    *,
    cases: Sequence[int] = (1, 2),
    sequences: Sequence[str | Sequence[str | int]] = (),
    directions: Sequence[str | None] | None = None,
    options: DfaOptions | None = None,
    assembly=None,
    budget_s: float | None = None,
    started: float | None = None,
) -> DfaReport:
    """Level reductions of ``sequences`` (or the fewest-levels search) for each case, plus Boothroyd.

    budget_s : time budget of the whole report from ``started`` (a ``time.perf_counter()``
        value; default: now), the Problem build included: each case's fewest-levels search
        (:func:`.levels.fewest_levels`) gets an equal share of what is left, less
        :data:`REPORT_S_PER_PART` times n seconds kept for the minimum-part-count answer that
        follows
    assembly : the design's geometry; with it, the chart handling and insertion times along the
        first sequence are computed, and give the design-efficiency index when the model has no
        task or tool times
    """
    import time

    from ..planner import Problem

    started = time.perf_counter() if started is None else started
    opt = options or DfaOptions()
    # built once and shared by the cases and the part count: the Problem, the pair facts (their
    # tables and touching pairs; each case restates its assumptions over them)
    problem = Problem.from_model(model)
    facts = pair_facts(model, opt)
    end = None if budget_s is None else started + budget_s
    # the reserves after the searches are measured at 8,000 parts; a first case whose greedy
    # completion took longer than its reserve (a loaded machine) scales the later ones
    slow = 1.0
    memo: dict = {}  # what the cases' searches share beyond the problem (see fewest_levels)
    rep = DfaReport(model.name, model.n, list(cases), opt)
    for c in cases:
        copt = DfaOptions(**{**opt.__dict__, "case": c})
        if sequences:
            rep.sequences[c] = [
                reduce_levels(
                    model, s, directions[k] if directions and k < len(directions) else None,
                    options=copt, problem=problem, facts=facts,
                )
                for k, s in enumerate(sequences)
            ]
        else:
            deadline = None
            if end is not None:
                stop = end - slow * REPORT_S_PER_PART * model.n
                now = time.perf_counter()
                deadline = now + (stop - now) / (len(cases) - len(rep.fewest))
            reserve = slow * FINISH_S_PER_PART * model.n
            f = rep.fewest[c] = fewest_levels(model, copt, problem=problem, facts=facts,
                                              budget_s=None if budget_s is None else budget_s / len(cases),
                                              deadline=deadline, finish_s=reserve, memo=memo)
            if f.hurried and reserve > 0:
                slow = max(slow, f.finish_s / reserve)
    first = sequences[0] if sequences else None
    first_red = rep.sequences[cases[0]][0] if sequences else None
    if first is None and rep.fewest:
        first_red = next(iter(rep.fewest.values())).best
        first = None if first_red is None else first_red.sequence
    rep.parts = minimum_parts(model, first, options=opt, problem=problem, facts=facts,
                              deadline=None if end is None else end - slow * REPORT_S_PER_PART * model.n / 2)
    if assembly is not None and first_red is not None:
        from .times import design_times, meshes_of

        seq = [model.names.index(n) for n in first_red.sequence]
        rep.times = design_times(model, seq, first_red.directions, meshes=meshes_of(assembly),
                                 theoretical_minimum=rep.parts.theoretical_minimum)
        if rep.parts.design_efficiency is None and rep.times.total_s > 0:
            mp = rep.parts
            mp.assembly_time_s = rep.times.total_s
            mp.time_source = "Boothroyd-Dewhurst chart handling + insertion times"
            mp.design_efficiency = rep.times.design_efficiency
    return rep
