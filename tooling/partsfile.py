"""An attributes-only assembly: a ``parts.toml`` with no geometry (seed 000's typed-in facts).

Same layout as the geometry sidecar (``[assembly]`` and one ``[parts.<name>]``
table per part, optional ``fastener``/``accessibility`` sub-tables), read into
a :class:`~asmplan.model.Model` with parts and attributes only, in file order.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import InputError
from ..model import Model, PartInfo
from .tomlfile import locate, read_toml

ASSEMBLY_KEYS = ("name", "base_part", "assembly_method", "source", "note", "units", "up", "meters_per_unit")


def load_parts_file(path: str | Path) -> Model:
    """Read ``path`` into an attributes-only model; :class:`InputError` naming file and line."""
    path = Path(path)
    data, text = read_toml(path)

    def fail(problem: str, table: str | None = None, key: str | None = None) -> None:
        line = locate(text, table, None, key)
        raise InputError(f"{path}:{line}" if line else path, problem)

    parts_t = data.get("parts")
    if not isinstance(parts_t, dict) or not parts_t:
        fail("no [parts.<name>] tables: not a parts file")
    meta = data.get("assembly", {})
    if not isinstance(meta, dict):
        fail("[assembly] must be a table", "assembly")
    for key in meta:
        if key not in ASSEMBLY_KEYS:
            fail(f"[assembly]: unknown field {key!r} (known: {', '.join(ASSEMBLY_KEYS)})", "assembly", key)
    parts = []
    for name, spec in parts_t.items():
        table = f"parts.{name}"
        if not isinstance(spec, dict):
            fail(f"parts.{name} must be a table", table)
        kind = spec.get("kind", "functional")
        if kind not in ("functional", "fastener"):
            fail(f"[{table}]: kind must be functional or fastener, got {kind!r}", table, "kind")
        for key in ("mass_kg", "volume_m3"):
            x = spec.get(key)
            if x is not None and (isinstance(x, bool) or not isinstance(x, (int, float)) or x <= 0):
                fail(f"[{table}]: {key} must be a positive number, got {x!r}", table, key)
        material = spec.get("material")
        if material is not None and not isinstance(material, str):
            fail(f"[{table}]: material must be a string", table, "material")
        attrs: dict[str, Any] = {k: v for k, v in spec.items() if k not in ("kind", "material", "mass_kg", "volume_m3")}
        parts.append(PartInfo(
            name=str(name), kind=kind, material=material,
            mass_kg=None if spec.get("mass_kg") is None else float(spec["mass_kg"]),
            volume_m3=None if spec.get("volume_m3") is None else float(spec["volume_m3"]),
            attributes=attrs,
        ))
    base = meta.get("base_part")
    if base is not None and base not in parts_t:
        fail(f"[assembly]: base_part {base!r} is not one of the parts", "assembly", "base_part")
    extra = {"assembly_method": meta["assembly_method"]} if "assembly_method" in meta else {}
    return Model(
        parts=parts, base_part=base, name=str(meta.get("name", path.stem)), source=str(path),
        provenance={"parts_file": str(path), **({"source": meta["source"]} if "source" in meta else {})},
        extra=extra,
    )


def merge_attributes(model: Model, facts: Model) -> Model:
    """A copy of ``model`` whose parts take kind, material, mass and attributes from the
    same-named parts of ``facts`` (a parts file) where it gives them."""
    import dataclasses

    by_name = {p.name: p for p in facts.parts}
    unknown = [n for n in by_name if n not in model.names]
    if unknown:
        raise InputError(facts.source, f"part(s) {', '.join(unknown)} are not in the model "
                                       f"(its parts: {', '.join(model.names)})")
    parts = []
    for p in model.parts:
        q = by_name.get(p.name)
        if q is None:
            parts.append(p)
            continue
        parts.append(dataclasses.replace(
            p, kind=q.kind, material=q.material or p.material,
            mass_kg=q.mass_kg if q.mass_kg is not None else p.mass_kg,
            volume_m3=p.volume_m3 if p.volume_m3 is not None else q.volume_m3,
            attributes={**p.attributes, **q.attributes},
        ))
    extra = {**model.extra, **facts.extra}
    return dataclasses.replace(model, parts=parts, extra=extra)
