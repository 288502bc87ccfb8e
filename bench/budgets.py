"""Time budgets on large typed-in models (issue 17: "budgets honoured, also on 8,000 parts").

For each size, a typed-in model from :func:`asmplan.planner.synthetic.random_model` (precedence,
directions, tools, task times; no geometry) is written to a JSON file (``--liaison``: also a
liaison matrix, the precedence made symmetric, and two materials, so that DFA has pairs to
merge and Boothroyd's third question to ask). Each figure is the median of ``--repeat`` runs
(3), each in a fresh process:

- ``solve()`` alone, as the Python API calls it (``solve(problem, objective, planner,
  Budget(time_s=B))``, no ``started``: the budget counts from the call): its wall time and its
  ``to_plan`` against the budget, the cost, the proven bound and the gap;
- the whole command ``asmplan plan MODEL --planner P --budget-s B --json -o plan.json`` per
  planner and ``asmplan dfa MODEL --budget-s B --json`` with case 1 and with both cases: the
  command's wall time, the file's load timed alone before it (outside the budget: the command
  loads the file again), and planning = command - load against the budget;
- ``asmplan run``'s planning stage (``pipeline.run._plan``, ``--planner auto`` and ``lns``; run
  needs CAD, so the typed-in model goes straight to the stage) against the budget.

    .venv/bin/python bench/budgets.py --sizes 1500 8000 --budget-s 2 --dfa
    .venv/bin/python bench/budgets.py --sizes 8000 --planners greedy --dfa --liaison
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

PLANNERS = ["exact", "greedy", "lns", "ga", "sa", "dpso", "aco"]

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from asmplan.model import Model
from asmplan.planner import Problem
from asmplan.planner.base import Budget, check_feasible, solve
from asmplan.planner.objective import Objective
path, planner, budget = sys.argv[1], sys.argv[2], float(sys.argv[3])
m = Model.load(path)
p = Problem.from_model(m)
check_feasible(p)
t1 = time.perf_counter()
try:
    r = solve(p, Objective(), planner, Budget(time_s=budget), seed=0)
    t2 = time.perf_counter()
    plan = r.to_plan(p, Objective())
    out = {"ok": True, "cost": r.evaluation.cost, "feasible": bool(r.evaluation.feasible),
           "lower_bound": r.lower_bound, "gap": r.gap, "solve_s": t2 - t1,
           "plan_s": time.perf_counter() - t1, "fallback": r.extra.get("fallback")}
except Exception as err:
    out = {"ok": False, "error": f"{type(err).__name__}: {err}", "solve_s": time.perf_counter() - t1}
out["setup_s"] = t1 - t0
out["total_s"] = time.perf_counter() - t0
print(json.dumps(out))
"""

# the whole command, in one process: the file's load timed alone first (the command loads it
# again), so planning = command - load is what --budget-s now covers
COMMAND = r"""
import json, sys, time
from asmplan.cli.main import cli
from asmplan.model import Model
path, args = sys.argv[1], sys.argv[2:]
t0 = time.perf_counter()
Model.load(path)
t1 = time.perf_counter()
try:
    cli.main(args, standalone_mode=False)
    code = 0
except SystemExit as e:
    code = e.code or 0
except Exception as err:
    code = f"{type(err).__name__}: {err}"
t2 = time.perf_counter()
print(json.dumps({"load_s": t1 - t0, "command_s": t2 - t1, "code": code}))
"""


# asmplan run's planning stage alone (run needs CAD; the typed-in model goes straight to it)
RUN_STAGE = r"""
import json, sys, time
from asmplan.model import Model
from asmplan.pipeline.run import RunOptions, _plan, _Stages
m = Model.load(sys.argv[1])
w = []
t = time.perf_counter()
plan, plans = _plan(m, RunOptions(planner=sys.argv[3], budget_s=float(sys.argv[2])), _Stages(None), w)
print(json.dumps({"stage_s": time.perf_counter() - t, "plans": len(plans), "best": plan.planner,
                  "cost": plan.totals.get("cost"), "warnings": w}))
"""


def run_stage(path: Path, budget_s: float, planner: str) -> dict:
    r = subprocess.run([sys.executable, "-c", RUN_STAGE, str(path), str(budget_s), planner],
                       capture_output=True, text=True, timeout=3600)
    lines = r.stdout.strip().splitlines()
    return json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {"error": r.stderr[-200:]}


def run_command(path: Path, args: list[str]) -> dict:
    """``asmplan ARGS`` in a fresh process: the file's load alone, the command's wall time."""
    r = subprocess.run([sys.executable, "-c", COMMAND, str(path), *args], capture_output=True, text=True,
                       timeout=3600)
    lines = r.stdout.strip().splitlines()
    if not lines or not lines[-1].startswith("{"):
        return {"load_s": float("nan"), "command_s": float("nan"), "planning_s": float("nan"), "code": r.returncode}
    d = json.loads(lines[-1])
    d["planning_s"] = d["command_s"] - d["load_s"]
    return d


def make_model(n: int, folder: Path, liaison: bool = False) -> Path:
    from asmplan.planner.synthetic import random_model

    path = folder / f"random{n}{'-liaison' if liaison else ''}.json"
    m = random_model(n, 0, task_times=True)
    if liaison:
        import numpy as np

        pred = np.asarray(m.precedence, dtype=bool)
        m.liaison = pred | pred.T
        for k, part in enumerate(m.parts):
            part.material = "steel" if k % 3 else "aluminium"
    m.save(path)
    return path


def median_of(runs: list[dict]) -> dict:
    """The run whose headline time is the median (each figure of one run, so they add up)."""
    ok = [r for r in runs if isinstance(r, dict)]
    key = next((k for k in ("plan_s", "planning_s", "stage_s") if all(k in r for r in ok)), None)
    if not ok or key is None:
        return ok[0] if ok else {}
    return sorted(ok, key=lambda r: r[key])[len(ok) // 2]


def run_planner(path: Path, planner: str, budget_s: float) -> dict:
    r = subprocess.run([sys.executable, "-c", CHILD, str(path), planner, str(budget_s)],
                       capture_output=True, text=True, timeout=3600)
    if r.returncode:
        return {"ok": False, "error": r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "crashed"}
    return json.loads(r.stdout.strip().splitlines()[-1])


def whole(label: str, r: dict, budget_s: float) -> str:
    """One line: the command's wall time, the load, and planning = command - load against the budget."""
    plan_s = r["command_s"] - r["load_s"]
    return (f"{label:30} command {r['command_s']:6.2f} s = load {r['load_s']:5.2f} s + planning {plan_s:6.2f} s"
            f" = {plan_s / budget_s:5.2f} x budget (exit {r['code']})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1500, 8000])
    ap.add_argument("--budget-s", type=float, default=2.0)
    ap.add_argument("--planners", nargs="+", default=PLANNERS)
    ap.add_argument("--dfa", action="store_true", help="also time asmplan dfa --budget-s")
    ap.add_argument("--liaison", action="store_true", help="models with a liaison matrix and materials")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure (the median is printed)")
    ap.add_argument("--no-solve", action="store_true", help="skip the solve()-alone table")
    args = ap.parse_args()
    rep = max(1, args.repeat)
    B = args.budget_s
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            path = make_model(n, Path(tmp), args.liaison)
            print(f"\n{n} parts (typed-in{', liaison, materials' if args.liaison else ''}, "
                  f"{path.stat().st_size / 1e6:.1f} MB), --budget-s {B:g}, medians of {rep} runs")
            if not args.no_solve:
                print("solve() alone (the Python API, the budget from the call):")
                print(f"{'planner':8} {'set-up s':>8} {'solve s':>8} {'+plan s':>8} {'/budget':>7} "
                      f"{'cost':>10} {'bound':>10} {'gap':>7}")
                for planner in args.planners:
                    r = median_of([run_planner(path, planner, B) for _ in range(rep)])
                    if not r.get("ok"):
                        print(f"{planner:8} failed: {r.get('error', '?')[:80]}")
                        continue
                    lb = "-" if r["lower_bound"] is None else f"{r['lower_bound']:.4g}"
                    gap = "-" if r["gap"] is None else f"{100 * r['gap']:.1f}%"
                    fb = " (greedy fallback)" if r.get("fallback") else ""
                    print(f"{planner:8} {r['setup_s']:8.2f} {r['solve_s']:8.2f} {r['plan_s']:8.2f} "
                          f"{r['plan_s'] / B:7.2f} {r['cost']:10.4g} {lb:>10} {gap:>7}{fb}")
            print("whole command (asmplan ... --budget-s B; planning = command - the file's load):")
            out = str(Path(tmp) / "plan.json")
            for planner in args.planners:
                r = median_of([run_command(path, ["plan", str(path), "--planner", planner, "--budget-s", str(B),
                                                  "--json", "-o", out]) for _ in range(rep)])
                print(whole(f"plan --planner {planner}", r, B))
            for planner in ["auto", "lns"]:
                r = median_of([run_stage(path, B, planner) for _ in range(rep)])
                if "error" in r or not r:
                    print(f"run --planner {planner}: failed: {r.get('error')}")
                    continue
                print(f"{'run --planner ' + planner:30} planning stage {r['stage_s']:6.2f} s = "
                      f"{r['stage_s'] / B:5.2f} x budget ({r['plans']} plan(s), best {r['best']} "
                      f"{r['cost']:.6g}{'; ' + r['warnings'][0][:70] if r['warnings'] else ''})")
            if args.dfa:
                for cases in (["--dfa-case", "1"], ["--dfa-case", "1", "--dfa-case", "2"]):
                    r = median_of([run_command(path, ["dfa", str(path), *cases, "--budget-s", str(B), "--json"])
                                   for _ in range(rep)])
                    print(whole("dfa " + " ".join(cases), r, B))


if __name__ == "__main__":
    main()
