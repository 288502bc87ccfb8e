"""Speed of the DFA searches: fewest_levels and minimum_parts on the gear sample and AS1.

Run: .venv/bin/python bench/dfa_levels.py [--repeat 5] [--as1 path/to/model.json]

Prints medians of repeated runs and the ratio to a baseline measured in the
same run (brute force over all sequences for the gear sample's fewest levels;
depth-first feasibility for the minimum part count).
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def median_s(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def brute_fewest(model, opt, problem):
    from asmplan.dfa import reduce_levels

    base = model.names.index(model.base_part)
    rest = [i for i in range(model.n) if i != base]
    best = None
    for perm in itertools.permutations(rest):
        seq = [base, *perm]
        if problem.is_feasible(seq):
            lv = reduce_levels(model, seq, options=opt, problem=problem).levels
            best = lv if best is None else min(best, lv)
    return best


def main(argv: list[str] | None = None) -> int:
    from asmplan.dfa import DfaOptions, fewest_levels, minimum_parts
    from asmplan.dfa import merge as merge_mod
    from asmplan.extraction import extract
    from asmplan.geometry import load_assembly
    from asmplan.model import Model
    from asmplan.planner import Problem

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--as1", type=Path, default=None, help="AS1 model JSON (asmplan extract output)")
    args = ap.parse_args(argv)

    gear = extract(load_assembly(ROOT / "samples" / "gear9" / "gear9.usda"))
    rows = []
    opt = DfaOptions(case=1)
    problem = Problem.from_model(gear)
    t_dp = median_s(lambda: fewest_levels(gear, opt, problem=problem), args.repeat)
    t_bf = median_s(lambda: brute_fewest(gear, opt, problem), max(1, args.repeat // 2))
    rows.append(("gear9 fewest_levels (DP)", t_dp, "brute force 8!", t_bf))
    t_mp = median_s(lambda: minimum_parts(gear), args.repeat)
    rows.append(("gear9 minimum_parts", t_mp, "-", float("nan")))
    if args.as1 is not None:
        as1 = Model.load(args.as1)
        t_f = median_s(lambda: fewest_levels(as1, opt), max(1, args.repeat // 2))
        rows.append(("AS1 fewest_levels (beam)", t_f, "-", float("nan")))
        t_g = median_s(lambda: minimum_parts(as1), args.repeat)
        greedy = merge_mod._greedy_disassembly
        merge_mod._greedy_disassembly = lambda problem: None  # force the depth-first baseline
        try:
            t_d = median_s(lambda: minimum_parts(as1), 1)
        finally:
            merge_mod._greedy_disassembly = greedy
        rows.append(("AS1 minimum_parts (greedy)", t_g, "depth-first", t_d))
    sys.stdout.write(f"{'case':<30} {'median s':>10} {'baseline':>16} {'base s':>10} {'ratio':>8}\n")
    for name, t, bname, tb in rows:
        ratio = tb / t if tb == tb and t > 0 else float("nan")
        sys.stdout.write(f"{name:<30} {t:>10.4f} {bname:>16} {tb:>10.4f} {ratio:>8.1f}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
