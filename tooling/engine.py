"""Evaluating rule conditions and checks, each with a one-line reason for the trace.

Facts are a flat dict of a part's attributes (symbols normalised by
:func:`asmplan.tooling.catalogue.symbol`). A list-valued attribute matches a
condition when any element does, as CLIPS's ``(head_type $? slotted $?)`` does
in seed 000 Fig. 4.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .catalogue import Gripper, Tool, symbol
from .rules import Check, Condition, SelectRule, Settings, TimeRule


def fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    return str(v)


def _missing(v: Any) -> bool:
    return v is None or (isinstance(v, str) and v == "")


def _values(v: Any) -> list[Any]:
    return [symbol(x) for x in v] if isinstance(v, (list, tuple)) else [symbol(v)]


def _eq(a: Any, b: Any, tol: float) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool) and not isinstance(b, bool):
        return abs(float(a) - float(b)) <= tol
    return a == b


def condition(c: Condition, facts: dict[str, Any], tol: float = 1e-9) -> tuple[bool, str]:
    """Whether ``c`` holds for ``facts``, and why (``"head_type = slotted"`` or
    ``"head_type is phillips, rule wants slotted"``)."""
    v = facts.get(c.attr)
    if c.op == "present":
        ok = (not _missing(v)) == bool(c.value)
        return ok, c.text() if ok else f"{c.attr} is {'not given' if _missing(v) else fmt(v)}, rule wants it {'given' if c.value else 'absent'}"
    if _missing(v):
        return False, f"{c.attr} is not given (rule wants {c.text()})"
    vals = _values(v)
    if c.op in ("eq", "in"):
        ok = any(_eq(x, y, tol) for x in vals for y in c.value)
    elif c.op == "not_in":
        ok = not any(_eq(x, y, tol) for x in vals for y in c.value)
    elif c.op == "ne":
        ok = all(not _eq(x, symbol(c.value), tol) for x in vals)
    else:
        nums = [x for x in vals if isinstance(x, (int, float)) and not isinstance(x, bool)]
        if not nums:
            return False, f"{c.attr} is {fmt(v)}, not a number (rule wants {c.text()})"
        cmp = {"lt": lambda a: a < c.value, "le": lambda a: a <= c.value,
               "gt": lambda a: a > c.value, "ge": lambda a: a >= c.value}[c.op]
        ok = any(cmp(x) for x in nums)
    return ok, c.text() if ok else f"{c.attr} is {fmt(v)}, rule wants {c.text()}"


def conditions(when: Sequence[Condition], when_any: Sequence[Sequence[Condition]], facts: dict[str, Any],
               tol: float = 1e-9) -> tuple[bool, list[str]]:
    """All of ``when`` and (if given) one group of ``when_any``; the reasons (the first failure
    when it does not hold)."""
    why: list[str] = []
    for c in when:
        ok, text = condition(c, facts, tol)
        if not ok:
            return False, [text]
        why.append(text)
    if when_any:
        fails = []
        for group in when_any:
            results = [condition(c, facts, tol) for c in group]
            if all(ok for ok, _ in results):
                return True, why + ["(" + " and ".join(t for _, t in results) + ")"]
            fails.append(next(t for ok, t in results if not ok))
        return False, ["no alternative holds: " + "; ".join(fails)]
    return True, why


Item = Tool | Gripper


def required_grip_force(mass_kg: float, fingers: int, st: Settings) -> float:
    """N each finger must press so friction holds the part under gravity plus acceleration:
    F = m (g + a) S / (mu n)."""
    return mass_kg * (st.gravity_m_s2 + st.acceleration_m_s2) * st.safety_factor / (st.friction * max(fingers, 1))


def check(ch: Check, facts: dict[str, Any], item: Item, st: Settings) -> tuple[bool, str]:
    """Whether catalogue ``item`` passes ``ch`` for the part described by ``facts``, and why."""
    pv = facts.get(ch.part)
    tol = st.tolerance if ch.tolerance is None else ch.tolerance
    fields = item.fields()
    if _missing(pv):
        if ch.if_missing == "pass":
            return True, f"{ch.name}: not checked ({ch.part} not given)"
        return False, f"{ch.name}: part gives no {ch.part}"
    if ch.op == "grip_force":
        mass = _num(pv)
        if mass is None:
            return False, f"{ch.name}: {ch.part} {fmt(pv)} is not a mass"
        field_name = ch.tool if isinstance(ch.tool, str) else "gripping_force"
        force = fields.get(field_name)
        need = required_grip_force(mass, int(fields.get("fingers", 2) or 2), st)
        ok = force is not None and need <= float(force)
        return ok, (f"{ch.name}: {fmt(mass)} kg needs {need:.3g} N per finger "
                    f"{'<=' if ok else '>'} {field_name} {fmt(force)} N")
    if ch.op == "within":
        lo_f, hi_f = ch.tool  # type: ignore[misc]
        lo, hi = float(fields.get(lo_f) or 0.0), float(fields.get(hi_f) or 0.0)
        x = _num(pv)
        if x is None:
            return False, f"{ch.name}: {ch.part} {fmt(pv)} is not a number"
        if hi == 0.0:
            if ch.unrated == "accept":
                return True, f"{ch.name}: tool not rated ({hi_f} 0), accepted"
            return False, f"{ch.name}: tool not rated ({hi_f} 0)"
        ok = lo - tol <= x <= hi + tol
        return ok, (f"{ch.name}: {ch.part} {fmt(x)} {'within' if ok else 'outside'} "
                    f"[{lo_f} {fmt(lo)}, {hi_f} {fmt(hi)}]")
    if ch.tool is not None:
        tv = fields.get(ch.tool)  # type: ignore[arg-type]
        label = f"{ch.tool} {fmt(tv)}"
        if _missing(tv):
            return False, f"{ch.name}: {item.name} has no {ch.tool}"
    else:
        tv = ch.value
        label = fmt(tv)
    if ch.unrated == "accept" and isinstance(tv, (int, float)) and not isinstance(tv, bool) and tv == 0:
        return True, f"{ch.name}: {item.name} {ch.tool} not rated (0), accepted"
    ok = _compare(ch.op, pv, tv, tol)
    sym = ch.op if ok else {"==": "!=", "!=": "==", "<": ">=", "<=": ">", ">": "<=", ">=": "<", "in": "not in"}[ch.op]
    return ok, f"{ch.name}: {ch.part} {fmt(pv)} {sym} {label}"


def _num(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def _compare(op: str, a: Any, b: Any, tol: float) -> bool:
    if op == "in":
        return any(_eq(x, y, tol) for x in _values(a) for y in _values(b))
    if op in ("==", "!="):
        same = any(_eq(x, y, tol) for x in _values(a) for y in _values(b))
        return same if op == "==" else not same
    x, y = _num(a), _num(b)
    if x is None or y is None:
        return False
    return {"<": x < y - tol, "<=": x <= y + tol, ">": x > y + tol, ">=": x >= y - tol}[op]


def first_failure(checks: Sequence[Check], facts: dict[str, Any], item: Item, st: Settings) -> tuple[Check | None, list[str]]:
    """Run ``checks`` in order; the first that fails (None if all pass) and the reasons so far."""
    why = []
    for ch in checks:
        ok, text = check(ch, facts, item, st)
        why.append(text)
        if not ok:
            return ch, why
    return None, why


def summarise_failure(ch: Check, facts: dict[str, Any], items: Sequence[Item], st: Settings) -> str:
    """One line for a check no candidate passed: the part's value and what the shop has."""
    pv = facts.get(ch.part)
    if _missing(pv):
        return f"{ch.name}: part gives no {ch.part}"
    if ch.op == "within":
        hi_f = ch.tool[1]  # type: ignore[index]
        his = [float(i.fields().get(hi_f) or 0) for i in items]
        los = [float(i.fields().get(ch.tool[0]) or 0) for i in items]  # type: ignore[index]
        x = _num(pv)
        if x is not None and his and x > max(his):
            return f"{ch.name}: {ch.part} {fmt(pv)} above every {hi_f} (largest {fmt(max(his))})"
        if x is not None and los and x < min(los):
            return f"{ch.name}: {ch.part} {fmt(pv)} below every {ch.tool[0]} (smallest {fmt(min(los))})"  # type: ignore[index]
        return f"{ch.name}: {ch.part} {fmt(pv)} inside no tool's range"
    if ch.op == "grip_force":
        best = max(items, key=lambda i: float(i.fields().get("gripping_force") or 0) * int(i.fields().get("fingers") or 1))
        return check(ch, facts, best, st)[1] + f" (strongest: {best.name})"
    if isinstance(ch.tool, str):
        vals = [i.fields().get(ch.tool) for i in items if not _missing(i.fields().get(ch.tool))]
        have = list(dict.fromkeys(fmt(x) for x in sorted(vals, key=lambda x: (not isinstance(x, (int, float)), x if isinstance(x, (int, float)) else str(x)))))
        return f"{ch.name}: {ch.part} {fmt(pv)} {ch.op} {ch.tool}: not met (shop has {ch.tool} {', '.join(have) or 'none'})"
    return f"{ch.name}: {ch.part} {fmt(pv)} {ch.op} {fmt(ch.value)}: not met"


def fire_time_rules(rules: Sequence[TimeRule], facts: dict[str, Any], tol: float) -> tuple[TimeRule | None, list[str]]:
    """The time rule that wins (highest salience, then file order) and a trace of all of them."""
    fired: list[TimeRule] = []
    trace: list[str] = []
    for r in rules:
        ok, why = conditions(r.when, r.when_any, facts, tol)
        if ok:
            fired.append(r)
            trace.append(f"time rule {r.name}: fired -> {fmt(r.time_s)} s ({'; '.join(why)})")
        else:
            trace.append(f"time rule {r.name}: not applicable: {why[0]}")
    trace = _condense(trace)
    if not fired:
        return None, trace
    best = max(fired, key=lambda r: r.salience)  # max keeps the first of equals: file order
    others = [r for r in fired if r is not best and r.time_s != best.time_s]
    if others:
        trace.append(f"time: {best.name} wins ({fmt(best.time_s)} s, salience {best.salience}) over "
                     + ", ".join(f"{r.name} ({fmt(r.time_s)} s, salience {r.salience})" for r in others))
    return best, trace


def applies(rule: SelectRule, facts: dict[str, Any], tol: float) -> tuple[bool, list[str]]:
    return conditions(rule.when, rule.when_any, facts, tol)


def _condense(trace: list[str]) -> list[str]:
    """Runs of time rules that failed for the same reason become one line."""
    out: list[str] = []
    run: list[str] = []
    reason = None

    def flush() -> None:
        if len(run) > 2:
            out.append(f"time rules {', '.join(run)}: not applicable: {reason}")
        else:
            out.extend(f"time rule {n}: not applicable: {reason}" for n in run)

    for line in trace:
        head, sep, why = line.partition(": not applicable: ")
        if sep:
            name = head.removeprefix("time rule ")
            if why == reason:
                run.append(name)
                continue
            if run:
                flush()
            run, reason = [name], why
        else:
            if run:
                flush()
            run, reason = [], None
            out.append(line)
    if run:
        flush()
    return out
