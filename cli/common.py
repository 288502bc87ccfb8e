"""Options and helpers shared by several commands."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

json_option = click.option("--json", "as_json", is_flag=True, help="Machine-readable JSON on stdout.")


def echo_json(data: Any) -> None:
    from ..fileio import dumps_json

    click.echo(dumps_json(data))  # compact when large: indenting 8,000 steps took seconds


def progress_enabled() -> bool:
    """Progress bars only on a terminal (never in pipes, tests or CI logs)."""
    return sys.stderr.isatty()


def table(rows: list[list[Any]], header: list[str]) -> str:
    """A plain fixed-width text table."""
    cells = [[str(h) for h in header]] + [["" if c is None else str(c) for c in r] for r in rows]
    widths = [max(len(r[k]) for r in cells) for k in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


class FiniteNumber(click.ParamType):
    """A finite number above 0 (``strict``) or at least 0, of ``unit`` when given: ``nan``,
    ``inf`` and what is below the limit are refused."""

    def __init__(self, name: str, unit: str | None = None, strict: bool = True) -> None:
        self.name = name
        self.what = "number" + (f" of {unit}" if unit else "")
        self.strict = strict

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        import math

        try:
            out = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a {self.what}", param, ctx)
        if not math.isfinite(out) or (out <= 0 if self.strict else out < 0):
            self.fail(f"{value!r} must be a finite {self.what} {'>' if self.strict else '>='} 0", param, ctx)
        return out


SECONDS = FiniteNumber("seconds", "seconds")  # a time: 0 and negatives refused
NON_NEGATIVE = FiniteNumber("number", strict=False)  # seconds per tool change and the like
SEED = click.IntRange(0, 2**32 - 1)  # what numpy's generators take
COUNT = click.IntRange(1)


# --- what kind of file the user gave, so that a wrong one gets the fix, not a parser's complaint ---

CAD_SUFFIXES = frozenset({".usd", ".usda", ".usdc", ".usdz", ".step", ".stp", ".glb", ".gltf", ".obj", ".stl",
                          ".ply", ".3mf", ".off"})  # geometry.loader.supported_suffixes(), without importing it
_SCHEMAS = {"asmplan.model": "model", "asmplan.plan": "plan", "asmplan.run": "run-manifest",
            "asmplan.diagnosis": "diagnosis", "asmplan.dfa-levels": "dfa", "asmplan.dfa-assessment": "dfa"}
_WHAT = {"cad": "a CAD file", "model": "a model", "plan": "a plan", "run": "a run folder",
         "run-manifest": "a run's manifest (run.json)", "diagnosis": "an interlock diagnosis",
         "dfa": "a DFA result", "recording": "a rerun recording", "report": "a report"}
# (wanted, given) -> how to get what the command wants from what was given
_FIX = {
    ("model", "cad"): "run `asmplan extract` or `asmplan run`",
    ("model", "plan"): "give the model it was planned from (the model.json beside it)",
    ("model", "run"): "give {path}/model.json",
    ("model", "recording"): "watch it with `asmplan view`",
    ("plan", "model"): "plan it first with `asmplan plan {path} -o plan.json`",
    ("plan", "cad"): "give it with --assembly, or run `asmplan run` on it",
    ("plan", "run"): "give {path}/plan.json (or the run folder alone, as MODEL)",
    ("cad", "model"): "it is already extracted: plan it with `asmplan plan`",
    ("cad", "plan"): "record it with `asmplan record MODEL PLAN -o FILE.rrd`",
    ("cad", "run"): "it is a finished run: watch it with `asmplan view {path}`",
    ("cad", "recording"): "watch it with `asmplan view {path}`",
    ("recording", "model"): "record it with `asmplan record MODEL PLAN -o FILE.rrd`, or run `asmplan run` on the CAD file",
    ("recording", "plan"): "record it with `asmplan record MODEL PLAN -o FILE.rrd`",
    ("recording", "cad"): "run `asmplan run {path} -o DIR`, then `asmplan view DIR`",
    ("recording", "run"): "run it again: this run folder has no recording.rrd",
}
_FIX_ANY = {"run-manifest": "give the folder it is in", "diagnosis": "give the model.json beside it",
            "dfa": "give the model.json beside it", "report": "give the model.json beside it",
            "model": "`asmplan plan` reads it", "plan": "`asmplan record MODEL PLAN` reads it",
            "cad": "run `asmplan extract` or `asmplan run`", "recording": "watch it with `asmplan view`",
            "run": "`asmplan view` and `asmplan record` read it"}


def file_kind(path: str | Path) -> str | None:
    """What ``path`` is, as far as its name and first bytes tell: ``cad``, ``model``, ``plan``,
    ``run`` (an ``asmplan run`` folder), ``recording``, ``diagnosis``, ``dfa``, ``run-manifest``,
    ``report``; None when it cannot tell (the loader then says what is wrong)."""
    import re

    p = Path(path)
    if p.is_dir():
        return "run" if (p / "run.json").is_file() else None
    suffix = p.suffix.lower()
    if suffix in CAD_SUFFIXES:
        return "cad"
    if suffix == ".rrd":
        return "recording"
    if suffix in (".md", ".html"):
        return "report"
    if suffix == ".json":
        try:
            with open(p, "rb") as fh:
                head = fh.read(4096).decode("utf-8", errors="replace")
        except OSError:
            return None
        m = re.search(r'"schema"\s*:\s*"([\w.-]+)/', head)
        return _SCHEMAS.get(m.group(1)) if m else None
    return None


def expect(path: str | Path, *wanted: str) -> None:
    """InputError (exit 2) when ``path`` is known to be another kind of file than any of ``wanted``,
    saying what it is and how to get what the command reads, e.g. ``gear9.usda: this is a CAD file,
    not a model: run `asmplan extract` or `asmplan run```."""
    from ..errors import InputError

    kind = file_kind(path)
    if kind is None or kind in wanted:
        return
    want = " or ".join(_WHAT[w] for w in wanted)
    fix = next((_FIX[(w, kind)] for w in wanted if (w, kind) in _FIX), _FIX_ANY.get(kind, ""))
    shown = str(path).rstrip("/")
    raise InputError(path, f"this is {_WHAT[kind]}, not {want}" + (f": {fix.format(path=shown)}" if fix else ""))


# --- the DFA merge case: one name (--dfa-case) and one default (1) in every command ---

DFA_CASE_HELP = ("DFA merge case (Bala Murali et al., s. 4): 1 merges touching parts that go in along one "
                 "direction; 2 also needs one material and no relative motion (sidecar moves_relative_to).")


def dfa_case_option(multiple: bool = False, help: str = DFA_CASE_HELP) -> Any:
    """``--dfa-case 1|2`` (default 1; ``multiple``: repeatable) passed on as ``dfa_case`` (an int, or a
    tuple of ints), with ``--case``, the old name in plan, dfa and redesign, kept as a hidden
    deprecated alias so that existing scripts work (they get a warning on stderr)."""
    import functools

    def deco(f: Any) -> Any:
        @functools.wraps(f)
        def wrapper(*args: Any, dfa_case: Any, old_case: Any, **kwargs: Any) -> Any:
            ctx = click.get_current_context()
            if old_case:
                if ctx.get_parameter_source("dfa_case") is not click.core.ParameterSource.DEFAULT:
                    raise click.UsageError("give --dfa-case only (--case is its old name)")
                click.echo("warning: --case is deprecated: use --dfa-case (same values)", err=True)
                dfa_case = old_case
            value = tuple(int(c) for c in dict.fromkeys(dfa_case)) if multiple else int(dfa_case)
            return f(*args, dfa_case=value, **kwargs)

        kind = click.Choice(["1", "2"])
        wrapper = click.option("--case", "old_case", type=kind, multiple=multiple, default=None, hidden=True)(wrapper)
        return click.option("--dfa-case", "dfa_case", type=kind, multiple=multiple,
                            default=("1",) if multiple else "1", show_default=True, help=help)(wrapper)

    return deco
