"""The assembly model every stage reads: named parts, triangle meshes in one frame.

Frame and units are fixed (DESIGN.md): metres, right-handed, +z up, gravity -z.
Readers convert once; nothing downstream converts again.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

PartKind = Literal["functional", "fastener"]


@dataclass
class Finding:
    """A validation result reported on load (never fatal by itself).

    ``code`` is a stable machine name (``not_watertight``, ``degenerate_faces``,
    ``zero_volume``, ``duplicate_name``, ``interpenetration``, ``nonfinite``...);
    ``parts`` the part names it concerns; ``value`` a number when one applies
    (faces, m^3 of overlap, ...).
    """

    code: str
    message: str
    parts: tuple[str, ...] = ()
    value: float | None = None
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "code": self.code,
            "message": self.message,
            "parts": list(self.parts),
            "value": self.value,
            "details": self.details,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Finding:
        return cls(d["code"], d["message"], tuple(d.get("parts", ())), d.get("value"), dict(d.get("details", {})))


@dataclass
class Part:
    """One rigid part of an assembly.

    vertices : (n, 3) float64, metres, assembly frame
    faces    : (m, 3) int64, indices into ``vertices``, counter-clockwise seen from outside
    kind     : "functional" or "fastener"
    material : material name, or None when unknown
    mass_kg  : given mass, or None (tooling derives it from volume and density)
    attributes : free-form attributes from the sidecar or the file (fastener spec,
        head type, torque, moves_relative_to, ...); keys are snake_case strings
    source   : where the part came from (file path, and prim path or node name)
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    kind: PartKind = "functional"
    material: str | None = None
    mass_kg: float | None = None
    attributes: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int64).reshape(-1, 3)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: axis-aligned min and max corners, metres."""
        if len(self.vertices) == 0:
            return np.zeros((2, 3))
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def to_trimesh(self, process: bool = False):
        """A ``trimesh.Trimesh`` of this part (trimesh imported here, not at module load)."""
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=process)


@dataclass
class Assembly:
    """Named parts in one frame (metres, +z up), plus what the reader learned.

    base_part : name of the base part when the sidecar or file names one
    findings  : validation findings (see :class:`Finding`)
    metadata  : reader provenance (source format, original units and up axis, ...)
    """

    parts: list[Part]
    source: Path | None = None
    name: str = ""
    base_part: str | None = None
    findings: list[Finding] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parts]

    def index(self, name: str) -> int:
        """Position of the part called ``name``; KeyError naming it otherwise."""
        for i, p in enumerate(self.parts):
            if p.name == name:
                return i
        raise KeyError(f"no part named {name!r}; parts are: {', '.join(self.names)}")

    def part(self, name: str) -> Part:
        return self.parts[self.index(name)]

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: bounds of all parts, metres."""
        b = np.array([p.bounds for p in self.parts if len(p.vertices)])
        if len(b) == 0:
            return np.zeros((2, 3))
        return np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    @property
    def scale_m(self) -> float:
        """Diagonal of the assembly's bounding box, metres: the length tolerances scale with."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def source_path(self) -> Path:
        return self.source if self.source is not None else Path(self.name or "<assembly>")
