"""numba kernel of :func:`.runs.search` (the A* over runs), imported only by :mod:`.compiled`.

Remaining sets are bitsets of ``W`` uint64 words, as in :mod:`._kernels`. A state's key is
its remaining set and one more word, its label (``g * NT + b + 1``; 0 for the start). The
kernel mirrors :meth:`.runs.Tables.free`, :meth:`.runs.Tables.closure`,
:meth:`.runs.Tables.h` and the loop of :func:`.runs.search` (the same bound and pruning; the
heap's ties may pop in another order, so an equally cheap plan may differ). It stops every
``limit`` expansions (status ``RUNNING``) so the caller can watch the clock, and returns
``GROW`` when its tables are too small for the next expansion. Tests:
``tests/test_planner_runs.py``.
"""

from __future__ import annotations

import numpy as np

from ._kernels import _inline, _jit, find_set, has_bit, heap_pop, heap_push, rehash

__all__ = ["rehash", "h", "search_run", "beam_layer"]  # rehash: the caller grows the table with it

EPS = 1e-9
RUNNING = 0
PROVEN = 2  # the smallest bound on the open list reached the plan in hand (or the list is empty)
STATES = 4  # the state budget was exceeded
GROW = 5


@_jit
def _removable(NR, opt_start, g, n, i, r, can_start, base):
    W = r.shape[0]
    alone = True
    for w in range(W):
        x = r[w]
        if w == (i >> 6):
            x &= ~(np.uint64(1) << np.uint64(i & 63))
        if x:
            alone = False
            break
    if alone:
        return can_start[i]
    if i == base:
        return False
    for o in range(opt_start[g * n + i], opt_start[g * n + i + 1]):
        hit = False
        for w in range(W):
            if NR[o, w] & r[w]:
                hit = True
                break
        if not hit:
            return True
    return False


@_inline
def free_sets(NR, opt_start, CD, can_start, base, n, rem, free):
    """Per direction group, the remaining parts that can come out along it now (``free``,
    overwritten), as :meth:`.runs.Tables.free` from scratch."""
    for g in range(CD.shape[0]):
        for w in range(rem.shape[0]):
            free[g, w] = 0
            x = CD[g, w] & rem[w]
            while x:
                low = x & (~x + np.uint64(1))
                x ^= low
                bit = 0
                y = low
                while y > np.uint64(1):
                    y >>= np.uint64(1)
                    bit += 1
                if _removable(NR, opt_start, g, n, w * 64 + bit, rem, can_start, base):
                    free[g, w] |= low


@_jit
def closure(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, r, work):
    """Remove from ``r`` (in place) every part label (g, b) can take out, one after another:
    ``work`` (overwritten) holds the parts to try, first those free now, then those waiting
    on a part just removed (``DEP``), as :meth:`.runs.Tables.closure`."""
    W = r.shape[0]
    alone_base = False
    while True:
        i = -1
        for w in range(W):
            if work[w]:
                low = work[w] & (~work[w] + np.uint64(1))
                work[w] ^= low
                bit = 0
                x = low
                while x > np.uint64(1):
                    x >>= np.uint64(1)
                    bit += 1
                i = w * 64 + bit
                break
        if i < 0:
            break
        wi = i >> 6
        low = np.uint64(1) << np.uint64(i & 63)
        if not r[wi] & low:
            continue
        if not _removable(NR, opt_start, g, n, i, r, can_start, base):
            continue
        r[wi] &= ~low
        for w in range(W):
            work[w] |= DEP[i, w] & CD[g, w] & TM[b, w] & r[w]
        if base >= 0 and not alone_base:
            only = True
            for w in range(W):
                x = r[w]
                if w == (base >> 6):
                    x &= ~(np.uint64(1) << np.uint64(base & 63))
                if x:
                    only = False
                    break
            if only and has_bit(r, base):
                alone_base = True
                bw = base >> 6
                work[bw] |= (np.uint64(1) << np.uint64(base & 63)) & CD[g, bw] & TM[b, bw]


@_inline
def held(word, NT):
    """(direction group, tool) of a state's label word (-1, -1 for the start's 0)."""
    lab = np.int64(word) - 1
    if lab < 0:
        return -1, -1
    return lab // NT, lab % NT


@_inline
def label_cost(c0, g0, b0, g, b, cd, ct, free, TM):
    """The cost after moving from label (g0, b0) to (g, b), or -1 when (g, b) is the label in
    hand or takes out nothing now (no free part of group ``g`` that tool ``b`` serves)."""
    if g == g0 and b == b0:
        return -1.0
    meet = False
    for w in range(free.shape[1]):
        if free[g, w] & TM[b, w]:
            meet = True
            break
    if not meet:
        return -1.0
    c2 = c0
    if g0 >= 0:
        if g != g0:
            c2 += cd
        if b != b0:
            c2 += ct
    return c2


@_inline
def close_to_key(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, rem, free, r, work, key):
    """The child of ``rem`` under label (g, b): its remaining set in ``r`` and ``key`` (with the
    label word); True when nothing is left (a plan)."""
    W = rem.shape[0]
    for w in range(W):
        r[w] = rem[w]
        work[w] = free[g, w] & TM[b, w]
    closure(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, r, work)
    empty = True
    for w in range(W):
        key[w] = r[w]
        if r[w]:
            empty = False
    key[W] = np.uint64(g * TM.shape[0] + b + 1)
    return empty


@_jit
def h(ever_dir, dir_order, tool_mask, tool_order, group_dir, cd, ct, ntools, r, g, b):
    v = 0.0
    if cd > 0:
        k = 0
        u = 0
        for i in dir_order:
            if has_bit(r, i):
                m = ever_dir[i]
                if not m & u:
                    u |= m
                    k += 1
        if k:
            d = group_dir[g] if g >= 0 else -1
            v += cd * (k - 1 if d < 0 or (u >> d) & 1 else k)
    if ct > 0 and ntools > 1:
        k = 0
        u = 0
        for i in tool_order:
            if has_bit(r, i):
                m = tool_mask[i]
                if not m & u:
                    u |= m
                    k += 1
        if k:
            v += ct * (k - 1 if b < 0 or (u >> b) & 1 else k)
    return v


@_jit
def search_run(NR, opt_start, CD, TM, DEP, can_start, base, n, HD, cd, ct,
               keys, cost, parent, label, slots, H, ctr, fl, limit, max_states):
    """Resume the A* over runs. ``H``: the heap (:func:`._kernels.heap_push`'s five arrays:
    f, cost, minus the push counter, unused, state index; popped in that order, as the
    Python loop's tuples). ``ctr``: [states stored, heap size, expanded, push counter,
    plan state (-1: none), status]; ``fl``: [plan cost (the bound to beat), last f popped].
    ``HD``: the bound's tables (ever_dir, dir_order, tool_mask, tool_order, group_dir)."""
    ever_dir, dir_order, tool_mask, tool_order, group_dir = HD
    hf, hc, _, _, hi = H
    W = keys.shape[1] - 1
    G = CD.shape[0]
    NT = TM.shape[0]
    cap = keys.shape[0]
    free = np.zeros((G, W), dtype=np.uint64)
    r = np.zeros(W, dtype=np.uint64)
    work = np.zeros(W, dtype=np.uint64)
    key = np.zeros(W + 1, dtype=np.uint64)
    done = 0
    while ctr[1] > 0:
        if ctr[0] + G * NT + 2 > cap or ctr[1] + G * NT + 2 > hf.shape[0] or 2 * (ctr[0] + G * NT + 2) > slots.shape[0]:
            ctr[5] = GROW
            return
        f = hf[0]
        fl[1] = f
        if f >= fl[0] - EPS:
            ctr[5] = PROVEN
            return
        if ctr[2] >= max_states:
            ctr[5] = STATES
            return
        if done >= limit:
            ctr[5] = RUNNING
            return
        c0 = hc[0]
        j = hi[0]
        ctr[1] = heap_pop(H, ctr[1])
        if cost[j] < c0 - 1e-12:
            continue  # a cheaper way to this state was found after this entry
        done += 1
        ctr[2] += 1
        g0, b0 = held(keys[j, W], NT)
        rem = keys[j, :W]
        free_sets(NR, opt_start, CD, can_start, base, n, rem, free)
        for g in range(G):
            for b in range(NT):
                c2 = label_cost(c0, g0, b0, g, b, cd, ct, free, TM)
                if c2 < 0 or c2 >= fl[0] - EPS:
                    continue
                empty = close_to_key(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, rem, free, r, work, key)
                s, k = find_set(slots, keys, key)
                if empty:
                    # a plan: kept as a state of its own (never pushed)
                    if k < 0:
                        k = ctr[0]
                        ctr[0] += 1
                        keys[k] = key
                        slots[s] = k
                    cost[k] = c2
                    parent[k] = j
                    label[k] = g * NT + b
                    fl[0] = c2
                    ctr[4] = k
                    continue
                if k >= 0 and cost[k] <= c2 + 1e-12:
                    continue
                f2 = c2 + h(ever_dir, dir_order, tool_mask, tool_order, group_dir, cd, ct, NT, r, g, b)
                if f2 >= fl[0] - EPS:
                    continue
                if k < 0:
                    k = ctr[0]
                    ctr[0] += 1
                    keys[k] = key
                    slots[s] = k
                cost[k] = c2
                parent[k] = j
                label[k] = g * NT + b
                ctr[3] += 1
                ctr[1] = heap_push(H, ctr[1], f2, c2, -ctr[3], 0, k)
    ctr[5] = PROVEN


@_jit
def beam_layer(NR, opt_start, CD, TM, DEP, can_start, base, n, cd, ct, lkeys, lcost, m_in,
               ckeys, ccost, cparent, clabel, slots, best):
    """One layer of :func:`.runs.beam`: every label from each of the layer's ``m_in`` states
    (``lkeys``: remaining set and label word, ``lcost``), the children deduplicated (the
    cheapest of each key) into ``ckeys`` / ``ccost`` / ``cparent`` (the state's index in the
    layer) / ``clabel``; a child with nothing left is a plan: ``best`` holds [cost, parent,
    label] of the cheapest below ``best[0]``. Returns the number of children."""
    W = lkeys.shape[1] - 1
    G = CD.shape[0]
    NT = TM.shape[0]
    free = np.zeros((G, W), dtype=np.uint64)
    r = np.zeros(W, dtype=np.uint64)
    work = np.zeros(W, dtype=np.uint64)
    key = np.zeros(W + 1, dtype=np.uint64)
    for s in range(slots.shape[0]):
        slots[s] = -1
    m = 0
    for j in range(m_in):
        rem = lkeys[j, :W]
        g0, b0 = held(lkeys[j, W], NT)
        c0 = lcost[j]
        free_sets(NR, opt_start, CD, can_start, base, n, rem, free)
        for g in range(G):
            for b in range(NT):
                c2 = label_cost(c0, g0, b0, g, b, cd, ct, free, TM)
                if c2 < 0 or c2 >= best[0]:
                    continue
                if close_to_key(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, rem, free, r, work, key):
                    best[0] = c2
                    best[1] = j
                    best[2] = g * NT + b
                    continue
                s, k = find_set(slots, ckeys, key)
                if k >= 0:
                    if c2 < ccost[k]:
                        ccost[k] = c2
                        cparent[k] = j
                    continue
                ckeys[m] = key
                ccost[m] = c2
                cparent[m] = j
                clabel[m] = g * NT + b
                slots[s] = m
                m += 1
    return m
