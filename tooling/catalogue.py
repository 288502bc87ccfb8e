"""The shop-floor catalogue: which assembly tools and grippers the shop has (seed 000 Fig. 2-3).

A user-editable TOML file of ``[[tool]]`` and ``[[gripper]]`` tables. Tool
fields are the slots of seed 000's ``tool_available`` template (Fig. 2);
gripper fields are the gripper data of section 2.1. Units: sizes and openings
in mm, torques in N*m, loads and forces in N, payload in kg. The default
catalogue ships as ``asmplan/tooling/data/catalogue.toml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .tomlfile import Schema, read_toml

ASSEMBLY_TYPES = ("manual", "robotic")
ACTUATION_TYPES = ("manual", "automatic")
NUM = (int, float)

# The seed spells it "philips"; one family name is used for tool-change counting.
TYPE_ALIASES = {"philips_screw_driver": "phillips_screw_driver"}


def symbol(value: Any) -> Any:
    """CLIPS-like symbol: lower case, spaces and hyphens as underscores (``"Hex socket"`` ->
    ``hex_socket``); booleans become ``yes``/``no``; other values unchanged."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, str):
        return "_".join(value.strip().lower().replace("-", " ").split())
    return value


@dataclass(frozen=True)
class Tool:
    """One ``tool_available`` fact (seed 000 Fig. 2); ``max_torque == 0`` means not rated.

    size_1, size_2 : mm (blade width/thickness, Phillips point size, key or jaw size), or None
    min_torque, max_torque : N*m
    max_load, cont_load : N
    """

    number: int
    name: str
    type: str
    assembly_type: str = "manual"
    actuation_type: str = "manual"
    size_1: float | None = None
    size_2: float | None = None
    min_torque: float = 0.0
    max_torque: float = 0.0
    max_load: float = 0.0
    cont_load: float = 0.0
    note: str = ""

    kind = "tool"

    @property
    def family(self) -> str:
        return self.type

    def fields(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in TOOL_FIELDS}

    def describe(self) -> str:
        sizes = "/".join(f"{s:g}" for s in (self.size_1, self.size_2) if s is not None)
        torque = f", {self.min_torque:g}-{self.max_torque:g} N*m" if self.max_torque else ""
        return f"{self.name} (#{self.number}, {self.assembly_type}/{self.actuation_type}" + (
            f", size {sizes}" if sizes else "") + f"{torque})"


@dataclass(frozen=True)
class Gripper:
    """One gripper of the shop (seed 000 section 2.1).

    shape_handling : enveloping shapes it can hold (cylindrical, prismatic, flat, ...)
    max_opening, min_opening : mm between the fingers
    gripping_force : N each finger presses on the part
    max_payload : kg (0 = not rated)
    """

    name: str
    type: str
    shape_handling: tuple[str, ...]
    max_opening: float
    gripping_force: float
    number: int = 0
    actuation: str = ""
    adaptability: str = ""
    fingers: int = 2
    tip_type: str = ""
    min_opening: float = 0.0
    max_payload: float = 0.0
    assembly_type: str = "robotic"
    note: str = ""

    kind = "gripper"

    @property
    def family(self) -> str:
        return self.type

    def fields(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in GRIPPER_FIELDS}

    def describe(self) -> str:
        return (
            f"{self.name} ({self.fingers}-finger {self.adaptability}, opening {self.min_opening:g}-"
            f"{self.max_opening:g} mm, {self.gripping_force:g} N/finger)"
        )


TOOL_SPEC: dict[str, tuple[Any, bool]] = {
    "number": (int, True), "name": (str, True), "type": (str, True),
    "assembly_type": (str, True), "actuation_type": (str, True),
    "size_1": (NUM, False), "size_2": (NUM, False),
    "min_torque": (NUM, False), "max_torque": (NUM, False),
    "max_load": (NUM, False), "cont_load": (NUM, False), "note": (str, False),
}
GRIPPER_SPEC: dict[str, tuple[Any, bool]] = {
    "name": (str, True), "type": (str, False), "number": (int, False),
    "shape_handling": (list, True), "max_opening": (NUM, True), "min_opening": (NUM, False),
    "gripping_force": (NUM, True), "actuation": (str, False), "adaptability": (str, False),
    "fingers": (int, False), "tip_type": (str, False), "max_payload": (NUM, False),
    "assembly_type": (str, False), "note": (str, False),
}
TOOL_FIELDS = tuple(k for k in TOOL_SPEC if k != "note")
GRIPPER_FIELDS = tuple(k for k in GRIPPER_SPEC if k != "note")


@dataclass
class Catalogue:
    """The tools and grippers of one shop floor."""

    tools: list[Tool] = field(default_factory=list)
    grippers: list[Gripper] = field(default_factory=list)
    path: Path | None = None
    name: str = ""

    def tools_of_type(self, tool_type: str) -> list[Tool]:
        return [t for t in self.tools if t.type == tool_type]

    def to_dict(self) -> dict[str, Any]:
        return {
            "path": None if self.path is None else str(self.path),
            "tools": [t.fields() for t in self.tools],
            "grippers": [{**g.fields(), "shape_handling": list(g.shape_handling)} for g in self.grippers],
        }


def default_catalogue_path() -> Path:
    return Path(str(resources.files("asmplan.tooling") / "data" / "catalogue.toml"))


def load_catalogue(path: str | Path | None = None) -> Catalogue:
    """Read a catalogue file (the shipped default when ``path`` is None).

    Raises :class:`asmplan.errors.CatalogueError` naming the file and line for
    invalid TOML, a missing or misspelt field, a wrong type, an unknown
    assembly/actuation type, or a duplicate tool number or name.
    """
    path = default_catalogue_path() if path is None else Path(path)
    data, text = read_toml(path)
    s = Schema(path, text)
    unknown = set(data) - {"catalogue", "tool", "gripper"}
    if unknown:
        key = sorted(unknown)[0]
        s.fail(f"unknown top-level entry {key!r} (expected [catalogue], [[tool]], [[gripper]])", key, None, key)
    for key in ("tool", "gripper"):
        if key in data and not isinstance(data[key], list):
            s.fail(f"{key!r} must be written as [[{key}]] tables", key, None, key)
    meta = data.get("catalogue", {})
    tools: list[Tool] = []
    for k, e in enumerate(data.get("tool", [])):
        s.fields(e, "tool", k, TOOL_SPEC)
        for key, allowed in (("assembly_type", ASSEMBLY_TYPES), ("actuation_type", ACTUATION_TYPES)):
            if symbol(e[key]) not in allowed:
                s.fail(f"[[tool]] #{k + 1} ({e['name']}): {key} must be one of {', '.join(allowed)}, got {e[key]!r}", "tool", k, key)
        for key in ("size_1", "size_2", "min_torque", "max_torque", "max_load", "cont_load"):
            if key in e and e[key] < 0:
                s.fail(f"[[tool]] #{k + 1} ({e['name']}): {key} must not be negative", "tool", k, key)
        if e.get("max_torque", 0) and e.get("min_torque", 0) > e["max_torque"]:
            s.fail(f"[[tool]] #{k + 1} ({e['name']}): min_torque is above max_torque", "tool", k, "min_torque")
        ttype = symbol(e["type"])
        tools.append(Tool(
            number=e["number"], name=e["name"], type=TYPE_ALIASES.get(ttype, ttype),
            assembly_type=symbol(e["assembly_type"]), actuation_type=symbol(e["actuation_type"]),
            size_1=_f(e.get("size_1")), size_2=_f(e.get("size_2")),
            min_torque=float(e.get("min_torque", 0)), max_torque=float(e.get("max_torque", 0)),
            max_load=float(e.get("max_load", 0)), cont_load=float(e.get("cont_load", 0)),
            note=e.get("note", ""),
        ))
    grippers: list[Gripper] = []
    for k, e in enumerate(data.get("gripper", [])):
        s.fields(e, "gripper", k, GRIPPER_SPEC)
        shapes = e["shape_handling"]
        if not shapes or not all(isinstance(x, str) for x in shapes):
            s.fail(f"[[gripper]] #{k + 1} ({e['name']}): shape_handling must be a non-empty list of shape names", "gripper", k, "shape_handling")
        for key in ("max_opening", "gripping_force"):
            if e[key] <= 0:
                s.fail(f"[[gripper]] #{k + 1} ({e['name']}): {key} must be positive", "gripper", k, key)
        if e.get("fingers", 2) < 1:
            s.fail(f"[[gripper]] #{k + 1} ({e['name']}): fingers must be at least 1", "gripper", k, "fingers")
        if e.get("min_opening", 0) > e["max_opening"]:
            s.fail(f"[[gripper]] #{k + 1} ({e['name']}): min_opening is above max_opening", "gripper", k, "min_opening")
        grippers.append(Gripper(
            name=e["name"], type=symbol(e.get("type", e["name"])), shape_handling=tuple(symbol(x) for x in shapes),
            max_opening=float(e["max_opening"]), gripping_force=float(e["gripping_force"]),
            number=e.get("number", 0), actuation=symbol(e.get("actuation", "")),
            adaptability=symbol(e.get("adaptability", "")), fingers=e.get("fingers", 2),
            tip_type=symbol(e.get("tip_type", "")), min_opening=float(e.get("min_opening", 0)),
            max_payload=float(e.get("max_payload", 0)), assembly_type=symbol(e.get("assembly_type", "robotic")),
            note=e.get("note", ""),
        ))
    _unique(s, [("tool", k, t.name, t.number) for k, t in enumerate(tools)]
            + [("gripper", k, g.name, g.number or None) for k, g in enumerate(grippers)])
    return Catalogue(tools, grippers, path, str(meta.get("name", "")) if isinstance(meta, dict) else "")


def _f(x: Any) -> float | None:
    return None if x is None else float(x)


def _unique(s: Schema, entries: list[tuple[str, int, str, int | None]]) -> None:
    names: dict[str, str] = {}
    numbers: dict[int, str] = {}
    for table, k, name, number in entries:
        if name in names:
            s.fail(f"[[{table}]] #{k + 1}: name {name!r} is used twice (also {names[name]})", table, k, "name")
        names[name] = f"[[{table}]] #{k + 1}"
        if number is not None:
            if number in numbers:
                s.fail(f"[[{table}]] #{k + 1} ({name}): number {number} is used twice (also {numbers[number]})", table, k, "number")
            numbers[number] = name
