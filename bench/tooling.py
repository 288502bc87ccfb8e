"""Benchmark of tool and gripper selection on the seed 000 motor drive, replicated.

Prints a table of medians of repeated runs: select_tools on n parts with the catalogue
and rules already loaded, per part, and the ratio to a baseline measured in the same
run (reading the shipped catalogue and rules files once).

Usage: .venv/bin/python bench/tooling.py [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

from asmplan.model import Model
from asmplan.tooling import load_catalogue, load_parts_file, load_rules, select_tools

ROOT = Path(__file__).resolve().parent.parent


def median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def replicated(model: Model, copies: int) -> Model:
    parts = [dataclasses.replace(p, name=f"{p.name}__{k}") for k in range(copies) for p in model.parts]
    return Model(parts=parts, extra=model.extra)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    repeats = 3 if args.quick else 7
    base = load_parts_file(ROOT / "samples" / "motor_drive" / "parts.toml")
    baseline = median_time(lambda: (load_catalogue(), load_rules()), repeats)
    cat, rules = load_catalogue(), load_rules()
    rows = []
    for copies in (1, 10) if args.quick else (1, 10, 100):
        m = replicated(base, copies)
        t = median_time(lambda m=m: select_tools(m, cat, rules), repeats)
        rows.append([m.n, f"{t * 1e3:.1f}", f"{t / m.n * 1e3:.2f}", f"{t / baseline:.1f}"])
    header = ["parts", "select ms", "ms/part", "x load files"]
    cells = [header] + rows
    w = [max(len(str(r[k])) for r in cells) for k in range(len(header))]
    print(f"baseline: load catalogue + rules {baseline * 1e3:.1f} ms (median of {repeats})")
    for k, r in enumerate(cells):
        print("  ".join(str(c).ljust(x) for c, x in zip(r, w, strict=True)))
        if k == 0:
            print("  ".join("-" * x for x in w))


if __name__ == "__main__":
    main()
