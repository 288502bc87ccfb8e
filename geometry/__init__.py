"""geometry: read CAD exports into an :class:`Assembly` (metres, +z up) and validate it."""

from .assembly import Assembly, Finding, Part

__all__ = ["Assembly", "Finding", "Part"]
