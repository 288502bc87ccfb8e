"""Speed of the blocking methods on generated assemblies (prints a table; not a test).

    .venv/bin/python bench/blocking.py [--quick] [--repeat 3]

Assemblies: random boxes and cylinders dropped on a millimetre grid (parts
touch, stack and overlap), and bolted plate stacks (plates, bolts, washers,
nuts: many zero-clearance contacts, every direction blocked somewhere).
Columns: parts, triangles, candidate pairs (shadows overlapping along some
axis), rays cast, median seconds of ``compute_blocking`` over the six axes,
and the ratio of its per-pair cost to the smallest case's (flat = linear in
pairs). The sweep method, the independent check, runs on the small cases for
the speed ratio between the two.
"""

from __future__ import annotations

import argparse
import statistics
import time
import tracemalloc

import numpy as np
from asmplan.extraction.blocking import compute_blocking
from asmplan.extraction.prepare import prepare_parts
from asmplan.extraction.tolerances import Tolerances
from asmplan.geometry.assembly import Assembly, Part
from asmplan.model import axis_directions

MM = 1e-3


def _box(lo, hi):
    import trimesh

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def _cyl(r, z0, z1, xy=(0.0, 0.0), sections=32):
    import trimesh

    m = trimesh.creation.cylinder(radius=r, height=z1 - z0, sections=sections)
    m.apply_translation((xy[0], xy[1], (z0 + z1) / 2))
    return m


def random_parts(n: int, sections: int, seed: int = 0) -> Assembly:
    """n boxes and z-cylinders on a grid in a cube sized so that about half touch."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(n ** (1 / 3))) * 6
    parts = []
    for k in range(n):
        lo = rng.integers(0, side, size=3).astype(float)
        if rng.random() < 0.5:
            m = _box(lo, lo + rng.integers(1, 7, size=3))
        else:
            r = float(rng.integers(1, 4))
            m = _cyl(r, lo[2], lo[2] + float(rng.integers(1, 8)), xy=lo[:2], sections=sections)
        parts.append(Part(f"p{k}", np.asarray(m.vertices) * MM, np.asarray(m.faces)))
    return Assembly(parts, name=f"random{n}")


def bolted_stacks(n_target: int, sections: int) -> Assembly:
    """Rows of two-plate joints, each with four bolts, washers and nuts (14 parts a joint)."""
    import manifold3d as mf

    def mfd(m):
        return mf.Manifold(
            mf.Mesh64(
                vert_properties=np.ascontiguousarray(m.vertices, dtype=np.float64),
                tri_verts=np.ascontiguousarray(m.faces, dtype=np.uint64),
            )
        )

    def back(m):
        out = m.to_mesh64()
        return np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts)

    parts = []
    joint = 0
    while len(parts) < n_target:
        ox = (joint % 8) * 60.0
        oy = (joint // 8) * 60.0
        holes = [(ox + dx, oy + dy) for dx in (-15, 15) for dy in (-15, 15)]
        shanks = [_cyl(4, -4, 16, xy=h, sections=sections) for h in holes]
        for name, z0, z1 in (("plate_a", 0, 5), ("plate_b", 5, 10)):
            m = mfd(_box((ox - 25, oy - 25, z0), (ox + 25, oy + 25, z1)))
            for s in shanks:
                m = m - mfd(s)
            v, f = back(m)
            parts.append(Part(f"{name}{joint}", v * MM, f))
        for b, (h, s) in enumerate(zip(holes, shanks, strict=True)):
            bolt = mfd(_cyl(7, -4, 0, xy=h, sections=sections)) + mfd(s)
            washer = mfd(_cyl(8, 10, 11, xy=h, sections=sections)) - mfd(s)
            nut = mfd(_cyl(7, 11, 16, xy=h, sections=6)) - mfd(s)
            for name, m in (("bolt", bolt), ("washer", washer), ("nut", nut)):
                v, f = back(m)
                parts.append(Part(f"{name}{joint}_{b}", v * MM, f))
        joint += 1
    return Assembly(parts[:n_target], name=f"bolted{n_target}")


def _run(asm: Assembly, method: str, repeat: int) -> dict:
    tol = Tolerances()
    parts = prepare_parts(asm, tol)
    times: list[float] = []
    cpu: list[float] = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        c0 = time.process_time()
        r = compute_blocking(parts, axis_directions(), tol, method=method)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    # peak memory in a separate run: tracing allocations slows the timed ones
    tracemalloc.start()
    compute_blocking(parts, axis_directions(), tol, method=method)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    stats = r.stats
    return {
        "parts": len(parts),
        "tris": sum(len(p.mesh.faces) for p in parts),
        "pairs": stats.get("pairs", 0),
        "rays": stats.get("rays", 0),
        "seconds": statistics.median(times),
        "cpu_s": statistics.median(cpu),
        "peak_mb": peak / 2**20,
        "blocked": int(r.blocks.sum()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small cases only")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", default="", help="run the cases whose name contains this text")
    args = ap.parse_args()
    cases = [
        ("random", 10, 32),
        ("random", 50, 32),
        ("random", 200, 32),
        ("random", 200, 512),
        ("random", 200, 1200),
        ("bolted", 14, 32),
        ("bolted", 56, 32),
        ("bolted", 210, 32),
        ("bolted", 210, 256),
    ]
    if args.quick:
        cases = [c for c in cases if c[1] <= 56]
    cases = [c for c in cases if args.only in f"{c[0]} n={c[1]} sec={c[2]}"]
    head = (
        f"{'case':28} {'parts':>5} {'tris':>8} {'pairs':>6} {'rays':>9} {'raycast s':>9} "
        f"{'cpu s':>7} {'x/pair':>6} {'peak MB':>7} {'sweep s':>8}"
    )
    print(head)
    print("-" * len(head), flush=True)
    base: dict[str, float] = {}
    for kind, n, sections in cases:
        asm = random_parts(n, sections) if kind == "random" else bolted_stacks(n, sections)
        rep = args.repeat if n <= 60 else 1
        r = {"case": f"{kind} n={n} sec={sections}", **_run(asm, "raycast", rep)}
        if n <= 14:
            r["sweep_s"] = _run(asm, "sweep", 1)["seconds"]
        # cost per judged pair relative to the smallest case of the same kind
        per_pair = r["cpu_s"] / max(r["pairs"], 1)
        base.setdefault(kind, per_pair)
        sw = f"{r['sweep_s']:8.2f}" if "sweep_s" in r else f"{'':8}"
        print(
            f"{r['case']:28} {r['parts']:5d} {r['tris']:8d} {r['pairs']:6d} {r['rays']:9d} "
            f"{r['seconds']:9.2f} {r['cpu_s']:7.2f} {per_pair / base[kind]:6.2f} {r['peak_mb']:7.1f} {sw}",
            flush=True,
        )


if __name__ == "__main__":
    main()
