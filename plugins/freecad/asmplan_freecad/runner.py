"""Run the configured `asmplan` executable as a separate process (FreeCAD's Python is not asmplan's).

The executable is, in order: the `exe` argument, the FreeCAD parameter
``User parameter:BaseApp/Preferences/Mod/asmplan/Executable``, the environment
variable ``ASMPLAN_EXE``, else ``asmplan`` on PATH.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import PluginError

PARAM_PATH = "User parameter:BaseApp/Preferences/Mod/asmplan"


@dataclass(frozen=True)
class RunOptions:
    """What `asmplan run` is asked for (see `asmplan run --help`)."""

    planner: str = "auto"
    budget_s: float = 30.0
    seed: int = 0
    objective: str = "weighted"
    compare: bool = True
    html: bool = True  # report.html beside report.md
    extra_args: tuple[str, ...] = ()

    def args(self) -> list[str]:
        out = ["--planner", self.planner, "--budget-s", f"{self.budget_s:g}", "--seed", str(self.seed),
               "--objective", self.objective]
        if not self.compare:
            out.append("--no-compare")
        if not self.html:
            out.append("--no-html")
        return out + list(self.extra_args)


@dataclass
class RunResult:
    """`asmplan run --json`'s report, and the stage lines seen on the way."""

    report: dict[str, Any]
    outdir: Path
    stages: list[str] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def plan_path(self) -> Path:
        return Path(self.report["files"]["plan"])

    @property
    def recording(self) -> Path | None:
        rec = self.report.get("files", {}).get("recording")
        return Path(rec) if rec else None


def parameters() -> Any:
    import FreeCAD

    return FreeCAD.ParamGet(PARAM_PATH)


def find_executable(exe: str | None = None) -> str:
    """The asmplan executable to run, or PluginError saying where it was looked for."""
    configured = exe
    where = "argument"
    if not configured:
        try:
            configured = parameters().GetString("Executable", "") or None
            where = f"parameter {PARAM_PATH}/Executable"
        except ImportError:  # outside FreeCAD (plain Python): no parameters
            configured = None
    if not configured and os.environ.get("ASMPLAN_EXE"):
        configured, where = os.environ["ASMPLAN_EXE"], "ASMPLAN_EXE"
    if not configured:
        found = shutil.which("asmplan")
        if found is None:
            raise PluginError("asmplan executable not found: set the parameter "
                              f"{PARAM_PATH}/Executable or ASMPLAN_EXE, or put asmplan on PATH")
        return found
    path = shutil.which(configured) or (configured if Path(configured).is_file() else None)
    if path is None:
        raise PluginError(f"asmplan executable not found: {configured} (from {where})")
    return path


def run_asmplan(step: Path, outdir: Path, options: RunOptions | None = None, exe: str | None = None,
                progress: Callable[[str], None] | None = None) -> RunResult:
    """``asmplan run STEP -o OUTDIR --json``; stage lines go to `progress` as they come.

    A non-zero exit raises PluginError with the CLI's own one-line ``error: ...`` message.
    """
    import time

    options = options or RunOptions()
    argv = [find_executable(exe), "run", str(step), "-o", str(outdir), "--json", *options.args()]
    start = time.monotonic()
    try:
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                text=True, encoding="utf-8", errors="replace")
    except OSError as err:
        raise PluginError(f"cannot start {argv[0]}: {err.strerror or err}") from None
    out: list[str] = []
    reader = threading.Thread(target=lambda: out.append(proc.stdout.read()), daemon=True)  # JSON can outgrow a pipe
    reader.start()
    stages: list[str] = []
    err_lines: list[str] = []
    for line in proc.stderr:
        line = line.rstrip("\n")
        err_lines.append(line)
        if line.startswith("asmplan: ") and line.endswith(" ..."):
            stages.append(line[len("asmplan: "):-4])
            if progress is not None:
                progress(stages[-1])
    code = proc.wait()
    reader.join()
    seconds = time.monotonic() - start
    if code != 0:
        raise PluginError(error_line(err_lines, code))
    try:
        report = json.loads("".join(out))
    except json.JSONDecodeError as err:
        raise PluginError(f"{argv[0]}: unreadable --json output ({err})") from None
    return RunResult(report=report, outdir=Path(report.get("outdir", outdir)), stages=stages, seconds=seconds)


def error_line(stderr_lines: list[str], code: int) -> str:
    """The CLI's one-line error (``error: <file>: <problem>``), else its last line, with the exit code."""
    errors = [ln for ln in stderr_lines if ln.startswith("error:") or ln.startswith("Error:")]
    if errors:
        return errors[-1]
    rest = [ln for ln in stderr_lines if ln.strip()]
    return f"asmplan failed (exit {code})" + (f": {rest[-1].strip()}" if rest else "")
