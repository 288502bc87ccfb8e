"""Loading speed of the geometry readers on the shared real CAD (not a test: prints a table).

For each input: median CPU and wall time of ``load_assembly`` (read, units/up,
repair, validation with interpenetration), of its parts (read only, repair,
interpenetration), and the baseline in the same run: trimesh's own
``load_scene`` of the same file(s) with no repair or validation.

Usage: .venv/bin/python bench/geometry.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from asmplan.cli.common import table
from asmplan.geometry import find_interpenetrations, load_assembly
from asmplan.geometry.cleanup import clean_mesh
from asmplan.geometry.loader import read_raw
from asmplan.geometry.tolerances import DEFAULT_TOLERANCES

REALDATA = Path(__file__).resolve().parent.parent.parent / "shared" / "realdata"
INPUTS = {"AS1 (STEP, 18 parts)": REALDATA / "as1" / "as1-oc-214.stp",
          "IndustReal gears (OBJ folder, 4 parts)": REALDATA / "industreal_gears"}


def _files(path: Path) -> list[Path]:
    return sorted(path.glob("*.obj")) if path.is_dir() else [path]


def _timed(fn, repeats: int) -> tuple[float, float]:
    cpu, wall = [], []
    for _ in range(repeats):
        c, w = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return statistics.median(cpu), statistics.median(wall)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    import trimesh

    rows = []
    for label, path in INPUTS.items():
        asm = load_assembly(path)  # warm imports and caches
        raws = [read_raw(f, whole_file=True) for f in _files(path)]
        stages = {
            "trimesh.load_scene (baseline)": lambda path=path: [trimesh.load_scene(str(f)) for f in _files(path)],
            "read only": lambda path=path: [read_raw(f, whole_file=True) for f in _files(path)],
            "repair": lambda raws=raws: [clean_mesh(p.vertices, p.faces, DEFAULT_TOLERANCES)
                                         for r in raws for p in r.parts],
            "interpenetrations": lambda asm=asm: find_interpenetrations(asm),
            "load_assembly (all)": lambda path=path: load_assembly(path),
        }
        base = None
        for stage, fn in stages.items():
            cpu, wall = _timed(fn, args.repeats)
            base = cpu if base is None else base
            rows.append([label, stage, f"{cpu:.3f}", f"{wall:.3f}", f"{cpu / base:.2f}"])
    print(f"median of {args.repeats} runs; ratio = CPU time over the trimesh baseline of the same input")
    print(table(rows, ["input", "stage", "CPU s", "wall s", "ratio"]))


if __name__ == "__main__":
    main()
