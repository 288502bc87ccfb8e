"""Export the visible solids of a FreeCAD document to STEP plus an asmplan sidecar.

Containers are flattened: App::Part, groups, App::Link (to a solid, to a
container, link arrays) and so Assembly4 models (App::Part of links) and A2plus
assemblies (plain Part features) become one placed solid each, in the
document's global frame. Each solid is written as its own STEP product named
after its FreeCAD label, so that ``asmplan``'s STEP reader (products become
part names) gives the parts back under the same names.

Custom properties named ``asmplan_<key>`` on a part's object go to the part's
table in the sidecar (see docs/sidecar.md): ``asmplan_kind``,
``asmplan_material``, ``asmplan_mass_kg``, ``asmplan_moves_relative_to``
(a string list), ``asmplan_fastener_<field>`` (gathered into the ``fastener``
table), any other key as given; ``asmplan_base_part = True`` names the base part.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import PluginError

PREFIX = "asmplan_"
# Properties the plug-in itself writes back (results.py): never exported as part facts.
RESULT_PROPERTIES = {"asmplan_step", "asmplan_direction", "asmplan_tool"}
_SAFE_STEM = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass
class ExportedPart:
    """One placed solid: its part name, the document object that owns it, and its facts."""

    name: str
    owner: str  # Name (not Label) of the object in the active document that carries the results
    path: str  # "Top.Child.Leaf." subname path from a top-level object (for messages)
    shape: Any  # Part.Shape in global coordinates (mm)
    facts: dict[str, Any] = field(default_factory=dict)
    base: bool = False


@dataclass
class Export:
    """What `export_document` wrote: the STEP file, its sidecar, and the parts in file order."""

    step: Path
    sidecar: Path
    parts: list[ExportedPart]
    skipped: list[str] = field(default_factory=list)  # visible objects without solids, for the log


def collect_solids(doc: Any) -> tuple[list[ExportedPart], list[str]]:
    """The visible solids of `doc`, flattened to global placement, with unique part names."""
    parts: list[ExportedPart] = []
    skipped: list[str] = []
    for top in doc.Objects:
        if _has_parent(top) or not getattr(top, "Visibility", False):
            continue
        _walk(top, "", top, [top], parts, skipped)
    seen: dict[str, int] = {}
    for p in parts:  # labels are unique per document, but not across link instances
        k = seen[p.name] = seen.get(p.name, 0) + 1
        if k > 1:
            p.name = f"{p.name}_{k}"
            while p.name in seen:
                p.name += "_"
            seen[p.name] = 1
    return parts, skipped


def export_document(doc: Any, folder: str | Path, name: str | None = None) -> Export:
    """Write `<folder>/<name>.step` and `<name>.assembly.toml` from the visible solids of `doc`.

    Raises PluginError (document untouched) when there is nothing to export.
    """
    import FreeCAD
    import Import

    parts, skipped = collect_solids(doc)
    if not parts:
        raise PluginError(f"document '{doc.Label}' has no visible solids to plan")
    stem = _SAFE_STEM.sub("_", name or doc.Name) or "assembly"
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    step, sidecar = folder / f"{stem}.step", folder / f"{stem}.assembly.toml"
    # A scratch document holds one plain feature per solid, so that each becomes
    # its own STEP product named by its label, with the placement baked in.
    active = FreeCAD.ActiveDocument
    scratch = FreeCAD.newDocument("asmplan_export", hidden=True)
    try:
        objs = []
        for p in parts:
            f = scratch.addObject("Part::Feature", "Solid")
            f.Shape = p.shape
            f.Label = p.name
            objs.append(f)
        labels = [o.Label for o in objs]
        if labels != [p.name for p in parts]:  # FreeCAD renamed one: names would not round-trip
            raise PluginError(f"cannot keep part names in the STEP export: {labels}")
        Import.export(objs, str(step))
    finally:
        FreeCAD.closeDocument(scratch.Name)
        if active is not None:
            FreeCAD.setActiveDocument(active.Name)
    if not step.is_file() or step.stat().st_size == 0:
        raise PluginError(f"{step}: FreeCAD wrote no STEP file")
    sidecar.write_text(sidecar_text(doc.Label, parts), encoding="utf-8")
    return Export(step=step, sidecar=sidecar, parts=parts, skipped=skipped)


def sidecar_text(assembly_name: str, parts: list[ExportedPart]) -> str:
    """The sidecar TOML: +z up (FreeCAD's frame; STEP carries its own units), base part, facts."""
    lines = ["# Written by the asmplan FreeCAD plug-in from asmplan_* properties.", "[assembly]",
             f"name = {_toml(assembly_name)}", 'up = "+z"']
    base = [p.name for p in parts if p.base]
    if len(base) > 1:
        raise PluginError(f"more than one part has asmplan_base_part set: {', '.join(base)}")
    if base:
        lines.append(f"base_part = {_toml(base[0])}")
    for p in parts:
        if not p.facts:
            continue
        lines += ["", f"[parts.{_toml(p.name)}]"]
        fastener = {}
        for key, value in p.facts.items():
            if key.startswith("fastener_"):
                fastener[key[len("fastener_"):]] = value
            else:
                lines.append(f"{_key(key)} = {_toml(value)}")
        if fastener:
            lines.append("fastener = { " + ", ".join(f"{_key(k)} = {_toml(v)}" for k, v in fastener.items()) + " }")
    return "\n".join(lines) + "\n"


def part_facts(obj: Any) -> tuple[dict[str, Any], bool]:
    """The `asmplan_*` custom properties of `obj` (sidecar keys without the prefix), and the base flag."""
    facts: dict[str, Any] = {}
    base = False
    for prop in obj.PropertiesList:
        if not prop.startswith(PREFIX) or prop in RESULT_PROPERTIES:
            continue
        value = _plain(getattr(obj, prop))
        key = prop[len(PREFIX):]
        if key == "base_part":
            base = bool(value)
        elif value is not None and value != "" and not (key != "moves_relative_to" and value == []):
            facts[key] = value
    return facts, base


def _walk(top: Any, sub: str, obj: Any, path: list[Any], out: list[ExportedPart], skipped: list[str]) -> None:
    import Part

    linked = obj.getLinkedObject(True)
    is_array = obj.TypeId == "App::Link" and getattr(obj, "ElementCount", 0) > 0
    if is_array or (not linked.isDerivedFrom("Part::Feature") and obj.getSubObjects()):
        for child_sub in obj.getSubObjects():
            child = obj.getSubObject(child_sub, 1)  # retType 1: the object (0 would give its shape)
            if isinstance(child, tuple):
                child = child[0]
            if child is None or not _element_visible(obj, child_sub, child):
                continue
            _walk(top, sub + child_sub, child, [*path, child], out, skipped)
        return
    if not linked.isDerivedFrom("Part::Feature"):
        return  # datums, sketches' origins, annotations: nothing to assemble
    shape = Part.getShape(top, sub) if sub else Part.getShape(top)
    if shape.isNull() or not shape.Solids:
        skipped.append(obj.Label)
        return
    if len(shape.Solids) == 1:
        shape = shape.Solids[0]
    # The instance the user placed carries the result: the last link on the path
    # (the leaf may be shared by several instances or live in another document).
    links = [k for k, o in enumerate(path) if o.TypeId in ("App::Link", "App::LinkElement")]
    start = links[-1] if links else len(path) - 1
    owner = path[start]
    while owner.Document is not top.Document and start > 0:  # results go into the active document
        start -= 1
        owner = path[start]
    name = "_".join(o.Label for o in path[start:]) if links else obj.Label
    facts, base = part_facts(obj)
    if links:  # facts on the instance override the shared leaf's
        f2, b2 = part_facts(owner)
        facts.update(f2)
        base = base or b2
    out.append(ExportedPart(name=name, owner=owner.Name, path=f"{top.Name}.{sub}", shape=shape, facts=facts, base=base))


def _has_parent(obj: Any) -> bool:
    """In a container (App::Part, Body, group): reached from that container instead."""
    geo = obj.getParentGeoFeatureGroup() if hasattr(obj, "getParentGeoFeatureGroup") else None
    group = obj.getParentGroup() if hasattr(obj, "getParentGroup") else None
    return geo is not None or group is not None


def _element_visible(parent: Any, child_sub: str, child: Any) -> bool:
    vis = parent.isElementVisible(child_sub.rstrip("."))
    if vis >= 0:
        return bool(vis)
    return bool(getattr(child, "Visibility", True))


def _plain(value: Any) -> Any:
    """FreeCAD property values as TOML-able Python values (quantities in their unit's number)."""
    if hasattr(value, "Value") and hasattr(value, "Unit"):
        return float(value.Value)
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "Label") and hasattr(value, "Name"):  # a link property: the part's label
        return value.Label
    return value


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml(key)


def _toml(value: Any) -> str:
    """One TOML value. JSON strings are valid TOML basic strings."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise PluginError(f"non-finite value {value} in an asmplan_* property")
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(str(value), ensure_ascii=False)
