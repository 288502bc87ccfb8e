"""Manual GUI smoke check of the plug-in (not run by CI: it needs a display).

    HOME=/tmp/h  # with the plug-in linked into /tmp/h/.local/share/FreeCAD/Mod/asmplan
    ASMPLAN_EXE=.venv/bin/asmplan ASMPLAN_FC_REPORT=/tmp/gui.json QTWEBENGINE_DISABLE_SANDBOX=1 \\
        xvfb-run -a freecad tests/freecad_scripts/gui_smoke.py

Activates the workbench, runs the Plan command on two boxes, and writes the
registered commands, the sequence, the view colours and whether the
step-through animation put every placement back, as JSON.
"""

import json
import os
import traceback

import FreeCAD
import FreeCADGui

out = {}
try:
    FreeCADGui.activateWorkbench("AsmplanWorkbench")
    out["commands"] = sorted(c for c in FreeCADGui.listCommands() if c.startswith("asmplan_"))
    doc = FreeCAD.newDocument("smoke")
    plate = doc.addObject("Part::Box", "Plate")
    plate.Length = plate.Width = 40
    plate.Height = 5
    plate.Label = "plate"
    block = doc.addObject("Part::Box", "Block")
    block.Placement.Base = FreeCAD.Vector(10, 10, 5)
    block.Label = "block"
    doc.recompute()
    params = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/asmplan")
    params.SetString("Planner", "exact")
    params.SetFloat("BudgetS", 2.0)
    FreeCADGui.runCommand("asmplan_Plan")
    from asmplan_freecad.animate import play
    from asmplan_freecad.results import find_result

    group = find_result(doc)
    out["sequence"] = list(group.Sequence)
    out["colors"] = {o.Label: list(o.ViewObject.ShapeColor)[:3] for o in (plate, block)}
    home = {o.Label: str(o.Placement) for o in (plate, block)}
    play(doc, group, frames_per_step=3, pause_s=0.0)
    out["restored"] = home == {o.Label: str(o.Placement) for o in (plate, block)}
except Exception:
    out["traceback"] = traceback.format_exc()
with open(os.environ.get("ASMPLAN_FC_REPORT", "/tmp/asmplan_gui_smoke.json"), "w") as f:
    json.dump(out, f, indent=1, default=str)
os._exit(0)  # closing the main window does not end a scripted GUI session
