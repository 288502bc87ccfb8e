"""Build seed 003's planetary gearbox (Ramteke & Zanwar, Tables 1-2) as solid geometry.

Run from the repository root::

    .venv/bin/python samples/make_gearbox.py            # writes samples/gearbox/
    .venv/bin/python samples/make_gearbox.py -o out/     # somewhere else

The 34 items of Table 1 become 73 parts: an item with a quantity > 1 is one part
per copy, named ``<item>_<name>_<copy>`` (``27_cheese_head_screw_01`` .. ``_16``),
a single item ``<item>_<name>`` (``01_main_housing``); attributes ``item`` and
``copy`` say which. Units mm (written in metres), +z up, the gearbox axis is z.
The housing stands on its output side; every internal part goes in from the top
(along -z), the plugs of the housing wall go in horizontally (the breather along
-y, the oil gauge along +y). Axial stations (z, mm)::

      0- 25  housing bottom wall, bore d120 for the output shaft
     25- 65  output flange 2 (cup d160, shoulder d180): seal 3, bearing 4,
             supporting ring 5, snap ring 6 stacked in its cup; convex gear 7
             (external spline) on the cup, snap ring 8 in 7's top counterbore
     45- 77  planetary carrier 9: hub with an internal spline over 7, plate,
             three integral planet pins; lead pivot 10 through the plate into 4
     77-105  stage 1 on each pin: bearing 11, snap ring 12, bearing 11, planet
             13 over them (its top lip holds them), snap ring 14; sun 15 on the
             head of 10
    107-139  carrier 16 (shaft into the bore of 15), snap ring 18 on its hub;
             on each pivot 17 (collar on the plate): snap ring 19, ball bearing
             20, snap ring 21, snap ring 19, planet 22 (lip on top); sun 23
             (spigot into 16) with its input shaft and ball bearing 24
    141-175  rear cover 26 (spigot in the housing counterbore, O-ring 25 in the
             housing's face groove), 16 screws 27, drain valve 30 with copper
             O-ring 28 and magnet 29, shaft O-ring 31; eye bolt 32 in a lug,
             breather 33 and oil gauge 34 in the wall

Gear teeth are simple trapezoids and do not mesh: the tip circles of sun,
planets and ring gear (teeth cut in the housing) keep a 1 mm radial gap, so
gears do not touch but still block each other sideways. The 16 screws are
modelled d10.6 in d10 holes, as the paper's CAD was (section III: "16 screws
which were modelled larger than their corresponding holes"): every screw
interpenetrates the cover and the housing. Everything else meets at zero
clearance (same polygon on both sides of a fit).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sample_solids import toml_value  # noqa: E402
from sample_solids import write as write_sample  # noqa: E402

MM = 0.001  # metres per design unit
PIN_ANGLES = (90.0, 210.0, 330.0)  # degrees: planet pins of both stages
PIN_R = 74.5  # planet pin circle radius (sun tip 30 + gap 1 + planet tip 43.5)
SCREW_R = 150.0  # screw circle radius
SCREW_HOLE = 5.0  # M10 tapped/clearance holes as drawn
SCREW_SHANK = 5.3  # the screws as the paper's CAD modelled them: larger than the holes
DRAIN_XY = (-90.0, 0.0)  # drain valve in the rear cover
EYE_XY = (190.0, 0.0)  # eye bolt in the housing lug

DENSITY_KG_M3 = {
    "cast_iron": 7200.0,
    "steel": 7850.0,
    "bearing_steel": 7810.0,
    "spring_steel": 7850.0,
    "rubber": 1200.0,
    "nbr_rubber": 1250.0,
    "copper": 8940.0,
    "ndfeb_magnet": 7500.0,
    "brass": 8500.0,
    "aluminium": 2700.0,
}

# Table 1: item -> (quantity, name)
TABLE1 = {
    1: (1, "main_housing"), 2: (1, "output_flange"), 3: (1, "flange_main_seal"),
    4: (1, "main_output_flange_bearing"), 5: (1, "supporting_ring"), 6: (1, "snap_ring"),
    7: (1, "convex_gear"), 8: (1, "snap_ring"), 9: (1, "planetary_carrier"), 10: (1, "lead_pivot"),
    11: (6, "cylindrical_roller_bearing"), 12: (3, "snap_ring"), 13: (3, "planetary_gear"),
    14: (3, "snap_ring"), 15: (1, "sun_gear"), 16: (1, "planetary_carrier"),
    17: (3, "planetary_carrier_pivot"), 18: (1, "snap_ring"), 19: (6, "snap_ring"),
    20: (3, "radial_ball_bearing"), 21: (3, "snap_ring"), 22: (3, "planetary_gear"), 23: (1, "sun_gear"),
    24: (1, "radial_ball_bearing"), 25: (1, "o_ring"), 26: (1, "rear_cover"), 27: (16, "cheese_head_screw"),
    28: (1, "o_ring_copper"), 29: (1, "magnet"), 30: (1, "oil_draining_safety_valve"), 31: (1, "o_ring"),
    32: (1, "eye_bolt"), 33: (1, "breather_bolt"), 34: (1, "oil_gauge"),
}

# Table 2, the 35 distinct work elements (the table prints 18-20 twice across its
# page break; the repeat is dropped). (element, description, time s, item, copies,
# relation, host items). Item 17 has no element: see IMPLIED_17.
TABLE2 = [
    (1, "Load 1", 3.0, 1, (1,), "load", ()),
    (2, "2 in 1", 10.0, 2, (1,), "in", (1,)),
    (3, "3 in 2", 4.0, 3, (1,), "in", (2,)),
    (4, "4 in 2", 4.0, 4, (1,), "in", (2,)),
    (5, "5 in 2", 3.0, 5, (1,), "in", (2,)),
    (6, "6 in 2", 3.0, 6, (1,), "in", (2,)),
    (7, "7 over 2", 5.0, 7, (1,), "over", (2,)),
    (8, "8 in 7", 3.0, 8, (1,), "in", (7,)),
    (9, "9 over 7", 7.0, 9, (1,), "over", (7,)),
    (10, "10 in 9", 3.0, 10, (1,), "in", (9,)),
    (11, "11 in 9", 9.0, 11, (1, 2, 3), "in", (9,)),
    (12, "12 in 9", 9.0, 12, (1, 2, 3), "in", (9,)),
    (13, "11 in 9", 9.0, 11, (4, 5, 6), "in", (9,)),
    (14, "13 over 11 and 12", 9.0, 13, (1, 2, 3), "over", (11, 12)),
    (15, "14 in 9", 6.0, 14, (1, 2, 3), "in", (9,)),
    (16, "15 in 9", 6.0, 15, (1,), "in", (9,)),
    (17, "16 in 15", 8.0, 16, (1,), "in", (15,)),
    (18, "18 in 16", 3.0, 18, (1,), "in", (16,)),
    (19, "19 in 17", 9.0, 19, (1, 2, 3), "in", (17,)),
    (20, "20 over 17", 9.0, 20, (1, 2, 3), "over", (17,)),
    (21, "21 over 17", 9.0, 21, (1, 2, 3), "over", (17,)),
    (22, "19 in 17", 9.0, 19, (4, 5, 6), "in", (17,)),
    (23, "22 in 17", 6.0, 22, (1, 2, 3), "in", (17,)),
    (24, "23 in 16", 4.0, 23, (1,), "in", (16,)),
    (25, "24 over 23", 3.0, 24, (1,), "over", (23,)),
    (26, "25 in 1", 3.0, 25, (1,), "in", (1,)),
    (27, "26 over 1", 7.0, 26, (1,), "over", (1,)),
    (28, "27 screwed in 1", 90.0, 27, tuple(range(1, 17)), "screwed in", (1,)),
    (29, "28 in 26", 3.0, 28, (1,), "in", (26,)),
    (30, "29 in 26", 3.0, 29, (1,), "in", (26,)),
    (31, "30 in 26", 4.0, 30, (1,), "in", (26,)),
    (32, "31 in 26", 3.0, 31, (1,), "in", (26,)),
    (33, "32 in 1", 3.0, 32, (1,), "in", (1,)),
    (34, "33 in 1", 3.0, 33, (1,), "in", (1,)),
    (35, "34 in 1", 3.0, 34, (1,), "in", (1,)),
]
# Table 2 never places the three carrier pivots 17 although elements 19-23 put
# parts on them; the sample gives them an implied "17 in 16" right after element
# 18, with no time (the P16 sum of section III has none for them either).
IMPLIED_17 = ("17 in 16 (implied: Table 2 has no element for item 17)", 0.0, (16,))

# Section III subassemblies: members by item (the task sums name the elements;
# the screws 27 join P26 to P01 and belong to no task sum: they go with P26).
SUBASSEMBLIES = {
    "P01": (1, 25, 32, 33, 34),
    "P02": (2, 3, 4, 5, 6, 7, 8),
    "P09": (9, 10, 11, 12, 13, 14, 15),
    "P16": (16, 17, 18, 19, 20, 21, 22, 23, 24),
    "P26": (26, 27, 28, 29, 30, 31),
}

MATERIAL = {
    1: "cast_iron", 2: "steel", 3: "nbr_rubber", 4: "bearing_steel", 5: "steel", 6: "spring_steel",
    7: "steel", 8: "spring_steel", 9: "steel", 10: "steel", 11: "bearing_steel", 12: "spring_steel",
    13: "steel", 14: "spring_steel", 15: "steel", 16: "steel", 17: "steel", 18: "spring_steel",
    19: "spring_steel", 20: "bearing_steel", 21: "spring_steel", 22: "steel", 23: "steel",
    24: "bearing_steel", 25: "nbr_rubber", 26: "cast_iron", 27: "steel", 28: "copper",
    29: "ndfeb_magnet", 30: "steel", 31: "nbr_rubber", 32: "steel", 33: "brass", 34: "aluminium",
}


@dataclass
class Design:
    """One part as built: a manifold solid in mm and its sidecar data."""

    item: int
    copy: int
    solid: object  # manifold3d.Manifold
    insertion: str  # designed insertion direction
    extra: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        qty, base = TABLE1[self.item]
        return f"{self.item:02d}_{base}" + (f"_{self.copy:02d}" if qty > 1 else "")


# ---------------------------------------------------------------- primitives
def segments(r: float) -> int:
    """Sides of a circle of radius r (mm): the same for both sides of every fit."""
    return 16 if r <= 12 else 32 if r <= 60 else 64


def circle(r: float, centre: tuple[float, float] = (0.0, 0.0), n: int | None = None) -> np.ndarray:
    """(n, 2) float: regular polygon of circumradius r, counter-clockwise, vertex at angle 0."""
    n = segments(r) if n is None else n
    t = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def section(outer: np.ndarray, *holes: np.ndarray):
    """A 2-D region: the outer polygon minus the hole polygons."""
    from manifold3d import CrossSection

    cs = CrossSection([np.asarray(outer, dtype=float)])
    for h in holes:
        cs = cs - CrossSection([np.asarray(h, dtype=float)])
    return cs


def extrude(cs, z0: float, z1: float):
    return cs.extrude(z1 - z0).translate((0.0, 0.0, z0))


def disc(r: float, z0: float, z1: float, centre=(0.0, 0.0)):
    return extrude(section(circle(r, centre)), z0, z1)


def ring(r_in: float, r_out: float, z0: float, z1: float, centre=(0.0, 0.0)):
    return extrude(section(circle(r_out, centre), circle(r_in, centre)), z0, z1)


def gear_outline(teeth: int, r_root: float, r_tip: float, centre=(0.0, 0.0), phase: float = 0.0) -> np.ndarray:
    """(4 teeth, 2) float: trapezoidal teeth, root gap 0.5 and tip 0.3 of the pitch angle."""
    p = 2.0 * np.pi / teeth
    pts = []
    for k in range(teeth):
        c = phase + k * p
        for r, f in ((r_root, -0.3), (r_tip, -0.15), (r_tip, 0.15), (r_root, 0.3)):
            pts.append((centre[0] + r * math.cos(c + f * p), centre[1] + r * math.sin(c + f * p)))
    return np.array(pts)


def union(*solids):
    from manifold3d import Manifold

    out = Manifold()
    for s in solids:
        out = out + s
    return out


def along_y(solid):
    """A solid built along z turned so that its z axis becomes y: (u, v, w) -> (x, y, z) = (v, w, u).

    An exact cyclic permutation of coordinates (a proper rotation), no rounding.
    """
    from manifold3d import Manifold, Mesh64

    mesh = solid.to_mesh64()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.uint64)
    return Manifold(Mesh64(np.ascontiguousarray(v[:, [1, 2, 0]]), np.array(f, dtype=np.uint64)))


def polar(r: float, deg: float) -> tuple[float, float]:
    a = math.radians(deg)
    return (r * math.cos(a), r * math.sin(a))


def screw_centres() -> list[tuple[float, float]]:
    return [polar(SCREW_R, 11.25 + 22.5 * k) for k in range(16)]


# ---------------------------------------------------------------- parts
def housing():
    """Item 1: cast housing with the output bore, the ring-gear teeth and the cover face."""
    ring_teeth = gear_outline(60, 125.0, 119.0)  # internal teeth: tips inward at r 119
    body = disc(170.0, 0.0, 145.0)
    lug = extrude(section(np.array([(160.0, -20.0), (205.0, -20.0), (205.0, 20.0), (160.0, 20.0)])), 115.0, 145.0)
    body = body + lug
    cuts = [
        disc(60.0, -1.0, 26.0),  # output bore
        extrude(section(ring_teeth), 25.0, 140.0),  # ring gear cavity
        disc(125.0, 140.0, 146.0),  # cover spigot counterbore
        ring(130.0, 136.0, 142.0, 146.0),  # O-ring groove in the top face
        disc(8.0, 125.0, 146.0, EYE_XY),  # eye bolt tapped hole
    ]
    cuts += [disc(SCREW_HOLE, 120.0, 146.0, c) for c in screw_centres()]
    # flats for the breather (+y) and the oil gauge (-y), and their blind holes
    flat = np.array([(-50.0, 168.0), (50.0, 168.0), (50.0, 200.0), (-50.0, 200.0)])
    cuts.append(extrude(section(flat), 60.0, 100.0))
    cuts.append(extrude(section((flat * np.array([1.0, -1.0]))[::-1]), 60.0, 100.0))
    cuts.append(along_y(disc(6.0, 148.0, 169.0, (80.0, 0.0))))
    cuts.append(along_y(disc(10.0, -169.0, -148.0, (80.0, 0.0))))
    return body - union(*cuts)


def output_flange():
    """Item 2: output shaft d120 through the housing bore, body d180, cup d160 with a d90 bore."""
    solid = disc(60.0, -40.0, 25.0) + disc(90.0, 25.0, 45.0) + disc(80.0, 45.0, 65.0)
    return solid - disc(45.0, 35.0, 66.0)


def convex_gear():
    """Item 7: external spline ring over the cup, counterbore for snap ring 8 on top."""
    g = extrude(section(gear_outline(30, 91.0, 95.0), circle(80.0)), 45.0, 65.0)
    return g - ring(79.0, 88.0, 62.0, 66.0)


def carrier_1():
    """Item 9: hub with internal spline over 7, plate d200, three integral pins d20."""
    hub = extrude(section(circle(105.0), gear_outline(30, 91.0, 95.0)), 45.0, 65.0)
    plate = extrude(section(circle(100.0), circle(25.0)), 65.0, 77.0)
    pins = [disc(10.0, 76.0, 105.0, polar(PIN_R, a)) for a in PIN_ANGLES]
    return union(hub, plate, *pins)


def lead_pivot():
    """Item 10: central pivot d50 through carrier 9 into bearing 4, head d56 on the plate."""
    return disc(25.0, 43.0, 77.0) + disc(28.0, 77.0, 83.0)


def planet(centre, z0: float, z1: float, r_bore: float, r_lip: float, lip: float):
    """A planet gear (27 teeth, tip 43.5) with a bore and a top lip that holds its bearings."""
    g = extrude(section(gear_outline(27, 36.75, 43.5, centre)), z0, z1)
    return g - disc(r_bore, z0 - 1.0, z1 - lip, centre) - disc(r_lip, z1 - lip - 1.0, z1 + 1.0, centre)


def sun_1():
    """Item 15: sun gear (18 teeth, tip 30) on the head of 10, bore d30 for carrier 16's shaft."""
    return extrude(section(gear_outline(18, 23.25, 30.0), circle(15.0)), 83.0, 107.0)


def carrier_2():
    """Item 16: shaft d30 into 15, plate d200, central bore for 23, blind holes for the pivots 17."""
    solid = disc(15.0, 87.0, 107.0) + disc(100.0, 107.0, 119.0)
    cuts = [disc(12.0, 109.0, 120.0)] + [disc(8.0, 111.0, 120.0, polar(PIN_R, a)) for a in PIN_ANGLES]
    return solid - union(*cuts)


def pivot_2(centre):
    """Item 17: pivot d16 in a blind hole of 16, collar d22 on the plate."""
    return disc(8.0, 111.0, 139.0, centre) + ring(8.0, 11.0, 119.0, 121.0, centre)


def sun_2():
    """Item 23: spigot d24 into 16, sun gear (18 teeth) on snap ring 18, shoulder, input shaft d24."""
    return union(
        disc(12.0, 109.0, 121.0),
        extrude(section(gear_outline(18, 23.25, 30.0)), 121.0, 139.0),
        disc(15.0, 139.0, 141.0),
        disc(12.0, 141.0, 175.0),
    )


def rear_cover():
    """Item 26: cover d340 on the housing face, spigot d250, bearing seat, shaft seal, drain hole."""
    solid = disc(170.0, 145.0, 165.0) + disc(125.0, 141.0, 145.0)
    cuts = [
        disc(25.0, 140.0, 156.0),  # bearing 24 seat
        disc(14.0, 155.0, 166.0),  # input shaft passage
        disc(18.0, 162.0, 166.0),  # O-ring 31 counterbore
        disc(8.0, 147.0, 166.0, DRAIN_XY),  # drain valve tapped blind hole
        disc(12.0, 163.0, 166.0, DRAIN_XY),  # its spot face for the copper O-ring 28
    ]
    cuts += [disc(SCREW_HOLE, 144.0, 166.0, c) for c in screw_centres()]
    return solid - union(*cuts)


def screw(centre):
    """Item 27: cheese-head screw M10x40, head d16 x 7, shank modelled d10.6 (the holes are d10)."""
    return disc(SCREW_SHANK, 125.0, 165.0, centre) + disc(8.0, 165.0, 172.0, centre)


def drain_valve():
    """Item 30: hex head AF20 on the copper ring in the spot face, shank d16 in the tapped hole."""
    hexagon = circle(20.0 / math.sqrt(3.0), DRAIN_XY, n=6)
    return disc(8.0, 152.0, 165.0, DRAIN_XY) + extrude(section(hexagon), 165.0, 173.0)


def eye_bolt():
    """Item 32: shank d16 in the lug, collar d28, eye d36/d20 in the xz plane."""
    shank = disc(8.0, 127.0, 145.0, EYE_XY) + disc(14.0, 145.0, 150.0, EYE_XY)
    # built along z in (u, v) = (z, x) and turned so w becomes y
    eye = along_y(ring(10.0, 18.0, -4.0, 4.0, (166.0, EYE_XY[0])))
    return shank + eye


def breather():
    """Item 33: breather bolt d12 in the +y wall, hex head AF17 (goes in along -y)."""
    head = along_y(extrude(section(circle(17.0 / math.sqrt(3.0), (80.0, 0.0), n=6)), 168.0, 176.0))
    return along_y(disc(6.0, 152.0, 168.0, (80.0, 0.0))) + head


def oil_gauge():
    """Item 34: sight-glass oil gauge d20 in the -y wall, head d32 (goes in along +y)."""
    return along_y(disc(10.0, -168.0, -154.0, (80.0, 0.0)) + disc(16.0, -176.0, -168.0, (80.0, 0.0)))


def build() -> list[Design]:
    """The 73 parts, in Table 1 order (items 1-34, copies in order)."""
    pins = [polar(PIN_R, a) for a in PIN_ANGLES]
    d: list[Design] = [
        Design(1, 1, housing(), "none", {"ring_gear": "60 teeth cut in the housing, tip d238"}),
        Design(2, 1, output_flange(), "-z"),
        Design(3, 1, ring(25.0, 45.0, 35.0, 43.0), "-z"),
        Design(4, 1, ring(25.0, 45.0, 43.0, 61.0), "-z", {"designation": "6010 envelope 50x90x18"}),
        Design(5, 1, ring(30.0, 45.0, 61.0, 63.0), "-z"),
        Design(6, 1, ring(33.0, 45.0, 63.0, 65.0), "-z"),
        Design(7, 1, convex_gear(), "-z"),
        Design(8, 1, ring(80.0, 88.0, 62.0, 65.0), "-z"),
        Design(9, 1, carrier_1(), "-z"),
        Design(10, 1, lead_pivot(), "-z"),
    ]
    # stage 1: per pin k, lower bearing (copy k), snap ring, upper bearing (copy 3 + k)
    d += [Design(11, k + 1, ring(10.0, 16.0, 77.0, 89.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(11, k + 4, ring(10.0, 16.0, 91.0, 103.0, c), "-z") for k, c in enumerate(pins)]
    d.sort(key=lambda x: (x.item, x.copy))
    d += [Design(12, k + 1, ring(10.0, 16.0, 89.0, 91.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(13, k + 1, planet(c, 77.0, 105.0, 16.0, 13.0, 2.0), "-z", {"teeth": 27, "module_mm": 3.0})
          for k, c in enumerate(pins)]
    d += [Design(14, k + 1, ring(10.0, 18.0, 105.0, 107.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(15, 1, sun_1(), "-z", {"teeth": 18, "module_mm": 3.0}), Design(16, 1, carrier_2(), "-z")]
    d += [Design(17, k + 1, pivot_2(c), "-z") for k, c in enumerate(pins)]
    d += [Design(18, 1, ring(12.0, 20.0, 119.0, 121.0), "-z")]
    d += [Design(19, k + 1, ring(8.0, 14.0, 121.0, 123.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(19, k + 4, ring(8.0, 14.0, 135.0, 137.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(20, k + 1, ring(8.0, 16.0, 123.0, 133.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(21, k + 1, ring(8.0, 14.0, 133.0, 135.0, c), "-z") for k, c in enumerate(pins)]
    d += [Design(22, k + 1, planet(c, 119.0, 139.0, 16.0, 12.0, 2.0), "-z", {"teeth": 27, "module_mm": 3.0})
          for k, c in enumerate(pins)]
    d += [
        Design(23, 1, sun_2(), "-z", {"teeth": 18, "module_mm": 3.0}),
        Design(24, 1, ring(12.0, 25.0, 141.0, 156.0), "-z", {"designation": "6201 envelope 24x50x15"}),
        Design(25, 1, ring(130.0, 136.0, 142.0, 145.0), "-z"),
        Design(26, 1, rear_cover(), "-z"),
    ]
    d += [Design(27, k + 1, screw(c), "-z") for k, c in enumerate(screw_centres())]
    d += [
        Design(28, 1, ring(8.0, 12.0, 163.0, 165.0, DRAIN_XY), "-z"),
        Design(29, 1, disc(6.0, 147.0, 152.0, DRAIN_XY), "-z"),
        Design(30, 1, drain_valve(), "-z"),
        Design(31, 1, ring(12.0, 18.0, 162.0, 165.0), "-z"),
        Design(32, 1, eye_bolt(), "-z"),
        Design(33, 1, breather(), "-y"),
        Design(34, 1, oil_gauge(), "+y"),
    ]
    d.sort(key=lambda x: (x.item, x.copy))
    return d


# ---------------------------------------------------------------- sidecar data
def part_names(designs: list[Design], item: int, copies=None) -> list[str]:
    return [x.name for x in designs if x.item == item and (copies is None or x.copy in copies)]


def elements(designs: list[Design]) -> list[dict]:
    """Table 2's elements with the parts each places (plus the implied one for item 17)."""
    out = []
    for el, text, t, item, copies, relation, hosts in TABLE2:
        out.append({"element": el, "description": text, "time_s": t, "item": item,
                    "parts": part_names(designs, item, copies), "relation": relation, "hosts": list(hosts)})
        if el == 18:
            text17, t17, hosts17 = IMPLIED_17
            out.append({"element": 0, "description": text17, "time_s": t17, "item": 17,
                        "parts": part_names(designs, 17), "relation": "in", "hosts": list(hosts17)})
    return out


def paper_sequence(designs: list[Design]) -> list[str]:
    """Part names in Table 2's element order (the implied 17 after element 18)."""
    return [nm for e in elements(designs) for nm in e["parts"]]


def subassembly_of(item: int) -> str:
    return next(s for s, members in SUBASSEMBLIES.items() if item in members)


def assembly(designs: list[Design] | None = None):
    """The gearbox as an :class:`asmplan.geometry.Assembly` (metres, +z up)."""
    from asmplan.geometry import Assembly, Part

    designs = build() if designs is None else designs
    el = elements(designs)
    by_part = {nm: e for e in el for nm in e["parts"]}
    parts = []
    for d in designs:
        mesh = d.solid.to_mesh64()
        v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3] * MM
        f = np.asarray(mesh.tri_verts, dtype=np.int64)
        e = by_part[d.name]
        material = MATERIAL[d.item]
        attrs = {
            "item": d.item,
            "copy": d.copy,
            "table1_name": TABLE1[d.item][1].replace("_", " "),
            "subassembly": subassembly_of(d.item),
            "element": e["element"],
            "work": e["description"],
            "task_time_s": round(e["time_s"] / len(e["parts"]), 4),
            "insertion": d.insertion,
        }
        attrs.update(d.extra)
        if d.item == 27:
            attrs["fastener"] = {"type": "screw", "specification": "M10", "head_type": "hex_socket",
                                 "head_size_1": 16.0}
            attrs["modelled_oversize_mm"] = round(2 * (SCREW_SHANK - SCREW_HOLE), 3)
        if d.item == 1:
            attrs["work_elements"] = [
                {"element": x["element"], "description": x["description"], "time_s": x["time_s"],
                 "parts": x["parts"]} for x in el
            ]
        parts.append(Part(
            name=d.name, vertices=np.ascontiguousarray(v), faces=np.ascontiguousarray(f),
            kind="fastener" if d.item == 27 else "functional", material=material,
            mass_kg=round(d.solid.volume() * MM**3 * DENSITY_KG_M3[material], 5), attributes=attrs,
            source="samples/make_gearbox.py",
        ))
    return Assembly(parts=parts, name="gearbox", base_part="01_main_housing",
                    metadata={"units": "m", "up": "+z", "generator": "samples/make_gearbox.py"})


def sidecar_text(asm) -> str:
    lines = [
        "# Sidecar for seed 003's planetary gearbox, written by samples/make_gearbox.py (do not edit).",
        "# item/copy: Table 1 item and copy; element/work/task_time_s: the Table 2 element that places",
        "# the part and its time split evenly over the copies it places; subassembly: section III's",
        "# P01, P02, P09, P16, P26 (the screws 27 join P26 to P01 and are listed with P26).",
        "# The full element list is work_elements on the base part 01_main_housing.",
        "[assembly]",
        'name = "gearbox"',
        'base_part = "01_main_housing"',
        "",
    ]
    for p in asm.parts:
        lines.append(f'[parts."{p.name}"]')
        lines.append(f"kind = {toml_value(p.kind)}")
        lines.append(f"material = {toml_value(p.material)}")
        lines.append(f"mass_kg = {toml_value(p.mass_kg)}")
        for k, v in p.attributes.items():
            if k == "work_elements":
                lines.append("work_elements = [")
                lines.extend(f"  {toml_value(x)}," for x in v)
                lines.append("]")
            else:
                lines.append(f"{k} = {toml_value(v)}")
        lines.append("")
    return "\n".join(lines)


def write(out_dir: Path) -> list[Path]:
    """Write gearbox.usda, gearbox.glb and assembly.toml into ``out_dir``; return the paths."""
    asm = assembly()
    return write_sample(asm, out_dir, "gearbox", sidecar_text(asm))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", type=Path, default=Path(__file__).resolve().parent / "gearbox")
    args = ap.parse_args(argv)
    for p in write(args.out):
        sys.stdout.write(f"wrote {p} ({p.stat().st_size / 1024:.0f} KiB)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
