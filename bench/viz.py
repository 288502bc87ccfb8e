"""Speed of the viz outputs on generated assemblies (prints a table; not a test).

    .venv/bin/python bench/viz.py [--quick] [--repeat 3]

Assemblies: a grid of stacked boxes (n parts, 12 triangles each, or finer
meshes with --faces), one step per part, axis directions cycling. Columns:
parts, triangles, median seconds of ``record`` (to an .rrd file), of
``write_animated_usd``, of the Markdown+HTML report, and the ratio of the
animated USD to plain ``write_usd`` of the same assembly measured in the same
run (the animation's overhead over writing the geometry at all).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from asmplan.geometry import Assembly, Part, write_usd
from asmplan.model import AXES, Model, PartInfo
from asmplan.plan import Plan, Step
from asmplan.viz import record, write_animated_usd, write_report


def _box(lo, hi, subdiv: int) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    m = trimesh.creation.box(extents=np.subtract(hi, lo))
    for _ in range(subdiv):
        m = m.subdivide()
    m.apply_translation((np.add(lo, hi)) / 2)
    return np.asarray(m.vertices), np.asarray(m.faces)


def case(n: int, subdiv: int) -> tuple[Assembly, Model, Plan]:
    side = int(np.ceil(np.sqrt(n)))
    parts = []
    for k in range(n):
        x, y = k % side, k // side
        v, f = _box((x * 0.1, y * 0.1, 0.0), (x * 0.1 + 0.09, y * 0.1 + 0.09, 0.05), subdiv)
        parts.append(Part(f"p{k}", v, f, kind="fastener" if k % 5 == 4 else "functional"))
    asm = Assembly(parts, name=f"grid{n}")
    model = Model(parts=[PartInfo(p.name, kind=p.kind) for p in parts])
    model.blocks = np.zeros((6, n, n), dtype=bool)
    plan = Plan([Step(p.name, AXES[k % 6], "gripper", 1.0) for k, p in enumerate(parts)], "bench", True,
                history={"best": list(np.linspace(10, 1, 50)), "mean": list(np.linspace(20, 2, 50))})
    return asm, model, plan


def median_s(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--faces", type=int, default=0, help="mesh subdivisions per box (x4 triangles each)")
    args = ap.parse_args()
    sizes = (10, 50) if args.quick else (10, 50, 200)
    print(f"{'parts':>6} {'tris':>8} {'record s':>9} {'usd anim s':>11} {'report s':>9} {'anim/plain usd':>15}")
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        # warm-up: the first call pays for importing rerun, pxr and matplotlib
        asm, model, plan = case(4, 0)
        record(out / "w.rrd", asm, model, plan)
        write_animated_usd(out / "w.usda", asm, plan)
        write_report(out / "w.md", model, [plan], assembly=asm)
        for n in sizes:
            asm, model, plan = case(n, args.faces)
            tris = sum(len(p.faces) for p in asm.parts)
            rec = median_s(lambda a=asm, m=model, p=plan: record(out / "r.rrd", a, m, p), args.repeat)
            anim = median_s(lambda a=asm, p=plan, m=model: write_animated_usd(out / "a.usda", a, p, model=m), args.repeat)
            plain = median_s(lambda a=asm: write_usd(a, out / "p.usda"), args.repeat)
            rep = median_s(lambda a=asm, m=model, p=plan: write_report(out / "r.md", m, [p], assembly=a), args.repeat)
            print(f"{n:>6} {tris:>8} {rec:>9.3f} {anim:>11.3f} {rep:>9.3f} {anim / plain:>15.2f}")


if __name__ == "__main__":
    main()
