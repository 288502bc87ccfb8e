"""viz: rerun recordings, animated USD and the run report.

Exports are lazy (PEP 562) so that importing ``asmplan.viz`` does not load
rerun, pxr or matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "record": "rerun_log",
    "RecordedPlan": "rerun_log",
    "Recording": "rerun_log",
    "write_animated_usd": "usd_anim",
    "AnimatedUsd": "usd_anim",
    "VizOptions": "steps",
    "StepView": "steps",
    "step_views": "steps",
    "write_report": "report",
    "plot_convergence": "report",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
