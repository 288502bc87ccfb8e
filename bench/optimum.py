"""Where the scale table's gap lies: long CP-SAT runs bracket the true optimum.

For each size (``random_product(n, seed=1)``, objective dc + tc: the scale
table's problems) it runs ``lns`` for ``--lns-s`` seconds (its plan and its
proven bound: what the scale table reports), then, from lns's plan as the
hint, CP-SAT's position model (:func:`asmplan.planner.cpsat.solve_cpsat`, an
exact model of these problems) and the run relaxation
(:func:`asmplan.planner.cpsat.segment_search`) for ``--long-s`` seconds each.
The best plan found and the best bound proven bracket the optimum; where they
meet it is proven. Comparing lns's plan with the best plan, and lns's bound
with the best bound, says whether the 10-second gap is the plans' or the
bounds'. One process per size, sizes one after the other (minutes: a bench,
never a test).

``--split-s S`` instead (for sizes whose plan-sized models are too large: 100 to 500
parts) bounds by the split bound, each term by deepening
(:func:`asmplan.planner.cpsat.split_bound`, S seconds a term), then the joint run
relaxation by deepening from it (S seconds), and takes the best plan of lns under
``--lns-s`` and a second lns run of ``2 x --lns-s``.

Usage::

    .venv/bin/python bench/optimum.py                      # 40 and 60 parts, 240 s each
    .venv/bin/python bench/optimum.py --sizes 40 --long-s 60
    .venv/bin/python bench/optimum.py --sizes 100 200 500 --split-s 60
"""

from __future__ import annotations

import argparse
import time


def bracket(n: int, lns_s: float, long_s: float, workers: int) -> dict:
    from asmplan.planner import Budget, Objective, Problem, evaluate, solve
    from asmplan.planner.bounds import compile_problem
    from asmplan.planner.cpsat import segment_search, solve_cpsat
    from asmplan.planner.synthetic import random_product

    p = Problem.from_model(random_product(n, seed=1))
    obj = Objective()
    r = solve(p, obj, "lns", budget=Budget(time_s=lns_s))
    row = {"n": n, "lns_cost": r.evaluation.cost, "lns_lb": r.lower_bound}
    hint = list(r.sequence)
    cp = compile_problem(p, obj)
    t = time.perf_counter()
    seg = segment_search(p, obj, long_s, hint, cp, seed=1)
    row.update(seg_s=time.perf_counter() - t, seg_lb=seg.lower_bound, seg_status=seg.status)
    seg_cost = evaluate(p, obj, seg.sequence).cost if seg.sequence is not None else float("inf")
    row["seg_cost"] = seg_cost
    if seg_cost < r.evaluation.cost:
        hint = list(seg.sequence)
    t = time.perf_counter()
    out = solve_cpsat(p, obj, long_s, hint=hint, workers=workers, cp=cp, seed=1)
    row.update(pos_s=time.perf_counter() - t, pos_cost=out.cost, pos_lb=out.lower_bound,
               pos_status=out.status, pos_optimal=out.optimal)
    if out.sequence is not None:
        row["pos_cost_checked"] = evaluate(p, obj, out.sequence).cost
    row["best_cost"] = min(r.evaluation.cost, seg_cost, out.cost)
    row["best_lb"] = max(r.lower_bound, seg.lower_bound, out.lower_bound)
    return row


def split_bracket(n: int, lns_s: float, split_s: float) -> dict:
    import numpy as np
    from asmplan.planner import Budget, Objective, Problem, solve
    from asmplan.planner.bounds import compile_problem
    from asmplan.planner.cpsat import segment_deepening, split_bound
    from asmplan.planner.synthetic import random_product

    p = Problem.from_model(random_product(n, seed=1))
    obj = Objective()
    r = solve(p, obj, "lns", budget=Budget(time_s=lns_s))
    r2 = solve(p, obj, "lns", budget=Budget(time_s=2 * lns_s), seed=1)
    row = {"n": n, "lns_cost": r.evaluation.cost, "lns_lb": r.lower_bound, "lns2_cost": r2.evaluation.cost}
    cp = compile_problem(p, obj)
    hint = list(min((r, r2), key=lambda x: x.evaluation.cost).sequence)
    t = time.perf_counter()
    sb, how = split_bound(p, obj, cp, hint, split_s, float("inf"), np.random.default_rng(1), max_cells=10**6)
    row.update(split_s=time.perf_counter() - t, split_lb=sb, split_counts=how.get("counts"),
               split_status="/".join(str(how.get(k)) for k in ("direction_changes", "tool_changes")))
    t = time.perf_counter()
    d = segment_deepening(p, obj, split_s, hint, cp, seed=1, max_cells=10**6, lower=sb,
                          term_counts=how.get("counts"))
    row.update(joint_s=time.perf_counter() - t, joint_lb=d.lower_bound, joint_status=d.status)
    row["best_cost"] = min(r.evaluation.cost, r2.evaluation.cost)
    row["best_lb"] = max(r.lower_bound, r2.lower_bound, sb, d.lower_bound)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[40, 60])
    ap.add_argument("--lns-s", type=float, default=10.0)
    ap.add_argument("--long-s", type=float, default=240.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--split-s", type=float, default=0.0, help="split and joint bounds by deepening instead")
    args = ap.parse_args()
    for n in args.sizes:
        if args.split_s > 0:
            row = split_bracket(n, args.lns_s, args.split_s)
        else:
            row = bracket(n, args.lns_s, args.long_s, args.workers)
        print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)


if __name__ == "__main__":
    main()
