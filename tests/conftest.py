"""Shared fixtures: paths to the bundled samples and the shared real CAD data."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "samples"
SHARED = ROOT.parent / "shared"


@pytest.fixture(scope="session")
def samples_dir() -> Path:
    return SAMPLES


@pytest.fixture(scope="session")
def realdata_dir() -> Path:
    d = SHARED / "realdata"
    if not d.exists():
        pytest.skip(f"shared real CAD data not found at {d}")
    return d


@pytest.fixture(scope="session")
def seeds_dir() -> Path:
    return SHARED / "seeds"
