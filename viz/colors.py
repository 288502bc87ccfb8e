"""Part colours: by kind or by material, with DFA merge groups in one colour each.

Colours are RGBA bytes. Known materials get a colour that suggests them; other
names take the next free colour of a fixed palette in order of first
appearance, so the same assembly always gets the same colours.
"""

from __future__ import annotations

KIND_COLORS: dict[str, tuple[int, int, int]] = {
    "functional": (110, 150, 200),
    "fastener": (230, 180, 40),
}
MATERIAL_COLORS: dict[str, tuple[int, int, int]] = {
    "steel": (150, 155, 165),
    "stainless_steel": (185, 190, 195),
    "cast_iron": (95, 95, 100),
    "aluminium": (200, 205, 215),
    "aluminum": (200, 205, 215),
    "brass": (210, 170, 70),
    "bronze": (180, 120, 60),
    "copper": (200, 110, 70),
    "plastic": (90, 160, 110),
    "nylon": (235, 230, 210),
    "rubber": (40, 40, 40),
}
# Tableau-like qualitative palette: distinguishable, and readable on dark and light backgrounds.
PALETTE: tuple[tuple[int, int, int], ...] = (
    (78, 121, 167),
    (242, 142, 43),
    (225, 87, 89),
    (118, 183, 178),
    (89, 161, 79),
    (237, 201, 72),
    (176, 122, 161),
    (255, 157, 167),
    (156, 117, 95),
    (186, 176, 172),
)
# Merge groups use colours that differ from the kind colours above.
MERGE_PALETTE: tuple[tuple[int, int, int], ...] = (
    (214, 39, 40),
    (148, 103, 189),
    (44, 160, 44),
    (23, 190, 207),
    (227, 119, 194),
    (188, 189, 34),
)
UNKNOWN = (160, 160, 160)


def part_colors(
    names: list[str],
    kinds: list[str],
    materials: list[str | None],
    color_by: str = "kind",
    merges: list[list[str]] | None = None,
) -> list[tuple[int, int, int]]:
    """RGB per part; parts of one DFA merge group share that group's colour."""
    out: list[tuple[int, int, int]] = []
    assigned: dict[str, tuple[int, int, int]] = {}
    for kind, material in zip(kinds, materials, strict=True):
        if color_by == "material":
            key = (material or "").strip().lower().replace(" ", "_")
            if not key:
                out.append(UNKNOWN)
            elif key in MATERIAL_COLORS:
                out.append(MATERIAL_COLORS[key])
            else:
                if key not in assigned:
                    assigned[key] = PALETTE[len(assigned) % len(PALETTE)]
                out.append(assigned[key])
        else:
            out.append(KIND_COLORS.get(kind, UNKNOWN))
    where = {n: k for k, n in enumerate(names)}
    for g, group in enumerate(merges or []):
        if len(group) < 2:
            continue
        for name in group:
            if name in where:
                out[where[name]] = MERGE_PALETTE[g % len(MERGE_PALETTE)]
    return out


def merge_color(group: int) -> tuple[int, int, int]:
    return MERGE_PALETTE[group % len(MERGE_PALETTE)]
