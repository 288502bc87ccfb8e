"""extraction: liaison, blocking, support/stability and tool-access matrices from an assembly's meshes.

``extract(assembly, options=None, progress=None) -> Model`` runs every stage
(see :mod:`asmplan.extraction.pipeline`). Names load lazily, so importing this
package does not pull in trimesh, fcl, open3d or manifold3d.
"""

from __future__ import annotations

import importlib
from typing import Any

# public name -> submodule that defines it
_LAZY = {
    "extract": "pipeline",
    "ExtractOptions": "pipeline",
    "Tolerances": "tolerances",
    "compute_contacts": "contact",
    "ContactResult": "contact",
    "ContactPatch": "contact",
    "compute_support": "support",
    "SupportResult": "support",
    "compute_tool_access": "toolaccess",
    "ToolAccessResult": "toolaccess",
    "ToolDefaults": "toolaccess",
    "prepare_parts": "prepare",
    "PreparedPart": "prepare",
    "compute_blocking": "blocking",
    "BlockingResult": "blocking",
    "suggest_directions": "directions",
}

__all__ = list(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
