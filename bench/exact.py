"""Benchmark of the exact planner: the motor drive, a 34-part gearbox, generated problems.

Prints tables (medians of repeated runs). Baselines are measured in the same run:
the motor drive's brute force (enumerate every feasible sequence and score it)
and, when registered, seed 000's GA with its defaults.

``--engines`` prints instead the compiled A* (numba, planner/compiled.py) against the
Python search it mirrors: medians of ``--repeats`` runs of the exact planner each way on
generated models, the 34-part gearbox, a block grid and the samples, the ratio, and
whether both give the same cost and states; then the kernels' compile time in a fresh
process with an empty cache (cold) and their load time from that cache (warm).

Usage: .venv/bin/python bench/exact.py [--quick]
       .venv/bin/python bench/exact.py --engines [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from asmplan.model import Model, PartInfo, ToolChoice
from asmplan.planner import PLANNERS, Budget, Objective, Problem, evaluate, load_planners, solve
from asmplan.planner.counting import count_feasible, enumerate_feasible, reachable_sets

ROOT = Path(__file__).resolve().parent.parent


def table(rows: list[list[object]], header: list[str]) -> str:
    cells = [header] + [[str(c) for c in r] for r in rows]
    w = [max(len(r[k]) for r in cells) for k in range(len(header))]
    out = ["  ".join(c.ljust(x) for c, x in zip(r, w, strict=True)) for r in cells]
    out.insert(1, "  ".join("-" * x for x in w))
    return "\n".join(out)


def median_time(fn, repeats: int) -> tuple[float, object]:
    ts, last = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        last = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), last


# ----------------------------------------------------------- motor drive
def bench_motor(repeats: int) -> None:
    m = Model.load(ROOT / "samples" / "motor_drive" / "model.json")
    p = Problem.from_model(m)
    o = Objective("weighted", {"direction_changes": 0.5, "tool_changes": 0.5})
    t_exact, r = median_time(lambda: solve(p, o, "exact"), repeats)

    def brute():
        return min(evaluate(p, o, s).cost for s in enumerate_feasible(p))

    t_brute, best = median_time(brute, max(1, repeats // 5))
    rows = [
        ["exact (A*)", f"{t_exact * 1000:.2f}", "1.00", f"{r.evaluation.cost:g}", r.optimal],
        [
            "brute force (180 seqs)",
            f"{t_brute * 1000:.2f}",
            f"{t_brute / t_exact:.1f}",
            f"{best:g}",
            True,
        ],
    ]
    load_planners()
    if "ga" in PLANNERS:
        t_ga, g = median_time(lambda: solve(p, o, "ga", seed=1), max(1, repeats // 5))
        rows.append(
            [
                "ga (seed 000 defaults)",
                f"{t_ga * 1000:.2f}",
                f"{t_ga / t_exact:.1f}",
                f"{g.evaluation.cost:g}",
                "-",
            ]
        )
    print("Motor drive (seed 000), w_x = w_y = 0.5; paper's GA: 2.5 s, cost 6.5 (4 dc, 9 tc)")
    print(table(rows, ["method", "median ms", "x exact", "cost", "proven"]))
    print(
        f"exact: {r.extra['states_expanded']} states expanded, {count_feasible(p)} feasible sequences\n"
    )


# ---------------------------------------------------- 34-part gearbox
GEARBOX_NAMES = [
    "main_housing", "output_flange", "flange_main_seal", "main_output_flange_bearing",
    "supporting_ring", "snap_ring_6", "convex_gear", "snap_ring_8", "planetary_carrier_1",
    "lead_pivot", "cylindrical_roller_bearings", "snap_rings_12", "planetary_gears_13",
    "snap_rings_14", "sun_gear_15", "planetary_carrier_2", "carrier_pivots", "snap_ring_18",
    "snap_rings_19", "radial_ball_bearings_20", "snap_rings_21", "planetary_gears_22",
    "sun_gear_23", "radial_ball_bearing_24", "o_ring_25", "rear_cover", "cheese_head_screws",
    "o_ring_copper", "magnet", "oil_draining_valve", "o_ring_31", "eye_bolt", "breather_bolt",
    "oil_gauge",
]  # fmt: skip
# seed 003 Table 2 work elements "x in / over y" -> y before x (items 1-based), plus
# retaining-ring and closing-cover order a fitter would add
GEARBOX_AFTER = {
    2: [1], 3: [2], 4: [2], 5: [2, 4], 6: [2, 4, 5], 7: [2], 8: [7], 9: [7, 8], 10: [9],
    11: [9], 12: [9, 11], 13: [11, 12], 14: [9, 13], 15: [9], 16: [15], 17: [16], 18: [16, 17],
    19: [17], 20: [17, 19], 21: [17, 20], 22: [17, 21], 23: [16], 24: [23], 25: [1],
    26: [1, 9, 16, 24, 25], 27: [1, 26], 28: [26], 29: [26], 30: [26, 29], 31: [26, 30],
    32: [1], 33: [1], 34: [1],
}  # fmt: skip
GEARBOX_TIME = [3, 10, 4, 4, 3, 3, 5, 3, 7, 3, 9, 9, 9, 6, 6, 8, 9, 3, 9, 9, 9, 6, 4, 3, 3, 7, 90,
                3, 3, 4, 3, 3, 3, 3]  # fmt: skip
GEARBOX_DIR = {**{k: "+z" for k in range(2, 9)}, **{k: "-z" for k in range(9, 30)}, 1: "-z",
               30: "+x", 31: "+x", 32: "-z", 33: "+y", 34: "-y"}  # fmt: skip
G = ["2_finger_parallel_gripper", "3_finger_adaptive_gripper"]
GEARBOX_TOOLS = {
    **{k: G for k in (1, 2, 7, 9, 10, 13, 15, 16, 17, 22, 23, 26, 29)},
    **{k: ["snap_ring_pliers"] for k in (6, 8, 12, 14, 18, 19, 21)},
    **{k: ["bearing_press", "soft_hammer"] for k in (4, 11, 20, 24)},
    **{k: ["o_ring_tool", "2_finger_parallel_gripper"] for k in (3, 25, 28, 31)},
    5: G, 27: ["torx_driver"], 30: ["open_end_wrench", "adjustable_wrench"],
    32: ["open_end_wrench"], 33: ["open_end_wrench"], 34: ["adjustable_wrench"],
}  # fmt: skip


def gearbox34() -> Model:
    """A 34-item planetary gearbox shaped like seed 003's (Tables 1-2), typed in as a model."""
    n = len(GEARBOX_NAMES)
    prec = np.zeros((n, n), dtype=bool)
    for k, before in GEARBOX_AFTER.items():
        for b in before:
            prec[k - 1, b - 1] = True
    return Model(
        parts=[PartInfo(x, attributes={"item": k + 1}) for k, x in enumerate(GEARBOX_NAMES)],
        precedence=prec,
        part_directions={GEARBOX_NAMES[k - 1]: [d] for k, d in GEARBOX_DIR.items()},
        tools={
            GEARBOX_NAMES[k - 1]: [ToolChoice(t, "tool") for t in v]
            for k, v in GEARBOX_TOOLS.items()
        },
        task_times_s={x: float(t) for x, t in zip(GEARBOX_NAMES, GEARBOX_TIME, strict=True)},
        base_part="main_housing",
        name="gearbox34",
    )


def bench_gearbox(repeats: int) -> None:
    p = Problem.from_model(gearbox34())
    print(
        "34-part planetary gearbox shaped like seed 003 (precedence from Table 2's work elements)"
    )
    rows = []
    for label, o in [
        ("dc + tc", Objective("weighted")),
        ("time, 5 s/tool, 8 s/reorient", Objective("time", tool_change_s=5.0, reorientation_s=8.0)),
    ]:
        t, r = median_time(lambda o=o: solve(p, o, "exact", Budget(time_s=120)), repeats)
        rows.append([
            label, f"{t:.3f}", r.extra["states_expanded"], f"{r.evaluation.cost:g}", r.optimal,
            f"{r.evaluation.totals['direction_changes']:g}/{r.evaluation.totals['tool_changes']:g}",
        ])  # fmt: skip
    print(table(rows, ["objective", "median s", "expanded", "cost", "proven", "dc/tc"]))
    try:
        print(
            f"feasible sequences: {count_feasible(p):,}; reachable placed sets: {reachable_sets(p):,}\n"
        )
    except Exception as err:  # counting has its own state budget
        print(f"counting: {err}\n")


# ---------------------------------------------------- generated problems
def generated(n: int, width: int, seed: int) -> Model:
    """Layered precedence DAG (``width`` parts per layer), one direction and 1-2 tools per part."""
    rng = np.random.default_rng(seed)
    prec = np.zeros((n, n), dtype=bool)
    layer = [0] + [1 + (k - 1) // width for k in range(1, n)]
    for i in range(1, n):
        prev = [j for j in range(i) if layer[j] == layer[i] - 1]
        for j in rng.choice(prev, size=min(len(prev), int(rng.integers(1, 3))), replace=False):
            prec[i, j] = True
    fam = ["g1", "g2", "screwdriver", "wrench", "pliers", "press"]
    tools = {
        f"p{i}": [
            ToolChoice(str(t), "tool")
            for t in rng.choice(fam, size=int(rng.integers(1, 3)), replace=False)
        ]
        for i in range(n)
    }
    dirs = {f"p{i}": [str(rng.choice(["-z", "-z", "+x", "-y", "+z"]))] for i in range(n)}
    return Model(
        parts=[PartInfo(f"p{i}") for i in range(n)],
        precedence=prec,
        tools=tools,
        part_directions=dirs,
        base_part="p0",
    )


def bench_generated(sizes: list[int], widths: list[int], seeds: int, time_s: float) -> None:
    print(
        f"Generated layered problems (objective dc + tc; budget {time_s:g} s or 2e6 states per run)"
    )
    rows = []
    for width in widths:
        for n in sizes:
            ts, exp, proven, gaps = [], [], 0, []
            for seed in range(seeds):
                p = Problem.from_model(generated(n, width, seed))
                r = solve(p, Objective("weighted"), "exact", Budget(time_s=time_s))
                ts.append(r.elapsed_s)
                exp.append(r.extra["states_expanded"])
                proven += bool(r.optimal)
                gaps.append(r.gap or 0.0)
            rows.append([
                n, width, f"{statistics.median(ts):.3f}", int(statistics.median(exp)),
                f"{proven}/{seeds}", f"{100 * max(gaps):.0f}%",
            ])  # fmt: skip
            print(
                table(
                    rows[-1:], ["n", "width", "median s", "median expanded", "proven", "max gap"]
                ).splitlines()[-1]
            )
            sys.stdout.flush()
    print()
    print(table(rows, ["n", "width", "median s", "median expanded", "proven", "max gap"]))


def grid(cx: int, cy: int, cz: int, seed: int) -> Model:
    """A cx x cy x cz block of cubes: each blocks its neighbours along its row, column and stack.

    Every part may take any of the six directions the geometry leaves open, so
    this is the hard, geometric kind of problem (no precedence, no forced
    directions); tools are 1-2 of four families at random.
    """
    rng = np.random.default_rng(seed)
    cells = [(x, y, z) for z in range(cz) for y in range(cy) for x in range(cx)]
    n = len(cells)
    b = np.zeros((6, n, n), dtype=bool)  # +x -x +y -y +z -z
    for i, (x, y, z) in enumerate(cells):
        for j, (u, v, w) in enumerate(cells):
            if i == j:
                continue
            if (y, z) == (v, w):
                b[0 if u > x else 1, i, j] = True
            if (x, z) == (u, w):
                b[2 if v > y else 3, i, j] = True
            if (x, y) == (u, v):
                b[4 if w > z else 5, i, j] = True
    fam = ["g1", "g2", "driver", "wrench"]
    tools = {
        f"c{i}": [
            ToolChoice(str(t), "tool")
            for t in rng.choice(fam, size=int(rng.integers(1, 3)), replace=False)
        ]
        for i in range(n)
    }
    return Model(parts=[PartInfo(f"c{i}") for i in range(n)], blocks=b, tools=tools, base_part="c0")


def bench_grid(dims: list[tuple[int, int, int]], time_s: float) -> None:
    print(f"Block grids, all six directions open (objective dc + tc; budget {time_s:g} s)")
    rows = []
    for d in dims:
        p = Problem.from_model(grid(*d, 0))
        r = solve(p, Objective("weighted"), "exact", Budget(time_s=time_s))
        rows.append([
            "x".join(map(str, d)), p.n, f"{r.elapsed_s:.3f}", r.extra["states_expanded"], r.optimal,
            f"{r.evaluation.cost:g}", f"{r.lower_bound:g}", f"{100 * (r.gap or 0):.0f}%",
        ])  # fmt: skip
        print(
            table(
                rows[-1:], ["grid", "n", "s", "expanded", "proven", "cost", "bound", "gap"]
            ).splitlines()[-1]
        )
        sys.stdout.flush()
    print()
    print(table(rows, ["grid", "n", "s", "expanded", "proven", "cost", "bound", "gap"]))
    print()


# ------------------------------------------------ compiled vs Python
def engine_cases() -> list[tuple[str, Problem, Objective, Budget]]:
    from asmplan.planner.synthetic import random_model, random_product

    w = Objective("weighted")
    out = [(f"random_model({n}, seed=1)", Problem.from_model(random_model(n, seed=1)), Objective(), Budget())
           for n in (20, 30, 40)]
    out.append(("random_model(50, seed=1), 200k states", Problem.from_model(random_model(50, seed=1)), Objective(),
                Budget(max_states=200_000)))
    out.append(("random_product(20, seed=1)", Problem.from_model(random_product(20, seed=1)), Objective(), Budget()))
    out.append(("random_product(100, seed=1), 20k states", Problem.from_model(random_product(100, seed=1)),
                Objective(), Budget(max_states=20_000)))
    out.append(("gearbox34 (dc + tc)", Problem.from_model(gearbox34()), w, Budget()))
    out.append(("grid 3x3x2 (blocking)", Problem.from_model(grid(3, 3, 2, 0)), w, Budget()))
    for path in sorted((ROOT / "samples").glob("*/model.json")):
        name = path.parent.name
        form = {"motor_drive": "seed000", "gearbox_tasks": "time"}.get(name, "weighted")
        out.append((f"{name} ({form})", Problem.from_model(Model.load(path)), Objective(form=form), Budget()))
    return out


def bench_engines(repeats: int) -> None:
    from asmplan.planner import compiled
    from asmplan.planner.bounds import compile_problem
    from asmplan.planner.exact import astar

    t0 = time.perf_counter()
    K = compiled.kernels()
    load = time.perf_counter() - t0
    if K is None:
        print(f"compiled A* unavailable: {compiled.why_not()}")
        return
    print(f"Exact planner (A*), Python search vs compiled (numba), medians of {repeats} runs (wall s, this process;"
          f" kernels loaded first: {load:.2f} s)")
    rows = []
    for label, p, o, b in engine_cases():
        why = compiled.unsupported(p, compile_problem(p, o))
        tp, rp = median_time(lambda p=p, o=o, b=b: astar(p, o, b, engine="python"), repeats)
        if why:
            rows.append([label, p.n, rp.expanded, f"{tp:.4f}", f"- ({why})", "-", "-"])
            continue
        tc, rc = median_time(lambda p=p, o=o, b=b: astar(p, o, b, engine="compiled"), repeats)
        same = (rc.cost == rp.cost and rc.expanded == rp.expanded and rc.sequence == rp.sequence
                and rc.lower_bound == rp.lower_bound)
        proven = "proven" if rc.optimal else f"bound {rc.lower_bound:g}"
        rows.append([label, p.n, rc.expanded, f"{tp:.4f}", f"{tc:.4f}", f"{tp / tc:.1f}",
                     f"{same} ({rc.cost:g}, {proven})"])
        print(table(rows[-1:], ENGINE_HEAD).splitlines()[-1], file=sys.stderr)
    print(table(rows, ENGINE_HEAD))
    print()
    bench_scorer(repeats)
    bench_compile_times()


def bench_scorer(repeats: int) -> None:
    """The metaheuristics' fast cost (``FastCost.cost``), Python against compiled: median
    microseconds a sequence over 200 random orders and the greedy plan; then DPSO's
    iterations in a 2-s budget either way."""
    from asmplan.planner import compiled
    from asmplan.planner.fastscore import FastCost
    from asmplan.planner.synthetic import random_model, random_product

    cases = [(f"random_product({n}, seed=1)", Problem.from_model(random_product(n, seed=1))) for n in (60, 200, 500)]
    cases.append(("random_model(40, seed=1)", Problem.from_model(random_model(40, seed=1))))
    cases.append(("motor drive", Problem.from_model(Model.load(ROOT / "samples" / "motor_drive" / "model.json"))))
    rows = []
    for label, p in cases:
        fc = FastCost(p, Objective())
        fast = compiled.scorer(fc)
        rng = np.random.default_rng(0)
        seqs = [solve(p, Objective(), "greedy").sequence] + [[int(x) for x in rng.permutation(p.n)] for _ in range(200)]
        tp, _ = median_time(lambda fc=fc, seqs=seqs: [fc.cost_python(s) for s in seqs], repeats)
        tc, _ = median_time(lambda fast=fast, seqs=seqs: [fast(s) for s in seqs], repeats)
        same = all(fast(s) == fc.cost_python(s) for s in seqs)
        rows.append([label, p.n, f"{1e6 * tp / len(seqs):.1f}", f"{1e6 * tc / len(seqs):.1f}", f"{tp / tc:.1f}", same])
    print("Fast scorer (FastCost.cost), Python vs compiled: median us per sequence")
    print(table(rows, ["problem", "n", "Python us", "compiled us", "ratio", "same"]))
    rows = []
    for label, p in cases[:2]:
        its = []
        for loaded in (False, True):
            saved = compiled._kernels_mod
            compiled._kernels_mod = saved if loaded else None
            try:
                r = solve(p, Objective(), "dpso", seed=0, budget=Budget(time_s=2.0))
            finally:
                compiled._kernels_mod = saved
            its.append((r.iterations, r.evaluation.cost))
        rows.append([label, p.n, its[0][0], its[1][0], f"{its[1][0] / max(its[0][0], 1):.1f}", its[0][1], its[1][1]])
    print("DPSO in a 2-s budget (seed 0): iterations with the Python / compiled scorer, and the cost reached")
    print(table(rows, ["problem", "n", "it Python", "it compiled", "ratio", "cost Python", "cost compiled"]))
    print()


ENGINE_HEAD = ["problem", "n", "expanded", "Python s", "compiled s", "ratio", "same answer (cost)"]


def bench_compile_times() -> None:
    """The kernels' compile time with an empty cache, then their load time from it, each in a
    fresh process (import numba, compile or load, the self-check)."""
    import os
    import subprocess
    import tempfile

    code = ("import time; t = time.perf_counter(); from asmplan.planner import compiled; "
            "assert compiled.kernels() is not None, compiled.why_not(); print(time.perf_counter() - t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        times = []
        for _ in range(3):
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            times.append(float(out.stdout.strip().splitlines()[-1]))
    print("Compiled kernels in a fresh process (numba import + compile or load + self-check), NUMBA_CACHE_DIR empty:")
    print(f"cold (compile, writes the cache): {times[0]:.2f} s; warm (load from the cache): "
          f"{times[1]:.2f} s, {times[2]:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    ap.add_argument("--engines", action="store_true", help="compiled A* against the Python search")
    ap.add_argument("--repeats", type=int, default=7, help="runs per engine and problem (--engines)")
    args = ap.parse_args()
    if args.engines:
        bench_engines(args.repeats)
        return
    rep = 5 if args.quick else 21
    bench_motor(rep)
    bench_gearbox(1 if args.quick else 3)
    dims = (
        [(2, 2, 2), (3, 2, 2), (3, 3, 2)]
        if args.quick
        else [(2, 2, 2), (3, 2, 2), (3, 3, 2), (3, 3, 3), (4, 4, 3)]
    )
    bench_grid(dims, 10.0 if args.quick else 20.0)
    sizes = [10, 20, 30] if args.quick else [10, 20, 30, 40, 50, 60]
    bench_generated(
        sizes,
        [2, 3],
        2,
        10.0 if args.quick else 20.0,
    )


if __name__ == "__main__":
    main()
