"""geometry: read CAD exports into an :class:`Assembly` (metres, +z up) and validate it.

Heavy libraries (trimesh, pxr, manifold3d, cascadio) load only when a function
that needs them is first used.
"""

from __future__ import annotations

import importlib
from typing import Any

from .assembly import Assembly, Finding, Part

# public name -> submodule that defines it
_LAZY = {
    "load_assembly": "loader",
    "supported_suffixes": "loader",
    "split_part": "loader",
    "write_usd": "writers",
    "write_glb": "writers",
    "validate": "validation",
    "find_interpenetrations": "validation",
    "part_stats": "validation",
    "PartStats": "validation",
    "read_sidecar": "sidecar",
    "find_sidecar": "sidecar",
    "Sidecar": "sidecar",
    "GeometryTolerances": "tolerances",
}

__all__ = ["Assembly", "Finding", "Part", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
