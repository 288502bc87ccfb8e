"""FreeCAD GUI commands (registered by InitGui.py; importable but unused under freecadcmd)."""

from __future__ import annotations

import subprocess
from typing import Any

from .errors import PluginError

ICON = ""


def _report(err: Exception) -> None:
    import FreeCAD
    import FreeCADGui

    FreeCAD.Console.PrintError(f"asmplan: {err}\n")
    try:
        from PySide import QtGui

        QtGui.QMessageBox.warning(FreeCADGui.getMainWindow(), "asmplan", str(err))
    except ImportError:
        pass


def _options() -> Any:
    from .runner import RunOptions, parameters

    p = parameters()
    return RunOptions(planner=p.GetString("Planner", "auto"), budget_s=p.GetFloat("BudgetS", 30.0) or 30.0,
                      compare=not p.GetBool("NoCompare", False))


class PlanCommand:
    """Export the visible solids, run asmplan, bring the sequence back."""

    def GetResources(self) -> dict[str, str]:
        return {"MenuText": "Plan assembly sequence", "ToolTip": self.__doc__, "Pixmap": ICON}

    def IsActive(self) -> bool:
        import FreeCAD

        return FreeCAD.ActiveDocument is not None

    def Activated(self) -> None:
        import FreeCAD
        import FreeCADGui

        from . import plan_document

        bar = FreeCAD.Base.ProgressIndicator()
        bar.start("asmplan", 0)

        def progress(stage: str) -> None:
            FreeCAD.Console.PrintMessage(f"asmplan: {stage} ...\n")
            FreeCADGui.updateGui()

        try:
            out = plan_document(FreeCAD.ActiveDocument, options=_options(), progress=progress)
        except PluginError as err:
            _report(err)
            return
        finally:
            bar.stop()
        g = out.group
        FreeCAD.Console.PrintMessage(f"asmplan: {len(g.Sequence)} steps, planner {g.Planner}, cost {g.Cost:g} "
                                     f"({g.Optimal} optimal); results in {g.RunFolder}\n")


class StepThroughCommand:
    """Animate the plan: each part slides in along its insertion direction, in sequence."""

    def GetResources(self) -> dict[str, str]:
        return {"MenuText": "Step through sequence", "ToolTip": self.__doc__, "Pixmap": ICON}

    def IsActive(self) -> bool:
        import FreeCAD

        from .results import find_result

        return FreeCAD.ActiveDocument is not None and find_result(FreeCAD.ActiveDocument) is not None

    def Activated(self) -> None:
        import FreeCAD

        from .animate import play
        from .results import find_result

        doc = FreeCAD.ActiveDocument
        play(doc, find_result(doc))


class OpenRecordingCommand:
    """Open the run's rerun recording in the rerun viewer."""

    def GetResources(self) -> dict[str, str]:
        return {"MenuText": "Open rerun recording", "ToolTip": self.__doc__, "Pixmap": ICON}

    def IsActive(self) -> bool:
        return StepThroughCommand().IsActive()

    def Activated(self) -> None:
        import FreeCAD

        from . import recording_command
        from .results import find_result

        try:
            argv = recording_command(find_result(FreeCAD.ActiveDocument))
            subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
        except (PluginError, OSError) as err:
            _report(err)


COMMANDS = {"asmplan_Plan": PlanCommand, "asmplan_StepThrough": StepThroughCommand,
            "asmplan_OpenRecording": OpenRecordingCommand}


def register() -> list[str]:
    import FreeCADGui

    for name, cls in COMMANDS.items():
        FreeCADGui.addCommand(name, cls())
    return list(COMMANDS)
