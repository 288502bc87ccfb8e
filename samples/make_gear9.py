"""Build seed 001's 9-part gear assembly (Fig. 1) as solid geometry, reproducibly.

Run from the repository root::

    .venv/bin/python samples/make_gear9.py            # writes samples/gear9/
    .venv/bin/python samples/make_gear9.py -o out/     # somewhere else

Parts (seed 001 Fig. 1 numbering; the number is the suffix of the name and the
``number`` attribute): 1 shaft, 2 and 4 bearings, 3 and 5 gears, 6 and 7
rotating discs, 8 and 9 nuts. The shaft lies along the y axis (seed 001 Table 2
uses direction 4 = -y and 3 = +y); +z is up.

Layout along y, in mm (design units; files are written in metres)::

    y: -32    -28  -15 -14 -10  0    12       32   44     59 60 64 65     78   83
       |thread| nut 9|d6|  |collar| b2 | gear 3 | b4 | gear 5| |d7| | nut 8 |thread|

- The shaft has a central collar (d 30) whose two faces are the shoulders:
  bearing 2 is pressed against its +y face, disc 6 against its -y face.
  Journals are d 20 (zero clearance with every bore), a d 18 step carries
  disc 7, the ends are M16 threads modelled at their major diameter (d 16;
  the nut bores are d 16 too).
- On the +y side bearing 2, gear 3, bearing 4 and gear 5 are stacked face to
  face; disc 7 sits on the d 18 step against its shoulder, clamped by nut 8.
  Each slides on from the +y end, so each goes in along -y (Table 2's
  direction 4), and each blocks the next one's removal. Disc 7 overhangs the
  end of its step by 1 mm so that nut 8 clamps the disc, not the shaft.
- Gear 5 floats 1 mm short of disc 7: seed 001 Table 3 lists exactly the
  sequences in which (2-3) and (4-5) merge, so in the paper's liaison gear 5
  and disc 7 do not touch (were they touching, rows 2 and 6 of Table 2 would
  merge (5-7) and reach 6 levels too).
- On the -y side disc 6 and nut 9 slide on from the -y end: +y (direction 3).

This matches the insertion directions of the dominant pattern of Table 2
(2, 3, 4, 5, 7, 8 along -y; 6, 9 along +y) in rows 1, 3 and 7, and the
direction-change counts of rows 1-8 and 10; see ``samples/gear9/README.md``
for the rows the table gets wrong.

Circles are shared polygons (``SEGMENTS`` sides, same phase) so a bore and the
journal it sits on coincide exactly: contacts are at zero clearance, not
overlaps.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sample_solids import toml_value  # noqa: E402
from sample_solids import write as write_sample  # noqa: E402

SEGMENTS = 64  # sides of every circle: moderate tessellation, small files
MM = 0.001  # metres per design unit

# Axial stations of the design (mm, along the shaft axis y)
THREAD_LO = (-32.0, -14.0)
JOURNAL_LO = (-14.0, -10.0)
COLLAR = (-10.0, 0.0)
JOURNAL_HI = (0.0, 60.0)
STEP_HI = (60.0, 64.0)
THREAD_HI = (64.0, 83.0)
R_JOURNAL = 10.0
R_STEP = 9.0
R_COLLAR = 15.0
R_THREAD = 8.0
CHAMFER = 1.0

DENSITY_KG_M3 = {
    "steel_C45": 7850.0,
    "steel_16MnCr5": 7850.0,
    "steel_100Cr6": 7810.0,
    "steel_42CrMo4": 7850.0,
    "aluminium_6061": 2700.0,
    "steel_class8": 7850.0,
}

# Motion groups: parts in one group do not move relative to each other; every
# other pair does (seed 001 assumption 2: part 2 does not move relative to part
# 3; the gears and discs rotate relative to the shaft; the nuts sit fixed on the
# shaft threads; bearing 4 turns relative to the shaft and to gear 5).
MOTION_GROUPS = (
    ("shaft_1", "nut_8", "nut_9"),
    ("bearing_2", "gear_3"),
    ("bearing_4",),
    ("gear_5",),
    ("disc_6",),
    ("disc_7",),
)


@dataclass
class Design:
    """One part as built: manifold solid in design units plus its sidecar data."""

    name: str
    number: int
    solid: object  # manifold3d.Manifold, local frame: extrusion axis z = assembly y
    material: str
    kind: str = "functional"
    extra: dict | None = None


def circle(r: float, n: int = SEGMENTS) -> np.ndarray:
    """(n, 2) float: a regular n-gon inscribed in radius r, counter-clockwise, vertex at angle 0."""
    t = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def prism(polygon: np.ndarray, y0: float, y1: float):
    """Extrude a counter-clockwise polygon from axial station y0 to y1."""
    from manifold3d import CrossSection

    return CrossSection([polygon]).extrude(y1 - y0).translate((0.0, 0.0, y0))


def tube(r_in: float, r_out: float, y0: float, y1: float):
    return prism(circle(r_out), y0, y1) - prism(circle(r_in), y0 - 1.0, y1 + 1.0)


def gear_outline(teeth: int, module: float) -> np.ndarray:
    """(k, 2) float: a spur gear's toothed outline (trapezoidal teeth with a rounded flank)."""
    r_pitch = module * teeth / 2.0
    r_tip = r_pitch + module
    r_root = r_pitch - 1.25 * module
    p = 2.0 * np.pi / teeth
    # (radius, angle offset from the tooth centre as a fraction of the pitch angle)
    flank = [
        (r_root, -0.36),
        (0.5 * (r_root + r_pitch), -0.29),
        (r_pitch, -0.25),
        (0.5 * (r_pitch + r_tip), -0.20),
        (r_tip, -0.14),
    ]
    half = flank + [(r, -f) for r, f in reversed(flank)]
    pts = []
    for k in range(teeth):
        c = k * p
        pts.append((r_root, c - 0.5 * p))
        pts.extend((r, c + f * p) for r, f in half)
    return np.array([(r * math.cos(a), r * math.sin(a)) for r, a in pts])


def ring_of_holes(count: int, radius: float, hole_r: float, y0: float, y1: float, phase: float = 0.0):
    from manifold3d import Manifold

    holes = Manifold()
    for k in range(count):
        a = phase + 2.0 * np.pi * k / count
        hole = prism(circle(hole_r, 24), y0 - 1.0, y1 + 1.0).translate(
            (radius * math.cos(a), radius * math.sin(a), 0.0)
        )
        holes = holes + hole
    return holes


def lathe(profile: list[tuple[float, float]], n: int = SEGMENTS):
    """A solid of revolution about the design z axis (assembly y) as a manifold.

    profile : (radius, axial) points from one end of the axis to the other,
        starting and ending on the axis (radius 0). Rings use :func:`circle`'s
        vertices, so a bore of the same radius coincides with them exactly.
    Built as a mesh directly (no booleans): no sliver faces at the steps.
    """
    from manifold3d import CrossSection, Manifold, Mesh64

    assert profile[0][0] == 0.0 and profile[-1][0] == 0.0
    ring_pts = profile[1:-1]
    verts = [(0.0, 0.0, profile[0][1])]
    for r, w in ring_pts:
        # the 2-D kernel snaps coordinates (~1e-8 mm); take its circle so that
        # bores (extruded cross-sections) meet these rings bit for bit
        c = np.asarray(CrossSection([circle(r, n)]).to_polygons()[0], dtype=np.float64)
        c = c[np.argsort(np.mod(np.arctan2(c[:, 1], c[:, 0]), 2.0 * np.pi))]
        verts.extend((x, y, w) for x, y in c)
    verts.append((0.0, 0.0, profile[-1][1]))
    faces = []
    first, last = 0, len(verts) - 1
    rings = [1 + k * n for k in range(len(ring_pts))]
    for k in range(n):  # cap at the start (normal along -w)
        faces.append((first, rings[0] + (k + 1) % n, rings[0] + k))
    for a, b in zip(rings, rings[1:], strict=False):
        for k in range(n):
            k1 = (k + 1) % n
            faces.append((a + k, a + k1, b + k1))
            faces.append((a + k, b + k1, b + k))
    for k in range(n):  # cap at the end (normal along +w)
        faces.append((last, rings[-1] + k, rings[-1] + (k + 1) % n))
    mesh = Mesh64(np.array(verts, dtype=np.float64), np.array(faces, dtype=np.uint64))
    return Manifold(mesh)


def shaft():
    """Stepped shaft: chamfered M16 thread ends, d 20 journals, d 30 collar."""
    c = CHAMFER
    profile = [
        (0.0, THREAD_LO[0]),
        (R_THREAD - c, THREAD_LO[0]),
        (R_THREAD, THREAD_LO[0] + c),
        (R_THREAD, THREAD_LO[1]),
        (R_JOURNAL, JOURNAL_LO[0]),
        (R_JOURNAL, JOURNAL_LO[1]),
        (R_COLLAR, COLLAR[0]),
        (R_COLLAR, COLLAR[1]),
        (R_JOURNAL, JOURNAL_HI[0]),
        (R_JOURNAL, JOURNAL_HI[1]),
        (R_STEP, STEP_HI[0]),
        (R_STEP, STEP_HI[1]),
        (R_THREAD, THREAD_HI[0]),
        (R_THREAD, THREAD_HI[1] - c),
        (R_THREAD - c, THREAD_HI[1]),
        (0.0, THREAD_HI[1]),
    ]
    return lathe(profile)


def bearing(y0: float, width: float = 12.0, r_out: float = 21.0):
    """Deep-groove ball bearing envelope 20 x 42 x 12 (6004), one solid ring.

    Shallow annular grooves on both faces mark the gap between inner and outer
    ring; they lie inside the face so contacts with neighbours stay annular.
    """
    b = tube(R_JOURNAL, r_out, y0, y0 + width)
    groove = 0.8
    b = b - tube(14.0, 16.0, y0 - 1.0, y0 + groove)
    b = b - tube(14.0, 16.0, y0 + width - groove, y0 + width + 1.0)
    return b


def gear(y0: float, width: float, teeth: int, module: float = 2.0, holes: int = 0):
    g = prism(gear_outline(teeth, module), y0, y0 + width)
    g = g - prism(circle(R_JOURNAL), y0 - 1.0, y0 + width + 1.0)
    if holes:
        r_root = module * teeth / 2.0 - 1.25 * module
        g = g - ring_of_holes(holes, 0.5 * (R_JOURNAL + 21.0) + 0.45 * (r_root - 21.0), 4.5, y0, y0 + width)
    return g


def disc(y0: float, thickness: float = 5.0, r_out: float = 35.0, r_bore: float = R_JOURNAL):
    d = tube(r_bore, r_out, y0, y0 + thickness)
    return d - ring_of_holes(6, 25.0, 4.0, y0, y0 + thickness, phase=np.pi / 6)


def hex_nut(y0: float, across_flats: float = 24.0, height: float = 13.0):
    """ISO 4032 M16 hex nut with 30-degree chamfered corners on both faces."""
    from manifold3d import Manifold

    r_corner = across_flats / math.sqrt(3.0)
    hexagon = np.array([(r_corner * math.cos(a), r_corner * math.sin(a)) for a in np.arange(6) * np.pi / 3])
    n = prism(hexagon, y0, y0 + height)
    r_face = across_flats / 2.0
    rise = (r_corner - r_face) * math.tan(math.radians(30.0)) + 0.5
    r_top = r_face + rise / math.tan(math.radians(30.0))
    body = Manifold.cylinder(rise, r_face, r_top, SEGMENTS)
    body = body + Manifold.cylinder(height - 2 * rise, r_top, r_top, SEGMENTS).translate((0, 0, rise))
    body = body + Manifold.cylinder(rise, r_top, r_face, SEGMENTS).translate((0, 0, height - rise))
    n = n ^ body.translate((0.0, 0.0, y0))
    return n - prism(circle(R_THREAD), y0 - 1.0, y0 + height + 1.0)


def build() -> list[Design]:
    """The nine parts in seed 001 order."""
    return [
        Design("shaft_1", 1, shaft(), "steel_C45",
               extra={"thread": "M16x1.5 both ends (modelled at major diameter)"}),
        Design("bearing_2", 2, bearing(0.0), "steel_16MnCr5",
               extra={"designation": "6004 envelope 20x42x12"}),
        Design("gear_3", 3, gear(12.0, 20.0, 28), "steel_16MnCr5",
               extra={"teeth": 28, "module_mm": 2.0}),
        Design("bearing_4", 4, bearing(32.0), "steel_100Cr6",
               extra={"designation": "6004 envelope 20x42x12"}),
        Design("gear_5", 5, gear(44.0, 15.0, 38, holes=5), "steel_42CrMo4",
               extra={"teeth": 38, "module_mm": 2.0}),
        Design("disc_6", 6, disc(-15.0), "aluminium_6061"),
        Design("disc_7", 7, disc(60.0, r_bore=R_STEP), "aluminium_6061"),
        Design("nut_8", 8, hex_nut(65.0), "steel_class8", kind="fastener",
               extra={"fastener": {"type": "nut", "specification": "M16", "head_type": "hex",
                                   "head_size_1": 24.0}}),
        Design("nut_9", 9, hex_nut(-28.0), "steel_class8", kind="fastener",
               extra={"fastener": {"type": "nut", "specification": "M16", "head_type": "hex",
                                   "head_size_1": 24.0}}),
    ]


def to_arrays(solid) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) in metres, assembly frame, and faces (m, 3) of a design-frame solid.

    The design frame extrudes along z; the assembly frame has the shaft along y
    and +z up. (u, v, w) -> (u, w, -v) is a proper rotation done by exact
    permutation, so coincident design vertices stay bit-identical.
    """
    mesh = solid.to_mesh64()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)
    out = np.column_stack([v[:, 0], v[:, 2], -v[:, 1]]) * MM
    return np.ascontiguousarray(out), np.ascontiguousarray(f)


def moves_relative_to(name: str) -> list[str]:
    group = next(g for g in MOTION_GROUPS if name in g)
    return [p for g in MOTION_GROUPS if g is not group for p in g]


def assembly(designs: list[Design] | None = None):
    """The gear assembly as an :class:`asmplan.geometry.Assembly` (metres, +z up)."""
    from asmplan.geometry import Assembly, Part

    designs = build() if designs is None else designs
    parts = []
    for d in designs:
        vertices, faces = to_arrays(d.solid)
        volume_m3 = d.solid.volume() * MM**3
        attributes = {"number": d.number, "moves_relative_to": moves_relative_to(d.name)}
        attributes.update(d.extra or {})
        parts.append(Part(
            name=d.name, vertices=vertices, faces=faces, kind=d.kind, material=d.material,
            mass_kg=round(volume_m3 * DENSITY_KG_M3[d.material], 4), attributes=attributes,
            source="samples/make_gear9.py",
        ))
    return Assembly(parts=parts, name="gear9", base_part="shaft_1",
                    metadata={"units": "m", "up": "+z", "generator": "samples/make_gear9.py"})


def sidecar_text(asm) -> str:
    lines = [
        "# Sidecar for the seed 001 gear assembly, written by samples/make_gear9.py (do not edit).",
        "# Seed 001 assumption 1: parts 2 and 3 are made of the same material.",
        "# Seed 001 assumption 2: part 2 does not move relative to part 3 (moves_relative_to",
        "# lists every part a part moves relative to during operation; the relation is symmetric).",
        "# No units or up axis here: USD and glTF both declare theirs (metres; +z / +y up).",
        "[assembly]",
        'name = "gear9"',
        'base_part = "shaft_1"',
        "",
    ]
    for p in asm.parts:
        lines.append(f"[parts.{p.name}]")
        lines.append(f"kind = {toml_value(p.kind)}")
        lines.append(f"material = {toml_value(p.material)}")
        lines.append(f"mass_kg = {toml_value(p.mass_kg)}")
        for k, v in p.attributes.items():
            lines.append(f"{k} = {toml_value(v)}")
        lines.append("")
    return "\n".join(lines)


def write(out_dir: Path) -> list[Path]:
    """Write gear9.usda, gear9.glb and assembly.toml into ``out_dir``; return the paths."""
    asm = assembly()
    return write_sample(asm, out_dir, "gear9", sidecar_text(asm))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", type=Path, default=Path(__file__).resolve().parent / "gear9")
    args = ap.parse_args(argv)
    for p in write(args.out):
        sys.stdout.write(f"wrote {p} ({p.stat().st_size / 1024:.0f} KiB)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
