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

    def contact(self, scale_m: float) -> float:
        """The contact tolerance in metres for an assembly of diagonal ``scale_m``."""
        if self.contact_m is not None:
            return float(self.contact_m)
        return float(self.contact_rel * max(scale_m, 1e-9))

    def with_contact_mm(self, mm: float | None) -> Tolerances:
        return self if mm is None else replace(self, contact_m=mm * 1e-3)
