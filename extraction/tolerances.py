"""Every extraction tolerance in one frozen dataclass, resolved once per assembly.

Lengths scale with the assembly (its bounding-box diagonal) unless given
absolutely; the CLI takes millimetres and converts here, once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class Tolerances:
    """Extraction tolerances.

    contact_m : surfaces closer than this are in contact; None -> contact_rel * scale
    contact_rel : contact tolerance relative to the assembly diagonal
    parallel_cos : a contact face whose normal n has |n . d| below this is parallel
        to d (sliding: does not block motion along d)
    overlap_ignore_fraction : lenient overlap policy: pairs whose overlap exceeds this
        fraction of the smaller part's volume do not block each other (reported)
    overlap_min_m3 : overlaps below this volume are tessellation noise (AS1 bolts:
        0.1-0.4 mm^3), judged on the non-overlapping material without comment
    hole_fill_max_edges : boundary loops up to this many edges are filled on repair
    """

    contact_m: float | None = None
    contact_rel: float = 2e-4
    parallel_cos: float = 0.05
    overlap_ignore_fraction: float = 0.10
    overlap_min_m3: float = 1e-9
    hole_fill_max_edges: int = 64
    # contact patches, support and stability (extraction-B)
    contact_opposed_cos: float = 0.97  # two surface samples touch when n_i . n_j <= -this (14 deg)
    contact_samples: int = 2000  # surface samples per side of a touching pair, about
    contact_cluster_cos: float = 0.996  # contact normals closer than ~5 deg are one normal
    support_cos: float = 0.05  # a contact supports against gravity when n . (-z) > this
    friction_mu: float = 1.0  # stability grade 1: at rest only thanks to friction of this coefficient

    # blocking (extraction-A)
    open_part_fallback: str = "shell"  # open part that repair cannot close: "shell" or "convex_hull"
    merge_rel: float = 1e-5  # repair: vertices closer than this x part diagonal are one (seams)
    ray_erosion_rel: float = 0.5  # ray bundle offset, x contact tolerance: wider slivers count
    ray_samples_per_pair: int = 256  # grid rays over a pair's projected overlap (plus face centroids)
    ray_centroids_per_part: int = 512  # face-centroid rays per part and pair, at most
    direction_dedup_deg: float = 5.0  # suggested directions closer than this are one

    def contact(self, scale_m: float) -> float:
        """The contact tolerance in metres for an assembly of diagonal ``scale_m``."""
        if self.contact_m is not None:
            return float(self.contact_m)
        return float(self.contact_rel * max(scale_m, 1e-9))

    def with_contact_mm(self, mm: float | None) -> Tolerances:
        return self if mm is None else replace(self, contact_m=mm * 1e-3)
