"""The run search (planner/runs.py) on generated products: beams' plans, and the A* over runs.

Problems: ``random_product(n, seed=1)`` (the scale table's, ``bench/planners.py --scale``),
objective direction plus tool changes. Two tables, each figure the median of ``--repeats``
runs in this process (the compiled kernels loaded once, before any timing):

- beams (``runs.beam``) of each ``--widths`` width: the plan's cost and seconds, against the
  greedy plan's cost (``greedy.disassemble``) as the baseline of the same run;
- the A* over runs (``runs.search``, from a width-64 beam's plan) with each engine, Python
  (the reference) and compiled (numba), up to ``--search-s`` seconds: cost, proven bound,
  proven or not, states expanded, seconds, and compiled / Python time where both prove it.

Usage::

    .venv/bin/python bench/runs.py
    .venv/bin/python bench/runs.py --sizes 40 --search-s 60 --beam-sizes 200 500 --widths 100 1000
"""

from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beam-sizes", type=int, nargs="+", default=[60, 100, 200, 500])
    ap.add_argument("--widths", type=int, nargs="+", default=[16, 64, 256])
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 25, 30, 40])
    ap.add_argument("--search-s", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    from asmplan.planner import Objective, Problem, compiled, evaluate
    from asmplan.planner.bounds import compile_problem
    from asmplan.planner.greedy import disassemble
    from asmplan.planner.runs import Tables, beam, search
    from asmplan.planner.synthetic import random_product

    t = time.perf_counter()
    have = compiled.run_kernels() is not None
    print(f"compiled run search {'loaded' if have else 'unavailable'} in {time.perf_counter() - t:.2f} s")
    obj = Objective()
    print("\nBeams over runs (random_product(n, seed=1), dc + tc; medians of", args.repeats, "runs)")
    print(f"{'parts':>5}  {'greedy':>6}  " + "  ".join(f"{'w' + str(w):>14}" for w in args.widths))
    for n in args.beam_sizes:
        p = Problem.from_model(random_product(n, seed=1))
        cp = compile_problem(p, obj)
        tb = Tables(p, cp)
        g = evaluate(p, obj, disassemble(p, 1.0, 1.0).sequence).cost
        cells = []
        for w in args.widths:
            costs, secs = [], []
            for _ in range(args.repeats):
                t = time.perf_counter()
                out = beam(p, obj, w, time.perf_counter() + 600, cp, tb)
                secs.append(time.perf_counter() - t)
                costs.append(out.cost)
            c = statistics.median(costs)
            cells.append(f"{c:g} ({c / g:.2f}x) {statistics.median(secs):.2f}s")
        print(f"{n:>5}  {g:>6g}  " + "  ".join(f"{x:>14}" for x in cells))
    print(f"\nA* over runs, up to {args.search_s:g} s (from a width-64 beam's plan)")
    print(f"{'parts':>5}  {'engine':>8}  {'cost':>5}  {'bound':>5}  {'proven':>6}  {'states':>9}  {'s':>7}  {'ratio':>6}")
    engines = ["python", "compiled"] if have else ["python"]
    for n in args.sizes:
        p = Problem.from_model(random_product(n, seed=1))
        cp = compile_problem(p, obj)
        tb = Tables(p, cp)
        b = beam(p, obj, 64, time.perf_counter() + 600, cp, tb)
        took = {}
        for eng in engines:
            secs, out = [], None
            for _ in range(args.repeats):
                t = time.perf_counter()
                out = search(p, obj, time.perf_counter() + args.search_s, cp, tb, upper=b.cost,
                             incumbent=b.sequence, max_states=10**9, engine=eng)
                secs.append(time.perf_counter() - t)
            took[eng] = (statistics.median(secs), out.optimal)
            ratio = ""
            if eng == "compiled" and took["python"][1] and out.optimal:
                ratio = f"{took['compiled'][0] / took['python'][0]:.3f}"
            print(f"{n:>5}  {eng:>8}  {out.cost:>5g}  {out.lower_bound:>5g}  {str(out.optimal):>6}  {out.states:>9}"
                  f"  {took[eng][0]:>7.2f}  {ratio:>6}")


if __name__ == "__main__":
    main()
