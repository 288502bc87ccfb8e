"""Hand-built configurations for the extraction-B tests (contacts, support, tool access).

Sizes in millimetres in the builders, meshes in metres. Every configuration
is a list of (name, trimesh mesh, kind, attributes).
"""

from __future__ import annotations

import numpy as np
import trimesh
from asmplan.geometry import Assembly, Part

MM = 1e-3


def box(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float) * MM, np.asarray(hi, float) * MM
    m = trimesh.creation.box(hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def zcyl(r, z0, z1, sections=32, xy=(0.0, 0.0)) -> trimesh.Trimesh:
    """Cylinder on the z axis (mm)."""
    m = trimesh.creation.cylinder(radius=r * MM, height=(z1 - z0) * MM, sections=sections)
    m.apply_translation((xy[0] * MM, xy[1] * MM, (z0 + z1) / 2 * MM))
    return m


def plate_with_hole(lo, hi, r) -> trimesh.Trimesh:
    """A box (mm) with a vertical through-hole of radius r on the z axis (same 32-gon as zcyl)."""
    z0, z1 = lo[2], hi[2]
    return box(lo, hi).difference(zcyl(r, z0 - 5, z1 + 5))


def block_on_plate():
    return [("plate", box((-50, -50, -10), (50, 50, 0)), "functional", {}),
            ("block", box((-20, -20, 0), (20, 20, 20)), "functional", {})]


def stack_of_three():
    return [("bottom", box((-30, -30, 0), (30, 30, 10)), "functional", {}),
            ("middle", box((-20, -20, 10), (20, 20, 20)), "functional", {}),
            ("top", box((-10, -10, 20), (10, 10, 30)), "functional", {})]


def wedge(angle_deg: float, length=100.0, width=60.0) -> trimesh.Trimesh:
    """A triangular prism: base on z = 0 from x = 0 to ``length``, top face rising at ``angle_deg``."""
    h = length * np.tan(np.radians(angle_deg))
    prof = [(0, 0), (length, 0), (length, h)]
    pts = np.array([(x, y, z) for x, z in prof for y in (-width / 2, width / 2)]) * MM
    return trimesh.convex.convex_hull(pts)


def on_slope(angle_deg: float):
    """A 20 x 20 x 10 mm block resting on the sloped face of a wedge, halfway up."""
    w = wedge(angle_deg)
    b = trimesh.creation.box(np.array([20.0, 20.0, 10.0]) * MM)
    b.apply_translation((0, 0, 5 * MM))  # bottom face on z = 0
    a = np.radians(angle_deg)
    rot = trimesh.transformations.rotation_matrix(-a, (0, 1, 0))
    b.apply_transform(rot)
    along = 50.0 / np.cos(a)  # the slope's midpoint, measured along the face
    b.apply_translation(np.array([np.cos(a), 0, np.sin(a)]) * along * MM)
    return [("wedge", w, "functional", {}), ("block", b, "functional", {})]


def pin_between_plates(d=0.5, x_offset=20.0):
    """A 0.5 mm pin lying along y between two 100 x 100 x 10 mm plates, off-centre in x.

    The 16-gon is turned so that flat facets face down and up.
    """
    sections = 16
    pin = trimesh.creation.cylinder(radius=d / 2 * MM, height=80 * MM, sections=sections)
    pin.apply_transform(trimesh.transformations.rotation_matrix(np.pi / sections, (0, 0, 1)))
    pin.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    half = d / 2 * np.cos(np.pi / sections)  # centre to flat facet
    pin.apply_translation((x_offset * MM, 0, half * MM))
    bottom = box((-50, -50, -10), (50, 50, 0))
    top = box((-50, -50, 2 * half), (50, 50, 2 * half + 10))
    return [("bottom", bottom, "functional", {}), ("pin", pin, "functional", {}), ("top", top, "functional", {})]


def bolted_joint(obstacles: bool = True, declared: bool = True):
    """M10-like bolt + washer through two plates, nut underneath; a cover over the
    head and a floor under the nut (both inside the tool volumes) and a post
    beside the head (outside them).

    z (mm): lower plate 0..10, upper plate 10..20, washer 20..22, head 22..29,
    shank -25..22, nut -8..0.
    """
    r = 5.0
    bolt = trimesh.boolean.union([zcyl(r, -25, 22.1), zcyl(8, 22, 29)])
    washer = trimesh.creation.annulus(r_min=r * MM, r_max=10 * MM, height=2 * MM, sections=32)
    washer.apply_translation((0, 0, 21 * MM))
    nut = trimesh.creation.cylinder(radius=9.5 * MM, height=8 * MM, sections=6).difference(zcyl(r, -20, 20))
    nut.apply_translation((0, 0, -4 * MM))
    fk = "fastener" if declared else "functional"
    parts = [
        ("plate_lower", plate_with_hole((-30, -30, 0), (30, 30, 10), r), "functional", {}),
        ("plate_upper", plate_with_hole((-30, -30, 10), (30, 30, 20), r), "functional", {}),
        ("washer", washer, fk, {"fastener": {"type": "washer"}} if declared else {}),
        ("bolt", bolt, fk, {"fastener": {"type": "bolt", "specification": "M10"}} if declared else {}),
        ("nut", nut, fk, {"fastener": {"type": "nut", "specification": "M10"}} if declared else {}),
    ]
    if obstacles:
        parts += [
            ("cover", box((-25, -25, 60), (25, 25, 65)), "functional", {}),
            ("floor", box((-25, -25, -90), (25, 25, -85)), "functional", {}),
            ("post", box((30, -5, 22), (40, 5, 40)), "functional", {}),
        ]
    return parts


def to_assembly(config, name="test") -> Assembly:
    parts = [
        Part(n, np.asarray(m.vertices), np.asarray(m.faces), kind=k, attributes=dict(a))
        for n, m, k, a in config
    ]
    return Assembly(parts=parts, name=name)


def meshes(config):
    return [m for _, m, _, _ in config]


def names(config):
    return [n for n, _, _, _ in config]


def matrix(names_, pairs, n=None, value=1, dtype=np.int8, symmetric=False):
    """An n x n matrix with ``value`` at the named (i, j) pairs."""
    n = n or len(names_)
    m = np.zeros((n, n), dtype=dtype)
    for a, b in pairs:
        i, j = names_.index(a), names_.index(b)
        m[i, j] = value
        if symmetric:
            m[j, i] = value
    return m
