"""Batch throughput and per-job dispatch overhead (prints tables; not a test).

    .venv/bin/python bench/batch.py [--jobs 4] [--repeat 2] [--overhead-jobs 20] [--samples]

Throughput: ``--jobs`` distinct small box assemblies (four boxes, the bolt at a
different height each, so every job has its own id) through the whole pipeline
(exact planner, 2 s budget), a fresh batch folder each repeat. Rows: in this
process (workers 0, the baseline: no pool, libraries already imported), the
local spawn pool with 1 and 2 workers, and a Dask LocalCluster on 127.0.0.1
with 1 and 2 single-threaded worker processes (started before the clock; its
start-up is a separate row). Columns: median wall seconds, assemblies per
minute, ratio to the baseline.

Overhead: unreadable inputs (each job fails in about a millisecond), so the
wall time is dispatch alone. A 1-job batch gives the fixed cost (local: pool
start, i.e. spawning workers that import asmplan; Dask: client connection to a
warm cluster); ``--overhead-jobs`` jobs give the marginal cost per extra job
(pickling, scheduling, result return): (T(N) - T(1)) / (N - 1), local pool
vs Dask with the same number of workers. The local pool starts afresh for
every batch, so its throughput rows include that start-up; the Dask rows run
on a cluster whose workers already imported the libraries.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from asmplan.batch import collect_jobs, run_batch  # noqa: E402
from asmplan.geometry import Assembly, Part, write_usd  # noqa: E402

OPTS = {"planner": "exact", "budget_s": 2.0, "compare": False, "html": False}


def boxes(path: Path, lift: float) -> Path:
    import viz_boxes as vb

    parts = []
    for name, (lo, hi, kind, material) in vb.BOXES.items():
        v, f = vb.box(lo, hi)
        if name == "bolt":
            v = v + np.array([0.0, 0.0, lift])
        parts.append(Part(name, v, f, kind=kind, material=material))
    write_usd(Assembly(parts, name=path.stem, base_part="base"), path)
    return path


def timed(jobs, root: Path, repeat: int, **kw) -> list[float]:
    out = []
    for r in range(repeat):
        folder = root / f"run{r}"
        shutil.rmtree(folder, ignore_errors=True)
        t0 = time.perf_counter()
        res = run_batch(jobs, folder, **kw)
        out.append(time.perf_counter() - t0)
        assert not res.counts.get("skipped"), "a bench repeat must run every job"
        expect = "failed" if all(Path(j.source).suffix == ".stl" for j in jobs) else "done"
        assert res.counts == {expect: len(jobs)}, f"bench jobs must all be {expect}: {res.counts}"
        shutil.rmtree(folder, ignore_errors=True)
    return out


def cluster(n: int):
    from distributed import LocalCluster

    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, protocol="tcp", host="127.0.0.1",
                        dashboard_address=None, silence_logs=40)


def table(rows: list[list[str]], header: list[str]) -> str:
    w = [max(len(str(x)) for x in col) for col in zip(header, *rows, strict=True)]
    lines = ["  ".join(str(c).ljust(k) for c, k in zip(r, w, strict=True)) for r in [header, *rows]]
    lines.insert(1, "  ".join("-" * k for k in w))
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--overhead-jobs", type=int, default=20)
    ap.add_argument("--samples", action="store_true",
                    help="throughput on the bundled gear9 and motor_drive (seeds 0..jobs/2-1) instead of boxes")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="asmplan-bench-batch-"))
    try:
        if args.samples:
            root = Path(__file__).resolve().parent.parent / "samples"
            small = [root / "gear9" / "gear9.usda", root / "motor_drive" / "motor_drive.usda"]
            jobs = [j for seed in range(max(args.jobs // 2, 1)) for j in collect_jobs(small, OPTS | {"seed": seed})]
            args.jobs = len(jobs)
        else:
            inputs = [boxes(tmp / f"box{k}.usda", 0.05 * k) for k in range(args.jobs)]
            jobs = collect_jobs(inputs, OPTS)
        bad = []
        for k in range(args.overhead_jobs):
            p = tmp / f"bad{k}.stl"
            p.write_text(f"not an stl {k}\n")
            bad.append(p)
        bad_jobs = collect_jobs(bad, OPTS)
        run_batch(jobs[:1], tmp / "warm", workers=0)  # import the libraries in this process first
        what = "sample (gear9, motor_drive)" if args.samples else "box"
        print(f"# asmplan batch bench: {args.jobs} {what} assemblies, repeat {args.repeat}, "
              f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
        thr: list[list[str]] = []
        base = None
        setups = [("in process (workers 0)", {"workers": 0}), ("local pool, 1 worker", {"workers": 1}),
                  ("local pool, 2 workers", {"workers": 2})]
        for label, kw in setups:
            t = statistics.median(timed(jobs, tmp / "t", args.repeat, **kw))
            base = base or t
            thr.append([label, f"{t:.1f}", f"{60 * args.jobs / t:.1f}", f"{t / base:.2f}"])
        over: list[list[str]] = []
        local_per = {}

        def marginal(**kw) -> tuple[float, float]:
            """(seconds for a 1-job batch, marginal seconds per extra job)."""
            t1 = statistics.median(timed(bad_jobs[:1], tmp / "o", args.repeat, **kw))
            tn = statistics.median(timed(bad_jobs, tmp / "o", args.repeat, **kw))
            return t1, (tn - t1) / (len(bad_jobs) - 1)

        for n in (1, 2):
            t1, per = marginal(workers=n)
            local_per[n] = per
            over.append([f"local pool, {n} worker(s)", f"{t1:.2f}", f"{1000 * per:.1f}", "1.00"])
        for n in (1, 2):
            t0 = time.perf_counter()
            with cluster(n) as c:
                start = time.perf_counter() - t0
                # warm the workers (the first task imports asmplan there), then time
                run_batch(jobs[:n], tmp / f"dwarm{n}", scheduler=c.scheduler_address)
                t = statistics.median(timed(jobs, tmp / "d", args.repeat, scheduler=c.scheduler_address))
                thr.append([f"dask LocalCluster (warm), {n} worker(s)", f"{t:.1f}", f"{60 * args.jobs / t:.1f}",
                            f"{t / base:.2f}"])
                t1, per = marginal(scheduler=c.scheduler_address)
                over.append([f"dask LocalCluster (warm), {n} worker(s)", f"{t1:.2f}", f"{1000 * per:.1f}",
                             f"{per / local_per[n]:.2f}" if local_per[n] > 0 else "n/a"])
            over.append([f"  (cluster start-up, {n} worker(s))", f"{start:.2f}", "", ""])
        print("\n## throughput (whole pipeline per job)\n")
        print(table(thr, ["executor", "median s", "assemblies/min", "ratio to in-process"]))
        print(f"\n## dispatch overhead ({len(bad_jobs)} jobs that fail at once)\n")
        print(table(over, ["executor", "1-job batch s", "ms per extra job", "ratio to local pool"]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
