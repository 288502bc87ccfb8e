"""The whole pipeline as one call: CAD file in, a folder of results out.

load -> extract -> select tools -> plan -> DFA -> write (model.json, plan.json,
plans/<planner>.json, dfa.json, recording.rrd, animated.usda, convergence.png,
report.md, report.html, run.json). The folder is written atomically
(:func:`asmplan.fileio.atomic_dir`): a run that fails leaves no folder, and an
existing folder is replaced only by a complete one, and only when it is empty or
an earlier run's output: its ``run.json`` is a valid manifest of this tool and
the folder holds nothing that manifest does not list (see
:func:`run_folder_replaceable`). The output path is locked for the whole run: a
second run writing it fails at once. The root, the home folder, the current
folder and its parents are refused unless ``force``.

Planner ``auto``: the exact planner first, with half the time budget; its
answer is taken when it proves optimality. The metaheuristics (every other
planner in the registry) then share the rest of the budget: the best of them
is taken when the exact planner did not prove its answer, and otherwise they
are kept for comparison (their gap to the proven optimum is in the report).

A stage that is not built (a module missing from this installation) is
reported plainly: extraction is required (there is nothing to plan without
it); tooling and DFA are skipped with a note in the result and the report.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import AsmplanError, InfeasibleError, InputError, OptionError, PlanningError
from ..fileio import atomic_dir, write_json

if TYPE_CHECKING:
    from ..geometry.assembly import Assembly
    from ..model import Model
    from ..plan import Plan

log = logging.getLogger(__name__)

Progress = Callable[[str, float], None]
STAGES = ("load", "extract", "tools", "plan", "dfa", "write")
MANIFEST = "run.json"  # what ran, with which options, and which files it wrote
MANIFEST_SCHEMA = "asmplan.run/1"


class StageMissing(AsmplanError):
    """A pipeline stage this run needs is not available in this installation."""


@dataclass(frozen=True)
class RunOptions:
    """How ``asmplan run`` plans.

    planner : "auto" or a registered planner name
    budget_s : total planning time budget in seconds
    exact_share : fraction of ``budget_s`` the exact planner gets under "auto"
    compare : under "auto", also run the metaheuristics when the exact planner
        proved optimality (for the report's comparison)
    dfa_case : seed 001's DFA case (1 or 2)
    color_by : part colours in the recording, "kind" or "material"
    redesign : apply the DFA merges to the geometry (mesh union), extract and
        plan the redesigned assembly too, and record both designs side by side
    base : the part placed first (overrides the sidecar's or the inferred one;
        "" for none); None: the model's
    liaison, stability, fastener_order : False turns that physical predicate off
        (each is on by default for a model from geometry, see ProblemOptions)
    subassemblies : when interlocked groups forbid every linear order, plan each
        group as one unit built aside (``asmplan.planner.subassembly``) instead
        of stopping with the diagnosis
    stations : schedule the plan on this many stations (``asmplan.planner.parallel``):
        subassemblies built aside at stations 2.. while station 1 builds the base;
        the schedule goes into ``plan.extra["schedule"]`` and the report's Gantt
        chart (None: the model's ``stations``, else no schedule)
    overlap_policy, overlap_ignore_fraction, directions : extraction's options
        (:class:`asmplan.extraction.ExtractOptions`)
    external_references : False refuses an input that refers to files outside its folder
        or to URLs (``--no-external-references``, :mod:`asmplan.geometry.refs`)
    max_memory_gb : the run's memory cap (``--max-memory``, :mod:`asmplan.limits`)
    """

    planner: str = "auto"
    budget_s: float = 30.0
    exact_share: float = 0.5
    seed: int | None = 0
    compare: bool = True
    objective_form: str = "weighted"
    dfa_case: int = 1
    spawn: bool = False
    connect: str | None = None
    html: bool = True
    color_by: str = "kind"
    redesign: bool = False
    base: str | None = None
    liaison: bool = True
    stability: bool = True
    fastener_order: bool = True

    subassemblies: bool = False
    stations: int | None = None
    external_references: bool = True
    max_memory_gb: float | None = None
    overlap_policy: str = "strict"
    overlap_ignore_fraction: float | None = None
    directions: str = "axes"

    def problem_options(self) -> Any:
        """The planner's :class:`~asmplan.planner.ProblemOptions` for these options."""
        from ..planner import ProblemOptions

        return ProblemOptions(
            require_liaison=None if self.liaison else False,
            require_stability=None if self.stability else False,
            require_fastener_order=None if self.fastener_order else False,
            base=self.base,
        )

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            why = option_problem(name, getattr(self, name))
            if why is not None:
                raise InputError(None, f"run option {name}: {why}")


def option_problem(name: str, value: Any) -> str | None:
    """Why ``value`` is not a valid :class:`RunOptions` field ``name`` (None when it is)."""
    if name == "budget_s":
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
        return None if ok else f"must be a finite number of seconds > 0, got {value!r}"
    if name == "exact_share":
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and 0 < value <= 1
        return None if ok else f"must be a fraction in (0, 1], got {value!r}"
    if name == "seed":
        ok = value is None or isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**32
        return None if ok else f"must be an integer from 0 to 2**32 - 1, got {value!r}"
    if name == "dfa_case":
        return None if value in (1, 2) and not isinstance(value, bool) else f"must be 1 or 2, got {value!r}"
    if name == "color_by":
        return None if value in ("kind", "material") else f"must be kind or material, got {value!r}"
    if name in ("planner", "objective_form"):
        return None if isinstance(value, str) and value else f"must be a name, got {value!r}"
    if name in ("compare", "spawn", "html", "redesign"):
        return None if isinstance(value, bool) else f"must be true or false, got {value!r}"
    if name == "stations":
        ok = value is None or isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 64
        return None if ok else f"must be a number of stations from 1 to 64, got {value!r}"
    if name == "connect":
        return None if value is None or isinstance(value, str) else f"must be a URL, got {value!r}"
    return None


@dataclass
class StageReport:
    name: str
    status: str  # "done", "skipped" (stage not built), "failed"
    seconds: float = 0.0
    message: str = ""


@dataclass
class RunResult:
    """What :func:`run_pipeline` produced; ``files`` maps a role to its path in ``outdir``."""

    outdir: Path
    plan: Plan
    plans: list[Plan]
    model: Model
    files: dict[str, Path] = field(default_factory=dict)
    stages: list[StageReport] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    dfa: Any = None
    redesign: Redesigned | None = None
    assessment: Any = None  # dfa.DfaAssessment: chart times, N_min, index, filtered merges


@dataclass
class Redesigned:
    """The design with the DFA merges applied, extracted and planned like the original."""

    assembly: Assembly
    model: Model
    plan: Plan
    assessment: Any = None


def _missing(err: ImportError, what: str) -> bool:
    """True when ``err`` says the stage module itself is absent (not a bug inside it)."""
    name = getattr(err, "name", "") or ""
    return name.startswith("asmplan.") or what in str(err)


class _Stages:
    """Times stages, forwards progress, and records what each stage did."""

    def __init__(self, progress: Progress | None):
        self.progress = progress
        self.reports: list[StageReport] = []

    def tick(self, stage: str, fraction: float) -> None:
        if self.progress is not None:
            self.progress(stage, min(max(float(fraction), 0.0), 1.0))

    def run(self, name: str, fn: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        self.tick(name, 0.0)
        try:
            out = fn()
        except BaseException:
            self.reports.append(StageReport(name, "failed", time.perf_counter() - t0))
            raise
        self.tick(name, 1.0)
        self.reports.append(StageReport(name, "done", time.perf_counter() - t0))
        return out

    def skip(self, name: str, message: str) -> None:
        log.info("%s: %s", name, message)
        self.reports.append(StageReport(name, "skipped", 0.0, message))


def _extract(assembly: Assembly, stages: _Stages, options: RunOptions | None = None) -> Model:
    try:
        from ..extraction import ExtractOptions, extract
    except ImportError as err:
        raise StageMissing(f"the extraction stage is not available ({err}); asmplan run cannot plan without it") from None
    o = options or RunOptions()
    opts = ExtractOptions(overlap_policy=o.overlap_policy, overlap_ignore_fraction=o.overlap_ignore_fraction,
                          directions=o.directions)
    try:
        opts.check()
    except ValueError as err:
        raise InputError(assembly.source_path(), str(err)) from None
    try:
        return extract(assembly, opts, progress=lambda s, f: stages.tick(f"extract: {s}", f))
    except ImportError as err:  # a lazily imported extraction module that is not built
        if _missing(err, "extraction"):
            raise StageMissing(f"the extraction stage is not available ({err}); asmplan run cannot plan without it") from None
        raise


def _tools(model: Model, assembly: Assembly, stages: _Stages, name: str = "tools") -> Model:
    try:
        from ..tooling import select_tools
    except ImportError as err:
        stages.skip(name, f"tooling stage not available ({err}): plans carry no tools")
        return model
    # The meshes let shape rules (gripper span, head size) measure the parts.
    meshes = {p.name: (p.vertices, p.faces) for p in assembly.parts}
    return stages.run(name, lambda: select_tools(model, meshes=meshes).apply(model))


def _redesign(assembly: Assembly, plan: Plan, options: RunOptions, stages: _Stages, warnings: list[str]) -> Redesigned | None:
    if not plan.merges:
        stages.skip("redesign", "DFA proposed no merges: nothing to redesign")
        return None
    try:
        from ..dfa import redesign
    except ImportError as err:
        stages.skip("redesign", f"DFA redesign not available ({err})")
        return None
    after = stages.run("redesign", lambda: redesign(assembly, plan.merges))
    model = stages.run("redesign: extract", lambda: _extract(after, stages, options))
    model = _tools(model, after, stages, "redesign: tools")
    # The same planner choice as the original design, without the comparison runs.
    same = RunOptions(**{**options.__dict__, "compare": False})
    after_plan, _ = stages.run("redesign: plan", lambda: _plan(model, same, stages, warnings))
    return Redesigned(after, model, after_plan, _assess(model, after_plan, after, stages, "redesign: dfa assessment"))


def _plan(model: Model, options: RunOptions, stages: _Stages, warnings: list[str]) -> tuple[Plan, list[Plan]]:
    """Plan under the physical predicates; when no order satisfies them all, drop them one by
    one (fastener order, then stability, then liaison) and say so in the warnings."""
    from dataclasses import replace

    from ..errors import InfeasibleError

    relaxed = options
    started = time.perf_counter()  # one --budget-s for the stage, however many predicate sets it tries
    for drop in (None, "fastener_order", "stability", "liaison"):
        if drop is not None:
            if not getattr(relaxed, drop):
                continue
            relaxed = replace(relaxed, **{drop: False})
        try:
            out = _plan_once(model, relaxed, stages, warnings, started)
        except InfeasibleError as err:
            if not (relaxed.fastener_order or relaxed.stability or relaxed.liaison):
                raise
            last = err
            continue
        if relaxed is not options:
            off = [k.replace("_", " ") for k in ("fastener_order", "stability", "liaison")
                   if getattr(options, k) and not getattr(relaxed, k)]
            warnings.append(f"no sequence satisfies every physical predicate ({last}); the plan ignores: "
                            + ", ".join(off))
        return out
    raise AssertionError("unreachable")


def _plan_once(model: Model, options: RunOptions, stages: _Stages, warnings: list[str],
               started: float | None = None) -> tuple[Plan, list[Plan]]:
    from ..planner import Budget, Objective, Problem, load_planners, solve

    if started is None:  # --budget-s is the whole planning stage's, from here (or the stage's start)
        started = time.perf_counter()
    objective = Objective(form=options.objective_form)
    problem = Problem.from_model(model, options.problem_options())
    base = base_record(model, options.base)
    missing = missing_data(model)
    registry = load_planners()
    units = []
    if options.subassemblies:
        from ..planner.interlock import interlocked_units

        units = interlocked_units(problem)

    def one(name: str, seconds: float, default_iterations: bool = False, since: float | None = None) -> Plan:
        stages.tick(f"plan: {name}", 0.0)
        # A time budget alone makes a metaheuristic run until the time is up; for a mere
        # comparison with a proven optimum its own default iteration count is enough.
        cls = registry[name]
        its = None
        if default_iterations and hasattr(cls, "iterations_limit"):
            # the planner resolves its own default (SA's levels=0: as many as its cooling takes)
            its = int(cls().iterations_limit(dict(cls.defaults)))
        budget = Budget(time_s=max(seconds, 0.05), iterations=its, started=since)
        if units:  # --subassemblies on a model with interlocked groups: plan units (planner/subassembly.py)
            from ..planner.subassembly import plan_with_subassemblies

            _, plan = plan_with_subassemblies(model, objective, name, budget, options.seed)
            stages.tick(f"plan: {name}", 1.0)
            return plan
        result = solve(problem, objective, name, budget, options.seed)
        plan = result.to_plan(problem, objective)
        plan.model = model.name or model.source or None
        plan.extra["base_part"] = base
        plan.extra["predicates"] = predicates_record(problem)
        annotate_support(problem, plan)
        if missing:
            plan.extra["unknown"] = missing
        stages.tick(f"plan: {name}", 1.0)
        return plan

    if options.planner != "auto":
        if options.planner not in registry:
            raise OptionError(f"unknown planner {options.planner!r}; valid: auto, {', '.join(sorted(registry))}")
        plan = one(options.planner, options.budget_s, since=started)
        return plan, [plan]

    plans: list[Plan] = []
    t0 = started
    exact = None
    if "exact" in registry:
        try:
            exact = one("exact", options.budget_s * options.exact_share, since=started)
            plans.append(exact)
        except InfeasibleError:
            raise
        except PlanningError as err:  # budget ran out before any sequence: the metaheuristics try
            warnings.append(f"planner exact: {err}")
    heuristics = [n for n in registry if n != "exact"]
    proven = exact is not None and exact.optimal is True and exact.feasible
    if heuristics and (not proven or options.compare):
        from ..planner.base import searches_in

        skipped: list[str] = []
        for k, name in enumerate(heuristics):
            # each gets an equal share of what is left of the stage's budget, counted from its
            # start (its own set-up and final evaluation included, see planner.base.solve)
            left = options.budget_s - (time.perf_counter() - t0)
            if plans and left < 0.02 * options.budget_s:
                skipped.extend(heuristics[k:])
                break
            # the planners still to run that would search in an equal share of what is left: the
            # last that would not is dropped until the rest fit (a share that could only repeat
            # the greedy answer costs the plan's fixed evaluation and write, 0.3-0.5 s at 8,000
            # parts, and says nothing new)
            fit = list(heuristics[k:])
            while fit and plans:
                short = [h for h in fit if not searches_in(problem, h, left / len(fit))]
                if not short:
                    break
                fit.remove(short[-1])
            if plans and name not in fit:
                skipped.append(name)
                continue
            share = left / (len(fit) if plans else len(heuristics) - k)
            try:
                plans.append(one(name, share, default_iterations=proven, since=time.perf_counter()))
            except PlanningError as err:  # one heuristic failing must not lose the others' answers
                warnings.append(f"planner {name} failed: {err}")
        if skipped:
            warnings.append(f"planning budget of {options.budget_s:g} s spent: not run: " + ", ".join(skipped))
    if not plans:
        raise PlanningError("no planner is registered")
    if proven:
        return exact, plans  # type: ignore[return-value]
    feasible = [p for p in plans if p.feasible]
    pool = feasible or plans
    best = min(pool, key=lambda p: p.totals.get("cost", math.inf))
    if not feasible:
        warnings.append("no planner found a feasible sequence; the plan written is the least infeasible")
    return best, plans


def _schedule(model: Model, plan: Plan, options: RunOptions, stages: _Stages, warnings: list[str]) -> None:
    """The plan on several stations (``planner/parallel.py``) into ``plan.extra["schedule"]``."""
    from dataclasses import replace

    from ..planner import Problem
    from ..planner.parallel import plan_stations

    m = options.stations if options.stations is not None else (len(model.stations.names) if model.stations else None)
    if m is None:
        return
    if plan.subassemblies or not plan.feasible:
        stages.skip("schedule", "the plan is not a feasible linear sequence of parts: no station schedule")
        return
    names = list(model.stations.names) if model.stations and len(model.stations.names) == m else None
    times = model.stations.times_s if names and model.stations and model.stations.times_s is not None else None
    seq = [model.index(s.part) for s in plan.steps]
    # the predicates the plan was made under (planning may have dropped some, see _plan)
    problem = None
    relaxed = options
    for drop in (None, "fastener_order", "stability", "liaison"):
        if drop is not None:
            relaxed = replace(relaxed, **{drop: False})
        p = Problem.from_model(model, relaxed.problem_options())
        if p.is_feasible(seq):
            problem = p
            break
    if problem is None:
        stages.skip("schedule", "the plan's sequence is infeasible under every predicate set: no station schedule")
        return
    budget = max(1.0, 0.25 * options.budget_s)
    sp = stages.run("schedule", lambda: plan_stations(problem, seq, m, budget_s=budget, seed=options.seed or 0,
                                                       times=times, resources=names))
    d = sp.to_dict()
    subs = "; ".join(f"{s['name']} ({len(s['parts'])} parts) built at {s['station']}" for s in d["subassemblies"])
    d["message"] = (f"{m} station(s): {sp.schedule.message}; one station: {sp.single_s:g} s"
                    + (f"; {subs}" if subs else "; no subassembly built aside shortens it"))
    untimed = missing_data(model).get("time") or []
    if untimed:  # neither the model nor tooling times them: counted as 0 s, and said so
        note = (f"{len(untimed)} part(s) have no task or fastening time ({_listing(untimed)}): counted as 0 s, "
                "so the makespans are lower than the real ones")
        d["assumed"] += "; " + note
        d["message"] += "; " + note
    plan.extra["schedule"] = d


def base_record(model: Model, override: str | None = None) -> dict[str, str] | None:
    """Which part goes first and why (``{"part", "source", "why"}``), or None."""
    from ..extraction.base import base_choice

    choice = base_choice(model, override)
    return None if choice is None else choice.to_dict()


def missing_data(model: Model) -> dict[str, list[str]]:
    """Parts whose tool, gripper or time is unknown: ``{"tool": [...], "gripper": [...],
    "time": [...]}`` (a kind is absent when nothing is missing; tooling skipped: every part)."""
    tools = model.tools
    times = model.task_times_s or {}
    out: dict[str, list[str]] = {"tool": [], "gripper": [], "time": []}
    for p in model.parts:
        choices = None if tools is None else tools.get(p.name)
        if not choices:
            out["tool" if p.kind == "fastener" else "gripper"].append(p.name)
        if times.get(p.name) is None and not any(c.time_s is not None for c in choices or []):
            out["time"].append(p.name)
    return {k: v for k, v in out.items() if v}


SIDECAR_FIX = {
    "tool": ("no tool fits {n} fastener(s) ({parts}): their tool and the tool changes are unknown; give each its "
             "fastener in the sidecar, e.g. [parts.NAME] fastener = {{ type = \"bolt\", head_type = \"hex\", "
             "head_size_1 = 17 }} (mm), or add a tool to the catalogue"),
    "gripper": ("no gripper fits {n} part(s) ({parts}): their gripper is unknown; give material and mass_kg under "
                "[parts.NAME] in the sidecar, or add a gripper to the catalogue"),
    "time": ("no task or fastening time for {n} part(s) ({parts}): their times, and the plan's total time, are "
             "unknown (not 0); give task_time_s under [parts.NAME] in the sidecar"),
}


def missing_warnings(missing: dict[str, list[str]]) -> list[str]:
    """One warning per kind of missing data, with what to add to the sidecar."""
    out = []
    for kind, parts in missing.items():
        shown = ", ".join(parts[:8]) + (f", ... ({len(parts) - 8} more)" if len(parts) > 8 else "")
        out.append(SIDECAR_FIX[kind].format(n=len(parts), parts=shown))
    return out


def annotate_support(problem: Any, plan: Plan) -> None:
    """Add to each step's ``why`` what holds the part up (rests on, held by a later fastener,
    on the table), when the plan obeys support under gravity."""
    placed = 0
    index = {n: i for i, n in enumerate(problem.names)}
    for step in plan.steps:
        i = index.get(step.part)
        if i is None:
            return
        line = problem.held_how(placed, i)
        if line and line not in step.why:
            step.why.append(line)
        placed |= 1 << i


def predicates_record(problem: Any) -> dict[str, Any]:
    """Which feasibility predicates the plan obeys, for the plan file and run.json."""
    from ..planner.problem import UNCARRIED, from_geometry

    o = problem.options
    geo = problem.model is not None and from_geometry(problem.model)
    return {
        "liaison": bool(o.require_liaison),
        "stability": ("gravity" if geo else "support matrix") if o.require_stability else False,
        "fastener_order": bool(o.require_fastener_order),
        "tool_access": bool(o.require_tool_access),
        "subassembly_bases": [problem.names[k] for k in problem.sub_bases],
        "assumed_held": [problem.names[i] for i, w in enumerate(problem.gravity_why) if w == UNCARRIED]
        if o.require_stability else [],
    }


def _dfa(model: Model, plan: Plan, options: RunOptions, stages: _Stages) -> dict[int, Any] | None:
    """Seed 001 level reduction of the chosen sequence, both cases; the chosen case's groups
    become ``plan.merges``."""
    if plan.subassemblies:
        stages.skip("dfa", "a subassembly plan: Bala Murali et al.'s level reduction needs a linear sequence of parts")
        return None
    try:
        from ..dfa import reduce_levels
    except ImportError as err:
        stages.skip("dfa", f"DFA stage not available ({err}): no merge proposals")
        return None

    def go() -> dict[int, Any]:
        from ..merge_rule import DfaOptions, pair_facts
        from ..planner import Problem

        seq, dirs = plan.sequence, [s.direction or None for s in plan.steps]
        # one Problem and one pair_facts for both cases (each case restates its assumptions)
        problem, facts = Problem.from_model(model), pair_facts(model, DfaOptions())
        out = {case: reduce_levels(model, seq, dirs, case=case, problem=problem, facts=facts) for case in (1, 2)}
        plan.merges = [list(g) for g in out[options.dfa_case].groups if len(g) > 1]
        return out

    return stages.run("dfa", go)


def _assess(model: Model, plan: Plan, assembly: Assembly | None, stages: _Stages, name: str = "dfa: assessment",
            source: str = "") -> Any:
    """Chart handling/insertion times, N_min and the design-efficiency index of ``plan``; when ``source``
    is given, ``plan.merges`` (the level-reduction groups) are filtered by the three questions."""
    try:
        from ..dfa import assess
    except ImportError as err:
        stages.skip(name, f"DFA assessment not available ({err})")
        return None
    cands = [list(g) for g in plan.merges] if source else []
    out = stages.run(name, lambda: assess(model, plan.sequence, [s.direction or None for s in plan.steps],
                                          assembly=assembly, candidates=cands, source=source))
    if source:
        plan.merges = out.recommended
    return out


def run_pipeline(
    source: str | Path,
    outdir: str | Path,
    options: RunOptions | None = None,
    progress: Progress | None = None,
    *,
    force: bool = False,
) -> RunResult:
    """Run every stage on the CAD file ``source`` and write the results into ``outdir`` (atomic).

    ``force`` allows an output folder that is the root, the home folder, the current
    folder or one of its parents (its content is still checked before it is replaced).
    """
    from ..limits import memory_cap

    options = options or RunOptions()
    outdir = Path(outdir)
    infeasible: InfeasibleError | None = None
    if not options.external_references:
        from ..geometry.refs import check_external_references

        check_external_references(source)
    with memory_cap(source, options.max_memory_gb), atomic_dir(outdir, run_folder_replaceable, force=force) as tmp:
        try:
            return _run_into(source, outdir, tmp, options, progress)
        except InfeasibleError as err:
            if getattr(err, "files", None) is None:
                raise
            infeasible = err  # its folder is written: let atomic_dir move it into place, then raise
    raise infeasible


def _run_into(source: str | Path, outdir: Path, tmp: Path, options: RunOptions, progress: Progress | None) -> RunResult:
    from ..geometry import load_assembly
    from ..viz.infeasible import subassembly_blocks
    from ..viz.report import plot_convergence, write_report
    from ..viz.rerun_log import RecordedPlan, record
    from ..viz.steps import VizOptions
    from ..viz.usd_anim import write_animated_usd

    stages = _Stages(progress)
    warnings: list[str] = []
    assembly = stages.run("load", lambda: load_assembly(source))
    model = stages.run("extract", lambda: _extract(assembly, stages, options))
    model = _tools(model, assembly, stages)
    try:
        plan, plans = stages.run("plan", lambda: _plan(model, options, stages, warnings))
    except InfeasibleError as err:  # still a folder to inspect (viz/infeasible.py), then exit 1
        _write_infeasible(err, source, outdir, tmp, assembly, model, options, stages, warnings)
        raise
    warnings.extend(missing_warnings(plan.extra.get("unknown") or {}))
    warnings.extend(f.message for f in model.findings if f.code == "disconnected")
    uncarried = (plan.extra.get("predicates") or {}).get("assumed_held") or []
    if uncarried:
        warnings.append(f"{', '.join(uncarried)}: nothing in the CAD can carry "
                        f"{'it' if len(uncarried) == 1 else 'them'} under gravity (no part below, no fastener): "
                        "planned as if held in place; a fastener or joint may be missing from the CAD")
    _schedule(model, plan, options, stages, warnings)
    dfa = _dfa(model, plan, options, stages)
    assessment = _assess(model, plan, assembly, stages, source=f"level reduction case {options.dfa_case}") \
        if dfa is not None else None
    for p in plans:
        if p is not plan:
            p.merges = []
    after = _redesign(assembly, plan, options, stages, warnings) if options.redesign else None
    files: dict[str, Path] = {}

    def write() -> None:
        model.save(tmp / "model.json")
        plan.save(tmp / "plan.json")
        files["model"], files["plan"] = outdir / "model.json", outdir / "plan.json"
        if len(plans) > 1:
            (tmp / "plans").mkdir()
            for p in plans:
                p.save(tmp / "plans" / f"{p.planner}.json")
            files["plans"] = outdir / "plans"
        ordered = [plan] + [p for p in plans if p is not plan]
        labels = [p.planner for p in ordered]  # one run per planner: unique
        recorded: list[Any] = list(ordered)
        if after is not None:
            _write_redesign(tmp / "redesign", after, files, outdir)
            recorded.append(RecordedPlan(after.plan, "redesign", after.assembly, after.model))
        rec = record(
            tmp / "recording.rrd", assembly, model, recorded, labels=labels + (["redesign"] if after else []),
            options=VizOptions(color_by=options.color_by), spawn=options.spawn, connect=options.connect,
            progress=lambda s, f: stages.tick("write: recording", f),
        )
        warnings.extend(rec.warnings)
        files["recording"] = outdir / "recording.rrd"
        if dfa:
            write_json(tmp / "dfa.json", {"schema": "asmplan.dfa-levels/1", "chosen_case": options.dfa_case,
                                          "cases": {str(c): r.to_dict() for c, r in dfa.items()},
                                          "assessment": None if assessment is None else assessment.to_dict()})
            files["dfa"] = outdir / "dfa.json"
        write_animated_usd(tmp / "animated.usda", assembly, plan.flattened(), model=model)
        files["animated_usd"] = outdir / "animated.usda"
        png = plot_convergence(plans, tmp / "convergence.png")
        if png is not None:
            files["convergence"] = outdir / "convergence.png"
        else:
            warnings.append("no planner recorded a convergence history: no convergence.png")
        notes = [f"chosen plan: {plan.planner}" + (" (proven optimal)" if plan.optimal else "")]
        unknown = plan.extra.get("unknown") or {}
        if plan.optimal and unknown:
            notes.append("the proof of optimality holds for the data known: "
                         + "; ".join(f"{k} unknown for {len(v)} part(s)" for k, v in unknown.items())
                         + " (counted as no tool change and 0 s)")
        base = plan.extra.get("base_part")
        if base:
            notes.append(f"base part: {base['part']} ({base['source']}; {base['why']})")
        pred = plan.extra.get("predicates") or {}
        if pred:
            on = [k.replace("_", " ") + ("" if v is True else f" ({v})") for k, v in pred.items()
                  if v and k != "subassembly_bases"]
            notes.append("every step obeys: blocking" + "".join(", " + x for x in on)
                         + ("" if len(on) >= 3 else "; not checked: "
                            + ", ".join(k.replace("_", " ") for k in ("liaison", "stability", "fastener_order")
                                        if not pred.get(k))))
        notes += [f"stage {s.name}: {s.status}" + (f" ({s.message})" if s.message else "")
                 for s in stages.reports if s.status != "done"] + warnings
        rep = write_report(
            tmp / "report.md", model, [p.flattened() for p in ordered], assembly=assembly, labels=labels, dfa=dfa, dfa_assessment=assessment,
            convergence_png="convergence.png" if png is not None else None,
            files={k: str(v.relative_to(outdir)) for k, v in files.items()}, notes=notes,
            extra=((_redesign_blocks(plan, model, dfa, after, options, assessment) if after is not None else [])
                   + subassembly_blocks(plan)) or None,
            html_too=options.html,
            redesign=None if after is None else (after.assembly, after.plan, after.model),
        )
        files["report"] = outdir / "report.md"
        if rep.html is not None:
            files["report_html"] = outdir / "report.html"
        if (tmp / "report_files").is_dir():  # the HTML report's pictures, charts and 3D viewer
            files["report_files"] = outdir / "report_files"
        for g in sorted(tmp.glob("gantt_*.png")):  # the report's Gantt charts (--stations)
            files[g.stem] = outdir / g.name
        written = sorted(p.relative_to(tmp).as_posix() for p in tmp.rglob("*") if not p.is_dir())
        write_json(tmp / MANIFEST, {
            "schema": MANIFEST_SCHEMA,
            "source": str(Path(source).resolve()),
            "options": {k: v for k, v in options.__dict__.items()},
            "chosen_planner": plan.planner,
            "base_part": plan.extra.get("base_part"),
            "predicates": plan.extra.get("predicates"),
            "files": {k: str(v.relative_to(outdir)) for k, v in files.items()},
            "stages": [s.__dict__ for s in stages.reports] + [{"name": "write", "status": "done"}],
            "warnings": warnings,
            "written": [*written, MANIFEST],  # every file: what a later run may replace
        })
        files["manifest"] = outdir / MANIFEST

    stages.run("write", write)
    return RunResult(outdir, plan, plans, model, files, stages.reports, warnings, dfa, after, assessment)


def _write_infeasible(err: InfeasibleError, source: str | Path, outdir: Path, tmp: Path, assembly: Assembly,
                      model: Model, options: RunOptions, stages: _Stages, warnings: list[str]) -> None:
    """Check what would free the interlocked groups (re-extracting them), write the folder, and
    leave ``outdir`` and ``files`` on the error for the CLI."""
    from ..planner import Problem
    from ..planner.interlock import Infeasibility
    from ..planner.unlock import check_options

    diag = err.diagnosis
    if isinstance(diag, Infeasibility) and diag.groups:
        from ..extraction.rejudge import rejudger

        stages.run("diagnose", lambda: check_options(diag, Problem.from_model(model), rejudger(assembly, model)))
    manifest = {"name": MANIFEST, "schema": MANIFEST_SCHEMA, "options": dict(options.__dict__),
                "chosen_planner": None, "warnings": warnings,
                "stages": [s.__dict__ for s in stages.reports] + [{"name": "write", "status": "done"}]}
    files = stages.run("write", lambda: write_infeasible(outdir, tmp, source, assembly, model, diag, manifest,
                                                         options.html))
    err.outdir, err.files = outdir, files  # type: ignore[attr-defined]


def _write_redesign(folder: Path, after: Redesigned, files: dict[str, Path], outdir: Path) -> None:
    from ..geometry import write_usd
    from ..viz.usd_anim import write_animated_usd

    folder.mkdir()
    write_usd(after.assembly, folder / "assembly.usda")
    after.model.save(folder / "model.json")
    after.plan.save(folder / "plan.json")
    write_animated_usd(folder / "animated.usda", after.assembly, after.plan, model=after.model)
    for role, name in (("redesign_assembly", "assembly.usda"), ("redesign_model", "model.json"),
                       ("redesign_plan", "plan.json"), ("redesign_animated_usd", "animated.usda")):
        files[role] = outdir / "redesign" / name


def _redesign_blocks(plan: Plan, model: Model, dfa: Any, after: Redesigned, options: RunOptions,
                     assessment: Any = None) -> list[Any]:
    """Before/after table and the redesigned sequence, for the report."""
    from ..viz.report import Block, sequence_blocks

    def row(label: str, f: Callable[[Plan, Model], Any]) -> list[str]:
        return [label, str(f(plan, model)), str(f(after.plan, after.model))]

    def total(key: str) -> Callable[[Plan, Model], Any]:
        return lambda p, m: "" if key not in p.totals else f"{p.totals[key]:g}"

    levels_before = getattr((dfa or {}).get(options.dfa_case), "levels", None)
    rows = [
        row("parts", lambda p, m: m.n),
        row("assembly levels (n - 1)", lambda p, m: m.n - 1),
        row("planner", lambda p, m: p.planner + (" (proven optimal)" if p.optimal else "")),
        row("feasible", lambda p, m: p.feasible),
        row("cost", total("cost")),
        row("direction changes", total("direction_changes")),
        row("tool changes", total("tool_changes")),
        row("time s", total("time_s")),
    ]
    for label, key in (("manual assembly time, DFA charts (s)", "total"), ("design-efficiency index", "index")):
        vals = []
        for a in (assessment, after.assessment):
            x = None if a is None else (a.times.total_s if key == "total" else a.design_efficiency)
            vals.append("-" if x is None else f"{x:.4g}")
        rows.append([label, *vals])
    text = (f"The DFA merges ({'; '.join(', '.join(g) for g in plan.merges)}) applied to the geometry by mesh "
            f"union, then extracted and planned again. Level reduction predicted {levels_before} levels.")
    return [Block("h2", "Redesign: before and after the DFA merges"), Block("p", text),
            Block("table", header=["", "before", "after"], rows=rows),
            *sequence_blocks("Sequence: redesign", after.plan, after.assembly, after.model)]


def run_folder_replaceable(folder: Path, extra: tuple[str, ...] = ()) -> str | None:
    """None when ``folder`` may be replaced by a new run: it is empty, or its ``run.json`` is a
    valid manifest of this tool and every file in it is one that manifest lists (``extra``:
    files a batch adds beside them). Otherwise the reason, naming what is not ours."""
    entries = list(folder.iterdir())
    if not entries:
        return None
    path = folder / MANIFEST
    if not path.is_file() or path.is_symlink():
        return (f"is not empty ({_listing(sorted(p.name for p in entries))}) and holds no {MANIFEST} "
                "of an earlier asmplan run")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        manifest = None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    written = manifest.get("written") if isinstance(manifest, dict) else None
    if (not isinstance(manifest, dict) or manifest.get("schema") != MANIFEST_SCHEMA or not isinstance(files, dict)
            or not all(isinstance(v, str) for v in files.values())
            or not (written is None or isinstance(written, list) and all(isinstance(v, str) for v in written))):
        return f"holds a {MANIFEST} that is not an asmplan run manifest"
    allowed = {MANIFEST, *extra}
    if written is not None:
        allowed.update(written)
        found = [p for p in folder.rglob("*") if p.is_symlink() or not p.is_dir()]
        foreign = sorted(p.relative_to(folder).as_posix() for p in found
                         if p.relative_to(folder).as_posix() not in allowed)
        # a folder the manifest does not know of (even an empty one) is the user's
        known_dirs = {str(Path(w).parent.as_posix()) for w in allowed}
        foreign += sorted(p.relative_to(folder).as_posix() + "/" for p in folder.rglob("*")
                          if p.is_dir() and not p.is_symlink() and p.relative_to(folder).as_posix() not in known_dirs)
    else:  # an older manifest lists files and folders by role only: compare the top level
        allowed.update(Path(v).parts[0] for v in files.values() if Path(v).parts)
        foreign = sorted(p.name for p in entries if p.name not in allowed)
    if foreign:
        return f"holds files that its {MANIFEST} does not list ({_listing(sorted(set(foreign)))})"
    return None


def _listing(names: list[str], most: int = 3) -> str:
    return ", ".join(names[:most]) + (f" and {len(names) - most} more" if len(names) > most else "")


def load_run(folder: str | Path) -> tuple[Any, Model, list[Any]]:
    """An earlier run's folder as ``(assembly, model, plans)`` ready for :func:`record`.

    The assembly is read back from ``animated.usda`` (the default time code is
    the assembled product), so the folder is self-contained. Plans: the chosen
    one first, then the others in ``plans/``, then ``redesign/`` as a
    :class:`RecordedPlan` with its own assembly and model.
    """
    from ..geometry import load_assembly
    from ..model import Model
    from ..plan import Plan
    from ..viz.rerun_log import RecordedPlan

    folder = Path(folder)
    if not (folder / MANIFEST).is_file():
        raise InputError(folder, f"not an asmplan run folder (no {MANIFEST})")
    from ..validate import check_plan_against

    model = Model.load(folder / "model.json")
    chosen = Plan.load(folder / "plan.json")
    check_plan_against(chosen, model, folder / "plan.json")
    plans: list[Any] = [RecordedPlan(chosen, chosen.planner)]
    for path in sorted((folder / "plans").glob("*.json")) if (folder / "plans").is_dir() else []:
        other = Plan.load(path)
        if other.planner != chosen.planner:
            plans.append(RecordedPlan(other, other.planner))
    red = folder / "redesign"
    if (red / "plan.json").is_file():
        plans.append(RecordedPlan(Plan.load(red / "plan.json"), "redesign",
                                  load_assembly(red / "animated.usda"), Model.load(red / "model.json")))
    return load_assembly(folder / "animated.usda"), model, plans


def write_infeasible(
    outdir: Path,
    tmp: Path,
    source: str | Path,
    assembly: Assembly | None,
    model: Model,
    diag: Any,
    manifest: dict[str, Any],
    html: bool = True,
) -> dict[str, Path]:
    """Write the files of an infeasible run into ``tmp``, the staging folder of ``outdir``
    (the caller's :func:`asmplan.fileio.atomic_dir` moves it into place); returns role -> path."""
    from ..viz.infeasible import diagnosis_blocks, record_diagnosis
    from ..viz.report import render_html, render_markdown

    files: dict[str, Path] = {}
    model.save(tmp / "model.json")
    files["model"] = outdir / "model.json"
    write_json(tmp / "diagnosis.json", {"schema": "asmplan.diagnosis/1", "feasible": False,
                                        "summary": diag.summary(), **diag.to_dict()})
    files["diagnosis"] = outdir / "diagnosis.json"
    blocks = diagnosis_blocks(diag, model)
    (tmp / "report.md").write_text(render_markdown(blocks), encoding="utf-8")
    files["report"] = outdir / "report.md"
    if html:
        (tmp / "report.html").write_text(render_html(blocks), encoding="utf-8")
        files["report_html"] = outdir / "report.html"
    record_diagnosis(tmp / "recording.rrd", assembly, model, diag)
    files["recording"] = outdir / "recording.rrd"
    written = sorted(p.relative_to(tmp).as_posix() for p in tmp.rglob("*") if not p.is_dir())
    write_json(tmp / manifest["name"], {
        **{k: v for k, v in manifest.items() if k != "name"},
        "source": str(Path(source).resolve()),
        "status": "infeasible",
        "files": {k: str(v.relative_to(outdir)) for k, v in files.items()},
        "written": [*written, manifest["name"]],  # every file: what a later run may replace
    })
    files["manifest"] = outdir / manifest["name"]
    return files
