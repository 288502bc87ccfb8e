"""numba kernels of :mod:`.compiled` (imported only by it, and only when numba is there).

Placed sets are bitsets of ``W`` uint64 words (part ``i`` is bit ``i % 64`` of word
``i // 64``), so any number of parts works. Direction and tool sets are int64 bitmasks
(fewer than 63 of each: :func:`.compiled.unsupported` checks). The tables tuple ``P`` is
built by :func:`.compiled.tables`; its layout is listed there.

Every function mirrors a Python reference and says which: the tests compare them value
for value (``tests/test_planner_compiled.py``).
"""

from __future__ import annotations

import numba as nb
import numpy as np


def _jit(fn, **kw):
    """``numba.njit(cache=True)``; without caching when no cache folder is writable (numba
    refuses to cache then: the kernels compile in every process instead)."""
    try:
        return nb.njit(cache=True, **kw)(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return nb.njit(**kw)(fn)


def _inline(fn):
    """A small helper, inlined into its callers (a call that passes arrays or the tables
    tuple costs reference counting: it made the move generator 4x slower)."""
    return _jit(fn, inline="always")


EPS = 1e-9  # as exact.EPS
INF = np.inf

# status codes of astar_run
RUNNING = 0  # the expansion limit of this call was reached: call again
GOAL = 1  # the full set was popped: its state index is out[0]
PROVEN = 2  # the smallest bound on the open list reached the incumbent: it is optimal
EXHAUSTED = 3  # the open list ran empty
STATES = 4  # the state budget was exceeded
GROW = 5  # the tables are too small for the next expansion: grow them and call again


@_inline
def has_bit(x, i):
    return (x[i >> 6] >> np.uint64(i & 63)) & np.uint64(1) != 0


@_inline
def meets(A, r, b):
    """Whether the bitset row ``A[r]`` and the bitset ``b`` share a bit."""
    for w in range(b.shape[0]):
        if A[r, w] & b[w]:
            return True
    return False


@_inline
def meets3(B, a, r, b):
    """Whether ``B[a, r]`` and ``b`` share a bit."""
    for w in range(b.shape[0]):
        if B[a, r, w] & b[w]:
            return True
    return False


@_inline
def within(A, r, b):
    """Whether every bit of the row ``A[r]`` is in ``b``."""
    for w in range(b.shape[0]):
        if A[r, w] & ~b[w]:
            return False
    return True


@_inline
def chain_count(parts, start, stop, masks, placed):
    """bounds._chain_count: (changes, item set of the first unplaced part) of one chain."""
    inter = np.int64(-1)
    cnt = 0
    first = np.int64(0)
    for k in range(start, stop):
        p = parts[k]
        if has_bit(placed, p):
            continue
        m = masks[p]
        if first == 0:
            first = m
        x = inter & m
        if x != 0:
            inter = x
        else:
            cnt += 1
            inter = m
    return cnt, first


@_inline
def set_info(P, placed, dcnt, dfirst, tcnt, tfirst):
    """Compiled.set_info: the bound's data of a placed set, (dead end, least own costs,
    direction family size, its directions, tool family size, its tools); the chains'
    counts and first item sets go into dcnt, dfirst, tcnt, tfirst."""
    base_lb = P[15]
    dir_order = P[16]
    dopt_start = P[17]
    dopt_bit = P[18]
    dopt_mask = P[19]
    tool_order = P[20]
    tool_mask = P[21]
    toolblock = P[5]
    flags = P[27]
    use_tb = flags[2]
    want_d = flags[4]
    ct = P[28][1]
    lb = 0.0
    kd = 0
    ud = np.int64(0)
    kt = 0
    ut = np.int64(0)
    for i in dir_order:
        if has_bit(placed, i):
            continue
        lb += base_lb[i]
        if use_tb and meets(toolblock, i, placed):
            return True, lb, kd, ud, kt, ut  # its fastening tool can never get in again
        if want_d:
            m = np.int64(0)
            for k in range(dopt_start[i], dopt_start[i + 1]):
                if not meets(dopt_mask, k, placed):
                    m |= dopt_bit[k]
            if m == 0:
                return True, lb, kd, ud, kt, ut  # blocking only grows: it can never go in
            if m & ud == 0:
                ud |= m
                kd += 1
    if ct > 0:
        for i in tool_order:
            if not has_bit(placed, i):
                m = tool_mask[i]
                if m & ut == 0:
                    ut |= m
                    kt += 1
    dch_start = P[22]
    for c in range(dch_start.shape[0] - 1):
        dcnt[c], dfirst[c] = chain_count(P[23], dch_start[c], dch_start[c + 1], P[26], placed)
    tch_start = P[24]
    for c in range(tch_start.shape[0] - 1):
        tcnt[c], tfirst[c] = chain_count(P[25], tch_start[c], tch_start[c + 1], tool_mask, placed)
    return False, lb, kd, ud, kt, ut


@_inline
def finish(P, lb, kd, ud, kt, ut, dcnt, dfirst, tcnt, tfirst, d, t):
    """Compiled.h's direction and tool terms from :func:`set_info`'s data, for (d, t)."""
    cd = P[28][0]
    ct = P[28][1]
    nd = P[22].shape[0] - 1
    if kd or nd > 0:
        v = kd - 1 if d < 0 or (ud >> d) & 1 else kd
        for c in range(nd):
            first = dfirst[c]
            w = dcnt[c] + (1 if d >= 0 and first != 0 and (first >> d) & 1 == 0 else 0)
            if w > v:
                v = w
        lb += cd * max(v, 0)
    nt = P[24].shape[0] - 1
    if kt or nt > 0:
        v = kt - 1 if t < 0 or (ut >> t) & 1 else kt
        for c in range(nt):
            first = tfirst[c]
            w = tcnt[c] + (1 if t >= 0 and first != 0 and (first >> t) & 1 == 0 else 0)
            if w > v:
                v = w
        lb += ct * max(v, 0)
    return lb


@_jit
def bound(P, placed, d, t):
    """Compiled.h(placed, -1, d, t) (set_info + the direction and tool terms): the lower
    bound on the cost still to come; inf for a dead end."""
    dcnt = np.zeros(max(P[22].shape[0] - 1, 1), np.int64)
    dfirst = np.zeros_like(dcnt)
    tcnt = np.zeros(max(P[24].shape[0] - 1, 1), np.int64)
    tfirst = np.zeros_like(tcnt)
    dead, lb, kd, ud, kt, ut = set_info(P, placed, dcnt, dfirst, tcnt, tfirst)
    if dead:
        return INF
    return finish(P, lb, kd, ud, kt, ut, dcnt, dfirst, tcnt, tfirst, d, t)


@_inline
def part_ok(pred, or_start, or_masks, liaison, support, toolblock, flags, placed, i):
    """Problem._part_ok without gravity (placed not empty)."""
    if not within(pred, i, placed):
        return False
    for g in range(or_start[i], or_start[i + 1]):
        if not meets(or_masks, g, placed):
            return False
    if flags[0] and not meets(liaison, i, placed):
        return False
    if flags[1] and not meets(support, i, placed):
        return False
    if flags[2] and meets(toolblock, i, placed):
        return False
    return True


@_inline
def moves(P, placed, n, out_part, out_start, out_dirs):
    """Problem.feasible_moves: fills out_part[k], out_dirs[out_start[k]:out_start[k + 1]];
    returns the number of moves."""
    pred = P[0]
    or_start = P[1]
    or_masks = P[2]
    liaison = P[3]
    support = P[4]
    toolblock = P[5]
    block = P[6]
    allowed_start = P[7]
    allowed_dirs = P[8]
    can_start = P[9]
    flags = P[27]
    empty = True
    for w in range(placed.shape[0]):
        if placed[w]:
            empty = False
            break
    k = 0
    q = 0
    out_start[0] = 0
    for i in range(n):
        if has_bit(placed, i):
            continue
        if empty:
            if not can_start[i] or allowed_start[i + 1] == allowed_start[i]:
                continue
            for j in range(allowed_start[i], allowed_start[i + 1]):
                out_dirs[q] = allowed_dirs[j]
                q += 1
        else:
            if not part_ok(pred, or_start, or_masks, liaison, support, toolblock, flags, placed, i):
                continue
            q0 = q
            for j in range(allowed_start[i], allowed_start[i + 1]):
                a = allowed_dirs[j]
                if not meets3(block, a, i, placed):
                    out_dirs[q] = a
                    q += 1
            if q == q0:
                continue
        out_part[k] = i
        k += 1
        out_start[k] = q
    return k


@_inline
def _hash(key):
    h = np.uint64(0x9E3779B97F4A7C15)
    for w in range(key.shape[0]):
        h = (h ^ key[w]) * np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(31)
    return h


@_inline
def find_set(slots, set_keys, key):
    """(slot, set index or -1) of the placed set ``key`` in the open-addressing table."""
    mask = slots.shape[0] - 1
    s = np.int64(_hash(key) & np.uint64(mask))
    W = key.shape[0]
    while True:
        j = slots[s]
        if j < 0:
            return s, -1
        same = True
        for w in range(W):
            if set_keys[j, w] != key[w]:
                same = False
                break
        if same:
            return s, j
        s = (s + 1) & mask


@_jit
def rehash(slots, set_keys, nsets):
    """Fill the (empty, -1) slot table with sets 0..nsets-1."""
    for j in range(nsets):
        s, _ = find_set(slots, set_keys, set_keys[j])
        slots[s] = j


@_inline
def _less(hf, hnd, hcnt, a, b):
    """Heap order of entries a and b: (f, negative depth, counter), as exact.astar's tuples."""
    if hf[a] != hf[b]:
        return hf[a] < hf[b]
    if hnd[a] != hnd[b]:
        return hnd[a] < hnd[b]
    return hcnt[a] < hcnt[b]


@_inline
def _swap(hf, hnd, hcnt, hg, hidx, a, b):
    hf[a], hf[b] = hf[b], hf[a]
    hnd[a], hnd[b] = hnd[b], hnd[a]
    hcnt[a], hcnt[b] = hcnt[b], hcnt[a]
    hg[a], hg[b] = hg[b], hg[a]
    hidx[a], hidx[b] = hidx[b], hidx[a]


@_inline
def heap_push(H, size, f, nd, cnt, g, idx):
    hf, hnd, hcnt, hg, hidx = H
    k = size
    hf[k] = f
    hnd[k] = nd
    hcnt[k] = cnt
    hg[k] = g
    hidx[k] = idx
    while k > 0:
        p = (k - 1) >> 1
        if _less(hf, hnd, hcnt, k, p):
            _swap(hf, hnd, hcnt, hg, hidx, k, p)
            k = p
        else:
            break
    return size + 1


@_inline
def heap_pop(H, size):
    """Moves the smallest entry to position ``size - 1``; returns the new size."""
    hf, hnd, hcnt, hg, hidx = H
    last = size - 1
    _swap(hf, hnd, hcnt, hg, hidx, 0, last)
    k = 0
    while True:
        c = 2 * k + 1
        if c >= last:
            break
        if c + 1 < last and _less(hf, hnd, hcnt, c + 1, c):
            c += 1
        if _less(hf, hnd, hcnt, c, k):
            _swap(hf, hnd, hcnt, hg, hidx, c, k)
            k = c
        else:
            break
    return last


@_jit
def astar_run(P, S, H, n, best_cost, max_states, limit, dominate, out):
    """exact.astar's main loop for at most ``limit`` expansions (see its docstring).

    S: the search's tables (set table, states); H: the heap's five arrays; out: int64
    counters [goal state, expanded, generated, nsets, nstates, heap size, counter] read and
    written (the call resumes where the last one stopped). Returns a status code.
    """
    (slots, set_keys, set_head, st_set, st_d, st_t, st_g, st_par, st_part, st_dir, st_tool,
     st_next) = S
    own = P[10]
    sv_start = P[11]
    sv_pairs = P[29]
    ti_start = P[12]
    ti_tool = P[13]
    ti_extra = P[14]
    flags = P[27]
    scal = P[28]
    free_d = flags[3]
    use_ws = flags[5]
    cd = scal[0]
    ct = scal[1]
    ws = scal[2]
    W = set_keys.shape[1]
    nsets = out[3]
    nstates = out[4]
    size = out[5]
    counter = out[6]
    expanded = out[1]
    generated = out[2]
    mpart = np.empty(n, np.int64)
    mstart = np.empty(n + 1, np.int64)
    mdirs = np.empty(max(P[8].shape[0], 1), np.int64)
    child = np.empty(W, np.uint64)
    dcnt = np.zeros(max(P[22].shape[0] - 1, 1), np.int64)
    dfirst = np.zeros_like(dcnt)
    tcnt = np.zeros(max(P[24].shape[0] - 1, 1), np.int64)
    tfirst = np.zeros_like(tcnt)
    dead = False
    lb = 0.0
    kd = 0
    kt = 0
    ud = np.int64(0)
    ut = np.int64(0)
    full_w = np.empty(W, np.uint64)
    for w in range(W):
        bitsn = min(64, n - 64 * w)
        full_w[w] = np.uint64(0xFFFFFFFFFFFFFFFF) if bitsn == 64 else (np.uint64(1) << np.uint64(bitsn)) - np.uint64(1)
    hf, hnd, hcnt, hg, hidx = H
    status = RUNNING
    done = 0
    max_children = 0  # children of one expansion at most: (part, direction, tool) triples
    for i in range(n):
        max_children += (P[7][i + 1] - P[7][i]) * (ti_start[i + 1] - ti_start[i])
    while True:
        if size == 0:
            status = EXHAUSTED
            break
        if done >= limit:
            status = RUNNING
            break
        # room for every child of the next expansion
        if (nstates + max_children > st_set.shape[0] or nsets + max_children > set_keys.shape[0]
                or 2 * (nsets + max_children) > slots.shape[0] or size + max_children > hf.shape[0]):
            status = GROW
            break
        size = heap_pop(H, size)
        f = hf[size]
        nd = hnd[size]
        g = hg[size]
        sidx = hidx[size]
        if g > st_g[sidx] + EPS:
            continue  # stale entry
        if f >= best_cost - EPS:
            size = 0
            status = PROVEN
            break
        placed = set_keys[st_set[sidx]]
        d = st_d[sidx]
        t = st_t[sidx]
        is_full = True
        for w in range(W):
            if placed[w] != full_w[w]:
                is_full = False
                break
        if is_full:
            out[0] = sidx
            status = GOAL
            break
        expanded += 1
        done += 1
        if expanded % 64 == 0 and nstates > max_states:
            cnt0 = 0
            size = heap_push(H, size, f, nd, cnt0, g, sidx)
            status = STATES
            break
        empty = True
        for w in range(W):
            if placed[w]:
                empty = False
                break
        k = moves(P, placed, n, mpart, mstart, mdirs)
        for mi in range(k):
            i = mpart[mi]
            base = own[i]
            if use_ws and not empty:
                tot = np.int64(0)
                for r in range(sv_start[i], sv_start[i + 1]):
                    if has_bit(placed, sv_pairs[r, 0]):
                        tot += sv_pairs[r, 1]
                base -= ws * tot
            for w in range(W):
                child[w] = placed[w]
            child[i >> 6] |= np.uint64(1) << np.uint64(i & 63)
            slot, cset = find_set(slots, set_keys, child)
            have_info = False  # the child set's bound data, computed at its first use
            dstop = mstart[mi] + 1 if free_d else mstart[mi + 1]
            for q in range(mstart[mi], dstop):
                a = mdirs[q]
                c1 = base + (cd if d >= 0 and a != d else 0.0)
                for r in range(ti_start[i], ti_start[i + 1]):
                    tt = ti_tool[r]
                    if tt < 0:
                        c = c1
                        ts = t
                    else:
                        c = c1 + ti_extra[r] + (ct if t >= 0 and tt != t else 0.0)
                        ts = tt
                    generated += 1
                    g2 = g + c
                    # the state (child, a, ts), and whether a label of the set dominates it
                    found = -1
                    skip = False
                    if cset >= 0:
                        e = set_head[cset]
                        while e >= 0:
                            if st_d[e] == a and st_t[e] == ts:
                                found = e
                                if st_g[e] <= g2 + EPS:
                                    skip = True
                                break
                            e = st_next[e]
                        if not skip and dominate:
                            e = set_head[cset]
                            while e >= 0:
                                extra = (cd if st_d[e] != a else 0.0) + (ct if st_t[e] != ts else 0.0)
                                if st_g[e] + extra <= g2 + EPS:
                                    skip = True
                                    break
                                e = st_next[e]
                    if skip:
                        continue
                    if not have_info:
                        dead, lb, kd, ud, kt, ut = set_info(P, child, dcnt, dfirst, tcnt, tfirst)
                        have_info = True
                    if dead:
                        continue
                    f2 = g2 + finish(P, lb, kd, ud, kt, ut, dcnt, dfirst, tcnt, tfirst, a, ts)
                    if f2 >= best_cost - EPS:
                        continue
                    if cset < 0:
                        cset = nsets
                        nsets += 1
                        for w in range(W):
                            set_keys[cset, w] = child[w]
                        set_head[cset] = -1
                        slots[slot] = cset
                    if found < 0:
                        found = nstates
                        nstates += 1
                        st_set[found] = cset
                        st_d[found] = a
                        st_t[found] = ts
                        st_next[found] = -1
                        # appended at the end of the set's list (a dict's insertion order)
                        e = set_head[cset]
                        if e < 0:
                            set_head[cset] = found
                        else:
                            while st_next[e] >= 0:
                                e = st_next[e]
                            st_next[e] = found
                    st_g[found] = g2
                    st_par[found] = sidx
                    st_part[found] = i
                    st_dir[found] = a
                    st_tool[found] = tt
                    counter += 1
                    size = heap_push(H, size, f2, nd - 1, counter, g2, found)
    out[1] = expanded
    out[2] = generated
    out[3] = nsets
    out[4] = nstates
    out[5] = size
    out[6] = counter
    return status


@_inline
def _add_set(slots, keys, nkeys, key):
    """Insert ``key`` into the open-addressing set (slots, keys); the new count. The caller
    keeps the load at most one half."""
    s, j = find_set(slots, keys, key)
    if j < 0:
        for w in range(key.shape[0]):
            keys[nkeys, w] = key[w]
        slots[s] = nkeys
        nkeys += 1
    return nkeys


@_inline
def _before(pf, pi, pa, pgen, x, y):
    """The dive's child order: (f, part, direction), then generation order (a stable sort)."""
    if pf[x] != pf[y]:
        return pf[x] < pf[y]
    if pi[x] != pi[y]:
        return pi[x] < pi[y]
    if pa[x] != pa[y]:
        return pa[x] < pa[y]
    return pgen[x] < pgen[y]


@_jit
def dive(P, start, d0, t0, g0, n, node_limit, bound_cost, deadline, lazy, prune_dead, path):
    """exact._dive: depth-first completion from (start, d0, t0) at cost g0, children cheapest
    bound first (``lazy``: cheapest step first, the bound only for the child entered),
    placed sets without completion remembered when ``prune_dead``. Returns (found, cost,
    steps): the steps' (part, direction, tool) in path[:steps]. ``deadline`` (perf_counter
    seconds, < 0: none) is looked at every 8 nodes, as the Python dive does."""
    own = P[10]
    sv_start = P[11]
    sv_pairs = P[29]
    ti_start = P[12]
    ti_tool = P[13]
    ti_extra = P[14]
    flags = P[27]
    scal = P[28]
    free_d = flags[3]
    use_ws = flags[5]
    cd = scal[0]
    ct = scal[1]
    ws = scal[2]
    W = start.shape[0]
    full_w = np.empty(W, np.uint64)
    for w in range(W):
        bitsn = min(64, n - 64 * w)
        full_w[w] = np.uint64(0xFFFFFFFFFFFFFFFF) if bitsn == 64 else (np.uint64(1) << np.uint64(bitsn)) - np.uint64(1)
    mpart = np.empty(n, np.int64)
    mstart = np.empty(n + 1, np.int64)
    mdirs = np.empty(max(P[8].shape[0], 1), np.int64)
    dcnt = np.zeros(max(P[22].shape[0] - 1, 1), np.int64)
    dfirst = np.zeros_like(dcnt)
    tcnt = np.zeros(max(P[24].shape[0] - 1, 1), np.int64)
    tfirst = np.zeros_like(tcnt)
    max_children = 0
    for i in range(n):
        max_children += (P[7][i + 1] - P[7][i]) * (ti_start[i + 1] - ti_start[i])
    # the stack: one level per step taken, children of every level in one pool
    depth_cap = n + 2
    sp = np.zeros((depth_cap, W), np.uint64)
    sd = np.zeros(depth_cap, np.int64)
    stt = np.zeros(depth_cap, np.int64)
    sg = np.zeros(depth_cap, np.float64)
    slo = np.zeros(depth_cap, np.int64)
    shi = np.zeros(depth_cap, np.int64)
    spos = np.zeros(depth_cap, np.int64)
    cap = 4 * max_children + 16
    pf = np.zeros(cap, np.float64)
    pc = np.zeros(cap, np.float64)
    pi = np.zeros(cap, np.int64)
    pa = np.zeros(cap, np.int64)
    ptt = np.zeros(cap, np.int64)
    pts = np.zeros(cap, np.int64)
    pgen = np.zeros(cap, np.int64)
    dslots = np.full(64, -1, np.int64)
    dkeys = np.zeros((32, W), np.uint64)
    ndead = 0
    child = np.empty(W, np.uint64)
    # level 0: the start
    for w in range(W):
        sp[0, w] = start[w]
    sd[0] = d0
    stt[0] = t0
    sg[0] = g0
    top = 0
    fill = True  # the children of level ``top`` are still to be generated
    nodes = 0
    while top >= 0:
        placed = sp[top]
        g = sg[top]
        if fill:
            fill = False
            lo = shi[top - 1] if top > 0 else 0
            if lo + max_children > pf.shape[0]:  # room for this level's children
                ncap = 2 * (lo + max_children)
                pf2 = np.zeros(ncap, np.float64)
                pc2 = np.zeros(ncap, np.float64)
                pi2 = np.zeros(ncap, np.int64)
                pa2 = np.zeros(ncap, np.int64)
                ptt2 = np.zeros(ncap, np.int64)
                pts2 = np.zeros(ncap, np.int64)
                pgen2 = np.zeros(ncap, np.int64)
                pf2[:lo] = pf[:lo]
                pc2[:lo] = pc[:lo]
                pi2[:lo] = pi[:lo]
                pa2[:lo] = pa[:lo]
                ptt2[:lo] = ptt[:lo]
                pts2[:lo] = pts[:lo]
                pgen2[:lo] = pgen[:lo]
                pf, pc, pi, pa, ptt, pts, pgen = pf2, pc2, pi2, pa2, ptt2, pts2, pgen2
            q = lo
            d = sd[top]
            t = stt[top]
            empty = True
            for w in range(W):
                if placed[w]:
                    empty = False
                    break
            k = moves(P, placed, n, mpart, mstart, mdirs)
            for mi in range(k):
                i = mpart[mi]
                base = own[i]
                if use_ws and not empty:
                    tot = np.int64(0)
                    for r in range(sv_start[i], sv_start[i + 1]):
                        if has_bit(placed, sv_pairs[r, 0]):
                            tot += sv_pairs[r, 1]
                    base -= ws * tot
                for w in range(W):
                    child[w] = placed[w]
                child[i >> 6] |= np.uint64(1) << np.uint64(i & 63)
                if ndead > 0:
                    _, j = find_set(dslots, dkeys, child)
                    if j >= 0:
                        continue
                have_info = False
                dead = False
                lb = 0.0
                kd = 0
                kt = 0
                ud = np.int64(0)
                ut = np.int64(0)
                dstop = mstart[mi] + 1 if free_d else mstart[mi + 1]
                for qq in range(mstart[mi], dstop):
                    a = mdirs[qq]
                    c1 = base + (cd if d >= 0 and a != d else 0.0)
                    for r in range(ti_start[i], ti_start[i + 1]):
                        tt = ti_tool[r]
                        if tt < 0:
                            c = c1
                            ts = t
                        else:
                            c = c1 + ti_extra[r] + (ct if t >= 0 and tt != t else 0.0)
                            ts = tt
                        if lazy:
                            f = c
                        else:
                            if not have_info:
                                dead, lb, kd, ud, kt, ut = set_info(P, child, dcnt, dfirst, tcnt, tfirst)
                                have_info = True
                            if dead:
                                continue
                            f = g + c + finish(P, lb, kd, ud, kt, ut, dcnt, dfirst, tcnt, tfirst, a, ts)
                            if not f < bound_cost - EPS:
                                continue
                        pf[q] = f
                        pc[q] = c
                        pi[q] = i
                        pa[q] = a
                        ptt[q] = tt
                        pts[q] = ts
                        pgen[q] = q
                        q += 1
            # insertion sort of this level's children (a handful to a few hundred)
            for x in range(lo + 1, q):
                y = x
                while y > lo and _before(pf, pi, pa, pgen, y, y - 1):
                    pf[y], pf[y - 1] = pf[y - 1], pf[y]
                    pc[y], pc[y - 1] = pc[y - 1], pc[y]
                    pi[y], pi[y - 1] = pi[y - 1], pi[y]
                    pa[y], pa[y - 1] = pa[y - 1], pa[y]
                    ptt[y], ptt[y - 1] = ptt[y - 1], ptt[y]
                    pts[y], pts[y - 1] = pts[y - 1], pts[y]
                    pgen[y], pgen[y - 1] = pgen[y - 1], pgen[y]
                    y -= 1
            slo[top] = lo
            shi[top] = q
            spos[top] = lo
        is_full = True
        for w in range(W):
            if placed[w] != full_w[w]:
                is_full = False
                break
        if is_full:
            return True, g, top
        if spos[top] >= shi[top]:  # every child tried: back up
            if prune_dead:
                if 2 * (ndead + 1) > dslots.shape[0]:
                    dk2 = np.zeros((2 * dkeys.shape[0], W), np.uint64)
                    dk2[:ndead] = dkeys[:ndead]
                    dkeys = dk2
                    dslots = np.full(2 * dslots.shape[0], -1, np.int64)
                    rehash(dslots, dkeys, ndead)
                ndead = _add_set(dslots, dkeys, ndead, placed)
            top -= 1
            continue
        x = spos[top]
        spos[top] = x + 1
        nodes += 1
        if nodes > node_limit:
            return False, INF, 0
        if deadline >= 0 and nodes % 8 == 0:
            with nb.objmode(now="float64"):
                now = _perf_counter()
            if now > deadline:
                return False, INF, 0
        i = pi[x]
        a = pa[x]
        c = pc[x]
        ts = pts[x]
        for w in range(W):
            child[w] = placed[w]
        child[i >> 6] |= np.uint64(1) << np.uint64(i & 63)
        if lazy:
            f = g + c + bound(P, child, a, ts)
            if not f < bound_cost - EPS:
                if not np.isfinite(f) and prune_dead:
                    if 2 * (ndead + 1) > dslots.shape[0]:
                        dk2 = np.zeros((2 * dkeys.shape[0], W), np.uint64)
                        dk2[:ndead] = dkeys[:ndead]
                        dkeys = dk2
                        dslots = np.full(2 * dslots.shape[0], -1, np.int64)
                        rehash(dslots, dkeys, ndead)
                    ndead = _add_set(dslots, dkeys, ndead, child)
                continue
        path[top, 0] = i
        path[top, 1] = a
        path[top, 2] = ptt[x]
        top += 1
        for w in range(W):
            sp[top, w] = child[w]
        sd[top] = a
        stt[top] = ts
        sg[top] = g + c
        fill = True
    return False, INF, 0


def _perf_counter():
    import time

    return time.perf_counter()


@_jit
def score(F, seq):
    """fastscore.FastCost.cost: (cost, infeasible steps) of ``seq`` (a permutation of the
    parts), with the same predicates as :func:`moves`, the greedy direction chain and the
    tool-in-hand programme, in the same order of float operations.

    F: (pred, OR start, OR masks, liaison, support, tool access, blocking, allowed start,
    allowed flat, may start, flags, allowed direction masks, tool option start, tool option
    index, tool option cost, untooled cost, has tools, support values (n, n) float,
    weights (direction change, tool change, stability, infeasible step, constant), tools).
    """
    (pred, or_start, or_masks, liaison, support, toolblock, block, allowed_start, allowed_dirs,
     can_start, flags, allowed_mask, to_start, to_tool, to_cost, untooled, has_tools, sv, wts,
     ntools) = F
    n = seq.shape[0]
    W = pred.shape[1]
    placed = np.zeros(W, np.uint64)
    n_inf = 0
    changes = 0
    cur = np.int64(0)  # the direction chain's current intersection (0: none, restart)
    val = np.zeros(max(ntools, 1), np.float64)
    present = np.zeros(max(ntools, 1), np.bool_)
    newval = np.zeros(max(ntools, 1), np.float64)
    none_state = True  # nothing in hand yet
    c_none = 0.0
    w_tool = wts[1]
    for k in range(n):
        i = seq[k]
        m = np.int64(0)
        if has_bit(placed, i):
            m = 0
        elif k == 0:
            if can_start[i]:
                m = allowed_mask[i]
        elif part_ok(pred, or_start, or_masks, liaison, support, toolblock, flags, placed, i):
            for j in range(allowed_start[i], allowed_start[i + 1]):
                a = allowed_dirs[j]
                if not meets3(block, a, i, placed):
                    m |= np.int64(1) << a
        if m != 0:
            opts = m
        else:
            n_inf += 1
            opts = allowed_mask[i]
        if opts == 0:
            cur = 0
        elif cur == 0:
            cur = opts
        else:
            x = cur & opts
            if x != 0:
                cur = x
            else:
                changes += 1
                cur = opts
        # the tool in hand
        if not has_tools[i]:
            u = untooled[i]
            if none_state:
                c_none = c_none + u
            else:
                for t in range(ntools):
                    if present[t]:
                        val[t] = val[t] + u
        elif none_state:
            for t in range(ntools):
                present[t] = False
            for r in range(to_start[i], to_start[i + 1]):
                val[to_tool[r]] = c_none + to_cost[r]
                present[to_tool[r]] = True
            none_state = False
        else:
            best = INF
            for t in range(ntools):
                if present[t] and val[t] < best:
                    best = val[t]
            best = best + w_tool
            for r in range(to_start[i], to_start[i + 1]):
                t = to_tool[r]
                old = val[t] if present[t] else best
                newval[t] = min(old, best) + to_cost[r]
            for t in range(ntools):
                present[t] = False
            for r in range(to_start[i], to_start[i + 1]):
                t = to_tool[r]
                val[t] = newval[t]
                present[t] = True
        placed[i >> 6] |= np.uint64(1) << np.uint64(i & 63)
    if none_state:
        tools = c_none
    else:
        tools = INF
        for t in range(ntools):
            if present[t] and val[t] < tools:
                tools = val[t]
    rest = 0.0
    if wts[2] != 0 and n > 1:
        s = 0.0
        for k in range(1, n):
            for q in range(k):
                s += sv[seq[k], seq[q]]
        rest -= wts[2] * s
    dc = changes if wts[0] != 0 else 0
    total = wts[0] * dc + tools + rest + wts[3] * n_inf + wts[4]
    return total, n_inf
