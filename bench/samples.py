"""Extraction and exact planning on the seed samples built as geometry (not a test: prints a table).

Samples: ``samples/gear9`` (seed 001), ``samples/motor_drive`` (seed 000) and
``samples/bearing`` (seed 002) and ``samples/gearbox`` (seed 003), each read from its USD file with its sidecar.
Per sample: load, every extraction stage, tool selection and the exact planner
under the paper's objective, medians of ``--repeat`` runs (wall clock; the
machine is shared, so ``cpu s`` is printed too). The baseline, measured in the
same run on the same meshes, is the naive contact test of ``bench/extraction.py``
(an fcl distance query for every pair of parts), against which the contacts
stage (broad phase, then patches) is compared.

Usage::

    .venv/bin/python bench/samples.py                 # 3 repeats
    .venv/bin/python bench/samples.py --repeat 1 --samples bearing
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT.parent))  # run from a checkout

# sample -> (file, objective form, ProblemOptions keywords)
SAMPLES = {
    "gear9": ("gear9.usda", "weighted", {}),
    "motor_drive": ("motor_drive.usda", "seed000", {}),
    "bearing": ("bearing.usda", "seed002", {"base": ""}),
    "gearbox": ("gearbox.usda", "weighted", {}),  # seed 003, 73 parts (the sidecar's task times are not read)
}
STAGES = ("prepare", "contacts", "overlaps", "blocking", "support", "tools")


def _bench_extraction():
    """bench/extraction.py as a module (its naive all-pairs contact baseline)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_extraction", ROOT / "bench" / "extraction.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(name: str, repeat: int) -> list[str]:
    from asmplan.extraction import extract
    from asmplan.extraction.prepare import prepare_parts
    from asmplan.extraction.tolerances import Tolerances
    from asmplan.geometry import load_assembly
    from asmplan.planner import Objective, Problem, ProblemOptions, solve
    from asmplan.tooling import select_tools

    naive_contacts = _bench_extraction().naive_contacts
    file, form, options = SAMPLES[name]
    path = ROOT / "samples" / name / file
    loads, totals, cpus, tools, plans = [], [], [], [], []
    stages: dict[str, list[float]] = {s: [] for s in STAGES}
    model = asm = None
    for _ in range(repeat):
        t = time.perf_counter()
        asm = load_assembly(path)
        loads.append(time.perf_counter() - t)
        t = time.perf_counter()
        model = extract(asm)
        totals.append(time.perf_counter() - t)
        cpus.append(sum((model.provenance.get("cpu_s") or {}).values()))
        for s in STAGES:
            stages[s].append(model.provenance["timings_s"].get(s, float("nan")))
        t = time.perf_counter()
        tooled = select_tools(model).apply(model)
        tools.append(time.perf_counter() - t)
        t = time.perf_counter()
        solve(Problem.from_model(tooled, ProblemOptions(**options)), Objective(form), "exact")
        plans.append(time.perf_counter() - t)
    tols = Tolerances()
    meshes = [p.mesh for p in prepare_parts(asm, tols)]
    naive = naive_contacts(meshes, tols.contact(asm.scale_m))
    med = statistics.median
    return [
        name, str(len(asm.parts)), str(sum(len(p.faces) for p in asm.parts)),
        f"{path.stat().st_size / 2**20:.2f}", f"{med(loads):.2f}", f"{med(totals):.2f}", f"{med(cpus):.2f}",
        *[f"{med(stages[s]):.2f}" for s in STAGES], f"{med(tools):.2f}", f"{med(plans):.2f}",
        f"{naive:.2f}", f"{med(stages['contacts']) / naive:.1f}" if naive > 0 else "-",
    ]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", default=",".join(SAMPLES))
    args = ap.parse_args(argv)
    from asmplan.cli.common import table

    header = ["sample", "parts", "triangles", "usda MB", "load s", "extract s", "cpu s",
              *[f"{s} s" for s in STAGES], "select tools s", "exact s", "naive contacts s", "contacts/naive"]
    rows = []
    for name in args.samples.split(","):
        rows.append(run(name, args.repeat))
        print(" ".join(rows[-1]), file=sys.stderr, flush=True)
    print(table(rows, header))
    print(f"\nrepeats: {args.repeat} (medians, wall clock)")


if __name__ == "__main__":
    main()
