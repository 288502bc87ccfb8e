"""Every planner against the exact optimum: optimality gap, share of optimal runs, time.

Problems: every ``samples/*/model.json`` (each under its paper's objective
form: seed 000's eq. 1 for the motor drive, seed 003's time for the gearbox
tasks, the weighted count of direction and tool changes otherwise), every
sample's solids (``samples/*/*.usda``) extracted, tools selected where the
paper has them, under the paper's objective (motor drive seed000, bearing
seed002, others weighted), and generated problems of 12, 30, 60, 120 and 200
parts (:func:`asmplan.planner.synthetic.random_model`).

The reference is the exact planner's proven optimum where it finishes within
``--exact-s``; otherwise the best cost known (the best of the exact planner's
incumbent and every run of every heuristic), marked ``best known``.

Each metaheuristic runs ``--seeds`` times in two configurations:

- ``default``: the paper's operators and the default budget (what
  ``asmplan plan --planner X`` does);
- ``timed``: a time budget of ``--timed-s`` seconds (the run uses it all),
  with ``repair=true`` for GA, SA and DPSO, on the generated problems of
  ``--timed-from`` (120) parts and more, ``--timed-seeds`` (3) seeds.

Prints one table and writes ``bench/results/planners.csv``; the gap is
``(cost - reference) / max(|reference|, 1)``; "at ref" counts the runs that
reach the reference (the optimum when it is proven). Times are medians of the
runs, wall clock (on a shared machine they vary with the load).

``--scale`` prints instead the scale table: generated products of 20 to 500
parts (:func:`asmplan.planner.synthetic.random_product`, seed 1: blocking
from contacts and lines of sight, all six directions open, 30 % of the
parent links as precedence, tools and grippers; the objective counts
direction and tool changes), each run in a fresh process (so its peak
resident memory is its own): the greedy plan (time, cost), the exact
planner (``--exact-s``, proven or gap) by A* and by CP-SAT (``method=cpsat``,
to ``--exact-max-n`` parts), and ``lns`` under ``--lns-s``: time to the
first feasible plan, final cost, its proven lower bound and gap, and the gap
to the best bound any of them proved. Then the
budget check: every planner under ``--budget-s`` on the 60 and 200-part
products (wall time / budget).

Usage::

    .venv/bin/python bench/planners.py --scale         # scale table (about 3 minutes)
    .venv/bin/python bench/planners.py                 # everything (several minutes)
    .venv/bin/python bench/planners.py --quick         # samples and 12/30 parts, 3 seeds
    .venv/bin/python bench/planners.py --sizes 200 --timed-s 30 --seeds 3
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEURISTICS = ("ga", "sa", "dpso", "aco")
SAMPLE_FORMS = {"motor_drive": "seed000", "gearbox_tasks": "time"}


@dataclass
class Case:
    name: str
    problem: object
    objective: object
    generated: bool


def sample_cases(with_geometry: bool) -> list[Case]:
    from asmplan.model import Model
    from asmplan.planner import Objective, Problem

    out = []
    for path in sorted((ROOT / "samples").glob("*/model.json")):
        name = path.parent.name
        form = SAMPLE_FORMS.get(name, "weighted")
        out.append(Case(f"{name} ({form})", Problem.from_model(Model.load(path)), Objective(form=form), False))
    if with_geometry:
        out += extracted_sample_cases()
    return out


# samples built as geometry (samples/make_*.py): objective form, problem options,
# whether tooling picks the tools (seed 002's tools are its grasp resources T1, T2 instead);
# any other samples/*/*.usda is extracted under the weighted objective
EXTRACTED_SAMPLES: dict[str, tuple[str, dict, bool]] = {
    "motor_drive": ("seed000", {}, True),
    "bearing": ("seed002", {"base": ""}, False),  # seed 002 Table 2: At1 holds part 6
}


def extracted_sample_cases() -> list[Case]:
    """Every sample's solids extracted (tools selected where the paper has them), under its paper's objective."""
    from asmplan.planner import Objective, Problem, ProblemOptions

    out = []
    for path in sorted((ROOT / "samples").glob("*/*.usda")):
        name = path.parent.name
        form, options, tooling = EXTRACTED_SAMPLES.get(name, ("weighted", {}, False))
        try:
            from asmplan.extraction import extract
            from asmplan.geometry import load_assembly

            model = extract(load_assembly(path))
            if tooling:
                from asmplan.tooling import select_tools

                model = select_tools(model).apply(model)
            problem = Problem.from_model(model, ProblemOptions(**options))
            out.append(Case(f"{name} (extracted, {form})", problem, Objective(form=form), False))
        except Exception as err:  # noqa: BLE001 - a bench should report, not stop
            print(f"{name} skipped: {type(err).__name__}: {err}", file=sys.stderr)
    return out


def generated_cases(sizes: list[int]) -> list[Case]:
    from asmplan.planner import Objective, Problem
    from asmplan.planner.synthetic import random_model

    return [Case(f"generated {n}", Problem.from_model(random_model(n, seed=1)), Objective(), True) for n in sizes]


@dataclass
class Row:
    problem: str
    n: int
    planner: str
    config: str
    reference: float
    proven: bool
    runs: int
    feasible: int
    optimal: int
    mean_gap: float
    max_gap: float
    median_s: float
    best_cost: float


def run_case(case: Case, args: argparse.Namespace) -> list[Row]:
    from asmplan.errors import InfeasibleError
    from asmplan.planner import Budget, solve

    p, obj = case.problem, case.objective
    t = time.perf_counter()
    try:
        ex = solve(p, obj, "exact", budget=Budget(time_s=args.exact_s))
        ex_cost, proven = ex.evaluation.cost, bool(ex.optimal)
    except InfeasibleError as err:
        print(f"{case.name}: exact planner stopped without a sequence: {err}", file=sys.stderr)
        ex_cost, proven = float("inf"), False
    ex_s = time.perf_counter() - t

    configs = [("default", {}, None)]
    if case.generated and p.n >= args.timed_from and args.timed_s > 0:
        configs.append(("timed", {"repair": True}, args.timed_s))
    runs: dict[tuple[str, str], list[tuple[float, bool, float]]] = {}
    for planner in args.planners:
        for cname, params, time_s in configs:
            prm = {} if planner == "aco" else dict(params)  # the ants build feasible sequences
            out = []
            for seed in range(args.seeds if time_s is None else args.timed_seeds):
                t = time.perf_counter()
                r = solve(p, obj, planner, seed=seed, params=prm, budget=Budget(time_s=time_s))
                out.append((r.evaluation.cost, r.evaluation.feasible, time.perf_counter() - t))
            runs[(planner, cname)] = out
            print(f"  {case.name:<28} {planner:<5} {cname:<8} best {min(c for c, _, _ in out):g}", file=sys.stderr)

    ref = ex_cost
    if not proven:
        ref = min([ex_cost] + [c for rs in runs.values() for c, f, _ in rs if f])
    rows = [Row(case.name, p.n, "exact", "default", ref, proven, 1, int(ex_cost < float("inf")),
                int(abs(ex_cost - ref) < 1e-9), gap(ex_cost, ref), gap(ex_cost, ref), ex_s, ex_cost)]
    for (planner, cname), out in runs.items():
        gaps = [gap(c, ref) if f else float("inf") for c, f, _ in out]
        rows.append(
            Row(case.name, p.n, planner, cname, ref, proven, len(out), sum(f for _, f, _ in out),
                sum(g < 1e-9 for g in gaps), statistics.fmean(gaps), max(gaps),
                statistics.median(s for _, _, s in out), min(c for c, _, _ in out))
        )
    return rows


SCALE_SIZES = [20, 40, 60, 100, 200, 500]


def _warm() -> None:
    """Import every planner and run each once on a tiny problem, and load the compiled A*'s
    kernels (numba's import and cache load, 0.5-0.9 s once per process), so timings leave
    out imports."""
    from asmplan.planner import Budget, Objective, Problem, compiled, load_planners, solve
    from asmplan.planner.synthetic import random_product

    compiled.kernels()
    p = Problem.from_model(random_product(6, seed=0))
    for name in load_planners():
        solve(p, Objective(), name, seed=0, budget=Budget(time_s=0.05))


def scale_one(n: int, exact_s: float, lns_s: float) -> dict:
    """One row of the scale table (run in a child process)."""
    from asmplan.errors import PlanningError
    from asmplan.planner import Budget, Objective, Problem, solve
    from asmplan.planner.synthetic import random_product

    _warm()
    p = Problem.from_model(random_product(n, seed=1))
    obj = Objective()
    t = time.perf_counter()
    g = solve(p, obj, "greedy")
    row = {"n": n, "greedy_s": time.perf_counter() - t, "greedy_cost": g.evaluation.cost}
    bounds = []
    if exact_s > 0:
        for key, method in (("exact", "astar"), ("cpsat", "cpsat")):
            t = time.perf_counter()
            try:
                ex = solve(p, obj, "exact", params={"method": method}, budget=Budget(time_s=exact_s))
                row.update({f"{key}_s": time.perf_counter() - t, f"{key}_cost": ex.evaluation.cost,
                            f"{key}_proven": bool(ex.optimal), f"{key}_gap": ex.gap or 0.0})
                bounds.append(ex.lower_bound)
            except PlanningError as err:
                row.update({f"{key}_s": time.perf_counter() - t, f"{key}_error": str(err)[:60]})
    t = time.perf_counter()
    r = solve(p, obj, "lns", budget=Budget(time_s=lns_s))
    row.update(lns_s=time.perf_counter() - t, first_s=r.extra.get("first_feasible_s"),
               cost=r.evaluation.cost, lb=r.lower_bound, gap=r.gap, optimal=bool(r.optimal),
               feasible=bool(r.evaluation.feasible))
    best_lb = max([r.lower_bound] + bounds)
    row.update(best_lb=best_lb, best_gap=(r.evaluation.cost - best_lb) / max(abs(r.evaluation.cost), 1.0))
    return row


def budget_one(n: int, planner: str, params: dict, budget_s: float) -> dict:
    from asmplan.planner import Budget, Objective, Problem, solve
    from asmplan.planner.synthetic import random_product

    _warm()
    p = Problem.from_model(random_product(n, seed=1))
    t = time.perf_counter()
    r = solve(p, Objective(), planner, seed=0, params=params, budget=Budget(time_s=budget_s))
    return {"s": time.perf_counter() - t, "cost": r.evaluation.cost, "feasible": bool(r.evaluation.feasible)}


def exact_one(n: int, method: str, time_s: float) -> dict:
    """The exact planner on a generated precedence model (``random_model(n, seed=1)``)."""
    from asmplan.planner import Budget, Objective, Problem, solve
    from asmplan.planner.synthetic import random_model

    _warm()
    p = Problem.from_model(random_model(n, seed=1))
    t, c = time.perf_counter(), time.process_time()
    r = solve(p, Objective(), "exact", params={"method": method}, budget=Budget(time_s=time_s))
    return {"s": time.perf_counter() - t, "cpu": time.process_time() - c, "cost": r.evaluation.cost,
            "lb": r.lower_bound, "optimal": bool(r.optimal)}


def _child(call: str, *args) -> tuple[dict, float]:
    """Run ``call(*args)`` of this file in a fresh process: (its result, its peak RSS in MiB)."""
    import json
    import os
    import subprocess

    here = str(Path(__file__).parent)
    code = (
        f"import json, sys; sys.path.insert(0, {here!r}); import planners as b; "
        f"print(json.dumps(b.{call}(*json.loads(sys.argv[1]))))"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, json.dumps(list(args))], stdout=subprocess.PIPE, text=True)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"{call}{args} failed with exit code {proc.returncode}")
    return json.loads(out.strip().splitlines()[-1]), usage.ru_maxrss / 1024.0


def run_scale(args: argparse.Namespace) -> None:
    print(f"Scale: generated products (random_product, seed 1), objective dc + tc; exact {args.exact_s:g} s, lns {args.lns_s:g} s")
    head = ["parts", "greedy s", "greedy cost", "exact A*", "exact CP-SAT", "lns first s", "lns cost",
            "lns bound", "lns gap", "best bound", "gap to best", "lns s", "peak MiB"]
    lines = [head]

    def cell(row: dict, key: str) -> str:
        if f"{key}_cost" not in row:
            return row.get(f"{key}_error", "-")
        if row[f"{key}_proven"]:
            return f"proven {row[f'{key}_cost']:g} in {row[f'{key}_s']:.2f} s"
        return f"{row[f'{key}_cost']:g}, gap {100 * row[f'{key}_gap']:.0f}% at {row[f'{key}_s']:.1f} s"

    for n in args.sizes:
        row, rss = _child("scale_one", n, args.exact_s if n <= args.exact_max_n else 0.0, args.lns_s)
        lines.append([str(n), f"{row['greedy_s']:.3f}", f"{row['greedy_cost']:g}", cell(row, "exact"), cell(row, "cpsat"),
                      f"{row['first_s']:.3f}", f"{row['cost']:g}", f"{row['lb']:g}", f"{100 * row['gap']:.1f}%",
                      f"{row['best_lb']:g}", f"{100 * row['best_gap']:.1f}%", f"{row['lns_s']:.1f}", f"{rss:.0f}"])
        print("  ".join(lines[-1]), file=sys.stderr)
    _print(lines)
    print(f"\nExact planners on generated precedence models (random_model, seed 1), objective dc + tc, {args.exact_s:g} s")
    lines = [["parts", "method", "s", "CPU s", "cost", "bound", "proven"]]
    for n in (20, 30, 40, 50):
        for method in ("astar", "cpsat"):
            row, _ = _child("exact_one", n, method, args.exact_s)
            lines.append([str(n), method, f"{row['s']:.2f}", f"{row['cpu']:.2f}", f"{row['cost']:g}",
                          f"{row['lb']:g}", str(row["optimal"])])
            print("  ".join(lines[-1]), file=sys.stderr)
    _print(lines)
    print(f"\nBudgets: wall time / --budget-s {args.budget_s:g} (fresh process each)")
    lines = [["parts", "planner", "params", "s", "ratio", "cost", "feasible"]]
    for n in (60, 200):
        for planner, params in [("exact", {}), ("exact", {"method": "dp"}), ("exact", {"method": "cpsat"}), ("lns", {}), ("ga", {}), ("ga", {"repair": True}),
                                ("sa", {}), ("sa", {"repair": True}), ("dpso", {}), ("dpso", {"repair": True}), ("aco", {})]:
            row, _ = _child("budget_one", n, planner, params, args.budget_s)
            lines.append([str(n), planner, ",".join(f"{k}={v}" for k, v in params.items()) or "-", f"{row['s']:.2f}",
                          f"{row['s'] / args.budget_s:.2f}", f"{row['cost']:g}", str(row["feasible"])])
            print("  ".join(lines[-1]), file=sys.stderr)
    _print(lines)


def _print(lines: list[list[str]]) -> None:
    widths = [max(len(x[k]) for x in lines) for k in range(len(lines[0]))]
    for k, line in enumerate(lines):
        print("  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)))
        if k == 0:
            print("  ".join("-" * w for w in widths))


def gap(cost: float, ref: float) -> float:
    return (cost - ref) / max(abs(ref), 1.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="*", default=[12, 30, 60, 120, 200])
    ap.add_argument("--exact-s", type=float, default=20.0, help="time budget of the exact planner")
    ap.add_argument("--timed-s", type=float, default=30.0, help="time budget of the 'timed' runs (0: none)")
    ap.add_argument("--timed-seeds", type=int, default=3, help="seeds of the 'timed' runs")
    ap.add_argument("--timed-from", type=int, default=120, help="smallest generated size with 'timed' runs")
    ap.add_argument("--no-geometry", "--no-gear9", dest="no_geometry", action="store_true", help="skip extracting the samples' geometry")
    ap.add_argument("--quick", action="store_true", help="samples and 12/30 parts, 3 seeds")
    ap.add_argument("--planners", nargs="*", default=list(HEURISTICS), choices=HEURISTICS, help="metaheuristics to run")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "planners.csv")
    ap.add_argument("--scale", action="store_true", help="the scale table (generated products, 20-500 parts)")
    ap.add_argument("--lns-s", type=float, default=10.0, help="time budget of lns in the scale table")
    ap.add_argument("--exact-max-n", type=int, default=60, help="largest size the scale table runs the exact planner on")
    ap.add_argument("--budget-s", type=float, default=2.0, help="budget of the budget check (--scale)")
    args = ap.parse_args()
    if args.scale:
        if args.sizes == [12, 30, 60, 120, 200]:
            args.sizes = SCALE_SIZES
        if args.exact_s == 20.0:
            args.exact_s = 10.0
        run_scale(args)
        return
    if args.quick:
        args.seeds, args.sizes, args.timed_s = 3, [12, 30], 0.0

    cases = sample_cases(not args.no_geometry) + generated_cases(args.sizes)
    rows: list[Row] = []
    for case in cases:
        rows += run_case(case, args)

    head = ["problem", "n", "planner", "config", "reference", "runs", "feasible", "at ref", "mean gap", "max gap", "median s"]
    lines = [head]
    for r in rows:
        lines.append([
            r.problem, str(r.n), r.planner, r.config,
            f"{r.reference:g}" + ("" if r.proven else " (best known)"),
            str(r.runs), f"{r.feasible}/{r.runs}", f"{r.optimal}/{r.runs}",
            f"{100 * r.mean_gap:.2f}%", f"{100 * r.max_gap:.2f}%", f"{r.median_s:.3f}",
        ])
    widths = [max(len(x[k]) for x in lines) for k in range(len(head))]
    for k, line in enumerate(lines):
        print("  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)))
        if k == 0:
            print("  ".join("-" * w for w in widths))

    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["problem", "n", "planner", "config", "reference", "proven", "runs", "feasible",
                    "at_reference", "mean_gap", "max_gap", "median_s", "best_cost"])
        for r in rows:
            w.writerow([r.problem, r.n, r.planner, r.config, r.reference, r.proven, r.runs, r.feasible,
                        r.optimal, r.mean_gap, r.max_gap, r.median_s, r.best_cost])
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
