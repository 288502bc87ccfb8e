"""What ``asmplan tools`` accepts: a model file, an attributes-only parts file, or a CAD export."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry.assembly import Assembly
from ..model import Model
from .partsfile import load_parts_file, merge_attributes


@dataclass
class ToolingInput:
    """A model to select tools for, and the part meshes when they are known.

    meshes : part name -> (vertices (n, 3) metres, faces (m, 3) int)
    """

    model: Model | Assembly
    meshes: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def read_input(path: str | Path, *, extract: bool = False, attributes: str | Path | None = None) -> ToolingInput:
    """``*.json`` -> :class:`Model`; ``*.toml`` -> attributes-only model (seed 000 facts);
    anything else -> :class:`Assembly` through :func:`asmplan.geometry.load_assembly` (and,
    with ``extract``, the extraction stage, so contacts and tool access feed the rules).
    ``attributes``: a parts file whose attributes are merged into the parts by name."""
    given = _read(Path(path), extract)
    if attributes is not None:
        model = given.model
        if isinstance(model, Assembly):
            from .selection import model_from_assembly

            model, meshes = model_from_assembly(model)
            given = ToolingInput(model, {**meshes, **given.meshes})
        given.model = merge_attributes(model, load_parts_file(attributes))
    return given


def _read(path: Path, extract: bool) -> ToolingInput:
    if not path.exists():
        raise InputError(path, "file not found")
    if path.suffix.lower() == ".json":
        return ToolingInput(Model.load(path))
    if path.suffix.lower() == ".toml":
        return ToolingInput(load_parts_file(path))
    try:
        from ..geometry import load_assembly
    except ImportError:
        raise InputError(path, "reading CAD files needs asmplan.geometry.load_assembly, "
                               "which this build lacks; give a model.json or parts.toml") from None
    assembly = load_assembly(path)
    if not extract:
        return ToolingInput(assembly)
    from ..extraction import extract as run_extraction

    meshes = {p.name: (p.vertices, p.faces) for p in assembly.parts}
    return ToolingInput(run_extraction(assembly), meshes)
