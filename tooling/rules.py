"""The rules file: how parts are matched to catalogue tools and grippers, and fastening times.

Rules are data (``asmplan/tooling/data/rules.toml`` is the default; see
docs/tooling.md for the format). Five kinds of table:

- ``[[tool_rule]]``: when a fastener's attributes match ``when`` (and one of
  ``when_any``), tools of ``tool_type`` are candidates if every ``match``
  check holds (seed 000 Fig. 4: type and head type select the tool family,
  ``size_1 = head_size_1`` ...).
- ``[[tool_check]]``: checks every candidate tool must pass whatever rule
  proposed it (torque inside the tool's range, the assembly method).
- ``[[gripper_rule]]`` / ``[[gripper_check]]``: the same for functional parts
  and grippers (shape, size against opening, mass against gripping force).
- ``[[time_rule]]``: fastening time from the part's accessibility attributes
  (DFA handling/insertion style); the highest ``salience`` that fires wins.

Conditions (``when``) compare a part attribute with a value: a scalar means
equal, a list means any of, an inline table gives operators
(``{ gt = 5 }``, ``{ present = true }``). Checks (``match``) compare a part
attribute with a catalogue field: ``op`` is one of ``== != < <= > >= in
within grip_force``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .catalogue import TYPE_ALIASES, symbol
from .tomlfile import Schema, read_toml

CONDITION_OPS = ("eq", "ne", "lt", "le", "gt", "ge", "in", "not_in", "present")
CHECK_OPS = ("==", "!=", "<", "<=", ">", ">=", "in", "within", "grip_force")
NUM = (int, float)


@dataclass(frozen=True)
class Condition:
    """``attr op value`` on a part's attributes; ``value`` is a tuple for ``eq``/``in``."""

    attr: str
    op: str
    value: Any

    def text(self) -> str:
        if self.op in ("eq", "in"):
            v = self.value
            return f"{self.attr} = {v[0]}" if len(v) == 1 else f"{self.attr} in [{', '.join(map(str, v))}]"
        if self.op == "not_in":
            return f"{self.attr} not in [{', '.join(map(str, self.value))}]"
        if self.op == "present":
            return f"{self.attr} {'given' if self.value else 'not given'}"
        sym = {"ne": "!=", "lt": "<", "le": "<=", "gt": ">", "ge": ">="}[self.op]
        return f"{self.attr} {sym} {self.value}"


@dataclass(frozen=True)
class Check:
    """A part attribute against a catalogue field (``tool``) or a literal (``value``).

    op ``within`` takes ``tool = [low_field, high_field]``; ``grip_force`` takes the
    part's mass and the gripper's ``gripping_force`` and ``fingers``.
    unrated : "accept" when a catalogue value of 0 means "not rated" and passes
    if_missing : "pass" when a part that does not give ``part`` passes (noted as not checked)
    """

    name: str
    part: str
    op: str
    tool: str | tuple[str, str] | None = None
    value: Any = None
    tolerance: float | None = None
    unrated: str = "reject"
    if_missing: str = "fail"


@dataclass(frozen=True)
class SelectRule:
    """A ``[[tool_rule]]`` or ``[[gripper_rule]]``: which catalogue family, under which checks."""

    name: str
    kind: str  # "tool" or "gripper"
    families: tuple[str, ...]  # tool types / gripper types; empty: every gripper
    when: tuple[Condition, ...] = ()
    when_any: tuple[tuple[Condition, ...], ...] = ()
    match: tuple[Check, ...] = ()
    note: str = ""


@dataclass(frozen=True)
class TimeRule:
    """A ``[[time_rule]]``: a fastening (or handling) time when its conditions hold."""

    name: str
    time_s: float
    when: tuple[Condition, ...] = ()
    when_any: tuple[tuple[Condition, ...], ...] = ()
    salience: int = 0
    note: str = ""


@dataclass(frozen=True)
class Settings:
    """Defaults and constants of the rules file's ``[settings]`` and ``[grip]`` tables.

    tolerance : mm, for ``==`` on sizes
    friction, safety_factor : finger-part friction coefficient and grip safety factor
    acceleration_m_s2, gravity_m_s2 : the robot's acceleration on top of gravity
    """

    assembly_method: str = "manual"
    tolerance: float = 0.01
    default_material: str = "steel"
    friction: float = 0.3
    safety_factor: float = 2.0
    acceleration_m_s2: float = 4.9
    gravity_m_s2: float = 9.81


@dataclass
class Rules:
    """Every rule of one rules file."""

    settings: Settings = field(default_factory=Settings)
    densities: dict[str, float] = field(default_factory=dict)
    derive: dict[str, dict[str, Any]] = field(default_factory=dict)
    tool_checks: list[Check] = field(default_factory=list)
    gripper_checks: list[Check] = field(default_factory=list)
    tool_rules: list[SelectRule] = field(default_factory=list)
    gripper_rules: list[SelectRule] = field(default_factory=list)
    time_rules: list[TimeRule] = field(default_factory=list)
    path: Path | None = None

    def density(self, material: str | None) -> float | None:
        found = self.density_of(material)
        return None if found is None else found[1]

    def density_of(self, material: str | None) -> tuple[str, float] | None:
        """(table entry, kg/m^3) for ``material``: the entry itself, else the longest entry
        its name starts with (``steel_C45`` -> steel, ``aluminium_6061`` -> aluminium)."""
        if material is None:
            return None
        m = symbol(material)
        if m in self.densities:
            return m, self.densities[m]
        words = m.split("_")
        for k in range(len(words) - 1, 0, -1):
            key = "_".join(words[:k])
            if key in self.densities:
                return key, self.densities[key]
        return None


def default_rules_path() -> Path:
    return Path(str(resources.files("asmplan.tooling") / "data" / "rules.toml"))


TOP = ("settings", "grip", "densities", "derive", "tool_check", "gripper_check",
       "tool_rule", "gripper_rule", "time_rule")
SETTINGS_SPEC = {"assembly_method": (str, False), "tolerance": (NUM, False), "default_material": (str, False)}
GRIP_SPEC = {"friction": (NUM, False), "safety_factor": (NUM, False),
             "acceleration_m_s2": (NUM, False), "gravity_m_s2": (NUM, False)}
CHECK_SPEC = {"name": (str, False), "part": (str, True), "op": (str, True), "tool": ((str, list), False),
              "value": ((str, int, float, bool, list), False), "tolerance": (NUM, False),
              "unrated": (str, False), "if_missing": (str, False), "note": (str, False)}
RULE_SPEC = {"name": (str, True), "tool_type": ((str, list), False), "gripper_type": ((str, list), False),
             "when": (dict, False), "when_any": (list, False), "match": (list, False), "note": (str, False)}
TIME_SPEC = {"name": (str, True), "time_s": (NUM, True), "when": (dict, False), "when_any": (list, False),
             "salience": (int, False), "note": (str, False)}


def load_rules(path: str | Path | None = None) -> Rules:
    """Read a rules file (the shipped default when ``path`` is None).

    Raises :class:`asmplan.errors.CatalogueError` naming the file and the line
    of the offending table or key.
    """
    path = default_rules_path() if path is None else Path(path)
    data, text = read_toml(path)
    s = Schema(path, text)
    for key in data:
        if key not in TOP:
            s.fail(f"unknown top-level entry {key!r} (expected {', '.join(TOP)})", key, None, key)
    for key in ("tool_check", "gripper_check", "tool_rule", "gripper_rule", "time_rule"):
        if key in data and not isinstance(data[key], list):
            s.fail(f"{key!r} must be written as [[{key}]] tables", key, None, key)
    st = s.fields(data.get("settings", {}), "settings", None, SETTINGS_SPEC)
    gr = s.fields(data.get("grip", {}), "grip", None, GRIP_SPEC)
    for key, v in gr.items():
        if v <= 0 and key != "acceleration_m_s2" or v < 0:
            s.fail(f"[grip]: {key} must be positive", "grip", None, key)
    settings = Settings(
        assembly_method=symbol(st.get("assembly_method", "manual")),
        tolerance=float(st.get("tolerance", 0.01)),
        default_material=symbol(st.get("default_material", "steel")),
        friction=float(gr.get("friction", 0.3)),
        safety_factor=float(gr.get("safety_factor", 2.0)),
        acceleration_m_s2=float(gr.get("acceleration_m_s2", 4.9)),
        gravity_m_s2=float(gr.get("gravity_m_s2", 9.81)),
    )
    dens = data.get("densities", {})
    if not isinstance(dens, dict):
        s.fail("[densities] must be a table of material = kg/m^3", "densities")
    densities: dict[str, float] = {}
    for mat, rho in dens.items():
        if isinstance(rho, bool) or not isinstance(rho, NUM) or rho <= 0:
            s.fail(f"[densities]: {mat} must be a positive number (kg/m^3), got {rho!r}", "densities", None, mat)
        densities[symbol(mat)] = float(rho)
    if "densities" not in data and path != default_rules_path():
        densities = dict(load_rules(None).densities)  # a rules file without a table uses the shipped one
    if settings.default_material not in densities:
        s.fail(f"[settings]: default_material {settings.default_material!r} has no entry in [densities]",
               "settings", None, "default_material")
    derive = data.get("derive", {})
    if not isinstance(derive, dict) or not all(isinstance(v, dict) for v in derive.values()):
        s.fail("[derive] must hold tables of attribute = { fastener type = value }", "derive")
    derive = {attr: {symbol(k): symbol(v) for k, v in table.items()} for attr, table in derive.items()}

    rules = Rules(settings=settings, densities=densities, derive=derive, path=path)
    rules.tool_checks = [_check(s, e, "tool_check", k) for k, e in enumerate(data.get("tool_check", []))]
    rules.gripper_checks = [_check(s, e, "gripper_check", k) for k, e in enumerate(data.get("gripper_check", []))]
    rules.tool_rules = [_select(s, e, "tool_rule", k) for k, e in enumerate(data.get("tool_rule", []))]
    rules.gripper_rules = [_select(s, e, "gripper_rule", k) for k, e in enumerate(data.get("gripper_rule", []))]
    for k, e in enumerate(data.get("time_rule", [])):
        s.fields(e, "time_rule", k, TIME_SPEC)
        if e["time_s"] < 0:
            s.fail(f"[[time_rule]] #{k + 1} ({e['name']}): time_s must not be negative", "time_rule", k, "time_s")
        when, when_any = _conditions(s, e, "time_rule", k)
        rules.time_rules.append(TimeRule(e["name"], float(e["time_s"]), when, when_any,
                                         e.get("salience", 0), e.get("note", "")))
    names: dict[str, int] = {}
    for table in ("tool_rule", "gripper_rule", "time_rule"):
        for k, e in enumerate(data.get(table, [])):
            if e["name"] in names:
                s.fail(f"[[{table}]] #{k + 1}: rule name {e['name']!r} is used twice", table, k, "name")
            names[e["name"]] = k
    return rules


def _conditions(s: Schema, e: dict, table: str, k: int) -> tuple[tuple[Condition, ...], tuple[tuple[Condition, ...], ...]]:
    when = _when(s, e.get("when", {}), table, k, "when")
    any_ = e.get("when_any", [])
    if not all(isinstance(x, dict) for x in any_):
        s.fail(f"[[{table}]] #{k + 1}: when_any must be a list of inline tables", table, k, "when_any")
    return when, tuple(_when(s, x, table, k, "when_any") for x in any_)


def _when(s: Schema, table_value: dict, table: str, k: int, key: str) -> tuple[Condition, ...]:
    out: list[Condition] = []
    for attr, v in table_value.items():
        if isinstance(v, dict):
            for op, x in v.items():
                if op not in CONDITION_OPS:
                    s.fail(f"[[{table}]] #{k + 1}: {key}.{attr}: unknown operator {op!r} (use {', '.join(CONDITION_OPS)})", table, k, key)
                if op in ("lt", "le", "gt", "ge") and (isinstance(x, bool) or not isinstance(x, NUM)):
                    s.fail(f"[[{table}]] #{k + 1}: {key}.{attr}: {op} needs a number, got {x!r}", table, k, key)
                if op in ("in", "not_in", "eq"):
                    x = tuple(symbol(y) for y in (x if isinstance(x, list) else [x]))
                out.append(Condition(attr, op, x))
        elif isinstance(v, list):
            if not v or any(isinstance(y, (list, dict)) for y in v):
                s.fail(f"[[{table}]] #{k + 1}: {key}.{attr}: a list of values to match, got {v!r}", table, k, key)
            out.append(Condition(attr, "eq", tuple(symbol(y) for y in v)))
        else:
            out.append(Condition(attr, "eq", (symbol(v),)))
    return tuple(out)


def _check(s: Schema, e: Any, table: str, k: int, inside: str | None = None) -> Check:
    where = f"[[{table}]] #{k + 1}" + (f" {inside}" if inside else "")
    if not isinstance(e, dict):
        s.fail(f"{where}: a check must be an inline table {{ part = ..., op = ..., tool = ... }}", table, k, inside)
    for key in e:
        if key not in CHECK_SPEC:
            s.fail(f"{where}: unknown field {key!r} (known: {', '.join(CHECK_SPEC)})", table, k, inside or key)
    for key, (types, required) in CHECK_SPEC.items():
        if required and key not in e:
            s.fail(f"{where}: missing required field {key!r}", table, k, inside)
        if key in e and not isinstance(e[key], types):
            s.fail(f"{where}: field {key!r} has the wrong type ({e[key]!r})", table, k, inside or key)
    op = e["op"]
    if op not in CHECK_OPS:
        s.fail(f"{where}: unknown op {op!r} (use {' '.join(CHECK_OPS)})", table, k, inside or "op")
    tool = e.get("tool")
    if op == "within":
        if not (isinstance(tool, list) and len(tool) == 2 and all(isinstance(x, str) for x in tool)):
            s.fail(f"{where}: op 'within' needs tool = [low_field, high_field]", table, k, inside or "tool")
        tool = (tool[0], tool[1])
    elif isinstance(tool, list):
        s.fail(f"{where}: tool must name one catalogue field for op {op!r}", table, k, inside or "tool")
    if op != "within" and op != "grip_force" and tool is None and "value" not in e:
        s.fail(f"{where}: give tool = <catalogue field> or value = <literal>", table, k, inside)
    for key, allowed in (("unrated", ("accept", "reject")), ("if_missing", ("pass", "fail"))):
        if e.get(key, allowed[-1] if key == "unrated" else "fail") not in allowed:
            s.fail(f"{where}: {key} must be one of {', '.join(allowed)}", table, k, inside or key)
    name = e.get("name") or f"{e['part']} {op} {tool if tool is not None else e.get('value')}"
    value = e.get("value")
    return Check(name, e["part"], op, tool, symbol(value) if not isinstance(value, list) else tuple(symbol(v) for v in value),
                 e.get("tolerance"), e.get("unrated", "reject"), e.get("if_missing", "fail"))


def _select(s: Schema, e: Any, table: str, k: int) -> SelectRule:
    s.fields(e, table, k, RULE_SPEC)
    kind = "tool" if table == "tool_rule" else "gripper"
    fam_key = "tool_type" if kind == "tool" else "gripper_type"
    other = "gripper_type" if kind == "tool" else "tool_type"
    if other in e:
        s.fail(f"[[{table}]] #{k + 1} ({e['name']}): {other!r} belongs in a [[{other.split('_')[0]}_rule]]", table, k, other)
    fam = e.get(fam_key, [])
    fam = [fam] if isinstance(fam, str) else fam
    if kind == "tool" and not fam:
        s.fail(f"[[{table}]] #{k + 1} ({e['name']}): missing required field 'tool_type'", table, k)
    families = tuple(TYPE_ALIASES.get(symbol(f), symbol(f)) for f in fam)
    when, when_any = _conditions(s, e, table, k)
    match = tuple(_check(s, c, table, k, "match") for c in e.get("match", []))
    return SelectRule(e["name"], kind, families, when, when_any, match, e.get("note", ""))
