"""Tolerances of the geometry stage, in one frozen dataclass (never bare literals in loops)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GeometryTolerances:
    """Length, area and volume thresholds used by the readers and validation.

    merge_m : vertices closer than this (metres, grid quantisation) are one vertex;
        CAD exports duplicate vertices along UV and normal seams.
    degenerate_area_rel : a face whose area is below this times the square of
        its part's bounding-box diagonal counts as zero-area.
    zero_volume_rel : a part whose |volume| is below this times its
        bounding-box diagonal cubed is reported as zero-volume.
    overlap_volume_rel : an interpenetration is reported when the overlap volume
        exceeds this times the smaller part's volume...
    overlap_volume_abs_m3 : ...and this absolute floor (tessellation noise of
        coincident faces is far below it).
    step_linear_deflection / step_angular_deflection_rad : OpenCASCADE's
        tessellation of STEP surfaces (chord deviation in the file's length unit,
        and angle); finer values shrink the tessellation overlaps of screws in
        holes at the cost of triangles.
    """

    merge_m: float = 1e-9
    degenerate_area_rel: float = 1e-14
    zero_volume_rel: float = 1e-9
    overlap_volume_rel: float = 1e-6
    overlap_volume_abs_m3: float = 1e-15
    step_linear_deflection: float = 0.01
    step_angular_deflection_rad: float = 0.5


DEFAULT_TOLERANCES = GeometryTolerances()
