"""Program-level checks on the AST: duplicates, goals no plan achieves, unreachable
plans, and the ASAF declarations. Clause-level checks (unknown names, arity, unbound
variables, argument types) come from the compiler, which sees the bindings."""

from __future__ import annotations

from ..resources import in_shipped_plans
from . import ast as A
from .diagnostics import Diagnostic, SourceMap

PAIN_CLASSES = ("PP", "IP", "SMP")  # Criterion 2, Table 3.1
PAIN_LEVELS = ("none", "slight", "moderate", "severe")  # Criterion 3
REGION_SIDES = ("positive", "negative", "both")

# The parameters the ASAF reads (asaf_bdi/asaf/config.py), and what each must be.
WHOLE, POSITIVE, NUMBER = "a whole number >= 1", "a number > 0", "a number"
NONNEGATIVE = "a number >= 0"
COUNT = "a whole number >= 0"
ASAF_PARAMS = {
    "model": ("spd", "pain_matrix"),
    "pattern_constant": WHOLE, "prediction_horizon": WHOLE, "smp_persistent": WHOLE,
    "prediction_period_s": POSITIVE,
    "similarity_epsilon": NUMBER, "booster_exteroceptive": (NUMBER, "camera"),
    "signal_exteroceptive": (NUMBER, "camera"),
    "booster": (NUMBER, "predicted_advance", "attended"),
    "reflex_acceleration": POSITIVE, "reflex_speed": POSITIVE,
    "actuation_latency_s": NONNEGATIVE, "reflex_velocity_window_s": NONNEGATIVE,
    "reflex_margin": NUMBER, "speech_s_per_char": NONNEGATIVE,
    "booster_false_rad": NONNEGATIVE, "instant_factor": POSITIVE, "pm_confirm": COUNT, "impossible_margin": NONNEGATIVE,
    "stuck_margin": NONNEGATIVE, "prediction_at_rest": ("up", "towards_region"),
    "pm_warn_from": ("medium", "low"),
    "spd_current_pain": ("2.1", "2.2"),
}

# What each means, one line (docs/asaf.md, "The ASAF's parameters", says the same).
PARAM_DOCS = {
    "model": "the pain activation model: SPD (Sec. 3.4.1) or the Pain Matrix (Sec. 3.4.2)",
    "pattern_constant": "c: prediction starts after c similar or c different readings "
                        "(Criterion 6)",
    "prediction_horizon": "H: predictions per reading (Eq. 4.1)",
    "prediction_period_s": "how far apart in time the predictions stand",
    "similarity_epsilon": "a change up to this is similar",
    "smp_persistent": "special readings in a row that diagnose a damaged sensor (SMP 3.2)",
    "booster": "the Pain Matrix's Booster, a number, predicted_advance or attended (Eq. 3.2-3.3)",
    "booster_exteroceptive": "the exteroceptive term of the Pain Originator (Eq. 3.2), a "
                             "number, or camera: minus the camera's projection error",
    "signal_exteroceptive": "the exteroceptive term of the Signal Distributor (Eq. 3.3), a "
                            "number, or camera: plus the camera's projection error",
    "reflex_acceleration": "rad/s^2: the largest speed-up a push gives the joint",
    "reflex_speed": "rad/s: the fastest a push moves the joint",
    "actuation_latency_s": "s: from the stiffness command to the joint held",
    "reflex_margin": "rad added to the reflex's worst-case reach",
    "reflex_velocity_window_s": "s: the joint's velocity is taken over at least this long",
    "impossible_margin": "rad beyond a push's worst-case travel at which a reading is special",
    "stuck_margin": "rad: the least motion an unchanged reading can hide",
    "prediction_at_rest": "the direction prediction takes when the first readings show "
                          "none: up (the thesis's) or towards_region (a joint whose only "
                          "faulty region is below 0 rad predicts downwards)",
    "speech_s_per_char": "how long mind.alert holds speaking/2 per character",
    "pm_confirm": "readings in a row whose predictions must have warned before the Pain "
                  "Matrix acts on current data",
    "instant_factor": "how many times the step before it a reading's step must be for "
                      "the percept change(J, instant) (default 2)",
    "booster_false_rad": "the Booster's counter-feedback: a reading larger than the mind "
                         "expected by this much, beyond noise and a push's acceleration, "
                         "is false information (0: off)",
    "spd_current_pain": "the pain code of the SPD's Inflammatory Pain on a current reading: "
                        "2.2 (real hardware damage, the default) or 2.1 (the thesis's, "
                        "Table 5.3)",
    "pm_warn_from": "the least danger zone of a Pain Matrix prediction that warns Future "
                    "Pain: medium (the thesis's, Table 6.64) or low",
}


def _param_problem(it) -> str:
    """What is wrong with a known ASAF parameter's value ("" when nothing)."""
    want = ASAF_PARAMS[it.name]
    value = _num(it.value)
    atom = it.value.name if isinstance(it.value, A.Lit) and it.value.args is None else None
    if isinstance(it.value, A.Str):  # a pain code: "2.1"
        atom = it.value.value
    if isinstance(want, tuple):
        if atom in want or (value is not None and (NUMBER in want or str(value) in want)):
            return ""
        return ", ".join(want[:-1]) + " or " + want[-1] if len(want) > 2 else " or ".join(want)
    if value is None:
        return want
    if want == WHOLE and (not isinstance(value, int) or value < 1):
        return want
    if want == COUNT and (not isinstance(value, int) or isinstance(value, bool) or value < 0):
        return want
    if want == POSITIVE and value <= 0:
        return want
    if want == NONNEGATIVE and value < 0:
        return want
    return ""


def _nodes(body):
    """Every node of a plan body, blocks' children included."""
    for n in body:
        yield n
        if isinstance(n, A.Block):
            yield from _nodes(n.body)


def _subgoals(body):
    return (n.goal for n in _nodes(body) if isinstance(n, A.SubGoal))


def _always_applicable(plan: A.Plan) -> bool:
    if plan.condition is not None or plan.maintain is not None:
        return False
    names = []
    for a in plan.goal.args or ():
        if not isinstance(a, A.Var):
            return False
        if not a.anonymous:
            names.append(a.name)
    return len(names) == len(set(names))


def _num(e):
    """A threshold: a number, or a negated number."""
    if isinstance(e, A.Num):
        return e.value
    if isinstance(e, A.Unary) and e.op == "-" and isinstance(e.operand, A.Num):
        return -e.operand.value
    return None


def check_items(items, sources: SourceMap) -> list[Diagnostic]:
    diags: list[Diagnostic] = []

    def report(sev, msg, pos, hint=""):
        diags.append(Diagnostic.at(sev, msg, pos, sources, hint))

    def first_seen(table, key, item, what):
        if key in table:
            report("error", f"{what} is declared twice", item.pos,
                   f"first declared at {table[key].pos}")
            return False
        table[key] = item
        return True

    beliefs, goals, params, pains, regions, awareness = {}, {}, {}, {}, {}, {}
    pairs, plans, initials = {}, {}, {}
    plans_by_goal: dict = {}
    adopted: set = set()

    for it in items:
        if isinstance(it, A.BeliefDecl):
            first_seen(beliefs, (it.name, len(it.params)), it, f"belief {it.name}/{len(it.params)}")
        elif isinstance(it, A.GoalDecl):
            first_seen(goals, (it.name, len(it.params)), it, f"goal {it.name}/{len(it.params)}")
        elif isinstance(it, A.Param):
            first_seen(params, it.name, it, f"param {it.name}")
            if it.name in ASAF_PARAMS:
                want = _param_problem(it)
                if want:
                    report("error", f"param {it.name} must be {want}", it.value.pos or it.pos,
                           "see docs/asaf.md, the ASAF's parameters")
        elif isinstance(it, A.Initial):
            if it.belief in initials:
                report("warning", "this initial belief is given twice", it.pos,
                       f"first given at {initials[it.belief].pos}")
            else:
                initials[it.belief] = it
        elif isinstance(it, A.Pair):
            if it in pairs:
                report("error", "this event-goal pair is a duplicate: the goal would be "
                       "adopted twice for one event", it.pos, f"first at {pairs[it].pos}")
            else:
                pairs[it] = it
            adopted.add((it.goal.name, it.goal.arity))
        elif isinstance(it, A.Plan):
            if it in plans:
                report("error", "this plan is a duplicate", it.pos, f"first at {plans[it].pos}")
            else:
                plans[it] = it
            plans_by_goal.setdefault((it.goal.name, it.goal.arity), []).append(it)
            for g in _subgoals(it.body):
                adopted.add((g.name, g.arity))
        elif isinstance(it, A.PainDecl):
            first_seen(pains, it.code, it, f"pain {it.code}")
            if it.pain_class not in PAIN_CLASSES:
                report("error", f"unknown pain class {it.pain_class}", it.pos,
                       f"use one of {', '.join(PAIN_CLASSES)} (Criterion 2)")
            for lv in it.levels:
                if lv not in PAIN_LEVELS:
                    report("error", f"unknown pain level {lv}", it.pos,
                           f"use {', '.join(PAIN_LEVELS)} (Criterion 3)")
        elif isinstance(it, A.FaultyRegion):
            _check_region(it, regions, report)
        elif isinstance(it, A.AwarenessRegion):
            first_seen(awareness, it.number, it, f"awareness region {it.number}")
            if it.number < 1 or it.cdv_from < 1 or it.cdv_from > it.cdv_to:
                report("error", "an awareness region needs a number >= 1 and a CDV range "
                       "from <= to, both >= 1", it.pos)
            for other in awareness.values():
                if other is not it and not (it.cdv_to < other.cdv_from or
                                            other.cdv_to < it.cdv_from):
                    report("error", f"CDV range {it.cdv_from} to {it.cdv_to} overlaps "
                           f"awareness region {other.number}", it.pos)
                    break

    for sig, decl in goals.items():
        if sig not in plans_by_goal:
            report("error", f"no plan achieves goal {sig[0]}/{sig[1]}", decl.pos,
                   f"add `plan {sig[0]}{_params(decl.params)} {{ ... }}`")
    for sig, decl in goals.items():
        if decl.achieve is not None and sig in plans_by_goal and \
                not _can_change(sig, _names(decl.achieve), plans_by_goal):
            report("error", f"achieve goal {sig[0]}/{sig[1]}: no plan for it runs an action "
                   "or changes a belief of its condition, so the condition cannot come to "
                   "hold and its plans would be selected again and again", decl.pos,
                   "give a plan an action or a belief update that can make the condition hold")
    for sig, group in plans_by_goal.items():
        decl = goals.get(sig)
        for p in group:
            loop = None if decl is not None and decl.achieve is not None else _endless(p)
            if loop is not None:
                report("warning", f"plan for {sig[0]}/{sig[1]} calls its own goal with nothing "
                       "before it that can end it: it recurses until the interpreter's depth "
                       "limit fails it", loop.pos,
                       "put a condition on the plan, a guard on the sub-goal, or an action or "
                       "sub-goal before it that can fail")
        if sig not in adopted and sig in goals:
            for p in group:
                if in_shipped_plans(p.pos):  # a shipped plan a program may adopt, or not
                    continue
                report("warning", f"plan for {sig[0]}/{sig[1]} is unreachable: no event-goal "
                       "pair or sub-goal adopts this goal", p.pos)
            continue
        for i, p in enumerate(group):
            if _always_applicable(p):
                for later in group[i + 1:]:
                    report("warning", f"plan for {sig[0]}/{sig[1]} is unreachable: the plan at "
                           f"{p.pos} always applies first", later.pos)
                break
    return diags


def _names(expr) -> set:
    """The names of the literals in an expression (the beliefs a condition queries)."""
    out: set = set()
    stack = [expr]
    while stack:
        e = stack.pop()
        if isinstance(e, A.Lit):
            out.add(e.name)
            stack.extend(e.args or ())
        elif isinstance(e, A.Unary):
            stack.append(e.operand)
        elif isinstance(e, A.Binary):
            stack.extend((e.left, e.right))
    return out


def _can_change(sig, names: set, plans_by_goal: dict) -> bool:
    """Whether a plan for goal ``sig``, or for a sub-goal it adopts (transitively), runs an
    action or updates a belief named in ``names``."""
    seen, todo = set(), [sig]
    while todo:
        goal = todo.pop()
        if goal in seen:
            continue
        seen.add(goal)
        for plan in plans_by_goal.get(goal, ()):
            for node in _nodes(plan.body):
                if isinstance(node, A.Action) or \
                        isinstance(node, A.Update) and node.belief.name in names:
                    return True
            todo.extend((g.name, g.arity) for g in _subgoals(plan.body))
    return False


def _endless(plan: A.Plan):
    """The sub-goal through which ``plan`` calls its own goal unconditionally, when
    nothing before it can end the plan (no plan condition, no argument patterns, only
    unguarded lets and belief updates before it); None otherwise."""
    if not _always_applicable(plan):
        return None
    sig = (plan.goal.name, plan.goal.arity)

    def scan(body):
        for node in body:
            if getattr(node, "guard", None) is not None:
                return None
            if isinstance(node, A.SubGoal):
                return node if (node.goal.name, node.goal.arity) == sig else None
            if isinstance(node, A.Block) and node.kind == "all":
                return scan(node.body)
            if not isinstance(node, (A.Let, A.Update)):
                return None
        return None
    return scan(plan.body)


def _params(params) -> str:
    return "(" + ", ".join(params) + ")" if params else ""


def _check_region(it: A.FaultyRegion, regions: dict, report) -> None:
    if it.side not in REGION_SIDES:
        report("error", f"unknown side {it.side}", it.pos,
               f"use {', '.join(REGION_SIDES)}: positive values, negative values, or both mirrored")
        return
    sides = ("positive", "negative") if it.side == "both" else (it.side,)
    for side in sides:
        if (it.joint, side) in regions:
            report("error", f"faulty region of {it.joint} on the {side} side is declared twice",
                   it.pos, f"first declared at {regions[(it.joint, side)].pos}")
            return
        regions[(it.joint, side)] = it
    vals = [_num(e) for e in (it.low, it.medium, it.high)]
    if None in vals:
        report("error", "low, medium and high must be constant numbers", it.pos)
        return
    mags = [abs(v) for v in vals]
    if not mags[0] < mags[1] < mags[2]:
        report("error", "thresholds must grow in magnitude: |low| < |medium| < |high|", it.pos)
    if it.side == "positive" and min(vals) < 0 or it.side == "negative" and max(vals) > 0:
        report("error", f"thresholds on the {it.side} side must be {it.side}", it.pos)
