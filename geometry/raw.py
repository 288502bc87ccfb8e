"""What a reader hands the loader: parts in the file's own units and up axis."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .assembly import Part


@dataclass
class RawScene:
    """Parts as read, before unit and up-axis conversion, repair and validation.

    meters_per_unit / up : what the file itself declares (None = it declares nothing,
        so the sidecar decides, else ``default_*``); up is "Z" or "Y"
    default_meters_per_unit / default_up : the format's own convention when the file
        declares nothing and no sidecar says otherwise
    """

    format: str
    parts: list[Part] = field(default_factory=list)
    name: str = ""
    base_part: str | None = None
    meters_per_unit: float | None = None
    up: str | None = None
    default_meters_per_unit: float = 1.0
    default_up: str = "Z"
    metadata: dict[str, Any] = field(default_factory=dict)
    # names of parts whose kind the file states (others may be guessed from their names)
    kind_given: set[str] = field(default_factory=set)
