"""The exact planner's A* search in compiled code (numba), the Python code its reference.

Profiled on ``synthetic.random_model(40, seed=1)`` (optimum 27, 8,486 states expanded,
126,908 generated), the Python A* spent its time in the bound (``Compiled.h`` and
``child_info``: 43 %), the main loop and its dicts (17 %), the move generator
(``_children``: 22 %), the dominance test (6 %) and ``Problem.feasible_moves`` (13 %).
:func:`search` runs that whole loop in :mod:`._kernels` (numba, ``cache=True``): the same
states in the same order (the heap orders by the same ``(f, depth, counter)`` keys), the
same bound (``bound`` mirrors ``Compiled.set_info`` + ``Compiled.h``), the same move
generator (``moves`` mirrors ``Problem.feasible_moves``) and the same dominance rule, over
bitsets of uint64 words (any number of parts). The greedy incumbent, the first dive, the
final dives and the evaluation stay in Python (:mod:`.exact`).

Covered: precedence (AND and OR), allowed directions, blocking (grasp resources
included), liaison, the stability mask (typed-in models), tool access, stability credits,
direction and tool changes, tool times. Not covered (:func:`unsupported` says why, and
the Python search runs): set-up times, consecutive interference, the levels term,
auxiliary resources, support under gravity (models from geometry with stability on),
more than 62 directions or tools.

Compile latency: the kernels are cached on disk (numba's ``cache=True``: next to this
file, else ``NUMBA_CACHE_DIR`` or the user's cache folder; compiled in every process when
none is writable). ``scripts/bootstrap.sh`` warms the cache once
(``python -m asmplan.planner.compiled --warm``). Without numba, with
``ASMPLAN_COMPILED=0``, or when the kernels fail to compile, :func:`kernels` returns None
and the Python search runs (same answers).
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time

import numpy as np

from .bounds import Compiled
from .problem import Problem

log = logging.getLogger(__name__)

#: environment switch: "0" never uses the compiled search
ENV = "ASMPLAN_COMPILED"
#: ``engine="auto"`` in a process without the kernels loaded: the Python search runs this
#: long before it hands over to the compiled one (restarted: the same search, so the same
#: answer), so a search that ends sooner never pays numba's start (0.5-1.5 s). About that
#: start, as in renting skis before buying: no search then takes much more than twice what
#: it would with the better engine known in advance (0.25 s made a one-shot 40-part proof,
#: 0.85 s in Python, take 1.3-2 s: 0.25 s, then numba's start, then 0.06 s compiled)
AUTO_SWITCH_S = 1.0
#: under a deadline, the hand-over only happens with this much time left (numba's start,
#: which no deadline interrupts, took up to 1.7 s on the loaded machine)
AUTO_MIN_LEFT_S = 2.5
#: largest number of directions or tools in one problem (int64 bitmasks)
MAX_ITEMS = 62

_kernels_mod = None
_tried = False
_why_not = ""


def kernels():
    """The kernels module, compiled (or loaded from the cache) and checked on a tiny problem;
    None without numba, with ``ASMPLAN_COMPILED=0``, or when compiling fails (the reason is
    :func:`why_not`)."""
    global _kernels_mod, _tried, _why_not
    if _tried:
        return _kernels_mod
    _tried = True
    if os.environ.get(ENV, "1").strip() == "0":
        _why_not = f"{ENV}=0"
        return None
    try:
        from . import _kernels as K

        _selfcheck(K)
    except Exception as err:  # noqa: BLE001 - no numba, or it fails to compile: Python runs
        _why_not = f"{type(err).__name__}: {err}".splitlines()[0][:200]
        log.warning("compiled A* unavailable (%s); the Python search runs", _why_not)
        return None
    _kernels_mod = K
    return K


_run_mod = None
_run_tried = False


def run_kernels():
    """The run search's kernel module (:mod:`._run_kernels`), or None where :func:`kernels`
    is None or it fails to compile (the Python run search runs)."""
    global _run_mod, _run_tried
    if _run_tried:
        return _run_mod
    _run_tried = True
    if kernels() is None:
        return None
    try:
        from . import _run_kernels as R
        from .runs import _selfcheck as run_selfcheck

        run_selfcheck(R)
    except Exception as err:  # noqa: BLE001 - the Python run search runs
        log.warning("compiled run search unavailable (%s); the Python one runs",
                    f"{type(err).__name__}: {err}".splitlines()[0][:200])
        return None
    _run_mod = R
    return R


def run_kernels_loaded() -> bool:
    """Whether the run search's kernels are already loaded in this process (no start to pay)."""
    return _run_mod is not None


def why_not() -> str:
    """Why :func:`kernels` returned None ("" when it did not, or was not asked yet)."""
    return _why_not


def reset() -> None:
    """Forget :func:`kernels`' answer (tests switch ``ASMPLAN_COMPILED``)."""
    global _kernels_mod, _tried, _why_not, _run_mod, _run_tried
    _kernels_mod, _tried, _why_not = None, False, ""
    _run_mod, _run_tried = None, False


def unsupported(problem: Problem, cp: Compiled) -> str:
    """Why the compiled search cannot run this (problem, objective); "" when it can."""
    if cp.uses_setup:
        return "set-up times"
    if cp.consec:
        return "consecutive interference"
    if cp.rule is not None or cp.wl:
        return "the levels term"
    if problem.aux:
        return "auxiliary resources"
    if problem.gravity is not None and problem.options.require_stability:
        return "support under gravity"
    if len(problem.direction_names) > MAX_ITEMS or len(cp.tool_names) > MAX_ITEMS:
        return f"more than {MAX_ITEMS} directions or tools"
    if not (math.isfinite(cp.cd) and math.isfinite(cp.ct) and math.isfinite(cp.ws)):
        return "a weight that is not finite"
    return ""


def use_compiled(problem: Problem, cp: Compiled, engine: str = "auto", deadline: float | None = None):
    """The kernels module when the compiled search should run from the start, else None.

    engine: "python" never; "compiled" whenever it covers the problem (compiling the
    kernels first if the cache is cold: seconds); "auto" when the kernels are loaded in
    this process already (else the Python search starts and :func:`switch` may hand over).
    """
    if engine == "python" or unsupported(problem, cp):
        return None
    if engine == "compiled" or _kernels_mod is not None:
        return kernels()
    return None


def may_switch(problem: Problem, cp: Compiled, engine: str = "auto") -> bool:
    """Whether a Python search of ``engine="auto"`` should call :func:`switch` once it has
    run ``AUTO_SWITCH_S``."""
    return engine == "auto" and not _tried and not unsupported(problem, cp)


def switch(deadline: float | None = None):
    """The kernels, for a Python search that has run ``AUTO_SWITCH_S`` (``engine="auto"``),
    when they load without compiling (numba's cache holds them) and, under a deadline, at
    least ``AUTO_MIN_LEFT_S`` is left; else None (the Python search goes on). Loading
    costs numba's start, 0.5-1.2 s once per process (import and first call, measured on the
    loaded 2-core machine), which a search shorter than ``AUTO_SWITCH_S`` never pays;
    compiling costs 45-105 s, which no search pays (bootstrap.sh does it once)."""
    if _kernels_mod is not None:
        return _kernels_mod
    if _tried:
        return None
    if deadline is not None and deadline - time.perf_counter() < AUTO_MIN_LEFT_S:
        return None
    if not cache_ready():
        log.info("compiled A*: numba's cache is cold (run python -m asmplan.planner.compiled"
                 " --warm); the Python search goes on")
        return None
    return kernels()


def cache_ready() -> bool:
    """Whether numba's on-disk cache holds the A* kernel for this source (so loading it needs
    no compilation). Reads numba's cache index (not a public API: False when that fails)."""
    if os.environ.get(ENV, "1").strip() == "0":
        return False
    try:
        from . import _kernels as K

        return bool(K.astar_run._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - no numba, caching off, or numba's internals moved
        return False


# ------------------------------------------------------------------ tables
def nwords(n: int) -> int:
    return max(1, (n + 63) // 64)


def words(mask: int, W: int) -> np.ndarray:
    """The bitset ``mask`` as W little-endian uint64 words."""
    return np.frombuffer(int(mask).to_bytes(8 * W, "little"), dtype="<u8").astype(np.uint64)


def to_int(w: np.ndarray) -> int:
    return int.from_bytes(np.ascontiguousarray(w, dtype="<u8").tobytes(), "little")


def word_rows(masks, W: int) -> np.ndarray:
    """(len(masks), W) uint64 words of int masks (one join of their bytes: 8,000 masks of
    8,000 bits in a few milliseconds)."""
    if not len(masks):
        return np.zeros((0, W), dtype=np.uint64)
    nb = 8 * W
    raw = b"".join(int(m).to_bytes(nb, "little") for m in masks)
    return np.frombuffer(raw, dtype="<u8").astype(np.uint64).reshape(len(masks), W)


def _ragged(lists) -> tuple[np.ndarray, np.ndarray]:
    start = np.zeros(len(lists) + 1, dtype=np.int64)
    flat: list = []
    for k, x in enumerate(lists):
        flat.extend(x)
        start[k + 1] = len(flat)
    return start, np.asarray(flat, dtype=np.int64) if flat else np.zeros(0, dtype=np.int64)


def _blocking(problem: Problem, W: int) -> np.ndarray:
    """Per direction and part, the parts that block it (geometry and grasp resources) as
    (D, n, W) words; one empty direction where the problem has none."""
    D = len(problem.direction_names)
    block = np.zeros((max(D, 1), problem.n, W), dtype=np.uint64)
    for a in range(D):
        ms = list(problem.block_mask[a])
        if problem.grasp_block is not None:
            ms = [x | y for x, y in zip(ms, problem.grasp_block[a], strict=True)]
        block[a] = word_rows(ms, W)
    return block


def tables(problem: Problem, cp: Compiled) -> tuple:
    """The kernels' tables of (problem, objective): a tuple whose layout ``_kernels`` unpacks.

    0 pred (n, W), 1-2 OR groups (start, masks), 3 liaison, 4 support, 5 tool access
    (n, W each), 6 blocking (D, n, W: geometry and grasp resources), 7-8 allowed directions
    (start, flat), 9 may start, 10 own cost, 11 stability credits' row starts (their
    (part, value) pairs are 29), 12-14 tool options
    (start, tool index or -1, extra cost), 15 per-part least cost, 16 parts by fewest
    directions, 17-19 direction options (start, bit, blocking mask), 20 tooled parts by
    fewest tools, 21 tool sets, 22-25 direction and tool chains (start, parts), 26 direction
    sets, 27 flags (liaison, support, tool access, one direction per move, direction
    families, stability credits), 28 (change cost of a direction, of a tool, stability
    weight), 29 the stability credits' (supporting part, value) pairs.
    """
    n, W = problem.n, nwords(problem.n)
    o = problem.options
    pred = word_rows(problem.pred_mask, W)
    or_start, _ = _ragged(problem.or_mask or [[] for _ in range(n)])
    or_flat = [g for gs in (problem.or_mask or [[] for _ in range(n)]) for g in gs]
    or_masks = word_rows(or_flat, W) if or_flat else np.zeros((0, W), dtype=np.uint64)
    use_lia = bool(o.require_liaison and problem.liaison_mask is not None)
    use_sup = bool(o.require_stability and problem.support_mask is not None)
    use_tb = problem.tool_block_mask is not None
    zero = [0] * n
    liaison = word_rows(problem.liaison_mask if use_lia else zero, W)
    support = word_rows(problem.support_mask if use_sup else zero, W)
    toolblock = word_rows(problem.tool_block_mask if use_tb else zero, W)
    block = _blocking(problem, W)
    allowed_start, allowed_dirs = _ragged(problem.allowed)
    can_start = np.array([problem.can_start(i) for i in range(n)], dtype=np.int64)
    own = np.asarray(cp.own, dtype=np.float64)
    # stability credits: per part its (supporting part, value) pairs (Compiled.supp), as
    # ragged rows (start; pairs), not an (n, n) matrix (512 MB at 8,000 parts)
    sv_start, _ = _ragged(cp.supp)
    sv_pairs = np.array([(j, v) for x in cp.supp for j, v in x], dtype=np.int64).reshape(-1, 2)
    ti_start, ti_tool = _ragged([[tt for tt, _ in x] for x in cp.tool_iter])
    ti_extra = np.asarray([xt for x in cp.tool_iter for _, xt in x], dtype=np.float64)
    base_lb = np.asarray(cp.base_lb, dtype=np.float64)
    dir_order = np.asarray(cp.dir_order, dtype=np.int64)
    dopt_start, dopt_bit = _ragged([[bit for bit, _ in x] for x in cp.dir_opts])
    dopt_mask = word_rows([m for x in cp.dir_opts for _, m in x], W)
    tool_order = np.asarray(cp.tool_order, dtype=np.int64)
    tool_mask = np.asarray(cp.tool_mask, dtype=np.int64)
    dch_start, dch_parts = _ragged(cp.dir_chains)
    tch_start, tch_parts = _ragged(cp.tool_chains)
    dir_masks = np.asarray(cp.dir_masks, dtype=np.int64)
    flags = np.array([use_lia, use_sup, use_tb, cp.free_d, cp.want_d, bool(cp.ws and any(cp.supp))],
                     dtype=np.int64)
    scal = np.array([cp.cd, cp.ct, cp.ws], dtype=np.float64)
    P = (pred, or_start, or_masks, liaison, support, toolblock, block, allowed_start, allowed_dirs,
         can_start, own, sv_start, ti_start, ti_tool, ti_extra, base_lb, dir_order, dopt_start, dopt_bit,
         dopt_mask, tool_order, tool_mask, dch_start, dch_parts, tch_start, tch_parts, dir_masks,
         flags, scal, sv_pairs)
    return tuple(np.ascontiguousarray(x) for x in P)


# ------------------------------------------------------------- the fast scorer
def scorer_unsupported(fc) -> str:
    """Why the compiled scorer cannot stand in for ``FastCost.cost`` (``fc``); "" when it can."""
    p = fc.problem
    if not fc.ok:
        return "the fast scorer declined"
    if p.aux:
        return "auxiliary resources"
    if p.setup_s and fc.w_time:
        return "set-up times"
    if p.gravity is not None and p.options.require_stability:
        return "support under gravity"
    tools = {t for c in p.tool_candidates for t in c}
    if len(p.direction_names) > MAX_ITEMS or len(tools) > 4 * MAX_ITEMS:
        return "too many directions or tools"
    return ""


def scorer(fc):
    """A function ``sequence -> (cost, feasible)`` equal to ``fc.cost`` (a
    :class:`.fastscore.FastCost`) by the compiled ``score`` kernel, or None: when the
    kernels are not loaded in this process (a metaheuristic's budget never pays numba's
    start), or :func:`scorer_unsupported` says why not."""
    K = _kernels_mod
    if K is None or scorer_unsupported(fc):
        return None
    p = fc.problem
    n, W = p.n, nwords(p.n)
    o = p.options
    use_lia = bool(o.require_liaison and p.liaison_mask is not None)
    use_sup = bool(o.require_stability and p.support_mask is not None)
    use_tb = p.tool_block_mask is not None
    zero = [0] * n
    or_lists = p.or_mask or [[] for _ in range(n)]
    or_start, _ = _ragged(or_lists)
    or_flat = [g for gs in or_lists for g in gs]
    block = _blocking(p, W)
    allowed_start, allowed_dirs = _ragged(p.allowed)
    names = sorted({t for c in p.tool_candidates for t in c})
    index = {t: k for k, t in enumerate(names)}
    opts = [fc.tool_opts[i] or [] for i in range(n)]
    to_start, to_tool = _ragged([[index[t] for t, _ in x] for x in opts])
    to_cost = np.asarray([c for x in opts for _, c in x], dtype=np.float64)
    w_stab = fc.w_stab if fc.sv is not None else 0.0
    # FastCost's own (n, n) matrix (no copy); a dummy when the term is off
    sv = np.asarray(fc.sv, dtype=np.float64) if w_stab else np.zeros((1, 1))
    F = (
        word_rows(p.pred_mask, W), or_start,
        word_rows(or_flat, W) if or_flat else np.zeros((0, W), dtype=np.uint64),
        word_rows(p.liaison_mask if use_lia else zero, W), word_rows(p.support_mask if use_sup else zero, W),
        word_rows(p.tool_block_mask if use_tb else zero, W), block, allowed_start, allowed_dirs,
        np.array([p.can_start(i) for i in range(n)], dtype=np.int64),
        np.array([use_lia, use_sup, use_tb], dtype=np.int64),
        np.array([sum(1 << a for a in al) for al in p.allowed], dtype=np.int64),
        to_start, to_tool, to_cost, np.asarray(fc.untooled_time, dtype=np.float64),
        np.array([x is not None for x in fc.tool_opts], dtype=np.int64), sv,
        np.array([fc.w_dir, fc.w_tool, w_stab, fc.w_feas, fc.constant], dtype=np.float64),
        np.int64(len(names)),
    )
    F = tuple(np.ascontiguousarray(x) if isinstance(x, np.ndarray) and x.ndim else x for x in F)
    kernel = K.score

    def cost(sequence) -> tuple[float, bool]:
        total, n_inf = kernel(F, np.asarray(sequence, dtype=np.int64))
        return float(total), n_inf == 0

    return cost


# ------------------------------------------------------------- one state
def bound(K, P, n: int, placed: int, d: int = -1, t: int = -1) -> float:
    """The compiled ``Compiled.h(placed, -1, d, t)``."""
    return float(K.bound(P, words(placed, nwords(n)), np.int64(d), np.int64(t)))


def moves(K, P, n: int, placed: int) -> list[tuple[int, list[int]]]:
    """The compiled ``Problem.feasible_moves(placed)``."""
    part = np.empty(n, dtype=np.int64)
    start = np.empty(n + 1, dtype=np.int64)
    dirs = np.empty(max(P[8].shape[0], 1), dtype=np.int64)
    k = K.moves(P, words(placed, nwords(n)), np.int64(n), part, start, dirs)
    return [(int(part[j]), [int(x) for x in dirs[start[j]:start[j + 1]]]) for j in range(k)]


# ------------------------------------------------------------------ search
class Search:
    """The A* open list and state tables of one search, in numpy arrays the kernel fills."""

    def __init__(self, K, P: tuple, n: int, h0: float, cap: int = 1 << 12):
        self.K, self.P, self.n, self.W = K, P, n, nwords(n)
        W = self.W
        self.slots = np.full(2 * cap, -1, dtype=np.int64)
        self.set_keys = np.zeros((cap, W), dtype=np.uint64)
        self.set_head = np.full(cap, -1, dtype=np.int64)
        i64 = [np.zeros(cap, dtype=np.int64) for _ in range(7)]
        self.st = [i64[0], i64[1], i64[2], np.zeros(cap), i64[3], i64[4], i64[5], i64[6], np.zeros(cap, dtype=np.int64)]
        self.heap = [np.zeros(cap), np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64), np.zeros(cap),
                     np.zeros(cap, dtype=np.int64)]
        # the start: set 0 (nothing placed), state 0 (no direction, no tool), cost 0
        st_set, st_d, st_t, st_g, st_par, st_part, st_dir, st_tool, st_next = self.st
        s, _ = K.find_set(self.slots, self.set_keys, self.set_keys[0])
        self.slots[s] = 0
        self.set_head[0] = 0
        st_d[0] = st_t[0] = st_par[0] = st_part[0] = st_dir[0] = st_tool[0] = st_next[0] = -1
        # counters: goal, expanded, generated, nsets, nstates, heap size, push counter
        self.out = np.array([-1, 0, 0, 1, 1, 0, 0], dtype=np.int64)
        if math.isfinite(h0):
            self.out[5] = 1
            self.heap[0][0] = h0

    def _grow(self) -> None:
        def bigger(a):
            b = np.zeros((2 * a.shape[0],) + a.shape[1:], dtype=a.dtype)
            b[: a.shape[0]] = a
            return b

        self.set_keys = bigger(self.set_keys)
        self.set_head = bigger(self.set_head)
        self.st = [bigger(a) for a in self.st]
        self.heap = [bigger(a) for a in self.heap]
        self.slots = np.full(2 * self.set_keys.shape[0], -1, dtype=np.int64)
        self.K.rehash(self.slots, self.set_keys, np.int64(self.out[3]))

    def run(self, best_cost: float, max_states: int, deadline: float | None, dominate: bool) -> int:
        """Search until a status other than RUNNING and GROW; -1 when the deadline passed."""
        K = self.K
        limit = 16
        while True:
            t0 = time.perf_counter()
            st = K.astar_run(self.P, (self.slots, self.set_keys, self.set_head, *self.st), tuple(self.heap),
                             np.int64(self.n), float(best_cost), np.int64(max_states), np.int64(limit),
                             bool(dominate), self.out)
            if st == K.GROW:
                self._grow()
                continue
            if st != K.RUNNING:
                return int(st)
            now = time.perf_counter()
            if deadline is not None and now > deadline:
                return -1
            # about 5 ms between looks at the clock
            took = now - t0
            if took < 0.002:
                limit = min(limit * 2, 1 << 20)
            elif took > 0.01:
                limit = max(limit // 2, 1)

    # ------------------------------------------------------------- reading
    @property
    def expanded(self) -> int:
        return int(self.out[1])

    @property
    def generated(self) -> int:
        return int(self.out[2])

    @property
    def states(self) -> int:
        return int(self.out[4])

    def state(self, idx: int) -> tuple[int, int, int, int, int]:
        """exact.astar's state tuple (placed, last part, direction, tool, merge context)."""
        st_set, st_d, st_t = self.st[0], self.st[1], self.st[2]
        return (to_int(self.set_keys[st_set[idx]]), -1, int(st_d[idx]), int(st_t[idx]), 0)

    def g(self, idx: int) -> float:
        return float(self.st[3][idx])

    def path(self, idx: int) -> list[tuple[int, int, int]]:
        """(part, direction, tool) steps from the start to state ``idx``."""
        st_par, st_part, st_dir, st_tool = self.st[4], self.st[5], self.st[6], self.st[7]
        out = []
        while st_par[idx] >= 0:
            out.append((int(st_part[idx]), int(st_dir[idx]), int(st_tool[idx])))
            idx = int(st_par[idx])
        out.reverse()
        return out

    def open_entries(self, k: int) -> list[tuple[float, float, int]]:
        """The ``k`` smallest open entries as (f, g, state index), in heap order (stale ones
        included, as ``heapq.nsmallest`` gives them)."""
        size = int(self.out[5])
        hf, hnd, hcnt, hg, hidx = (a[:size] for a in self.heap)
        order = np.lexsort((hcnt, hnd, hf))[:k]
        return [(float(hf[j]), float(hg[j]), int(hidx[j])) for j in order]

    def open_min(self) -> float:
        size = int(self.out[5])
        return float(self.heap[0][:size].min()) if size else math.inf


def _selfcheck(K) -> None:
    """Compile (or load) every kernel on a 3-part problem and check one answer."""
    from ..model import Model, PartInfo
    from .objective import Objective

    prec = np.zeros((3, 3), dtype=bool)
    prec[1, 0] = prec[2, 1] = True
    p = Problem.from_model(Model(parts=[PartInfo(f"w{k}") for k in range(3)], precedence=prec))
    from .bounds import compile_problem

    cp = compile_problem(p, Objective())
    P = tables(p, cp)
    s = Search(K, P, p.n, bound(K, P, p.n, 0))
    st = s.run(math.inf, 1000, None, True)
    if st != K.GOAL or [x[0] for x in s.path(int(s.out[0]))] != [0, 1, 2]:
        raise RuntimeError(f"compiled A* self-check failed (status {st})")
    if moves(K, P, p.n, 1) != [(1, list(p.allowed[1]))]:
        raise RuntimeError("compiled move generator self-check failed")
    from .fastscore import FastCost

    global _kernels_mod
    saved, _kernels_mod = _kernels_mod, K  # scorer() builds only with the kernels loaded
    try:
        fc = FastCost(p, Objective())
        fast = scorer(fc)
    finally:
        _kernels_mod = saved
    if fast is None or fast([0, 1, 2]) != fc.cost([0, 1, 2]) or fast([2, 1, 0]) != fc.cost([2, 1, 0]):
        raise RuntimeError("compiled scorer self-check failed")
    path = np.zeros((3, 3), dtype=np.int64)
    for lazy, deadline in ((False, -1.0), (True, time.perf_counter() + 60.0)):
        ok, _, steps = K.dive(P, words(0, 1), np.int64(-1), np.int64(-1), 0.0, np.int64(3), np.int64(100),
                              math.inf, deadline, lazy, True, path)
        if not ok or steps != 3 or list(path[:, 0]) != [0, 1, 2]:
            raise RuntimeError("compiled dive self-check failed")


def warm() -> float:
    """Compile the kernels into numba's cache (or load them); seconds taken."""
    t0 = time.perf_counter()
    if kernels() is None:
        raise SystemExit(f"compiled A*: unavailable ({why_not()})")
    if run_kernels() is None:
        raise SystemExit("compiled run search: unavailable (see the warning above)")
    return time.perf_counter() - t0


if __name__ == "__main__":  # python -m asmplan.planner.compiled --warm
    if sys.argv[1:] != ["--warm"]:
        raise SystemExit("usage: python -m asmplan.planner.compiled --warm")
    print(f"compiled A*: kernels ready in {warm():.2f} s")
