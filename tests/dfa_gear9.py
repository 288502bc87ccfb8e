"""Shared by the DFA tests: the gear sample and the model extracted from it, computed once per run."""

from __future__ import annotations

import functools
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GEAR9 = ROOT / "samples" / "gear9" / "gear9.usda"


@functools.lru_cache(maxsize=1)
def gear9_assembly():
    from asmplan.geometry import load_assembly

    return load_assembly(GEAR9)


@functools.lru_cache(maxsize=1)
def gear9_model():
    """The gear sample's model from ``asmplan.extraction.extract`` (liaison and blocking from geometry)."""
    from asmplan.extraction import extract

    return extract(gear9_assembly())


def seq_indices(model, text: str) -> list[int]:
    """Seed 001 sequence ``1-2-3-...`` -> part indices (through the parts' ``number`` attribute)."""
    by_number = {str(p.attributes["number"]): k for k, p in enumerate(model.parts)}
    return [by_number[t] for t in text.split("-")]
