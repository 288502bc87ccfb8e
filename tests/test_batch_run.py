"""Batches through the real pipeline: samples plus broken files, three executors, kill and resume, sweep.

The planner budget is tiny (exact, 2 s) and the small inputs are generated box
assemblies, so the file stays within a minute or two on two shared cores.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import viz_boxes as vb
from asmplan.batch import collect_jobs, run_batch, sweep
from asmplan.batch.summary import _cell, read_summary
from asmplan.batch.work import row_from_run
from asmplan.geometry import Assembly, Part, write_usd
from asmplan.model import Model

OPTS = {"planner": "exact", "budget_s": 2.0, "compare": False, "html": False}
# What must agree whichever executor ran the job (times and the worker's pid do not).
RESULT_COLUMNS = ("index", "input", "job_id", "status", "error", "parts", "feasible", "optimal", "planner", "cost",
                  "direction_changes", "tool_changes", "levels_before", "levels", "merges", "sequence")


def boxes(path: Path, drop: tuple[str, ...] = (), lift: float = 0.0) -> Path:
    """The four-box assembly of the viz tests (optionally without some parts, the bolt lifted) as USD."""
    parts = []
    for name, (lo, hi, kind, material) in vb.BOXES.items():
        if name in drop:
            continue
        v, f = vb.box(lo, hi)
        if name == "bolt":
            v = v + np.array([0.0, 0.0, lift])
        parts.append(Part(name, v, f, kind=kind, material=material))
    write_usd(Assembly(parts, name=path.stem, base_part="base"), path)
    return path


def broken(folder: Path) -> list[Path]:
    """Two unreadable inputs: an STL with no triangles and a USD with a syntax error."""
    stl = folder / "broken.stl"
    stl.write_text("this is not an STL file\n")
    usd = folder / "truncated.usda"
    usd.write_text("#usda 1.0\n(\n    defaultPrim = \n")
    return [stl, usd]


def _complete(folder: Path) -> bool:
    return all((folder / n).is_file() for n in ("run.json", "plan.json", "model.json", "batch.json"))


def test_samples_and_two_broken_files_one_row_each(samples_dir, tmp_path):
    bad = broken(tmp_path)
    # the two small samples (the larger gearbox would take minutes on shared cores); folder
    # expansion over samples/ is checked in test_batch_jobs.py
    small = [samples_dir / "gear9" / "gear9.usda", samples_dir / "motor_drive" / "motor_drive.usda"]
    jobs = collect_jobs([*small, *bad], OPTS)
    out = tmp_path / "out"
    res = run_batch(jobs, out, workers=2)
    rows = read_summary(out / "summary.csv")
    assert [r["input"] for r in rows] == [j.label for j in jobs]  # input order, one row per input
    assert len(rows) == len(jobs) == 4
    by = {Path(r["input"]).name: r for r in rows}
    for name in ("gear9.usda", "motor_drive.usda"):
        r = by[name]
        assert r["status"] == "done" and r["error"] == "" and r["feasible"] == "true", r
        folder = out / r["job_id"]
        assert _complete(folder)
        model = Model.load(folder / "model.json")
        assert int(r["parts"]) == model.n and int(r["levels_before"]) == model.n - 1
        plan = json.loads((folder / "plan.json").read_text())
        assert float(r["cost"]) == plan["totals"]["cost"] and r["sequence"].split() == [s["part"] for s in plan["steps"]]
        dfa = json.loads((folder / "dfa.json").read_text())
        assert int(r["levels"]) == dfa["cases"]["1"]["levels"]
        assert float(r["t_extract_s"]) > 0 and float(r["t_job_s"]) >= float(r["t_extract_s"])
        # the row is what the run folder says (read back from its own files)
        again = row_from_run(folder)
        assert {k: _cell(v) for k, v in again.items() if k != "t_write_s"} == {k: r[k] for k in again if k != "t_write_s"}
    assert int(by["gear9.usda"]["parts"]) == 9
    for p in bad:
        r = by[p.name]
        assert r["status"] == "failed" and r["error"].startswith("InputError: ") and str(p) in r["error"]
        assert r["parts"] == "" and not (out / r["job_id"]).exists()
    assert res.counts == {"done": len(jobs) - 2, "failed": 2}
    # the Parquet file holds the same rows, typed
    import pyarrow.parquet as pq

    table = pq.read_table(out / "summary.parquet").to_pylist()
    assert [t["job_id"] for t in table] == [r["job_id"] for r in rows]
    assert table[[t["input"] for t in table].index(str(samples_dir / "gear9" / "gear9.usda"))]["parts"] == 9
    # no staging or temp folder is left behind
    assert not [p.name for p in out.iterdir() if p.name.startswith(".") and p.name != ".batch.lock"]


@pytest.fixture(scope="module")
def small_inputs(tmp_path_factory) -> list[Path]:
    d = tmp_path_factory.mktemp("small")
    return [boxes(d / "four.usda"), *broken(d)]


def _results(rows: list[dict]) -> list[dict]:
    return [{k: r[k] for k in RESULT_COLUMNS} for r in rows]


def test_same_results_with_one_two_workers_and_dask(small_inputs, tmp_path):
    from distributed import LocalCluster

    jobs = collect_jobs(small_inputs, OPTS)
    one = run_batch(jobs, tmp_path / "w1", workers=1)
    two = run_batch(jobs, tmp_path / "w2", workers=2)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        dask = run_batch(jobs, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert dask.executor == "dask" and one.executor == "local:1"
    assert _results(one.rows) == _results(two.rows) == _results(dask.rows)
    statuses = [r["status"] for r in one.rows]
    assert statuses == ["done", "failed", "failed"]
    assert [r["parts"] for r in one.rows] == [4, None, None]
    assert one.rows[0]["feasible"] is True and one.rows[0]["levels_before"] == 3
    # two workers really ran in two processes; the Dask jobs ran in this one (processes=False)
    assert len({r["worker"] for r in two.rows}) >= 2
    assert {r["worker"].split(":")[1] for r in dask.rows} == {str(os.getpid())}
    for res in (one, two, dask):
        for r in res.rows:
            assert _complete(res.outdir / r["job_id"]) == (r["status"] == "done")


def test_kill_midway_then_rerun_runs_only_the_missing_jobs(tmp_path, samples_dir):
    # a quick job, then a longer one (so the kill surely lands while it runs)
    inputs = [boxes(tmp_path / "b0.usda"), samples_dir / "motor_drive" / "motor_drive.usda"]
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "asmplan.cli.main", "batch", *map(str, inputs), "-o", str(out),
           "--workers", "1", "--planner", "exact", "--budget-s", "2", "--no-compare", "--no-html"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if any(p.is_dir() and _complete(p) for p in out.glob("*-usda-*")):
                break
            time.sleep(0.1)
        assert proc.poll() is None, "the batch finished before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its pool workers, mid-job
        proc.wait()
    finished = {p.name: p.stat().st_mtime_ns for p in out.glob("*-usda-*") if _complete(p)}
    assert len(finished) == 1 and next(iter(finished)).startswith("b0-usda-")
    assert not (out / "summary.csv").exists()
    jobs = collect_jobs(inputs, OPTS)  # the CLI's options, defaults filled in: the same job ids
    res = run_batch(jobs, out, workers=0)  # in this process: the libraries are loaded already
    status = {r["job_id"]: r["status"] for r in res.rows}
    assert {j for j, s in status.items() if s == "skipped"} == set(finished)
    assert list(status.values()).count("done") == 1
    for name, mtime in finished.items():  # untouched by the rerun
        assert (out / name).stat().st_mtime_ns == mtime
    assert all(_complete(out / r["job_id"]) for r in res.rows)
    assert not list(out.glob(".staging-*"))  # the killed job's staging folder is gone
    assert [r["status"] for r in read_summary(out / "summary.csv")] == [r["status"] for r in res.rows]
    # a third run does nothing but report
    again = run_batch(jobs, out, workers=0)
    assert [r["status"] for r in again.rows] == ["skipped"] * 2


def test_sweep_ranks_the_merged_design_first(tmp_path):
    src = boxes(tmp_path / "four.usda")
    # a candidate naming no part of the assembly cannot be built: its variants fail, the others run
    res = sweep(src, tmp_path / "sweep", OPTS, [["block", "bolt"], ["base", "nosuchpart"]], workers=0)
    assert res.candidates == [["block", "bolt"], ["base", "nosuchpart"]]
    assert [r["variant"] for r in res.ranking] == ["block+bolt", "baseline", "base+nosuchpart",
                                                   "block+bolt__base+nosuchpart"]
    assert all(r["status"] == "failed" and "nosuchpart" in r["error"] for r in res.ranking[2:])
    best, base = res.ranking[:2]
    assert best["status"] == base["status"] == "done" and best["feasible"] == base["feasible"] == "true"
    assert (int(best["parts"]), int(base["parts"])) == (3, 4)
    assert best["merges"] == "block + bolt" and best["rank"] == 1
    ranking = read_summary(res.ranking_csv)
    assert [r["variant"] for r in ranking][:2] == ["block+bolt", "baseline"] and len(ranking) == 4
    merged = Model.load(tmp_path / "sweep" / best["job_id"] / "model.json")
    assert "block+bolt" in merged.names and "bolt" not in merged.names


def test_a_job_over_its_time_limit_fails_and_leaves_nothing(small_inputs, tmp_path):
    # SA given a time budget and no iteration cap uses all of it, so the job outlasts its limit
    # on any machine, warm or cold (the four boxes alone take well under 0.2 s once imported);
    # the alarm may land where a C extension's callback swallows it: the job still fails
    slow = {**OPTS, "planner": "sa", "budget_s": 5.0}
    jobs = collect_jobs(small_inputs[:1], slow, timeout_s=0.2)
    res = run_batch(jobs, tmp_path / "out", workers=0)  # SIGALRM in this (main) thread
    (row,) = res.rows
    assert row["status"] == "failed" and row["error"].startswith("JobTimeout: job exceeded its time limit of 0.2 s")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [".batch.lock", "summary.csv", "summary.parquet"]
