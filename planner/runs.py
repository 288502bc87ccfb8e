"""Run search: plans built one run at a time, exact on monotone problems with change costs.

Under the change-count objectives a sequence's cost depends only on its runs:
maximal stretches of steps with one direction and one tool (a label ``(a, b)``);
each boundary costs a direction change, a tool change or both. Read backwards
(disassembly, DESIGN.md; seed 002 s. 3.1) on a monotone problem
(:func:`.greedy.is_monotone`: removing a part only makes the others easier to
remove), a run's label once chosen, removing every part that can come out along
``a`` with tool ``b``, one after another until none can (the label's *closure*),
is never worse than removing fewer:

    Let a feasible disassembly have runs ``R1 .. Rm`` with labels ``L1 .. Lm``.
    Closing ``L1 .. Lk`` in turn removes at least ``R1 .. Rk``: if a part of
    ``R(k+1)`` stayed, the first such part ``r`` (in the sequence's order) had, when
    the sequence removed it, at least the parts the closure leaves (everything the
    sequence removed before it is gone) around it, so it could come out along the
    label's direction then and can now. So the closures of the same labels remove
    everything, with no more changes (a label whose closure is empty is skipped,
    which by the triangle inequality of the change costs never costs more).

So the optimum is the cheapest string of labels whose closures remove every part:
a shortest path over states ``(remaining parts, label in hand)`` with at most one
transition per label, where a part-by-part search (:mod:`.exact`) has one per part
and direction and many more states. :func:`search` runs it as A* (exact, with the
smallest open bound as a proven lower bound when the budget ends) and
:func:`beam` as a beam search (the best ``width`` states per run, scored by cost
plus the plan's cost per remaining part): plans far better than part-by-part
greedy and local search at 100-500 parts, in a fraction of their time.

It applies (:func:`applies`) when the problem is monotone and every cost that
depends on the order is a direction or tool change with a non-negative price: no
set-up times, tool-dependent times, stability credits, auxiliary resources or
levels. A part with no tool keeps the tool in hand (any label's tool serves it);
with a zero direction-change cost the runs are of tools alone and a part may come
out along any direction it can (likewise with a zero tool-change cost).
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from . import compiled
from .bounds import Compiled, ancestors, compile_problem
from .greedy import is_monotone
from .objective import Objective, evaluate
from .problem import Problem, bits, successor_masks

#: time to go from which :func:`widening` loads the compiled beam (numba's start, about 1 s)
LOAD_FOR_S = 2.5
#: ``engine="auto"``: the Python A* over runs hands over to the compiled one after this long
#: (random_model(40, seed=1)'s proof takes 0.9 s in Python: at 1 s it sometimes paid the start)
SWITCH_S = 1.5


def applies(problem: Problem, objective: Objective, cp: Compiled | None = None) -> str | None:
    """None when run search is exact for ``objective`` on ``problem``; else why not."""
    if not is_monotone(problem):
        return "a predicate breaks monotony (liaison, support, OR groups, resources or consecutive rules)"
    cp = cp or compile_problem(problem, objective)
    if cp.rule is not None or cp.wl:
        return "the levels term depends on the order of parts"
    if cp.uses_setup:
        return "set-up times depend on the previous part"
    if cp.ws and problem.support_value is not None and problem.support_value.any():
        return "the stability term depends on the placed set"
    if cp.wr and problem.aux:
        return "the auxiliary-resource term depends on the placed set"
    if any(x for row in cp.tool_extra for x in row):
        return "a part's time depends on the tool it is fastened with"
    if cp.cd < 0 or cp.ct < 0:
        return "a change has a negative cost"
    if any(not problem.allowed[i] for i in range(problem.n)):
        return "a part has no direction it may take"
    return None


class Tables:
    """Per-part masks of the disassembly under each label group.

    ``groups[g]``: the directions of direction group ``g`` (one each, or all of them when
    direction changes cost nothing); ``need[g][i]``: per direction of the group allowed to
    ``i``, the parts that must be gone before ``i`` can come out along it (its blockers
    along it, the parts that need ``i`` before them, the parts in its fastening tool's way).
    ``tools[b]``: the parts tool group ``b`` serves.
    """

    def __init__(self, problem: Problem, cp: Compiled):
        n = problem.n
        self.n = n
        self.base = problem.base
        self.cd = max(cp.cd, 0.0)
        self.ct = max(cp.ct, 0.0)
        succ = successor_masks(problem.pred_mask)
        tb = problem.tool_block_mask
        D = len(problem.direction_names)
        per_dir: list[list[int | None]] = [[None] * n for _ in range(D)]
        for i in range(n):
            other = succ[i] | (tb[i] if tb is not None else 0)
            for bit, m in cp.dir_opts[i]:
                per_dir[bit.bit_length() - 1][i] = (m | other) & ~(1 << i)
        self.groups = [[a] for a in range(D)] if self.cd > 0 else [list(range(D))]
        self.group_dirs = [g[0] if len(g) == 1 else -1 for g in self.groups]
        self.need: list[list[tuple[int, ...]]] = []
        self.cand_dir: list[int] = []
        for g in self.groups:
            rows = []
            cm = 0
            for i in range(n):
                opts = tuple(per_dir[a][i] for a in g if per_dir[a][i] is not None)
                rows.append(opts)
                if opts:
                    cm |= 1 << i
            self.need.append(rows)
            self.cand_dir.append(cm)
        T = len(cp.tool_names)
        toolless = sum(1 << i for i in range(n) if cp.tools[i] == [-1])
        if self.ct > 0 and T > 0:
            self.tools = [toolless | sum(1 << i for i in range(n) if b in cp.tools[i]) for b in range(T)]
            self.tool_names = list(cp.tool_names)
        else:
            self.tools = [(1 << n) - 1]
            self.tool_names = [None]
        # dep[j]: parts whose removal may wait on j
        dep = [0] * n
        for rows in self.need:
            for i, opts in enumerate(rows):
                for m in opts:
                    for j in bits(m):
                        dep[j] |= 1 << i
        self.dep = dep
        self.can_start = [problem.can_start(i) for i in range(n)]
        self._families(problem, cp, per_dir)
        self.arrays: tuple | None = None  # the compiled kernels' copy (kernel_tables)

    def _families(self, problem: Problem, cp: Compiled, per_dir: list[list[int | None]]) -> None:
        """The bound's data: per part the directions it may ever come out along (never one its
        predecessors, which stay until it is out, block) and its tools, fewest first."""
        n = self.n
        got = ancestors(list(problem.pred_mask))
        # (a precedence cycle: no plan at all; the direct predecessors keep the bound valid)
        anc = got[1] if got is not None else list(problem.pred_mask)
        if self.base is not None:
            anc = [m | (1 << self.base if i != self.base else 0) for i, m in enumerate(anc)]
        self.ever_dir = [0] * n
        for i in range(n):
            for a, row in enumerate(per_dir):
                if row[i] is not None and not (row[i] & anc[i] & ~(1 << i)):
                    self.ever_dir[i] |= 1 << a
        self.dir_order = sorted(range(n), key=lambda i: self.ever_dir[i].bit_count())
        self.dir_full = 0
        for m in self.ever_dir:
            self.dir_full |= m
        self.tool_mask = [sum(1 << b for b in range(len(self.tools)) if self.tools[b] >> i & 1) for i in range(n)]
        full_t = (1 << len(self.tools)) - 1
        self.tool_order = sorted((i for i in range(n) if self.tool_mask[i] != full_t),
                                 key=lambda i: self.tool_mask[i].bit_count())

    def closure(self, rem: int, g: int, b: int, order: list[int] | None = None, start: int | None = None) -> int:
        """What remains after removing, along group ``g`` with tool ``b``, every part that can
        come out, one after another; the parts in ``order`` as removed. ``start``: the parts
        to try first (default: every candidate; the others are tried when a removal frees them)."""
        cand = self.cand_dir[g] & self.tools[b] & rem
        need = self.need[g]
        base = self.base
        work = cand if start is None else cand & start
        while work:
            low = work & -work
            work ^= low
            if not rem & low:
                continue
            i = low.bit_length() - 1
            rest = rem ^ low
            if not rest:
                if not self.can_start[i]:
                    continue
            elif i == base:
                continue
            else:
                for m in need[i]:
                    if not m & rest:
                        break
                else:
                    continue
            rem = rest
            cand ^= low
            if order is not None:
                order.append(i)
            work |= self.dep[i] & cand
            if base is not None and rem == 1 << base:
                work |= cand & rem
        return rem

    def change(self, g0: int, b0: int, g: int, b: int) -> float:
        if g0 < 0:
            return 0.0
        return (self.cd if g != g0 else 0.0) + (self.ct if b != b0 else 0.0)

    def h(self, rem: int, g: int, b: int) -> float:
        """A lower bound on the changes still to come: families of remaining parts whose
        possible directions (tools) are pairwise disjoint each need one (less the one in hand)."""
        v = 0.0
        if self.cd > 0:
            k, u = _family(self.dir_order, self.ever_dir, rem, self.dir_full)
            if k:
                d = self.group_dirs[g] if g >= 0 else -1
                v += self.cd * (k - 1 if d < 0 or u >> d & 1 else k)
        if self.ct > 0 and len(self.tools) > 1:
            k, u = _family(self.tool_order, self.tool_mask, rem, (1 << len(self.tools)) - 1)
            if k:
                v += self.ct * (k - 1 if b < 0 or u >> b & 1 else k)
        return v

    def _removable(self, g: int, i: int, rem: int) -> bool:
        rest = rem & ~(1 << i)
        if not rest:
            return self.can_start[i]
        if i == self.base:
            return False
        for m in self.need[g][i]:
            if not m & rest:
                return True
        return False

    def free(self, rem: int, prev: tuple[int, ...] | None = None, gone: int = 0) -> tuple[int, ...]:
        """Per direction group, the remaining parts that can come out along it now: from
        scratch, or from ``prev`` (those of a state that had ``gone`` too; monotony: a part
        free there is free here, and only a part waiting on one of ``gone`` may newly be)."""
        out = []
        if prev is None:
            check = [self.cand_dir[g] & rem for g in range(len(self.groups))]
        else:
            dep = 0
            x = gone
            while x:
                low = x & -x
                x ^= low
                dep |= self.dep[low.bit_length() - 1]
            if self.base is not None and rem == 1 << self.base:
                dep |= rem
            check = [self.cand_dir[g] & rem & dep & ~prev[g] for g in range(len(self.groups))]
        for g, x in enumerate(check):
            f = prev[g] & rem if prev is not None else 0
            while x:
                low = x & -x
                x ^= low
                if self._removable(g, low.bit_length() - 1, rem):
                    f |= low
            out.append(f)
        return tuple(out)

    def labels(self, free: tuple[int, ...]):
        """The labels ``(g, b)`` whose closure removes something (``free``: :meth:`free`)."""
        for g, f in enumerate(free):
            if f:
                for b, tm in enumerate(self.tools):
                    if tm & f:
                        yield g, b


def _family(order: list[int], masks: list[int], rem: int, full: int) -> tuple[int, int]:
    """A greedy family of remaining parts (in ``order``, fewest bits first) with pairwise
    disjoint ``masks``: its size and the union of its masks (once that is ``full`` no later
    part, whose mask is not empty, can join)."""
    k = u = 0
    for i in order:
        if rem >> i & 1:
            m = masks[i]
            if not m & u:
                u |= m
                k += 1
                if u == full:
                    break
    return k, u


@dataclass
class RunOutcome:
    """A run search's plan (assembly order) and what it proved."""

    sequence: list[int] | None
    cost: float  # the changes' cost of the plan, as evaluated (inf: none found)
    lower_bound: float  # on the changes' cost (-inf: nothing proven)
    optimal: bool
    states: int
    complete: bool  # the search ran to its end (not cut short)
    elapsed_s: float
    exhaustive: bool = False  # a beam that never left a state out (no wider one finds more)


def _unwind(node) -> list[int]:
    runs = []
    while node is not None:
        order, node = node
        runs.append(order)
    seq = [i for order in reversed(runs) for i in order]
    return seq[::-1]  # removal order reversed: the assembly order


def beam(problem: Problem, objective: Objective, width: int, deadline: float,
         cp: Compiled | None = None, tables: Tables | None = None, upper: float = math.inf,
         rng: np.random.Generator | None = None, rate: float | None = None,
         noise: float = 0.0, engine: str = "auto") -> RunOutcome:
    """Beam search over runs: per run the ``width`` best states (cost plus ``rate``, the cost
    per part of the best plan known, times the parts left; ``rng`` breaks ties at random, and
    with ``noise`` adds a uniform jitter of up to that many cost units: other beams), every
    label from each. Returns the cheapest complete plan below ``upper`` (None when none, or out of
    time before one). ``engine``: "python" (this loop), "compiled" (:mod:`._run_kernels`, one
    call a run; the same states, selection and plan) or "auto"
    (compiled when the kernels are loaded in this process: a beam never pays numba's start)."""
    t0 = time.perf_counter()
    cp = cp or compile_problem(problem, objective)
    tb = tables or Tables(problem, cp)
    n = problem.n
    if rate is None:
        rate = upper / n if math.isfinite(upper) else 0.3
    if engine != "python":
        R = compiled.run_kernels() if engine == "compiled" or compiled.run_kernels_loaded() else None
        if R is not None:
            return _beam_compiled(problem, objective, width, deadline, cp, tb, upper, rng, rate, noise, R)
    best_cost, best_node = math.inf, None
    # state (remaining, group, tool) -> (cost, path node, the parent's free sets, parts gone since)
    layer: dict[tuple[int, int, int], tuple] = {(problem.full, -1, -1): (0.0, None, None, 0)}
    states = 0
    complete = True
    cut = False
    while layer:
        nxt: dict[tuple[int, int, int], tuple] = {}
        for (rem, g0, b0), (cost, node, pfree, gone) in layer.items():
            states += 1
            free = tb.free(rem, pfree, gone)
            for g, b in tb.labels(free):
                if g == g0 and b == b0:
                    continue
                c2 = cost + tb.change(g0, b0, g, b)
                if c2 >= min(best_cost, upper):
                    continue
                order: list[int] = []
                r2 = tb.closure(rem, g, b, order, free[g])
                if not r2:
                    best_cost, best_node = c2, (tuple(order), node)
                    continue
                key = (r2, g, b)
                old = nxt.get(key)
                if old is None or c2 < old[0]:
                    nxt[key] = (c2, (tuple(order), node), free, rem & ~r2)
        if time.perf_counter() > deadline:
            complete = False
            break
        lam = rate
        items = list(nxt.items())
        if len(items) > width:
            cut = True
            jitter = rng.random(len(items)) * max(noise, 1e-6) if rng is not None else np.zeros(len(items))
            score = [v[0] + lam * k[0].bit_count() + e for (k, v), e in zip(items, jitter, strict=True)]
            keep = np.argpartition(np.asarray(score), width - 1)[:width]
            items = [items[int(k)] for k in keep]
        layer = dict(items)
    seq = _unwind(best_node) if best_node is not None else None
    if seq is not None:  # the order may cost less than its runs' labels say (other directions, tools)
        best_cost = min(best_cost, changes_cost(problem, objective, seq, cp))
    return RunOutcome(seq, best_cost, -math.inf, False, states, complete, time.perf_counter() - t0,
                      complete and not cut)


def _beam_compiled(problem: Problem, objective: Objective, width: int, deadline: float, cp: Compiled,
                   tb: Tables, upper: float, rng: np.random.Generator | None, rate: float, noise: float,
                   R) -> RunOutcome:
    t0 = time.perf_counter()
    NR, opt_start, CD, TM, DEP, can_start, base, n, HD, cd, ct, W = kernel_tables(tb)
    G, NT = CD.shape[0], TM.shape[0]
    cap = max(1, width) * G * NT
    lkeys = np.zeros((1, W + 1), dtype=np.uint64)
    lkeys[0, :W] = compiled.words(problem.full, W)
    lcost = np.zeros(1)
    ckeys = np.zeros((cap, W + 1), dtype=np.uint64)
    ccost = np.zeros(cap)
    cparent = np.zeros(cap, dtype=np.int64)
    clabel = np.zeros(cap, dtype=np.int64)
    slots = np.full(1 << max(4, (2 * cap - 1).bit_length()), -1, dtype=np.int64)
    best = np.array([upper, -1.0, -1.0])
    parents: list[np.ndarray] = []  # per layer kept: the parent's index in the layer before, the label
    labels: list[np.ndarray] = []
    found = None  # (layer, parent index, label) of the best plan
    states = 0
    complete = True
    cut = False
    while lkeys.shape[0]:
        before = best[0]
        m = R.beam_layer(NR, opt_start, CD, TM, DEP, can_start, base, n, cd, ct, lkeys, lcost,
                         lkeys.shape[0], ckeys, ccost, cparent, clabel, slots, best)
        states += lkeys.shape[0]
        if best[0] < before:
            found = (len(parents), int(best[1]), int(best[2]))
        if time.perf_counter() > deadline:
            complete = False
            break
        if not m:
            break
        score = ccost[:m] + rate * np.bitwise_count(ckeys[:m, :W]).sum(axis=1)
        if rng is not None:
            score = score + rng.random(m) * max(noise, 1e-6)
        cut = cut or m > width
        keep = np.argpartition(score, width - 1)[:width] if m > width else np.arange(m)
        parents.append(cparent[keep].copy())
        labels.append(clabel[keep].copy())
        lkeys = ckeys[keep].copy()
        lcost = ccost[keep].copy()
    if found is None:
        return RunOutcome(None, math.inf, -math.inf, False, states, complete, time.perf_counter() - t0,
                          complete and not cut)
    layer, j, lab = found
    path = [lab]
    while layer > 0:
        layer -= 1
        path.append(int(labels[layer][j]))
        j = int(parents[layer][j])
    rem = problem.full
    order: list[int] = []
    for lab in reversed(path):
        rem = tb.closure(rem, lab // NT, lab % NT, order)
    assert rem == 0, "the compiled beam's plan does not remove every part"
    seq = order[::-1]
    cost = min(float(best[0]), changes_cost(problem, objective, seq, cp))
    return RunOutcome(seq, cost, -math.inf, False, states, complete, time.perf_counter() - t0,
                      complete and not cut)


def search(problem: Problem, objective: Objective, deadline: float, cp: Compiled | None = None,
           tables: Tables | None = None, upper: float = math.inf, incumbent: list[int] | None = None,
           max_states: int = 2_000_000, engine: str = "auto") -> RunOutcome:
    """A* over runs (exact on the problems :func:`applies` accepts): the cheapest string of
    labels whose closures remove everything. ``upper`` (the changes' cost of
    ``incumbent``, when given) prunes; when the search ends with no cheaper plan, the
    incumbent is optimal. Cut short by ``deadline`` or ``max_states``, the smallest
    open bound is a proven lower bound on the changes' cost.

    ``engine``: "python" (this loop, the reference), "compiled" (:mod:`._run_kernels`, numba;
    Python where it is unavailable) or "auto": compiled at once where the kernels are loaded
    in this process, else Python for :data:`SWITCH_S` (numba's start costs about a second:
    most searches that end sooner never pay it), then, unfinished, the compiled search from
    the start with the plan found as the bound to beat."""
    cp = cp or compile_problem(problem, objective)
    tb = tables or Tables(problem, cp)
    if (engine == "compiled" and compiled.run_kernels() is not None) or (engine == "auto" and compiled.run_kernels_loaded()):
        return _search_compiled(problem, tb, deadline, upper, incumbent, max_states)
    if engine != "auto":
        return _search_python(problem, objective, deadline, cp, tb, upper, incumbent, max_states)
    t0 = time.perf_counter()
    switch = t0 + SWITCH_S
    out = _search_python(problem, objective, min(deadline, switch), cp, tb, upper, incumbent, max_states)
    if out.complete or out.states >= max_states or time.perf_counter() >= deadline - 0.05:
        return out
    R = compiled.run_kernels()
    if time.perf_counter() >= deadline - 0.05:  # (loading the kernels took the time left)
        return out
    if R is None:
        got = _search_python(problem, objective, deadline, cp, tb, out.cost, out.sequence, max_states - out.states)
    else:
        got = _search_compiled(problem, tb, deadline, out.cost, out.sequence, max_states - out.states)
    lb = max(got.lower_bound, out.lower_bound)
    return RunOutcome(got.sequence, got.cost, min(lb, got.cost), got.optimal or lb >= got.cost - 1e-9,
                      out.states + got.states, got.complete, time.perf_counter() - t0)


def kernel_tables(tb: Tables) -> tuple:
    """The arrays :func:`._run_kernels.search_run` takes, from the Python tables (built once
    per tables: every beam of a widening and the search use the same)."""
    if tb.arrays is None:
        tb.arrays = _kernel_arrays(tb)
    return tb.arrays


def _kernel_arrays(tb: Tables) -> tuple:
    n = tb.n
    W = compiled.nwords(n)
    rows: list[int] = []
    opt_start = [0]
    for g in range(len(tb.groups)):
        for i in range(n):
            rows.extend(tb.need[g][i])
            opt_start.append(len(rows))
    NR = compiled.word_rows(rows, W)
    CD = compiled.word_rows(tb.cand_dir, W)
    TM = compiled.word_rows(tb.tools, W)
    HD = (np.array(tb.ever_dir, dtype=np.int64), np.array(tb.dir_order, dtype=np.int64),
          np.array(tb.tool_mask, dtype=np.int64), np.array(tb.tool_order, dtype=np.int64),
          np.array(tb.group_dirs, dtype=np.int64))
    DEP = compiled.word_rows(tb.dep, W)
    return (NR, np.array(opt_start, dtype=np.int64), CD, TM, DEP, np.array(tb.can_start, dtype=np.bool_),
            -1 if tb.base is None else int(tb.base), n, HD, float(tb.cd), float(tb.ct), W)


def _search_compiled(problem: Problem, tb: Tables, deadline: float, upper: float,
                     incumbent: list[int] | None, max_states: int, R=None) -> RunOutcome:
    if R is None:
        R = compiled.run_kernels()
    t0 = time.perf_counter()
    NR, opt_start, CD, TM, DEP, can_start, base, n, HD, cd, ct, W = kernel_tables(tb)
    cap = 1 << 14
    keys = np.zeros((cap, W + 1), dtype=np.uint64)
    cost = np.zeros(cap)
    parent = np.full(cap, -1, dtype=np.int64)
    label = np.full(cap, -1, dtype=np.int64)
    slots = np.full(2 * cap, -1, dtype=np.int64)
    # the heap (f, cost, minus the push counter, unused, state index): _kernels' heap order
    H = (np.zeros(cap), np.zeros(cap), np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64),
         np.zeros(cap, dtype=np.int64))
    full = compiled.words(problem.full, W)
    keys[0, :W] = full
    R.rehash(slots, keys, 1)
    h0 = R.h(*HD, cd, ct, TM.shape[0], full, -1, -1)
    H[0][0] = h0
    ctr = np.array([1, 1, 0, 0, -1, 0], dtype=np.int64)
    fl = np.array([upper, h0])
    while True:
        R.search_run(NR, opt_start, CD, TM, DEP, can_start, base, n, HD, cd, ct,
                     keys, cost, parent, label, slots, H, ctr, fl, 4096, max_states)
        status = int(ctr[5])
        if status == R.GROW:
            grow = 2 * keys.shape[0]
            keys = np.concatenate([keys, np.zeros_like(keys)])
            cost = np.concatenate([cost, np.zeros_like(cost)])
            parent = np.concatenate([parent, np.full_like(parent, -1)])
            label = np.concatenate([label, np.full_like(label, -1)])
            H = tuple(np.concatenate([x, np.zeros_like(x)]) for x in H)
            slots = np.full(2 * grow, -1, dtype=np.int64)
            R.rehash(slots, keys, int(ctr[0]))
            continue
        if status == R.RUNNING and time.perf_counter() < deadline:
            continue
        break
    ub = float(fl[0])
    seq = incumbent
    if ctr[4] >= 0:  # the plan's labels, read back from the state's parents, closed again here
        labels = []
        k = int(ctr[4])
        while k > 0:
            labels.append(int(label[k]))
            k = int(parent[k])
        rem = problem.full
        order: list[int] = []
        NT = len(tb.tools)
        for lab in reversed(labels):
            rem = tb.closure(rem, lab // NT, lab % NT, order)
        assert rem == 0, "the compiled run search's plan does not remove every part"
        seq = order[::-1]
    states = int(ctr[2])
    if status == R.PROVEN:
        if seq is None:
            return RunOutcome(None, math.inf, math.inf, False, states, True, time.perf_counter() - t0)
        return RunOutcome(seq, ub, ub, True, states, True, time.perf_counter() - t0)
    lb = min(float(H[0][0]) if ctr[1] > 0 else ub, ub)
    return RunOutcome(seq, ub, lb, lb >= ub - 1e-9, states, False, time.perf_counter() - t0)


def _selfcheck(R) -> None:
    """The compiled run search on a tiny problem: three parts stacked along -z, two tools."""
    from ..model import Model, PartInfo, ToolChoice

    m = Model(parts=[PartInfo(x) for x in "abc"], precedence=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], bool),
              tools={"a": [ToolChoice("g1", "gripper")], "b": [ToolChoice("g2", "gripper")],
                     "c": [ToolChoice("g1", "gripper")]})
    p = Problem.from_model(m)
    obj = Objective()
    cp = compile_problem(p, obj)
    out = _search_compiled(p, Tables(p, cp), time.perf_counter() + 60, math.inf, None, 1000, R)
    if not out.optimal or out.sequence != [0, 1, 2] or out.cost != 2.0:
        raise RuntimeError(f"compiled run search self-check failed: {out}")
    b = _beam_compiled(p, obj, 4, time.perf_counter() + 60, cp, Tables(p, cp), math.inf, None, 0.3, 0.0, R)
    if b.sequence != [0, 1, 2] or b.cost != 2.0:
        raise RuntimeError(f"compiled beam self-check failed: {b}")


def _search_python(problem: Problem, objective: Objective, deadline: float, cp: Compiled,
                   tb: Tables, upper: float, incumbent: list[int] | None, max_states: int) -> RunOutcome:
    t0 = time.perf_counter()
    full = problem.full
    best: dict[tuple[int, int, int], float] = {(full, -1, -1): 0.0}
    seen: dict[int, list] = {}  # remaining set -> [least cost, per group, per tool]
    cdt = tb.cd + tb.ct
    heap = [(tb.h(full, -1, -1), 0.0, 0, full, -1, -1, None, None, 0)]
    tie = 0
    states = 0
    ub, ub_node = upper, None
    while heap:
        f, cost, _, rem, g0, b0, node, pfree, gone = heap[0]
        if f >= ub - 1e-9:
            break  # nothing open can beat the plan in hand
        if states >= max_states or time.perf_counter() > deadline:
            lb = min(f, ub)
            seq = _unwind(ub_node) if ub_node is not None else incumbent
            return RunOutcome(seq, ub, lb, lb >= ub - 1e-9, states, False, time.perf_counter() - t0)
        heapq.heappop(heap)
        if best.get((rem, g0, b0), math.inf) < cost - 1e-12:
            continue
        states += 1
        free = tb.free(rem, pfree, gone)
        for g, b in tb.labels(free):
            if g == g0 and b == b0:
                continue
            c2 = cost + tb.change(g0, b0, g, b)
            if c2 >= ub - 1e-9:
                continue
            order: list[int] = []
            r2 = tb.closure(rem, g, b, order, free[g])
            if not r2:
                ub, ub_node = c2, (tuple(order), node)
                continue
            key = (r2, g, b)
            if best.get(key, math.inf) <= c2 + 1e-12:
                continue
            # dominance: a state of the same remaining set, cheaper by at least the changes
            # that separate the two labels, can copy any continuation of this one for no more
            dom = seen.get(r2)
            if dom is not None and (c2 >= dom[0] + cdt - 1e-9 or c2 >= dom[1].get(g, math.inf) + tb.ct - 1e-9
                                    or c2 >= dom[2].get(b, math.inf) + tb.cd - 1e-9):
                continue
            f2 = c2 + tb.h(r2, g, b)
            if f2 >= ub - 1e-9:
                continue
            best[key] = c2
            if dom is None:
                seen[r2] = dom = [c2, {}, {}]
            dom[0] = min(dom[0], c2)
            dom[1][g] = min(dom[1].get(g, math.inf), c2)
            dom[2][b] = min(dom[2].get(b, math.inf), c2)
            tie += 1
            heapq.heappush(heap, (f2, c2, -tie, r2, g, b, (tuple(order), node), free, rem & ~r2))
    seq = _unwind(ub_node) if ub_node is not None else incumbent
    if seq is None:  # no plan at all: the problem has no feasible sequence
        return RunOutcome(None, math.inf, math.inf, False, states, True, time.perf_counter() - t0)
    return RunOutcome(seq, ub, ub, True, states, True, time.perf_counter() - t0)


def changes_cost(problem: Problem, objective: Objective, sequence: list[int], cp: Compiled | None = None) -> float:
    """The part of a sequence's cost that runs change: its cost less what no order changes."""
    cp = cp or compile_problem(problem, objective)
    return evaluate(problem, objective, sequence).cost - objective.constant(problem) - sum(cp.own)


def widening(problem: Problem, objective: Objective, deadline: float, cp: Compiled | None = None,
             upper: float = math.inf, rng: np.random.Generator | None = None,
             first: int = 8, most: int = 1 << 16, tables: Tables | None = None) -> tuple[RunOutcome | None, int]:
    """Beams of doubling width (from ``first``) while the next one is expected to end by
    ``deadline`` (a beam's time grows with its width: the last one's times 2.2); each scores
    states by the best plan's cost per part so far. With :data:`LOAD_FOR_S` or more to go it
    loads the compiled beam first (about a second from numba's cache: 4-7 x faster beams,
    so wider ones in the time: 500 parts, 126 at width 64 in Python against 110 at 256
    compiled in the same seconds). Returns the cheapest plan's outcome
    (None: none below ``upper``) and the widest width run."""
    cp = cp or compile_problem(problem, objective)
    tb = tables or Tables(problem, cp)
    best: RunOutcome | None = None
    w, widest = first, 0
    engine = "auto"
    if deadline - time.perf_counter() >= LOAD_FOR_S:
        engine = "compiled" if compiled.run_kernels() is not None else "python"
    bound = upper
    while w <= most:
        t = time.perf_counter()
        if t >= deadline:
            break
        out = beam(problem, objective, w, deadline, cp, tb, upper=bound, rng=rng,
                   rate=(bound / problem.n) if math.isfinite(bound) else None, engine=engine)
        if not out.complete:
            break
        widest = w
        if out.sequence is not None and out.cost < bound:
            best, bound = out, out.cost
        if out.exhaustive:
            break  # it left no state out: a wider beam finds nothing more
        took = time.perf_counter() - t
        if time.perf_counter() + 2.2 * took > deadline:
            break
        w *= 2
    return best, widest
