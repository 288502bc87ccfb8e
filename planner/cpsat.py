"""A second exact engine: the sequence as a CP-SAT model (OR-Tools), with its proven bound.

Position model: ``x[i][k]`` (part ``i`` is the ``k``-th placed; a permutation
matrix), ``pos[i] = sum_k k x[i][k]``, a direction choice ``z[i][a]`` among
the part's open directions and a tool choice ``w[i][c]`` among its
candidates. Per position, the direction ``Y[k][a]`` and the tool used
``U[k][b]`` (``x[i][k] and z[i][a] -> Y[k][a]``, exactly one per position;
a part with no direction or no tool takes the value "none"), the tool in
hand ``H[k][b]`` (a step with no tool keeps the previous one), and change
indicators ``dc[k] >= Y[k][a] - Y[k-1][a] - Y[k-1][none]`` and
``tc[k] >= U[k][b] - H[k-1][b] - H[k-1][empty]``. Predicates:

- precedence (given and implied by :func:`.relax.tighten`: a part blocked by
  ``j`` along every open direction goes in before ``j``), the base part first;
- blocking: ``z[i][a] -> pos[i] < pos[j]`` for every ``j`` blocking ``i``
  along ``a`` (grasp resources included);
- OR groups, and liaison / support when the problem requires them: some part
  of the group before ``i`` (the first part is exempt from liaison/support);
- tool access: ``i`` before every part that obstructs its fastening tool.

Not modelled: support under gravity (the centre-of-mass test) and auxiliary
resources' obstruction. With either present the model is a relaxation: its
bound still holds, and a sequence it returns is kept only when
:meth:`.problem.Problem.is_feasible` accepts it.

Objective: the direction-change and tool-change costs (weights and
reorientation / tool-change seconds), each part's least time and its tool's
extra time, scaled to integers (exactly: an objective whose coefficients are
not multiples of 1/1000 is refused). Terms that depend on the placed set or
the previous part (stability, auxiliary resources, set-up times, levels) are
refused too: :func:`supports` says which objectives the engine takes.

``ortools`` is imported inside the functions that use it (``asmplan --help``
stays instant).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from .base import Budget, Result, relative_gap
from .bounds import Compiled, compile_problem
from .objective import Objective, evaluate
from .problem import Problem, bits

SCALES = (1, 2, 4, 5, 10, 20, 100, 1000)


@dataclass
class CpOutcome:
    """What :func:`solve_cpsat` found (costs are the objective's full cost)."""

    sequence: list[int] | None
    directions: list[int] | None
    tools: list[str | None] | None
    cost: float  # the model's cost of the sequence (inf when none)
    lower_bound: float  # proven (inf: the model, hence the problem, has no feasible sequence)
    optimal: bool
    status: str
    elapsed_s: float
    exact_model: bool  # every predicate modelled (False: gravity or auxiliary resources left out)


def supports(problem: Problem, objective: Objective, cp: Compiled | None = None) -> str | None:
    """None when the engine models ``objective`` on ``problem`` exactly; else why not."""
    cp = cp or compile_problem(problem, objective)
    if cp.rule is not None:
        return "the levels term (merge context) is not modelled"
    if cp.uses_setup:
        return "set-up times (sequence-dependent) are not modelled"
    if cp.ws and problem.support_value is not None and problem.support_value.any():
        return "the stability term (support values) is not modelled"
    if cp.wr and problem.aux:
        return "the auxiliary-resource term is not modelled"
    if _scale(cp) is None:
        return "objective coefficients are not multiples of 1/1000"
    return None


def _coefficients(cp: Compiled) -> list[float]:
    out = [cp.cd, cp.ct]
    for row in cp.tool_extra:
        out.extend(row)
    return out


def _scale(cp: Compiled) -> int | None:
    vals = _coefficients(cp)
    if any(v < 0 for v in vals[:2]):
        return None
    for s in SCALES:
        if all(abs(v * s - round(v * s)) < 1e-9 for v in vals):
            return s
    return None


def solve_cpsat(
    problem: Problem,
    objective: Objective,
    time_s: float,
    hint: list[int] | None = None,
    workers: int = 2,
    cp: Compiled | None = None,
    seed: int = 0,
    options: dict | None = None,
    max_literals: int = 400_000,
) -> CpOutcome:
    """Solve (or bound) ``problem`` under ``objective`` with CP-SAT in ``time_s`` seconds."""
    t0 = time.perf_counter()  # before the import: the first one takes most of a second
    from ortools.sat.python import cp_model

    from .relax import tighten

    cp = cp or compile_problem(problem, objective)
    why = supports(problem, objective, cp)
    if why is not None:
        raise PlanningError(f"cpsat: {why}")
    s = _scale(cp)
    assert s is not None
    n = problem.n
    const = objective.constant(problem) + sum(cp.own)
    exact_model = problem.gravity is None and not problem.aux
    t = tighten(problem, cp)
    if t is None:
        return CpOutcome(None, None, None, math.inf, math.inf, False, "infeasible", time.perf_counter() - t0, exact_model)
    pred, open_dirs = t
    D = len(problem.direction_names)
    T = len(cp.tool_names)
    if n * n * (D + T + 2) > max_literals:
        return CpOutcome(None, None, None, math.inf, -math.inf, False, "too large", time.perf_counter() - t0, exact_model)
    m = cp_model.CpModel()
    x = [[m.new_bool_var(f"x{i}_{k}") for k in range(n)] for i in range(n)]
    for i in range(n):
        m.add_exactly_one(x[i])
    for k in range(n):
        m.add_exactly_one(x[i][k] for i in range(n))
    pos = [m.new_int_var(0, n - 1, f"pos{i}") for i in range(n)]
    for i in range(n):
        m.add(pos[i] == sum(k * x[i][k] for k in range(1, n)))
    # directions: the open ones (closed ones are blocked by an ancestor)
    dirs = [[a for a in problem.allowed[i] if open_dirs[i] >> a & 1] for i in range(n)]
    z = [{a: m.new_bool_var(f"z{i}_{a}") for a in dirs[i]} for i in range(n)]
    for i in range(n):
        if z[i]:
            m.add_exactly_one(z[i].values())
    # tools: candidate indices into cp.tool_names (-1: none)
    w = [{c: m.new_bool_var(f"w{i}_{c}") for c, tt in enumerate(cp.tools[i]) if tt >= 0} for i in range(n)]
    for i in range(n):
        if w[i]:
            m.add_exactly_one(w[i].values())

    def before(j: int, i: int) -> None:
        m.add(pos[j] + 1 <= pos[i])

    if problem.base is not None:
        m.add(x[problem.base][0] == 1)
    for i in range(n):
        for j in bits(pred[i]):
            before(j, i)
        for a, za in z[i].items():
            bm = problem.block_mask[a][i]
            if problem.grasp_block is not None:
                bm |= problem.grasp_block[a][i]
            for j in bits(bm & ~(1 << i)):
                m.add(pos[i] + 1 <= pos[j]).only_enforce_if(za)
        if problem.tool_block_mask is not None:
            for j in bits(problem.tool_block_mask[i] & ~(1 << i)):
                before(i, j)
    order: dict[tuple[int, int], object] = {}

    def lit_before(j: int, i: int):
        key = (j, i)
        if key not in order:
            b = m.new_bool_var(f"b{j}_{i}")
            m.add(pos[j] + 1 <= pos[i]).only_enforce_if(b)
            order[key] = b
        return order[key]

    groups: list[tuple[int, int, bool]] = []  # (part, mask, the first part is exempt)
    for i in range(n):
        for g in problem.or_mask[i] if problem.or_mask else []:
            groups.append((i, g, False))
        o = problem.options
        if o.require_liaison and problem.liaison_mask is not None:
            groups.append((i, problem.liaison_mask[i], True))
        if o.require_stability and problem.support_mask is not None:
            groups.append((i, problem.support_mask[i], True))
    for i, g, exempt in groups:
        if any(pred[i] >> j & 1 for j in bits(g)):
            continue  # a predecessor is in the group: always met
        lits = [lit_before(j, i) for j in bits(g & ~(1 << i)) if not pred[j] >> i & 1]
        if exempt:
            lits.append(x[i][0])
        if not lits:
            return CpOutcome(None, None, None, math.inf, math.inf, False, "infeasible", time.perf_counter() - t0, exact_model)
        m.add_bool_or(lits)

    # per-position direction and tool values ("none" last)
    need_dnone = any(not dirs[i] for i in range(n))
    need_tnone = any(not w[i] for i in range(n))
    Y = [[m.new_bool_var(f"Y{k}_{a}") for a in range(D + need_dnone)] for k in range(n)]
    U = [[m.new_bool_var(f"U{k}_{b}") for b in range(T + need_tnone)] for k in range(n)]
    for k in range(n):
        if time.perf_counter() - t0 > 0.5 * time_s:  # building the model would eat the budget
            return CpOutcome(None, None, None, math.inf, -math.inf, False, "too large to build in time",
                             time.perf_counter() - t0, exact_model)
        m.add_exactly_one(Y[k])
        m.add_exactly_one(U[k])
        for i in range(n):
            if dirs[i]:
                for a, za in z[i].items():
                    m.add_bool_or([x[i][k].Not(), za.Not(), Y[k][a]])
            else:
                m.add_implication(x[i][k], Y[k][D])
            if w[i]:
                for c, wc in w[i].items():
                    m.add_bool_or([x[i][k].Not(), wc.Not(), U[k][cp.tools[i][c]]])
            else:
                m.add_implication(x[i][k], U[k][T])
    # tool in hand: U itself when every part uses a tool
    if need_tnone:
        H = [[m.new_bool_var(f"H{k}_{b}") for b in range(T + 1)] for k in range(n)]  # T: empty hand
        for k in range(n):
            m.add_exactly_one(H[k])
            for b in range(T):
                m.add_implication(U[k][b], H[k][b])
                if k == 0:
                    m.add(H[k][b] == 0).only_enforce_if(U[k][T])
                else:
                    m.add(H[k][b] == H[k - 1][b]).only_enforce_if(U[k][T])
    else:
        H = U
    dc_terms, tc_terms = [], []
    for k in range(1, n):
        if cp.cd > 0:
            dk = m.new_bool_var(f"dc{k}")
            for a in range(D):
                prev_none = Y[k - 1][D] if need_dnone else 0
                m.add(dk >= Y[k][a] - Y[k - 1][a] - prev_none)
            dc_terms.append(dk)
        if cp.ct > 0:
            tk = m.new_bool_var(f"tc{k}")
            for b in range(T):
                empty = H[k - 1][T] if need_tnone else 0
                m.add(tk >= U[k][b] - H[k - 1][b] - empty)
            tc_terms.append(tk)
    cd, ct = round(cp.cd * s), round(cp.ct * s)
    extra = [
        round(cp.tool_extra[i][c] * s) * wc for i in range(n) for c, wc in w[i].items() if cp.tool_extra[i][c]
    ]
    m.minimize(cd * sum(dc_terms) + ct * sum(tc_terms) + sum(extra))
    if hint is not None:
        ev = evaluate(problem, objective, hint)
        index = {nm: b for b, nm in enumerate(cp.tool_names)}
        for k, i in enumerate(ev.sequence):
            for kk in range(n):
                m.add_hint(x[i][kk], kk == k)
            d = ev.directions[k]
            for a, za in z[i].items():
                m.add_hint(za, a == d)
            tn = ev.tools[k]
            for c, wc in w[i].items():
                m.add_hint(wc, tn is not None and cp.tools[i][c] == index[tn])
    solver = cp_model.CpSolver()
    left = max(0.05, time_s - (time.perf_counter() - t0))
    # CP-SAT stops a little after its limit (presolve, the last solutions' checks)
    solver.parameters.max_time_in_seconds = max(0.05, 0.9 * left - 0.05)
    solver.parameters.num_workers = max(1, min(2, workers))
    solver.parameters.random_seed = seed
    for k, v in (options or {}).items():
        if k == "subsolvers":
            solver.parameters.subsolvers.extend(v)
        else:
            setattr(solver.parameters, k, v)
    st = solver.solve(m)
    name = solver.status_name(st)
    elapsed = time.perf_counter() - t0
    if st == cp_model.INFEASIBLE:
        return CpOutcome(None, None, None, math.inf, math.inf, False, name, elapsed, exact_model)
    lb = solver.best_objective_bound / s + const if st in (cp_model.OPTIMAL, cp_model.FEASIBLE) else -math.inf
    if st not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return CpOutcome(None, None, None, math.inf, lb, False, name, elapsed, exact_model)
    seq = sorted(range(n), key=lambda i: solver.value(pos[i]))
    dsel = [next((a for a, za in z[i].items() if solver.value(za)), -1) for i in seq]
    tsel = [
        next((cp.tool_names[cp.tools[i][c]] for c, wc in w[i].items() if solver.value(wc)), None)
        for i in seq
    ]
    cost = solver.objective_value / s + const
    return CpOutcome(seq, dsel, tsel, cost, lb, st == cp_model.OPTIMAL, name, elapsed, exact_model)


def plan_cpsat(
    problem: Problem, objective: Objective, budget: Budget, rng: np.random.Generator, params: dict
) -> Result:
    """The exact planner's ``method=cpsat``: CP-SAT under ``budget.time_s`` (``time_s``
    seconds without one), started from the constructive plan (``hint``), with
    ``workers`` (at most 2) search workers; the plan states the proven bound and gap."""
    from .greedy import disassemble
    from .relax import lower_bound

    t0 = time.perf_counter()
    total = budget.time_s if budget.time_s is not None else float(params.get("time_s", 10.0))
    cp = compile_problem(problem, objective)
    why = supports(problem, objective, cp)
    if why is not None:
        raise PlanningError(f"exact method=cpsat: {why}; use method=astar or the lns planner")
    hint = None
    if params.get("hint", True):
        from .lns import improve

        # on a monotone problem the greedy never gets stuck: past its share it goes on unranked
        # (hurried) rather than giving up, so a large model still has its plan (at 1,500 parts
        # and 2 s it had none: "no feasible sequence found within the budget")
        g = disassemble(problem, max(cp.cd, 0.0), max(cp.ct, 0.0), 200_000, t0 + 0.1 * total, finish=True)
        hint = g.sequence
        if hint is not None and cp.rule is None:
            # a better start models fewer segments
            hint, _ = improve(problem, objective, hint, t0 + 0.15 * total, cp=cp)
    lb = lower_bound(problem, objective, cp)
    status = ""
    seg = None
    if hint is not None and params.get("segments", True):
        # the run relaxation first: when its optimum linearises, that plan is proven optimal
        seg = segment_search(problem, objective, 0.5 * (total - (time.perf_counter() - t0)), hint, cp,
                             int(rng.integers(0, 2**31)))
        lb = max(lb, seg.lower_bound)
        status = f"runs {seg.status}"
        if seg.sequence is not None and problem.is_feasible(seg.sequence):
            if evaluate(problem, objective, seg.sequence).cost < evaluate(problem, objective, hint).cost:
                hint = seg.sequence
    seq = hint
    out = None
    if hint is None or evaluate(problem, objective, hint).cost > lb + 1e-9:
        # the final evaluation and result take a few hundredths of a second
        left = total - (time.perf_counter() - t0) - min(0.05 * total, 0.3)
        out = solve_cpsat(problem, objective, left, hint, int(params.get("workers", 2)), cp,
                          int(rng.integers(0, 2**31)))
        lb = max(lb, out.lower_bound)
        status = (status + ", " if status else "") + f"positions {out.status}"
        if out.sequence is not None and problem.is_feasible(out.sequence):
            if hint is None or evaluate(problem, objective, out.sequence).cost < evaluate(problem, objective, hint).cost:
                seq = out.sequence
    if seq is None:
        if math.isinf(lb) and lb > 0:
            from ..errors import InfeasibleError
            from .diagnosis import diagnose

            diag = diagnose(problem)
            raise InfeasibleError("no feasible sequence: " + diag.summary(), diag)
        raise PlanningError("exact method=cpsat: no feasible sequence found within the budget; raise it")
    ev = evaluate(problem, objective, seq)
    lb = min(lb, ev.cost)
    gap = relative_gap(ev.cost, lb)
    optimal = gap <= 1e-12
    msg = f"proven optimal: cost {ev.cost:g}" if optimal else (
        f"CP-SAT ({status}): best cost {ev.cost:g}, lower bound {lb:g}, gap {100 * gap:.1f}%"
    )
    return Result(
        sequence=list(ev.sequence),
        evaluation=ev,
        planner="exact",
        success=bool(ev.feasible),
        message=msg,
        iterations=0,
        elapsed_s=time.perf_counter() - t0,
        seed=None,
        optimal=optimal,
        lower_bound=lb,
        gap=0.0 if optimal else gap,
        params=dict(params),
        extra={"method": "cpsat", "status": status,
               "exact_model": problem.gravity is None and not problem.aux},
    )


@dataclass
class SegmentOutcome:
    """What :func:`segment_search` found: a feasible sequence (or None) and a proven bound."""

    sequence: list[int] | None
    lower_bound: float  # full cost (objective constant included); -inf: none proven
    status: str
    elapsed_s: float


def segment_search(
    problem: Problem,
    objective: Objective,
    time_s: float,
    hint: list[int],
    cp: Compiled | None = None,
    seed: int = 0,
    max_cells: int = 40_000,
    symmetry: bool = True,
    subsolvers: tuple[str, ...] = ("core", "max_lp"),
    term_counts: tuple[int, int] | None = None,
    segments: int | None = None,
    refute: bool = False,
    build_share: float = 0.5,
) -> SegmentOutcome:
    """CP-SAT on the run relaxation: better plans, and a proven bound.

    Any sequence is a series of segments (maximal runs of one direction and one
    tool); its cost is the changes between consecutive segments. The model gives
    each part a segment ``s[i]`` (at most ``cost(hint)`` changes, so
    ``cost(hint) + 1`` segments), each segment a direction and a tool, a part
    only a segment whose direction is open to it and whose tool is one of its
    candidates, and orders segments as precedence (strictly where the two parts
    share no open direction or no tool), blocking (``z[i][a] -> s[i] <= s[j]``
    for ``j`` blocking ``i`` along ``a``) and tool access require. The order
    inside a segment is left free, so every feasible sequence is a solution
    (same cost) and the model's proven bound holds for the problem. A solution is
    turned into a sequence segment by segment, each part placed when the
    predicates let it go in along its segment's direction; None when that gets
    stuck. Only the direction- and tool-change objective with per-part constant
    times (:func:`supports`), every part with an open direction; ``max_cells``
    caps parts x segments (beyond it: no model, bound -inf).

    ``segments`` (K) below ``cost(hint) + 1`` models only the sequences of at most K
    segments: a smaller model, proven faster. The bound stays one of the whole problem:
    a sequence with more than K segments has at least K boundaries, each changing
    something (at least ``unit``, the cheaper change cost), so the bound returned is
    ``min(model bound, K * unit)`` (plus the constant), and a model with no solution
    proves ``K * unit``, not infeasibility. ``refute``: no objective (a feasibility
    problem, refuted faster); when every change cost is a multiple of ``unit`` it also caps
    the changes' cost at ``(K - 1) * unit`` (a sequence that cheap has at most K - 1
    boundaries, so it is a solution), so a refutation proves ``K * unit`` of the cost
    itself, where the segment count alone proves less when one boundary may change both.
    """
    t0 = time.perf_counter()  # before the import: the first one takes most of a second
    from ortools.sat.python import cp_model

    from .relax import tighten

    cp = cp or compile_problem(problem, objective)
    none = SegmentOutcome(None, -math.inf, "not modelled", 0.0)
    if supports(problem, objective, cp) is not None or cp.cd <= 0 and cp.ct <= 0:
        return none
    if any(x for row in cp.tool_extra for x in row):
        return none  # tool-dependent times: not in this model
    ev = evaluate(problem, objective, hint)
    n = problem.n
    const = objective.constant(problem) + sum(cp.own)
    unit = min(c for c in (cp.cd, cp.ct) if c > 0)
    K = int(math.floor((ev.cost - const) / unit + 1e-9)) + 1
    cap = math.inf  # the bound of the sequences the model leaves out (more than K segments)
    if segments is not None and 1 <= segments < K:
        K = segments
        cap = const + K * unit
    if n * K > max_cells:
        return none
    t = tighten(problem, cp)
    if t is None:
        return SegmentOutcome(None, math.inf, "infeasible", time.perf_counter() - t0)
    pred, open_dirs = t
    dirs = [[a for a in problem.allowed[i] if open_dirs[i] >> a & 1] for i in range(n)]
    if cp.cd > 0 and not all(dirs):
        return none  # a part with no direction resets the change count: not modelled
    s_ = _scale(cp)
    assert s_ is not None
    D = len(problem.direction_names)
    T = len(cp.tool_names)
    m = cp_model.CpModel()
    seg = [m.new_int_var(0, K - 1, f"s{i}") for i in range(n)]
    x = [[m.new_bool_var(f"x{i}_{k}") for k in range(K)] for i in range(n)]
    for i in range(n):
        m.add_exactly_one(x[i])
        m.add(seg[i] == sum(k * x[i][k] for k in range(1, K)))
    z = [{a: m.new_bool_var(f"z{i}_{a}") for a in dirs[i]} for i in range(n)]
    tl = [sorted({tt for tt in cp.tools[i] if tt >= 0}) for i in range(n)]
    w = [{b: m.new_bool_var(f"w{i}_{b}") for b in tl[i]} for i in range(n)]
    for i in range(n):
        if z[i]:
            m.add_exactly_one(z[i].values())
        if w[i]:
            m.add_exactly_one(w[i].values())
    Dk = [[m.new_bool_var(f"D{k}_{a}") for a in range(D)] for k in range(K)]
    Tk = [[m.new_bool_var(f"T{k}_{b}") for b in range(T)] for k in range(K)]
    for k in range(K):
        m.add_exactly_one(Dk[k])
        if T:
            m.add_exactly_one(Tk[k])
    if problem.base is not None:
        m.add(seg[problem.base] == 0)
    for i in range(n):
        if time.perf_counter() - t0 > build_share * time_s:  # building the model would eat the budget
            return SegmentOutcome(None, -math.inf, "too large to build in time", time.perf_counter() - t0)
        for j in bits(pred[i]):
            split = (cp.cd > 0 and not open_dirs[i] & open_dirs[j]) or (
                cp.ct > 0 and tl[i] and tl[j] and not cp.tool_mask[i] & cp.tool_mask[j]
            )
            m.add(seg[j] + int(bool(split)) <= seg[i])
        for a, za in z[i].items():
            bm = problem.block_mask[a][i]
            if problem.grasp_block is not None:
                bm |= problem.grasp_block[a][i]
            for j in bits(bm & ~(1 << i)):
                m.add(seg[i] <= seg[j]).only_enforce_if(za)
                # j blocks i along a and i blocks j along b: not both (each must go in first)
                for b, zb in z[j].items():
                    if j > i and _blockers(problem, j, b) >> i & 1:
                        m.add_bool_or([za.Not(), zb.Not()])
        if problem.tool_block_mask is not None:
            for j in bits(problem.tool_block_mask[i] & ~(1 << i)):
                m.add(seg[i] <= seg[j])
        for k in range(K):
            if cp.cd > 0:
                m.add_bool_or([x[i][k].Not()] + [Dk[k][a] for a in dirs[i]])
                for a, za in z[i].items():
                    m.add_bool_or([x[i][k].Not(), za.Not(), Dk[k][a]])
            if cp.ct > 0 and tl[i]:
                m.add_bool_or([x[i][k].Not()] + [Tk[k][b] for b in tl[i]])
                for b, wb in w[i].items():
                    m.add_bool_or([x[i][k].Not(), wb.Not(), Tk[k][b]])
    terms = []
    cd, ct = round(cp.cd * s_), round(cp.ct * s_)
    # symmetry: the used segments are a prefix, and each used one after the first changes
    # something counted (two neighbours alike would merge into one)
    used = [m.new_bool_var(f"u{k}") for k in range(K)]
    for k in range(K):
        m.add_max_equality(used[k], [x[i][k] for i in range(n)])
        if k:
            m.add_implication(used[k], used[k - 1])
    dcs: list = []
    tcs: list = []
    for k in range(1, K):
        changes = []
        if cd:
            d = m.new_bool_var(f"dc{k}")
            for a in range(D):
                m.add(d >= Dk[k][a] - Dk[k - 1][a])
            terms.append(cd * d)
            changes.append(d)
            dcs.append(d)
        if ct and T:
            tc = m.new_bool_var(f"tc{k}")
            for b in range(T):
                m.add(tc >= Tk[k][b] - Tk[k - 1][b])
            terms.append(ct * tc)
            changes.append(tc)
            tcs.append(tc)
        if symmetry and changes:
            m.add_bool_or(changes).only_enforce_if(used[k])
    if symmetry:
        m.add(sum(terms) >= min(c for c in (cd, ct) if c > 0) * sum(used[1:]))
    if term_counts is not None:  # proven least direction / tool changes (split_bound)
        if dcs:
            m.add(sum(dcs) >= int(term_counts[0]))
        if tcs:
            m.add(sum(tcs) >= int(term_counts[1]))
    if not refute:
        m.minimize(sum(terms))
    elif cap < math.inf and _multiples(cp, unit):
        # no sequence costs (K - 1) x unit or less: every cost is a multiple of unit, so a
        # refuted model proves K x unit, and one of at most K - 1 boundaries is all it needs
        m.add(sum(terms) <= round((K - 1) * unit * s_))
    # hint: the plan's own segments
    index = {nm: b for b, nm in enumerate(cp.tool_names)}
    k, hd, ht = 0, [0] * K, [0] * K
    for step, i in enumerate(ev.sequence):
        if step and (ev.steps[step].terms["direction_changes"] or ev.steps[step].terms["tool_changes"]):
            k += 1
        k = min(k, K - 1)
        m.add_hint(seg[i], k)
        for kk in range(K):
            m.add_hint(x[i][kk], kk == k)
        d, tn = ev.directions[step], ev.tools[step]
        for a, za in z[i].items():
            m.add_hint(za, a == d)
        for b, wb in w[i].items():
            m.add_hint(wb, tn is not None and index[tn] == b)
        hd[k] = d if d >= 0 else hd[k]
        ht[k] = index[tn] if tn is not None else ht[k]
    for kk in range(K):
        if kk > k:  # unused segments keep the last one's direction and tool
            hd[kk], ht[kk] = hd[k], ht[k]
        for a in range(D):
            m.add_hint(Dk[kk][a], a == hd[kk])
        for b in range(T):
            m.add_hint(Tk[kk][b], b == ht[kk])
    solver = cp_model.CpSolver()
    # CP-SAT stops a little after its limit (presolve, the last solutions' checks)
    solver.parameters.max_time_in_seconds = max(0.05, 0.9 * (time_s - (time.perf_counter() - t0)) - 0.05)
    solver.parameters.num_workers = 2
    # the core-based worker raises the bound; max_lp finds solutions
    solver.parameters.subsolvers.extend(subsolvers)
    solver.parameters.random_seed = seed
    st = solver.solve(m)
    name = solver.status_name(st)
    if st not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        # the objective bound holds with no solution found too (UNKNOWN)
        lb = math.inf if st == cp_model.INFEASIBLE else solver.best_objective_bound / s_ + const
        return SegmentOutcome(None, min(lb, cap), name, time.perf_counter() - t0)
    lb = min(solver.best_objective_bound / s_ + const, cap)
    segs = [solver.value(seg[i]) for i in range(n)]
    da = [next((a for a, za in z[i].items() if solver.value(za)), -1) for i in range(n)]
    seq = _linearise(problem, segs, da)
    return SegmentOutcome(seq, lb, name, time.perf_counter() - t0)


def _multiples(cp: Compiled, unit: float) -> bool:
    """Every change cost is a whole multiple of ``unit`` (so is every sequence's)."""
    return all(abs(c / unit - round(c / unit)) < 1e-9 for c in (cp.cd, cp.ct) if c > 0)


def _blockers(problem: Problem, i: int, a: int) -> int:
    bm = problem.block_mask[a][i]
    if problem.grasp_block is not None:
        bm |= problem.grasp_block[a][i]
    return bm & ~(1 << i)


def _linearise(problem: Problem, segs: list[int], da: list[int]) -> list[int] | None:
    """Segment by segment, each part once the parts that must precede it (predecessors, and
    parts it blocks along their chosen direction) are in and it can go in along its own
    direction (None: stuck, e.g. a cycle inside a segment)."""
    n = problem.n
    first = [0] * n  # parts that must go in before i
    for i in range(n):
        first[i] |= problem.pred_mask[i]
        if da[i] >= 0:
            for j in bits(_blockers(problem, i, da[i])):
                first[j] |= 1 << i
    out: list[int] = []
    placed = 0
    for k in sorted(set(segs)):
        todo = [i for i in range(n) if segs[i] == k]
        while todo:
            for i in todo:
                if first[i] & ~placed & ~(1 << i):
                    continue
                fd = problem.feasible_directions(placed, i)
                if fd and (da[i] < 0 or da[i] in fd):
                    break
            else:
                return None
            todo.remove(i)
            out.append(i)
            placed |= 1 << i
    return out


def segment_deepening(
    problem: Problem,
    objective: Objective,
    time_s: float,
    hint: list[int],
    cp: Compiled | None = None,
    seed: int = 0,
    max_cells: int = 40_000,
    lower: float = -math.inf,
    term_counts: tuple[int, int] | None = None,
) -> SegmentOutcome:
    """The run relaxation's bound by deepening: ever more segments, each model small.

    :func:`segment_search` with ``segments`` K proves ``K * unit`` (plus the constant)
    when no sequence of at most K segments exists, and such a model, below the optimum,
    is refuted as a feasibility problem (no objective) in a fraction of a second where the
    full model (``cost(hint) + 1`` segments) proves little in the same time (200 parts,
    tool changes alone: 25 in 2.8 s by the refutations, nothing in 3.7 s by the full
    model). From the proven ``lower`` (a cost), K grows by a step (a quarter of the way to
    the hint's segment count); each refuted K is the new floor; a try that runs out of
    time halves the step. The last try, when the step reaches the first K no try decided
    or a try finds a solution, optimises a model a little above the floor with the rest
    of the time: its proven bound (the relaxation's optimum when OPTIMAL), never below the
    floor, and its sequence. Every bound returned is one of the whole problem (the
    docstring of :func:`segment_search`). ``lower_bound`` -inf: nothing proven (not
    modelled, too large).
    """
    t0 = time.perf_counter()
    end = t0 + time_s
    cp = cp or compile_problem(problem, objective)
    none = SegmentOutcome(None, -math.inf, "not modelled", 0.0)
    if supports(problem, objective, cp) is not None or cp.cd <= 0 and cp.ct <= 0:
        return none
    const = objective.constant(problem) + sum(cp.own)
    unit = min(c for c in (cp.cd, cp.ct) if c > 0)
    ev = evaluate(problem, objective, hint)
    full = int(math.floor((ev.cost - const) / unit + 1e-9)) + 1  # the hint's segments
    # where K starts. A refuted K proves a cost of K x unit; with every cost a multiple of
    # unit the refutation caps the cost at (K - 1) x unit (segment_search), so a cost bound
    # L is the floor (L - const) / unit; else it says at least (L - const) / (the dearer
    # change) boundaries
    per = unit if _multiples(cp, unit) else max(cp.cd, cp.ct)
    lo = max(0, math.floor((lower - const) / per + 1e-9)) if math.isfinite(lower) else 0
    if problem.n * min(full, lo + 2) > max_cells:
        return none  # not even the smallest model fits
    # (no change cost is negative: every sequence costs at least the constant)
    lb, status, seq = max(lower, const), "no time" if lo + 1 < full else "at the hint", None
    least = 0.3 + 0.002 * problem.n  # a try's model takes about 1 ms a part to build
    step = max(1, (full - lo) // 4)
    unknown = full  # the fewest segments a refutation could not decide
    tries = 0
    while lo + 1 < full:
        left = end - time.perf_counter()
        if left < 0.15:
            break
        K = lo + step
        if K >= unknown and step > 1:
            step = max(1, step // 2)
            continue
        if K >= unknown:
            break
        out = segment_search(problem, objective, min(left, max(least, 0.5 * left)), hint, cp, seed + tries,
                             max_cells, term_counts=term_counts, segments=K, refute=True,
                             subsolvers=("default_lp", "no_lp"), build_share=0.8)
        tries += 1
        if out.status == "not modelled":
            return out if tries == 1 else SegmentOutcome(seq, lb, status, time.perf_counter() - t0)
        if out.status == "too large to build in time":
            if end - time.perf_counter() < least:
                break
            continue  # (a loaded machine): the next try has the rest of the time
        if out.status == "INFEASIBLE":
            lo = K
            lb, status = max(lb, const + K * unit), f"refuted {K} segments"
            continue
        unknown = K  # a solution with K segments (FEASIBLE, OPTIMAL), or undecided
        if out.status in ("OPTIMAL", "FEASIBLE"):
            break
        step = max(1, step // 2)
    left = end - time.perf_counter()
    if left >= 0.15 and lo + 1 < full:
        # refuting the optimum's own segment count is the hardest try; a model a little above
        # the floor has solutions, and its optimisation may prove more than the floor
        K = min(full, max(lo + 3, unknown))
        out = segment_search(problem, objective, left, hint, cp, seed + tries, max_cells,
                             term_counts=term_counts, segments=None if K >= full else K, build_share=0.8)
        if out.status == "INFEASIBLE" and K >= full:
            return SegmentOutcome(None, math.inf, "infeasible", time.perf_counter() - t0)
        if out.status == "INFEASIBLE":
            lb, status = max(lb, const + K * unit), f"refuted {K} segments"
        elif math.isfinite(out.lower_bound) or out.sequence is not None:
            if out.lower_bound > lb or out.status == "OPTIMAL":
                lb, status = max(lb, out.lower_bound), f"{out.status} with {K} segments"
            seq = out.sequence
    return SegmentOutcome(seq, lb, status, time.perf_counter() - t0)


def split_bound(
    problem: Problem,
    objective: Objective,
    cp: Compiled,
    hint: list[int],
    seconds_each: float,
    deadline: float,
    rng: np.random.Generator,
    max_cells: int = 30_000,
) -> tuple[float, dict]:
    """A proven bound: the least direction changes alone plus the least tool changes alone.

    Every sequence pays ``cd * dc + ct * tc`` (plus what no order changes), so the sum
    of the two separate optima (each from :func:`segment_search` on the objective with
    the other change cost set to zero; its proven bound where it is not proven
    optimal) is a lower bound of the whole. A term the run relaxation does not bound
    (not modelled, too large, out of time) takes the cheap bound of that term alone
    (:func:`.relax.lower_bound` on its objective: chains and families on the tightened
    problem), and each term the larger of the two, so the sum is never below the
    cheap bound of the whole. Returns (bound, {term: status}); -inf only when neither
    bounds a term. ``how["counts"]``: the least direction and tool changes proven.
    """
    if cp.cd <= 0 or cp.ct <= 0:
        return -math.inf, {}
    base = objective.constant(problem) + sum(cp.own)
    parts = {
        "direction_changes": Objective(objective.form, {**dict(objective.weights), "tool_changes": 0.0},
                                       0.0, objective.reorientation_s),
        "tool_changes": Objective(objective.form, {**dict(objective.weights), "direction_changes": 0.0},
                                  objective.tool_change_s, 0.0),
    }
    from .relax import lower_bound

    total = base
    how: dict = {}
    counts: list[int] = []
    for term, obj in parts.items():
        cp1 = compile_problem(problem, obj)
        cheap = lower_bound(problem, obj, cp1, deadline=deadline)  # this term alone, no search
        if cheap == math.inf:
            return math.inf, how
        term_lb = cheap
        left = min(seconds_each, deadline - time.perf_counter())
        if left > 0.1:
            # a plan good for this term alone: fewer segments to model
            from .greedy import disassemble
            from .lns import improve

            t0 = time.perf_counter()
            g = disassemble(problem, max(cp1.cd, 0.0), max(cp1.ct, 0.0), 200_000, t0 + 0.05 * left)
            h = hint
            if g.sequence is not None:  # (the deepening's models do not grow with the hint's cost)
                h, _ = improve(problem, obj, g.sequence, t0 + 0.1 * left, cp=cp1)
                if evaluate(problem, obj, hint).cost < evaluate(problem, obj, h).cost:
                    h = hint
            left -= time.perf_counter() - t0
            out = segment_deepening(problem, obj, left, h, cp1, int(rng.integers(0, 2**31)), max_cells,
                                    lower=cheap)
            how[term] = out.status
            if out.lower_bound == math.inf:
                return math.inf, how
            term_lb = max(term_lb, out.lower_bound)
        else:
            how[term] = "no time"
        if not math.isfinite(term_lb):
            return -math.inf, how
        total += term_lb - base
        w = cp.cd if term == "direction_changes" else cp.ct
        counts.append(max(0, math.ceil((term_lb - base) / w - 1e-9)))
    how["counts"] = tuple(counts)
    return total, how
