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

from ._kernels import _hash, _jit, has_bit

EPS = 1e-9
RUNNING = 0
PROVEN = 2  # the smallest bound on the open list reached the plan in hand (or the list is empty)
STATES = 4  # the state budget was exceeded
GROW = 5


@_jit
def _find(slots, keys, key):
    mask = slots.shape[0] - 1
    s = np.int64(_hash(key) & np.uint64(mask))
    K = key.shape[0]
    while True:
        j = slots[s]
        if j < 0:
            return s, -1
        same = True
        for w in range(K):
            if keys[j, w] != key[w]:
                same = False
                break
        if same:
            return s, j
        s = (s + 1) & mask


@_jit
def rehash(slots, keys, nstates):
    for j in range(nstates):
        s, _ = _find(slots, keys, keys[j])
        slots[s] = j


@_jit
def _less(hf, hc, hn, a, b):
    if hf[a] != hf[b]:
        return hf[a] < hf[b]
    if hc[a] != hc[b]:
        return hc[a] < hc[b]
    return hn[a] > hn[b]


@_jit
def _swap(hf, hc, hn, hi, a, b):
    hf[a], hf[b] = hf[b], hf[a]
    hc[a], hc[b] = hc[b], hc[a]
    hn[a], hn[b] = hn[b], hn[a]
    hi[a], hi[b] = hi[b], hi[a]


@_jit
def _push(hf, hc, hn, hi, size, f, c, cnt, idx):
    k = size
    hf[k] = f
    hc[k] = c
    hn[k] = cnt
    hi[k] = idx
    while k > 0:
        p = (k - 1) >> 1
        if _less(hf, hc, hn, k, p):
            _swap(hf, hc, hn, hi, k, p)
            k = p
        else:
            break
    return size + 1


@_jit
def _pop(hf, hc, hn, hi, size):
    last = size - 1
    _swap(hf, hc, hn, hi, 0, last)
    k = 0
    while True:
        c = 2 * k + 1
        if c >= last:
            break
        if c + 1 < last and _less(hf, hc, hn, c + 1, c):
            c += 1
        if _less(hf, hc, hn, c, k):
            _swap(hf, hc, hn, hi, c, k)
            k = c
        else:
            break
    return last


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
               keys, cost, parent, label, slots, hf, hc, hn, hi, ctr, fl, limit, max_states):
    """Resume the A* over runs. ``ctr``: [states stored, heap size, expanded, push counter,
    plan state (-1: none), status]; ``fl``: [plan cost (the bound to beat), last f popped].
    ``HD``: the bound's tables (ever_dir, dir_order, tool_mask, tool_order, group_dir)."""
    ever_dir, dir_order, tool_mask, tool_order, group_dir = HD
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
        ctr[1] = _pop(hf, hc, hn, hi, ctr[1])
        if cost[j] < c0 - 1e-12:
            continue  # a cheaper way to this state was found after this entry
        done += 1
        ctr[2] += 1
        lab = np.int64(keys[j, W]) - 1
        g0 = lab // NT if lab >= 0 else -1
        b0 = lab % NT if lab >= 0 else -1
        rem = keys[j, :W]
        for g in range(G):
            for w in range(W):
                free[g, w] = 0
            for w in range(W):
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
        for g in range(G):
            for b in range(NT):
                if g == g0 and b == b0:
                    continue
                meet = False
                for w in range(W):
                    if free[g, w] & TM[b, w]:
                        meet = True
                        break
                if not meet:
                    continue
                c2 = c0
                if g0 >= 0:
                    if g != g0:
                        c2 += cd
                    if b != b0:
                        c2 += ct
                if c2 >= fl[0] - EPS:
                    continue
                for w in range(W):
                    r[w] = rem[w]
                    work[w] = free[g, w] & TM[b, w]
                closure(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, r, work)
                empty = True
                for w in range(W):
                    key[w] = r[w]
                    if r[w]:
                        empty = False
                key[W] = np.uint64(g * NT + b + 1)
                s, k = _find(slots, keys, key)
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
                ctr[1] = _push(hf, hc, hn, hi, ctr[1], f2, c2, ctr[3], k)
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
        lab = np.int64(lkeys[j, W]) - 1
        g0 = lab // NT if lab >= 0 else -1
        b0 = lab % NT if lab >= 0 else -1
        c0 = lcost[j]
        for g in range(G):
            for w in range(W):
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
        for g in range(G):
            for b in range(NT):
                if g == g0 and b == b0:
                    continue
                meet = False
                for w in range(W):
                    if free[g, w] & TM[b, w]:
                        meet = True
                        break
                if not meet:
                    continue
                c2 = c0
                if g0 >= 0:
                    if g != g0:
                        c2 += cd
                    if b != b0:
                        c2 += ct
                if c2 >= best[0]:
                    continue
                empty = True
                for w in range(W):
                    r[w] = rem[w]
                    work[w] = free[g, w] & TM[b, w]
                closure(NR, opt_start, CD, TM, DEP, can_start, base, n, g, b, r, work)
                for w in range(W):
                    key[w] = r[w]
                    if r[w]:
                        empty = False
                if empty:
                    best[0] = c2
                    best[1] = j
                    best[2] = g * NT + b
                    continue
                key[W] = np.uint64(g * NT + b + 1)
                s, k = _find(slots, ckeys, key)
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
