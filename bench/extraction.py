"""Extraction speed and memory on generated assemblies (not a test: prints a table).

Two families, each made of repeated 10-part units placed side by side:

- ``plates``: bolted plate stacks: two plates with four holes, four bolts
  through them, four nuts underneath; units sit on a common base rail in rows
  so that neighbouring units touch it (contacts across units, not only within).
- ``shafts``: shaft-and-hub trains: a stepped shaft carrying nine hubs pressed
  face to face along it.

For each size (parts) the cylinders' segment count is chosen to reach the
triangle budget (default 10 parts: 25k, 50: 125k, 200: 500k, 500: 1M). Every
stage of ``extract`` is timed (median of ``--repeat`` runs) and its peak
Python-side memory measured (tracemalloc: numpy arrays, not the C++ BVHs);
the process's peak RSS is printed too. ``cpu s`` is the process's CPU time
(all threads): on a shared machine wall time is well above it. The baseline, measured in the same run
on the same assembly, is the naive contact test: an fcl distance query for
every one of the n(n-1)/2 pairs, which the broad phase avoids (``--baseline``
up to a part count, default 60).

Usage:
    .venv/bin/python bench/extraction.py                    # all sizes, both families
    .venv/bin/python bench/extraction.py --sizes 10,50 --families plates --repeat 3
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # run from a checkout

from asmplan.extraction import ExtractOptions, extract  # noqa: E402
from asmplan.geometry import Assembly, Part  # noqa: E402

MM = 1e-3
STAGES = ("prepare", "contacts", "overlaps", "blocking", "support", "tools")


def _mf_cyl(r, z0, z1, n, xy=(0.0, 0.0)):
    import manifold3d as mf

    return mf.Manifold.cylinder(z1 - z0, r, r, n).translate((xy[0], xy[1], z0))


def _mesh(man):
    m = man.to_mesh()
    return np.asarray(m.vert_properties, dtype=float)[:, :3] * MM, np.asarray(m.tri_verts, dtype=np.int64)


def _box(lo, hi):
    import manifold3d as mf

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return mf.Manifold.cube(tuple(hi - lo)).translate(tuple(lo))


def plate_unit(ox: float, oy: float, seg: int, tag: str) -> list[Part]:
    """Two 60 x 60 x 8 mm plates, four M8 bolts and nuts (mm), origin (ox, oy) on the rail top z = 0."""
    holes = [(ox + dx, oy + dy) for dx in (-20, 20) for dy in (-20, 20)]
    parts = []
    for k, (z0, z1) in enumerate(((10, 18), (18, 26))):
        plate = _box((ox - 30, oy - 30, z0), (ox + 30, oy + 30, z1))
        for h in holes:
            plate = plate - _mf_cyl(4, z0 - 1, z1 + 1, seg, h)
        parts.append(Part(f"{tag}_plate{k}", *_mesh(plate)))
    for b, h in enumerate(holes):
        bolt = _mf_cyl(4, 2, 26.05, seg, h) + _mf_cyl(6.5, 26, 31.5, seg, h)
        parts.append(Part(f"{tag}_bolt{b}", *_mesh(bolt), kind="fastener"))
        nut = _mf_cyl(7.5, 4, 10, 6, h) - _mf_cyl(4, 0, 12, seg, h)
        parts.append(Part(f"{tag}_nut{b}", *_mesh(nut), kind="fastener"))
    return parts


def shaft_unit(ox: float, oy: float, seg: int, tag: str) -> list[Part]:
    """A d 20 shaft along x with nine hubs (d 20 bore, d 50, 12 mm long) face to face, on a collar."""
    import manifold3d as mf

    def xcyl(r, x0, x1, n):
        return mf.Manifold.cylinder(x1 - x0, r, r, n).rotate((0, 90, 0)).translate((ox + x0, oy, 30))

    shaft = xcyl(10, -10, 120, seg) + xcyl(16, -10, 0, seg)
    parts = [Part(f"{tag}_shaft", *_mesh(shaft))]
    for k in range(9):
        hub = xcyl(25, 12 * k, 12 * (k + 1), seg) - xcyl(10, 12 * k - 1, 12 * (k + 1) + 1, seg)
        parts.append(Part(f"{tag}_hub{k}", *_mesh(hub)))
    return parts


def generate(family: str, n_parts: int, triangles: int) -> Assembly:
    """An assembly of about ``n_parts`` parts and ``triangles`` triangles."""
    units = max(1, n_parts // 10)
    # faces per unit grow ~ linearly with the segment count: probe once, scale
    make = plate_unit if family == "plates" else shaft_unit
    probe = make(0, 0, 32, "p")
    per_seg = sum(len(p.faces) for p in probe) / 32
    seg = int(np.clip(triangles / units / per_seg, 8, 2048))
    cols = int(np.ceil(np.sqrt(units)))
    pitch = 70.0 if family == "plates" else 150.0
    parts: list[Part] = []
    for u in range(units):
        r, c = divmod(u, cols)
        parts += make(c * pitch, r * (pitch if family == "plates" else 60.0), seg, f"u{u}")
    if family == "plates":
        # rails under each row of units: every unit's nuts stand on one (cross-unit contacts)
        rows = int(np.ceil(units / cols))
        for r in range(rows):
            rail = _box((-35, r * pitch - 35, -5), ((cols - 1) * pitch + 35, r * pitch + 35, 4))
            parts.append(Part(f"rail{r}", *_mesh(rail)))
    return Assembly(parts=parts, name=f"{family}{n_parts}")


def naive_contacts(meshes, tol: float) -> float:
    """Seconds for an fcl distance query on every pair (no broad phase)."""
    from asmplan.extraction.contact import fcl_distance, fcl_object

    t0 = time.perf_counter()
    objs = [fcl_object(m) for m in meshes]
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            fcl_distance(objs[i], objs[j])
    return time.perf_counter() - t0


def run_case(family: str, n: int, triangles: int, repeat: int, baseline_max: int, memory: bool = True) -> dict:
    asm = generate(family, n, triangles)
    tri = sum(len(p.faces) for p in asm.parts)
    times: dict[str, list[float]] = {s: [] for s in STAGES}
    cpu: list[float] = []
    total = []
    model = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        model = extract(asm, ExtractOptions())
        total.append(time.perf_counter() - t0)
        for s in STAGES:
            times[s].append(model.provenance["timings_s"].get(s, float("nan")))
        cpu.append(sum(model.provenance["cpu_s"].values()))
    peaks: dict[str, float] = {}
    if memory:  # a separate run: tracemalloc slows allocation, so it times nothing
        tracemalloc.start()
        peaks = dict(extract(asm, ExtractOptions()).provenance.get("peak_memory_mb", {}))
        tracemalloc.stop()
    out = {
        "family": family,
        "parts": len(asm.parts),
        "triangles": tri,
        "pairs": len(model.contacts),
        "broad": model.provenance["counts"]["broad_phase_pairs"],
        "total_s": statistics.median(total),
        "cpu_s": statistics.median(cpu),
        "stages": {s: statistics.median(v) for s, v in times.items()},
        "peaks": peaks,
        "naive_s": None,
    }
    if len(asm.parts) <= baseline_max:
        from asmplan.extraction.prepare import prepare_parts
        from asmplan.extraction.tolerances import Tolerances

        tols = Tolerances()
        meshes = [p.mesh for p in prepare_parts(asm, tols)]
        out["naive_s"] = naive_contacts(meshes, tols.contact(asm.scale_m))
    return out


def _warm_up() -> None:
    """Import the heavy libraries and run a tiny extraction once, so no case pays for imports."""
    extract(generate("plates", 10, 2000), ExtractOptions())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10,50,200,500")
    ap.add_argument("--families", default="plates,shafts")
    ap.add_argument("--triangles", default="", help="per size, e.g. 25000,125000,500000,1000000")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--baseline", type=int, default=60, help="naive all-pairs baseline up to this many parts")
    ap.add_argument("--no-memory", action="store_true", help="skip the tracemalloc run")
    args = ap.parse_args(argv)
    _warm_up()
    sizes = [int(x) for x in args.sizes.split(",")]
    budgets = [int(x) for x in args.triangles.split(",")] if args.triangles else [2500 * s if s <= 200 else 2000 * s for s in sizes]
    from asmplan.cli.common import table

    header = ["family", "parts", "triangles", "contacts", "broad pairs", "total s", "cpu s", *[f"{s} s" for s in STAGES],
              "naive contacts s", "contacts/naive", "peak MB (stage)"]
    rows = []
    for fam in args.families.split(","):
        for n, tri in zip(sizes, budgets, strict=True):
            r = run_case(fam, n, tri, args.repeat, args.baseline, not args.no_memory)
            st = r["stages"]
            peak = max(r["peaks"].items(), key=lambda kv: kv[1], default=("-", float("nan")))
            rows.append([
                fam, r["parts"], r["triangles"], r["pairs"], r["broad"], f"{r['total_s']:.2f}", f"{r['cpu_s']:.2f}",
                *[f"{st[s]:.2f}" for s in STAGES],
                "-" if r["naive_s"] is None else f"{r['naive_s']:.2f}",
                "-" if r["naive_s"] is None else f"{st['contacts'] / r['naive_s']:.2f}",
                f"{peak[1]:.0f} ({peak[0]})",
            ])
            print(" ".join(str(c) for c in rows[-1]), file=sys.stderr, flush=True)
    print(table(rows, header))
    print(f"\nrepeats: {args.repeat} (medians); peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
