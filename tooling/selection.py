"""Selecting every suitable tool for each fastener and gripper for each functional part.

Seed 000 section 2.1: the knowledge base matches each part's facts against the
shop's tools and grippers and keeps every one that fits (Table 2 lists three
grippers for one part); the planner chooses among them. Each choice carries
the rule that fired and the trace of why the other rules and tools failed; a
part nothing fits gets an explicit ``no_tool``/``no_gripper`` finding naming
the unmet conditions, never a silent gap.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry.assembly import Assembly, Finding
from ..model import Model, PartInfo, ToolChoice
from .attributes import PartFacts, ShapeTolerances, derive
from .catalogue import Catalogue, Gripper, Tool, load_catalogue
from .engine import applies, fire_time_rules, first_failure, fmt, summarise_failure
from .rules import Check, Rules, SelectRule, load_rules

FINDING_CODES = ("no_tool", "no_gripper", "no_fastening_time")


@dataclass
class PartSelection:
    """The knowledge base's answer for one part.

    choices : one :class:`ToolChoice` per suitable tool/gripper family (the name the
        planner counts tool changes by), in catalogue order
    entries : family -> the catalogue entries of that family that fit
    trace : every rule tried, fired or not, and why
    """

    part: str
    kind: str
    number: int | None
    choices: list[ToolChoice] = field(default_factory=list)
    entries: dict[str, list[str]] = field(default_factory=dict)
    facts: PartFacts | None = None
    trace: list[str] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.choices]

    @property
    def time_s(self) -> float | None:
        times = [c.time_s for c in self.choices if c.time_s is not None]
        return min(times) if times else None

    def to_dict(self) -> dict[str, Any]:
        f = self.facts
        return {
            "part": self.part, "kind": self.kind, "number": self.number,
            "choices": [{**c.to_dict(), "entries": self.entries.get(c.name, [])} for c in self.choices],
            "attributes": {} if f is None else _jsonable(f.values),
            "derived": {} if f is None else dict(f.derived),
            "trace": self.trace,
            "findings": [x.to_dict() for x in self.findings],
        }


@dataclass
class Selection:
    """Tools and grippers for every part of a model, with the findings of the selection."""

    parts: list[PartSelection]
    catalogue: Catalogue
    rules: Rules
    model: Model
    findings: list[Finding] = field(default_factory=list)

    @property
    def tools(self) -> dict[str, list[ToolChoice]]:
        """Part name -> suitable choices (empty list where nothing fits)."""
        return {p.part: list(p.choices) for p in self.parts}

    def part(self, key: str | int) -> PartSelection:
        """The selection for a part given by name or by its ``number`` attribute."""
        for p in self.parts:
            if p.part == key or (p.number is not None and str(p.number) == str(key)):
                return p
        raise KeyError(f"no part {key!r}; parts are: {', '.join(p.part for p in self.parts)}")

    def apply(self, model: Model | Assembly | None = None) -> Model:
        """A copy of ``model`` (default: the one selected on) with ``tools`` filled in,
        this selection's findings added (earlier tooling findings replaced) and the
        catalogue, rules and derived attributes recorded in ``provenance["tooling"]``."""
        if model is None:
            model = self.model
        elif isinstance(model, Assembly):
            model, _ = model_from_assembly(model)
        missing = [p.part for p in self.parts if p.part not in model.names]
        if missing:
            raise KeyError(f"the model has no part(s) {', '.join(missing)} of this selection")
        kept = [f for f in model.findings if f.code not in FINDING_CODES]
        prov = dict(model.provenance)
        prov["tooling"] = {
            "catalogue": None if self.catalogue.path is None else str(self.catalogue.path),
            "rules": None if self.rules.path is None else str(self.rules.path),
            "derived": {p.part: dict(p.facts.derived) for p in self.parts if p.facts and p.facts.derived},
        }
        return dataclasses.replace(model, tools=self.tools, findings=kept + list(self.findings), provenance=prov)

    def to_dict(self) -> dict[str, Any]:
        return {
            "catalogue": None if self.catalogue.path is None else str(self.catalogue.path),
            "rules": None if self.rules.path is None else str(self.rules.path),
            "parts": [p.to_dict() for p in self.parts],
            "findings": [f.to_dict() for f in self.findings],
        }


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def model_from_assembly(assembly: Assembly) -> tuple[Model, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """A parts-only model of ``assembly`` and its meshes (part name -> (vertices, faces))."""
    parts, meshes = [], {}
    for p in assembly.parts:
        b = p.bounds
        parts.append(PartInfo(
            name=p.name, kind=p.kind, material=p.material, mass_kg=p.mass_kg,
            centroid_m=tuple(float(x) for x in p.vertices.mean(axis=0)) if len(p.vertices) else None,
            bounds_m=(tuple(map(float, b[0])), tuple(map(float, b[1]))) if len(p.vertices) else None,
            attributes=dict(p.attributes),
        ))
        meshes[p.name] = (p.vertices, p.faces)
    model = Model(parts=parts, base_part=assembly.base_part, name=assembly.name,
                  source=None if assembly.source is None else str(assembly.source),
                  findings=list(assembly.findings))
    return model, meshes


def select_tools(model: Model | Assembly, catalogue: Catalogue | str | Path | None = None,
                 rules: Rules | str | Path | None = None, *, meshes: dict | None = None,
                 shape_tolerances: ShapeTolerances | None = None) -> Selection:
    """Every suitable tool (fasteners) and gripper (functional parts) for each part.

    ``model`` may be an :class:`~asmplan.geometry.Assembly` (attributes then come from its
    parts and meshes); ``catalogue`` and ``rules`` may be loaded objects, file paths, or
    None for the shipped defaults.
    """
    if isinstance(model, Assembly):
        model, from_asm = model_from_assembly(model)
        meshes = {**from_asm, **(meshes or {})}
    cat = catalogue if isinstance(catalogue, Catalogue) else load_catalogue(catalogue)
    rul = rules if isinstance(rules, Rules) else load_rules(rules)
    facts = derive(model, rul, meshes, shape_tolerances)
    parts = [_select_part(f, cat, rul) for f in facts]
    findings = [x for p in parts for x in p.findings]
    return Selection(parts, cat, rul, model, findings)


def _pool(rule: SelectRule, cat: Catalogue) -> list[Tool | Gripper]:
    if rule.kind == "tool":
        return [t for fam in rule.families for t in cat.tools_of_type(fam)]
    if not rule.families:
        return list(cat.grippers)
    return [g for g in cat.grippers if g.type in rule.families]


def _select_part(f: PartFacts, cat: Catalogue, rules: Rules) -> PartSelection:
    st = rules.settings
    is_fastener = f.kind == "fastener"
    kind = "tool" if is_fastener else "gripper"
    sel_rules = rules.tool_rules if is_fastener else rules.gripper_rules
    global_checks: list[Check] = rules.tool_checks if is_fastener else rules.gripper_checks
    ps = PartSelection(f.name, kind, f.number, facts=f)
    head = f"{f.name} ({f.kind}" + (f", no. {f.number}" if f.number is not None else "") + ")"
    ps.trace.append(head)
    if f.derived:
        ps.trace.append("derived: " + "; ".join(f"{k} = {fmt(f.values[k])} ({how})" for k, how in f.derived.items()))

    fired: dict[str, tuple[SelectRule, list[str]]] = {}
    suitable: dict[str, list[tuple[Tool | Gripper, list[str]]]] = {}
    unmet: list[str] = []
    failed_rules: list[str] = []
    for rule in sel_rules:
        ok, why = applies(rule, f.values, st.tolerance)
        if not ok:
            line = f"{kind} rule {rule.name}: not applicable: {why[0]}"
            ps.trace.append(line)
            failed_rules.append(line)
            continue
        ps.trace.append(f"{kind} rule {rule.name}: fired ({'; '.join(why) or 'no conditions'})")
        pool = _pool(rule, cat)
        if not pool:
            msg = f"rule {rule.name}: the catalogue has no {kind} of type {', '.join(rule.families)}"
            ps.trace.append("  " + msg)
            unmet.append(msg)
            continue
        checks = list(rule.match) + list(global_checks)
        failures: dict[int, tuple[Check, list[Tool | Gripper]]] = {}
        n_ok = 0
        for item in pool:
            bad, lines = first_failure(checks, f.values, item, st)
            if bad is None:
                suitable.setdefault(item.family, []).append((item, lines))
                fired.setdefault(item.family, (rule, why))
                ps.trace.append(f"  {item.describe()}: suitable ({'; '.join(lines)})")
                n_ok += 1
            else:
                ps.trace.append(f"  {item.describe()}: rejected ({lines[-1]})")
                depth = checks.index(bad)
                failures.setdefault(depth, (bad, []))[1].append(item)
        if n_ok == 0:
            # the checks candidates got furthest through first: the closest misses
            for depth in sorted(failures, reverse=True):
                bad, items = failures[depth]
                unmet.append(f"rule {rule.name}: {summarise_failure(bad, f.values, items, st)}")
            failed_rules.append(f"{kind} rule {rule.name}: fired but no {kind} passed its checks")

    time_traces: dict[str, list[str]] = {}
    for family, hits in suitable.items():
        rule, why = fired[family]
        facts_t = {**f.values, "tool_type": family}
        best, ttrace = fire_time_rules(rules.time_rules, facts_t, st.tolerance)
        ps.entries[family] = [item.name for item, _ in hits]
        trace = [f"{kind} rule {rule.name} fired ({'; '.join(why) or 'no conditions'})"]
        trace += [f"suitable: {item.describe()}: {'; '.join(lines)}" for item, lines in hits]
        trace += [t for t in ttrace if ": fired" in t or t.startswith("time: ")]
        if best is None and is_fastener:
            trace.append("no time rule fired: fastening time not known")
        trace += [f"not used: {line}" for line in failed_rules]
        ps.choices.append(ToolChoice(name=family, kind=kind, time_s=None if best is None else best.time_s,
                                     rule=rule.name + ("" if best is None else f"; time: {best.name}"), trace=trace))
        time_traces[family] = ttrace
    distinct = {tuple(t) for t in time_traces.values()}
    if len(distinct) == 1:  # the time does not depend on the family: say it once
        ps.trace += next(iter(time_traces.values()))
    else:
        for family, ttrace in time_traces.items():
            ps.trace.append(f"time with {family}:")
            ps.trace += ["  " + t for t in ttrace]
    if not ps.choices:
        code = "no_tool" if is_fastener else "no_gripper"
        if unmet:
            reason = "; ".join(unmet)
        elif sel_rules:
            reason = f"no {kind} rule applies ({_why_no_rule(failed_rules)})"
        else:
            reason = f"the rules file has no {kind} rules"
        derived = [k for k in f.derived if any(f"{k} " in u for u in unmet)]
        if derived:
            reason += " [derived: " + "; ".join(f"{k} from {f.derived[k]}" for k in derived) + "]"
        msg = f"{f.name}: no {kind} fits: {reason}"
        ps.trace.append(msg)
        ps.findings.append(Finding(code, msg, (f.name,), None, {"unmet": unmet or [reason], "rules": failed_rules}))
    elif is_fastener and all(c.time_s is None for c in ps.choices):
        ps.findings.append(Finding("no_fastening_time", f"{f.name}: no time rule fired (fastening time unknown)",
                                   (f.name,)))
    return ps


def _why_no_rule(failed: list[str]) -> str:
    """The reasons no selection rule applied, one per missing attribute or distinct mismatch."""
    missing: dict[str, list[str]] = {}
    other: dict[str, list[str]] = {}
    for line in failed:
        head, _, why = line.partition(": not applicable: ")
        rule = head.split(" rule ", 1)[-1]
        attr, sep, _ = why.partition(" is not given")
        (missing.setdefault(attr, []) if sep else other.setdefault(why, [])).append(rule)
    if missing:  # the actionable part: what to add to the sidecar
        return "; ".join(f"{a} not given (needed by {', '.join(r)})" for a, r in missing.items())
    return "; ".join(f"{why} ({', '.join(r)})" for why, r in other.items())
