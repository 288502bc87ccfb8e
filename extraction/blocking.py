"""Blocking matrices: which parts obstruct which, translating along each direction.

``blocks[d, i, j]`` is True when part j obstructs part i translating along d
to infinity (DESIGN.md). Only one direction of each opposite pair is computed;
the other is its transpose, so ``blocks[opp(d)] == blocks[d].T`` holds by
construction.

Methods are registered by name in :data:`METHODS` (``raycast`` is the fast
primary, ``sweep`` the independent exact check). Both judge interpenetrating
parts on their non-overlapping material; on top of that the ``lenient``
policy ignores blocking between pairs that overlap by more than
``Tolerances.overlap_ignore_fraction`` of the smaller part (threads or press
fits modelled as solid), and those pairs are reported under either policy.
"""

from __future__ import annotations

import importlib
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..model import Direction, Overlap, opposite_indices
from .prepare import PreparedPart
from .tolerances import Tolerances

log = logging.getLogger(__name__)

POLICIES = ("strict", "lenient")


@dataclass
class MethodOutput:
    """What one blocking method returns for K directions (one of each opposite pair).

    ahead : (K, n, n) bool, ``ahead[k, i, j]``: j obstructs i translating along vector k
    overlap_m3 : (i, j) with i < j -> interpenetration volume the method measured
    """

    ahead: np.ndarray
    overlap_m3: dict[tuple[int, int], float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    stats: dict[str, int] = field(default_factory=dict)  # e.g. pairs judged, rays cast


MethodFn = Callable[[list[PreparedPart], np.ndarray, float, Tolerances], MethodOutput]

# name -> "module:function" under asmplan.extraction, imported when first used
METHODS: dict[str, str] = {
    "raycast": "raycast:raycast_blocking",
    "sweep": "sweep:sweep_blocking",
}


def get_method(name: str) -> MethodFn:
    """The blocking method registered as ``name``; ValueError listing the valid names."""
    if name not in METHODS:
        raise ValueError(f"unknown blocking method {name!r}; valid: {', '.join(sorted(METHODS))}")
    mod, fn = METHODS[name].split(":")
    return getattr(importlib.import_module(f"{__package__}.{mod}"), fn)


@dataclass
class BlockingResult:
    """Blocking matrices of an assembly and how they were judged.

    blocks : (D, n, n) bool, after the chosen overlap policy; ``blocks[opp(d)] == blocks[d].T``
    strict_blocks : (D, n, n) bool, judged on non-overlapping material only
    ignored_pairs : (i, j), i < j, overlapping beyond ``overlap_ignore_fraction``:
        the pairs whose blocking the lenient policy drops (listed under either policy)
    overlap_fraction : (i, j) -> overlap volume over the smaller part's volume,
        for every interpenetrating pair known (given or measured)
    """

    blocks: np.ndarray
    strict_blocks: np.ndarray
    ignored_pairs: list[tuple[int, int]]
    method: str
    timings: dict[str, float]
    notes: list[str]
    policy: str = "strict"
    overlap_fraction: dict[tuple[int, int], float] = field(default_factory=dict)
    contact_m: float = 0.0
    stats: dict[str, int] = field(default_factory=dict)


def frame(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (u, v) completing unit ``d`` ((3,) float) to a right-handed frame."""
    d = np.asarray(d, dtype=np.float64)
    a = np.eye(3)[int(np.argmin(np.abs(d)))]
    u = np.cross(d, a)
    u /= np.linalg.norm(u)
    return u, np.cross(d, u)


def compute_blocking(
    parts: list[PreparedPart],
    directions: list[Direction],
    tol: Tolerances,
    overlaps: Sequence[Overlap] = (),
    policy: str = "strict",
    method: str = "raycast",
) -> BlockingResult:
    """Blocking matrices for ``directions`` (see module docstring).

    overlaps : known interpenetrations (``geometry.find_interpenetrations``);
        pairs the method finds overlapping beyond these are measured and added
    policy : "strict" (judge on non-overlapping material) or "lenient" (also
        ignore blocking between pairs overlapping beyond the threshold)
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown overlap policy {policy!r}; valid: {', '.join(POLICIES)}")
    fn = get_method(method)
    n, D = len(parts), len(directions)
    vectors = np.array([d.vector for d in directions], dtype=np.float64).reshape(-1, 3)
    norms = np.linalg.norm(vectors, axis=1)
    if D and (norms < 1e-12).any():
        bad = [d.name for d, nn in zip(directions, norms, strict=True) if nn < 1e-12]
        raise ValueError(f"direction(s) with a zero vector: {', '.join(bad)}")
    if D:
        vectors = vectors / norms[:, None]
    opp = opposite_indices(vectors)
    canon = [a for a in range(D) if opp[a] < 0 or a < opp[a]]
    timings: dict[str, float] = {}
    notes: list[str] = []
    strict = np.zeros((D, n, n), dtype=bool)
    if n == 0 or D == 0:
        return BlockingResult(strict, strict.copy(), [], method, timings, notes, policy)
    lo = np.min([p.bounds[0] for p in parts], axis=0)
    hi = np.max([p.bounds[1] for p in parts], axis=0)
    contact_m = tol.contact(float(np.linalg.norm(hi - lo)))

    t0 = time.perf_counter()
    out = fn(parts, vectors[canon], contact_m, tol)
    timings[f"blocking_{method}_s"] = time.perf_counter() - t0
    notes.extend(out.notes)
    for k, a in enumerate(canon):
        m = out.ahead[k].copy()
        np.fill_diagonal(m, False)
        strict[a] = m
        if opp[a] >= 0:
            strict[opp[a]] = m.T

    t0 = time.perf_counter()
    fraction = _overlap_fractions(parts, overlaps, out.overlap_m3, tol)
    timings["blocking_overlaps_s"] = time.perf_counter() - t0
    heavy = sorted(p for p, f in fraction.items() if f > tol.overlap_ignore_fraction)
    lenient = strict.copy()
    for i, j in heavy:
        lenient[:, i, j] = False
        lenient[:, j, i] = False
    names = [p.name for p in parts]
    for i, j in heavy:
        act = (
            "ignored (lenient policy)"
            if policy == "lenient"
            else "kept (strict policy; lenient would ignore it)"
        )
        notes.append(
            f"{names[i]} and {names[j]} overlap by {100 * fraction[(i, j)]:.1f}% of the smaller part: "
            f"blocking between them {act}"
        )
    notes.extend(_locked_notes(strict, lenient, directions, names, heavy, policy))
    for p in parts:
        if p.approximation is not None:
            notes.append(
                f"{p.name}: judged {'as ' + p.approximation if p.approximation != 'repaired' else 'after repair'}"
                f" ({'; '.join(p.repairs) or p.approximation})"
            )
    blocks = lenient if policy == "lenient" else strict
    return BlockingResult(
        blocks, strict, heavy, method, timings, notes, policy, fraction, contact_m, dict(out.stats)
    )


def _overlap_fractions(
    parts: list[PreparedPart],
    given: Sequence[Overlap],
    measured: dict[tuple[int, int], float],
    tol: Tolerances,
) -> dict[tuple[int, int], float]:
    """(i, j) -> overlap volume / smaller volume, from ``given`` and, for others, measured."""
    out: dict[tuple[int, int], float] = {}
    for o in given:
        key = (min(o.i, o.j), max(o.i, o.j))
        f = o.fraction
        if not f:
            small = min(parts[o.i].volume_m3, parts[o.j].volume_m3)
            f = o.volume_m3 / small if small > 0 else 0.0
        if o.volume_m3 > tol.overlap_min_m3:
            out[key] = max(out.get(key, 0.0), float(f))
    for (i, j), vol in measured.items():
        if (i, j) in out or vol <= tol.overlap_min_m3:
            continue
        pi, pj = parts[i], parts[j]
        if pi.watertight and pj.watertight:
            from .sweep import overlap_volume

            vol = overlap_volume(pi, pj)  # exact, where the rays only estimated
        small = min(pi.volume_m3, pj.volume_m3)
        if vol > tol.overlap_min_m3 and small > 0:
            out[(i, j)] = vol / small
    return out


def _locked_notes(
    strict: np.ndarray,
    lenient: np.ndarray,
    directions: list[Direction],
    names: list[str],
    heavy: list[tuple[int, int]],
    policy: str,
) -> list[str]:
    """Parts that strict blocking locks in every direction but the lenient policy frees."""
    notes = []
    free_s = ~strict.any(axis=2)  # (D, n): part free to leave along d
    free_l = ~lenient.any(axis=2)
    for i in range(strict.shape[1]):
        if free_s[:, i].any() or not free_l[:, i].any():
            continue
        dirs = [directions[a].name for a in np.nonzero(free_l[:, i])[0]]
        with_ = [names[b if a == i else a] for a, b in heavy if i in (a, b)]
        notes.append(
            f"{names[i]} is locked in every direction under the strict reading but leaves along "
            f"{' '.join(dirs)} when overlaps with {', '.join(with_) or 'other parts'} are ignored "
            f"(policy {policy})"
        )
    return notes
