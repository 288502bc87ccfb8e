"""Bring `asmplan run`'s plan back into the FreeCAD document.

One result group (``asmplan_result``) holds the run's facts as properties and a
spreadsheet (``asmplan_sequence``: step, part, direction, tool, time_s); each
part's owning object gets ``asmplan_step`` (1 = placed first),
``asmplan_direction`` and ``asmplan_tool``; with a GUI, parts are coloured by
step. Everything is checked before the first change, so a bad plan leaves the
document as it was.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .errors import PluginError
from .export import Export
from .runner import RunResult

GROUP = "asmplan_result"
SHEET = "asmplan_sequence"
HEADER = ("step", "part", "direction", "tool", "time_s")
STEP_PROPERTIES = (("asmplan_step", "App::PropertyInteger"), ("asmplan_direction", "App::PropertyString"),
                   ("asmplan_tool", "App::PropertyString"))


def load_plan(path: Path) -> dict[str, Any]:
    try:
        plan = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as err:
        raise PluginError(f"{path}: cannot read the plan ({err})") from None
    if not isinstance(plan, dict) or not isinstance(plan.get("steps"), list):
        raise PluginError(f"{path}: not an asmplan plan (no steps)")
    return plan


def sequence_rows(plan: dict[str, Any]) -> list[tuple[int, str, str, str, float]]:
    """(step, part, direction, tool, time_s) per placement, first placed first."""
    return [(k + 1, str(s["part"]), str(s.get("direction") or ""), str(s.get("tool") or ""), float(s.get("time_s") or 0.0))
            for k, s in enumerate(plan["steps"])]


def bring_back(doc: Any, export: Export, run: RunResult) -> Any:
    """Write the plan of `run` into `doc`; returns the result group."""
    import FreeCAD

    plan = load_plan(run.plan_path)
    rows = sequence_rows(plan)
    owners = {p.name: p.owner for p in export.parts}
    unknown = [r[1] for r in rows if r[1] not in owners]
    if unknown:
        raise PluginError(f"{run.plan_path}: plan names parts the export did not write: {', '.join(unknown)}")
    targets = {}
    for _, part, *_rest in rows:
        obj = doc.getObject(owners[part])
        if obj is None:
            raise PluginError(f"object {owners[part]} of part {part} is no longer in the document")
        targets[part] = obj

    doc.openTransaction("asmplan plan")
    try:
        _remove_previous(doc)
        group = doc.addObject("App::DocumentObjectGroup", GROUP)
        group.Label = "asmplan plan"
        sheet = doc.addObject("Spreadsheet::Sheet", SHEET)
        sheet.Label = "asmplan sequence"
        group.addObject(sheet)
        for col, title in zip("ABCDE", HEADER, strict=True):
            sheet.set(f"{col}1", title)
        for r, (step, part, direction, tool, time_s) in enumerate(rows, start=2):
            sheet.set(f"A{r}", str(step))
            sheet.set(f"B{r}", "'" + part)  # a leading quote keeps names like 1e3 text
            sheet.set(f"C{r}", "'" + direction)
            sheet.set(f"D{r}", "'" + tool)
            sheet.set(f"E{r}", repr(time_s))
        _add(group, "App::PropertyPath", "RunFolder", str(run.outdir))
        _add(group, "App::PropertyPath", "PlanFile", str(run.plan_path))
        _add(group, "App::PropertyPath", "Recording", str(run.recording or ""))
        _add(group, "App::PropertyPath", "StepFile", str(export.step))
        _add(group, "App::PropertyString", "Planner", str(plan.get("planner") or ""))
        _add(group, "App::PropertyString", "Optimal", {True: "proven", False: "not proven", None: "unknown"}[plan.get("optimal")])
        _add(group, "App::PropertyBool", "Feasible", bool(plan.get("feasible")))
        _add(group, "App::PropertyFloat", "Cost", float(plan.get("totals", {}).get("cost", 0.0)))
        _add(group, "App::PropertyString", "Message", str(plan.get("message") or ""))
        _add(group, "App::PropertyStringList", "Sequence", [r[1] for r in rows])
        _add(group, "App::PropertyStringList", "Directions", [r[2] for r in rows])
        _add(group, "App::PropertyStringList", "Owners", [targets[r[1]].Name for r in rows])
        seen: set[str] = set()
        for step, part, direction, tool, _time in rows:
            obj = targets[part]
            if obj.Name in seen:
                continue  # one instance holding several solids keeps its earliest step
            seen.add(obj.Name)
            for prop, kind in STEP_PROPERTIES:
                if prop not in obj.PropertiesList:
                    obj.addProperty(kind, prop, "asmplan", "set by the asmplan plug-in")
            obj.asmplan_step, obj.asmplan_direction, obj.asmplan_tool = step, direction, tool
        doc.recompute()
        if FreeCAD.GuiUp:
            color_by_step(doc, group)
    except Exception:
        doc.abortTransaction()
        raise
    doc.commitTransaction()
    return group


def find_result(doc: Any) -> Any | None:
    """The document's result group (by its properties: FreeCAD may have renamed it)."""
    for obj in doc.Objects:
        if obj.TypeId == "App::DocumentObjectGroup" and {"Sequence", "Owners", "RunFolder"} <= set(obj.PropertiesList):
            return obj
    return None


def step_color(k: int, n: int) -> tuple[float, float, float]:
    """Blue (first) through green to red (last)."""
    import colorsys

    t = 0.0 if n <= 1 else k / (n - 1)
    return colorsys.hsv_to_rgb((1.0 - t) * 0.66, 0.75, 0.95)


def color_by_step(doc: Any, group: Any) -> None:
    """Colour each owner by its step (GUI only: view providers do not exist under freecadcmd)."""
    owners = list(group.Owners)
    n = len(owners)
    for k, name in enumerate(owners):
        obj = doc.getObject(name)
        view = getattr(obj, "ViewObject", None) if obj is not None else None
        if view is not None and hasattr(view, "ShapeColor"):
            view.ShapeColor = step_color(k, n)


def _remove_previous(doc: Any) -> None:
    old = find_result(doc)
    if old is not None:
        for child in list(old.Group):
            doc.removeObject(child.Name)
        doc.removeObject(old.Name)
    for obj in doc.Objects:
        for prop, _kind in STEP_PROPERTIES:
            if prop in obj.PropertiesList:
                obj.removeProperty(prop)


def _add(obj: Any, kind: str, name: str, value: Any) -> None:
    obj.addProperty(kind, name, "asmplan", "set by the asmplan plug-in")
    setattr(obj, name, value)
