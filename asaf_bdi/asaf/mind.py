"""The Robot Mind: the ASAF kernels on one side, a BDI agent running the response plans
on the other (Fig. 4.3-4.4; docs/rules.md, section 1).

For every reading of a monitored joint:
perceive -> special check -> belief (current or special) -> pattern data acquisition ->
prediction -> pain activation (SPD or Pain Matrix) -> the model's warning and pain
events into the agent -> the agent's cycles (event-goal pairs, plans, AND/OR intentions)
-> primitive actions. :meth:`RobotMind.perceive` returns one record per reading (the
keys of ``asaf-bdi replay --json``, documented as
``reading`` in schema/trace.schema.json).
"""

from __future__ import annotations

import math
from typing import Optional

from ..core.beliefs import CURRENT
from ..core.values import Atom, to_json
from . import actions as mind_actions
from . import pain_matrix, spd
from .config import AsafConfig
from .pattern import Pattern
from .predict import make_predictor
from .reflex import period_of, reach, span, velocity
from .regions import FaultyRegion, pain_region
from .special import SensorLimits, diagnose, why_special

STOP_LEVEL = "stop_now"  # an alert at this level stops the interaction (Table 3.2: Stop Now)
_SPD_DANGER = ("none", "none", "low", "medium")  # a prediction's danger by its pain region


def _predictions(values, times, regions, dangers) -> list:
    """The record's predictions: step j from 1, its value, time, SPD pain region and
    danger (the model's); ``dangers`` None: SPD's, by pain region. (An index loop: it
    runs for every reading; compiled, with zip and enumerate it cost 12,700 instructions
    a reading, as this 6,900.)"""
    out = []
    for i in range(len(values)):
        g = regions[i]
        out.append({"step": i + 1, "value": values[i], "time": times[i], "region": g,
                    "danger": _SPD_DANGER[g] if dangers is None else dangers[i]})
    return out


def _first_danger(dangers, warn_low: bool) -> int:
    """The step (from 1) of the first prediction whose danger warns: "medium", or with
    ``warn_low`` any danger zone. (A function of its own: compiled, the mind's assess
    cannot hold a generator.)"""
    return next(j for j, d in enumerate(dangers, 1)
                if d == "medium" or (warn_low and d != "none"))


def _pm_idle(initiation: str) -> dict:
    """A Pain Matrix record whose modules did not run (Table 3.3: Ignored)."""
    return {"painorg": None, "sigdist": None, "booster": None, "consciousness_modifier": None,
            "response": None, "initiation": initiation, "routes": [], "response_kind": None,
            "booster_feedback": None}


class JointState:
    """What the mind keeps per monitored joint. (A plain class, not a dataclass: compiled,
    it is an extension type whose fields mind.pxd types.)"""

    def __init__(self, pattern: Pattern, region: Optional[FaultyRegion] = None,
                 limits: Optional[SensorLimits] = None):
        self.pattern = pattern
        self.times: list = []  # trusted readings only
        self.values: list = []
        self.special_run = 0
        self.identical_run = 0
        self.previously_warned = False  # the last reading's predictions were in a danger zone
        self.warned_run = 0  # readings in a row, up to the last, whose predictions warned
        self.last_seq: Optional[int] = None  # of the last reading, trusted or not
        self.last_time: Optional[float] = None
        # the configuration's faulty region and sensor limits of the joint, read at its
        # first reading
        self.region = region
        self.limits = limits if limits is not None else SensorLimits()
        self.trusted = 0  # trusted readings so far: which state the lists are in
        # the velocity over the trusted readings, and ``trusted`` when it was found (the
        # reflex's percept finds it; the next reading's check of what a push can do reads
        # it)
        self.velocity = 0.0
        self.velocity_of = -1
        # how many trusted readings in a row, up to the last, have the last's value (0
        # with none; it may exceed the values kept): the stuck check's run of identical
        # readings, counted as they come rather than by walking back through up to
        # ``keep`` values (54 at 10 ms sensing) at each reading of a joint at rest
        self.same_tail = 0
        # the Consciousness Modifier's reaction on the joint's last trusted reading (the
        # attended Booster listens to it)
        self.last_cm = None
        # (time, value) of the last reading the Booster countered as false information,
        # and what it took it as: the next readings' expectation starts from there
        self.taken_as = None


class MindCore:
    """The Robot Mind's state and its reading's path; RobotMind is the class to use.
    (Compiled, this is an extension type whose fields mind.pxd types, and RobotMind a
    Python class on it, which the benchmarks can wrap a method of.)"""

    def __init__(self, agent, config: AsafConfig, predictor: str = "asaf",
                 exteroceptive: bool = False, cdv: Optional[int] = None,
                 sampling_s: Optional[float] = None):
        self.agent = agent
        self.config = config
        # readings per prediction period: 1 at 0.52 s sampling (the thesis's first intervals)
        period = sampling_s if sampling_s else config.prediction_period_s
        self.lag = max(1, round(config.prediction_period_s / period))
        self.sampling_s = sampling_s
        # trusted readings kept per joint: what the predictors and the velocity look back on
        self.keep = 2 * self.lag + 2
        if config.reach is not None and sampling_s:
            self.keep = max(self.keep, int(config.reach.velocity_window_s / sampling_s) + 2)
        self.predictor_name = predictor
        self.exteroceptive = exteroceptive
        self.joints: dict[str, JointState] = {}
        self.predictors: dict = {}
        self.actions: list = []  # dispatched since the last record
        self.completed: list = []  # asynchronous actions completed since the last record
        self._pending: dict = {}  # handle id -> the action's entry, until it completes
        self._outputs_seen = 0
        self._failures_seen = 0
        self.max_cycles = 10_000  # reasoning cycles one reading may take
        agent.on_action_done = self._record_action
        # the holds and reassessments of the reading (mind.hold, mind.reassess), and the
        # reading each joint's held recommendation was held at
        self._notes = agent.__dict__.setdefault("_recommendations", [])
        self._held_at: dict = {}
        # a percept no plan mentions would change nothing: it is not pushed
        used = agent.program.used_beliefs
        self._push_joint = ("joint", 3) in used
        self._push_predicted = ("predicted", 4) in used
        self._push_reach = ("reach", 4) in used
        self._push_pm_response = ("pm_response", 3) in used
        self._push_pm_internal = ("pm_internal", 2) in used
        self._push_change = ("change", 2) in used
        if self._push_reach and config.reach is None:
            from .config import ConfigError
            raise ConfigError("the program uses reach/4 but declares none of the reflex's "
                              "params; include asaf:reflex.plan")
        if cdv is not None:
            mind_actions.set_cdv(agent, cdv)

    def _reassessment(self, seq: int, warning: str) -> list:
        """The reading's holds and reassessments, each with the reading its recommendation
        was held at and, for a reassessment, the warning that settled it."""
        out = []
        for note in self._notes:
            joint = note["joint"]
            if "reassessed" in note:
                note["held_at"] = self._held_at.pop(joint, None)
                note["by"] = warning
            else:
                self._held_at[joint] = note["held_at"] = seq
            out.append(note)
        self._notes.clear()
        return out

    def _record_action(self, handle: int, intention: int, name: str, args: tuple,
                       status: str, error: str) -> None:
        """Every action's outcome: at dispatch when it completed at once; an asynchronous
        one is listed as pending, and again under ``completed`` when its handle completes."""
        entry = self._pending.pop(handle, None)
        if entry is not None:
            done = dict(entry, status=status, time=self.agent.now())
            if error:
                done["error"] = error
            self.completed.append(done)
            return
        entry = {"name": name, "args": [to_json(a) for a in args], "status": status,
                 "time": self.agent.now()}
        if error:
            entry["error"] = error
        if status == "pending":
            self._pending[handle] = {"name": entry["name"], "args": entry["args"]}
        self.actions.append(entry)

    def settle(self) -> None:
        """Let the agent act on completed actions between two readings; what it does is
        reported with the next reading."""
        if self.agent.feedback:
            self.agent.run_until_idle()

    def _state(self, joint: str) -> JointState:
        st = self.joints.get(joint)
        if st is None:
            cfg = self.config
            region = cfg.region(joint)  # no thresholds for it: refused here
            down = cfg.at_rest_towards_region and region.negative is not None and \
                region.positive is None
            st = JointState(Pattern(cfg.c, cfg.eps, -1 if down else 1), region=region,
                            limits=cfg.limits.get(joint, SensorLimits()))
            self.joints[joint] = st
            self.predictors[joint] = make_predictor(self.predictor_name)
            # two readings, each within eps of the truth, differ by up to twice it
            self.predictors[joint].noise = 2 * cfg.eps
        return st

    # ---- one reading
    def assess(self, joint: str, seq: int, time: float, value,
               commanded_moving: bool = False) -> dict:
        """The kernels' view of one reading. The agent is only asked whether the mind has
        constrained itself (then a push's bounds no longer judge the readings)."""
        cfg = self.config
        st = self.joints.get(joint) or self._state(joint)
        region, limits = st.region, st.limits
        times, values = st.times, st.values
        if values:
            last_v, last_t = values[-1], times[-1]
            st.identical_run = st.identical_run + 1 if value == last_v else 0
        else:
            last_v = last_t = None
            st.identical_run = 0
        reason = why_special(value, time, last_v, last_t, limits, commanded_moving,
                             st.identical_run, 2 * cfg.eps)
        bounds = cfg.reach
        if reason is None and bounds is not None and last_t is not None and time > last_t \
                and not mind_actions.is_constrained(self.agent):
            # a push's bounds hold while a person moves the joint; once the mind has
            # constrained itself, its own stiffened motors move the arm, and faster
            reason = self._beyond_reach(st, float(value), time)
            if reason is None and st.identical_run >= limits.stuck_after:
                reason = self._stuck(st, float(value), time)
        rec = {"seq": seq, "joint": joint, "time": time,
               "value": value if isinstance(value, (int, float)) else math.nan,
               "belief": "current", "predictions": [], "warning": "none", "pain": []}
        if st.last_seq is not None:
            gap = self._gap(st, seq, time)
            if gap:
                rec["gap"] = {"missing": gap}
        st.last_seq, st.last_time = seq, time
        if self.exteroceptive:
            rec["exteroceptive"], rec["proprioceptive"] = True, False
        if reason is not None:
            st.special_run += 1
            smp = diagnose(st.special_run, cfg.smp_persistent)
            rec.update(belief="special", special=reason, diagnosis=smp.diagnosis)
            rec["pain"] = [cfg.pains.evoke(smp.code, smp.level)]
            if cfg.model == "pain_matrix":  # external data, but nothing for PO to trust
                rec["pain_matrix"] = _pm_idle("exteroceptive" if self.exteroceptive
                                              else "proprioceptive")
            return rec
        st.special_run = 0
        value = float(value)
        st.same_tail = st.same_tail + 1 if values and value == values[-1] else 1
        times.append(time)
        values.append(value)
        st.trusted += 1
        if len(values) > self.keep:
            del times[0], values[0]
        if bounds is not None:  # the reflex's percept: from the first trusted reading on
            r = reach(value, self._velocity(st), bounds, period_of(times, self.sampling_s),
                      region)
            rec["reach"] = {"angle": r.angle, "within_s": r.within_s, "region": r.region,
                            "velocity": r.velocity}
        pattern = st.pattern.observe(value)
        if self._push_change and pattern.started and len(values) >= 3:
            rec["change"] = self._change(st, pattern.direction)
        if not pattern.started:
            if cfg.model == "pain_matrix":  # Table 3.3: initiated internally, PM idle
                rec["pain_matrix"] = _pm_idle("internal")
            return rec  # the mind only collects data before the prediction start
        preds, when = self.predictors[joint].predict(times, values, pattern.direction,
                                                     cfg.horizon, self.lag)
        regions = [pain_region(p, region) for p in preds]
        if cfg.model == "spd":
            rec["predictions"] = _predictions(preds, when, regions, None)
            res = spd.decide(value, pain_region(value, region), preds, regions, region,
                             cfg.pains, cfg.spd_current_pain)
            rec["warning"] = res.warning
            rec["pain"] = list(res.pain)
            if res.interval is not None:
                rec["interval"] = res.interval
            return rec
        ext = cfg.extero if self.exteroceptive else (0.0, 0.0)
        booster = cfg.booster
        attended = booster.kind != "attended" or st.last_cm is not None or \
            self._attends()
        false_rad = self._false_rad(st)
        expected = self._expected(st, false_rad) if false_rad else None
        res = pain_matrix.assess(value, preds, region, cfg.pains, booster,
                                 st.warned_run >= cfg.pm_confirm, ext,
                                 initiation="exteroceptive" if self.exteroceptive
                                 else "proprioceptive",
                                 expected=expected, false_rad=false_rad,
                                 warn_low=cfg.pm_warn_low, attended=attended)
        st.last_cm = res.cm
        if res.feedback == "counter":
            st.taken_as = (time, expected)
        rec["predictions"] = _predictions(preds, when, regions, res.danger)
        st.previously_warned = res.warned
        st.warned_run = st.warned_run + 1 if res.warned else 0
        rec.update(warning=res.warning, pain=list(res.pain))
        rec["pain_matrix"] = {"painorg": res.painorg, "sigdist": res.sigdist,
                              "booster": res.boost,
                              "consciousness_modifier": res.cm, "response": res.response,
                              "initiation": res.initiation, "routes": list(res.routes),
                              "response_kind": res.response_kind,
                              "booster_feedback": res.feedback}
        if res.warning == "future_pain":
            rec["interval"] = _first_danger(res.danger, cfg.pm_warn_low)
        return rec

    def _attends(self) -> bool:
        """Whether the consciousness direction is on what the Pain Matrix assesses: the
        robot's own body, attention in a subjective awareness region (the first half of
        the regions, Fig. 4.2: 1-3 of 6); in empathy the object of its exteroceptive
        sensors, an objective region (Sec. 3.4.2: "During empathic actions, the Pain
        Originator ... sets the focus of attention on the object of the robot's
        exteroceptive sensors")."""
        regions = mind_actions.direction(self.agent).regions
        here = self.agent.value_of("attention")
        half = (len(regions) + 1) // 2
        return any(r.number == here for r in (regions[half:] if self.exteroceptive
                                               else regions[:half]))

    def _expected(self, st: JointState, false_rad: float) -> Optional[float]:
        """What the Booster's counter-feedback expects of the reading just taken (the last
        of ``st.values``): the trusted reading before it moved on at the speed of the
        step before that, or None before three trusted readings. At the thesis's
        sampling this is the first prediction the reading before made of it. A reading
        the Booster countered counts as what it was taken as; the reading after one is
        not judged when it confirms it (within ``false_rad``: the joint did go there)."""
        times, values = st.times, st.values
        if len(values) < 3 or times[-2] <= times[-3]:
            return None
        v1, v2 = values[-3], values[-2]
        taken = st.taken_as
        if taken is not None:
            if taken[0] == times[-2]:
                if abs(values[-1] - v2) <= false_rad:
                    return None  # confirmed: it was no false information
                v2 = taken[1]
            elif taken[0] == times[-3]:
                v1 = taken[1]
        return v2 + (v2 - v1) / (times[-2] - times[-3]) * (times[-1] - times[-2])

    def _change(self, st: JointState, direction) -> str:
        """instant when the step to the reading just taken goes the way the predictions
        do (``direction``, the pattern's) and outgrew the step before it, scaled to the
        same interval, by ``param instant_factor``, with the sensor's noise (twice the
        similarity epsilon) on top; else gradual. A step back, however large, cannot make
        the mind late."""
        times, values = st.times, st.values
        dt0, dt1 = times[-2] - times[-3], times[-1] - times[-2]
        step = values[-1] - values[-2]
        if dt0 <= 0 or step * direction <= 0:
            return "gradual"
        before = abs(values[-2] - values[-3]) * dt1 / dt0
        return "instant" if abs(step) > self.config.instant_factor * before + \
            2 * self.config.eps else "gradual"

    def _false_rad(self, st: JointState) -> float:
        """How far from what was expected a reading is false information: ``param
        booster_false_rad``, plus twice the similarity epsilon (what the sensor's noise
        moves a two-step extrapolation by), plus what the reflex's largest acceleration
        can add over the time since the reading before (a push that speeds up is not
        false) when the program declares the reflex's bounds; 0 (off) when the param
        is 0."""
        cfg = self.config
        false = cfg.booster_false_rad
        if not false:
            return 0.0
        false += 2 * cfg.eps
        bounds = cfg.reach
        if bounds is not None and len(st.times) >= 2:
            dt = st.times[-1] - st.times[-2]
            false += 0.5 * bounds.acceleration * dt * dt
        return false

    def _gap(self, st: JointState, seq: int, time: float) -> int:
        """Readings missing before this one (a dropout), after a first reading: by seq,
        and by time when the sampling period is known."""
        missing = max(0, seq - st.last_seq - 1)
        if self.sampling_s and st.last_time is not None:
            missing = max(missing, round((time - st.last_time) / self.sampling_s) - 1)
        return missing

    def _velocity(self, st: JointState) -> float:
        """The joint's velocity over its trusted readings (reflex.velocity), found once
        for each last trusted reading: the lists change only when one is added."""
        if st.velocity_of != st.trusted:
            st.velocity = velocity(st.times, st.values, self.config.reach.velocity_window_s)
            st.velocity_of = st.trusted
        return st.velocity

    def _beyond_reach(self, st: JointState, value: float, time: float) -> Optional[str]:
        """Why a reading is impossible given the trusted ones before it: further from the
        last than the joint can travel in the time between, at the reflex's bounds
        (docs/asaf.md, "Special readings"); None when it is possible."""
        b = self.config.reach
        dt = time - st.times[-1]
        v = self._velocity(st)
        last = st.values[-1]
        # the slack is physical: reflex_margin is the reflex's choice, not this
        down, up = span(last, v, b, dt, b.impossible_margin)
        if down <= value <= up:
            return None
        return (f"moved {abs(value - last):.3f} rad in {dt:g} s, further than a push can move "
                f"the joint ({(up if value > up else down) - last:+.3f} rad at most)")

    def _stuck(self, st: JointState, value: float, time: float) -> Optional[str]:
        """Why the same reading again cannot be true: the readings before showed the joint
        moving so fast that, slowing down at no more than a push can (the reflex's
        acceleration bound), it must have gone further than ``stuck_margin`` since. Not
        at the joint's mechanical stops, where a joint does stop at once."""
        b, limits = self.config.reach, st.limits
        for lim in (limits.lower, limits.upper):
            if lim is not None and abs(value - lim) <= limits.tolerance:
                return None
        values = st.values
        # the trusted readings at the end equal to this one (floats: == is exact); the
        # run may have begun before the oldest value kept
        same = min(st.same_tail, len(values)) if values and value == values[-1] else 0
        if same == len(values):
            return None  # it never moved: a joint at rest reads the same value
        first = len(values) - same  # the first of the identical readings
        v = abs(velocity(st.times, values, b.velocity_window_s, end=first + 1))
        since = time - st.times[first]
        if v <= 0 or since <= 0:
            return None
        stop = v / b.acceleration
        least = v * v / (2 * b.acceleration) if since >= stop else v * since - \
            0.5 * b.acceleration * since * since
        if least <= b.stuck_margin:
            return None
        return (f"stuck: the same reading for {since:g} s, where a joint moving at "
                f"{v:.2f} rad/s goes at least {least:.3f} rad")

    def perceive(self, joint: str, seq: int, time: float, value,
                 commanded_moving: bool = False) -> dict:
        """Assess a reading, let the agent respond, and return the reading's record."""
        agent = self.agent
        mind_actions.tick(agent, time)  # words said by now are over (speaking/2)
        rec = self.assess(joint, seq, time, value, commanded_moving)
        push = agent.push_percept
        if self._push_joint:
            push("joint", (joint, rec["value"], time), rec["belief"], time)
        if self._push_predicted:
            for p in rec["predictions"]:
                push("predicted", (joint, p["step"], p["value"], p["time"]), "prediction", time)
        if self._push_reach and "reach" in rec:
            r = rec["reach"]
            push("reach", (joint, r["angle"], r["within_s"], r["region"]), CURRENT, time)
        push("warning", (joint, Atom(rec["warning"]), rec.get("interval", 0)), CURRENT, time)
        pm = rec.get("pain_matrix")
        if self._push_pm_response and pm and pm["response_kind"]:
            push("pm_response", (joint, Atom(pm["response_kind"]), Atom(pm["response"])),
                 CURRENT, time)
        if self._push_change and "change" in rec:
            push("change", (joint, Atom(rec["change"])), CURRENT, time)
        if self._push_pm_internal and pm and pm["consciousness_modifier"]:
            # the Signal Distributor's internal route (Sec. 3.4.2): to the Consciousness
            # Modifier, whose reaction moves attention, whether or not the Matrix acts
            push("pm_internal", (joint, Atom(pm["consciousness_modifier"])), CURRENT, time)
        for pain in rec["pain"]:
            if pain["class"] == "PP":
                agent.evoke_pain("pp", (joint, pain["code"], Atom(pain["level"]),
                                        rec.get("interval", 0)))
            elif pain["class"] == "IP":
                agent.evoke_pain("ip", (joint, pain["code"], Atom(pain["level"])))
            else:
                agent.evoke_pain("smp", (joint, pain["code"], Atom(pain["level"]),
                                         Atom(rec.get("diagnosis", "temporary"))))
        rec["cycles"] = agent.run_until_idle(self.max_cycles)
        if not agent.idle:  # the reading's cycles ran out with work left (an event storm?)
            rec["work_left"] = {"cycles": rec["cycles"], "events": len(agent.events),
                                "queued": len(agent.egpq), "runnable": len(agent.runnable)}
        # what happened since the last reading's record, this reading's responses included
        rec["actions"], self.actions = self.actions, []
        if self._notes:
            rec["reassessment"] = self._reassessment(seq, rec["warning"])
        if self.completed:
            rec["completed"], self.completed = self.completed, []
        outputs = agent.outputs
        if outputs.total != self._outputs_seen:
            said = outputs.since(self._outputs_seen)
            self._outputs_seen = outputs.total
            rec["alerts"] = [{"level": o.get("level"), "text": o["text"],
                              "time": o["time"]} for o in said]
            rec["stop_now"] = any(o.get("level") == STOP_LEVEL for o in said)
        else:
            rec["alerts"], rec["stop_now"] = [], False
        failures = agent.unhandled_failures
        if failures.total != self._failures_seen:
            failed = failures.since(self._failures_seen)
            self._failures_seen = failures.total
            rec["failures"] = [{k: f[k] for k in ("goal", "error", "message", "action", "at")}
                               for f in failed]
        rec["mind_state"] = "constrained" if mind_actions.is_constrained(agent) \
            else "unconstrained"
        rec["cdv"] = agent.value_of("cdv")
        rec["region"] = agent.value_of("attention")
        return rec


class RobotMind(MindCore):
    """The Robot Mind of one agent (Sec. 4.1): each reading is assessed by the ASAF
    kernels, the agent's plans respond, and the reading's record says what happened."""
