"""The episode loop: one environment (protocol.Environment) times one mind times the
sinks (the database, a live record hook, the trace), for every robot and every command
that runs a simulated episode: ``asaf-bdi run``, ``bench safety``, ``sweep`` and the API.

``Robot`` holds what the episodes of one robot in one process share: its plugin, its
registry, its manifest's scenarios and plans and the parsed programs. ``run`` is the
loop; ``Mind`` says which mind runs, or none (the control).
"""

from __future__ import annotations

import math
import time
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Optional

from . import protocol
from .discovery import build_registry, load
from .manifest import faulty_region, load_manifest
from .series import Series

MODELS = ("spd", "pain_matrix")


@dataclass
class Mind:
    """The mind of an episode. ``on`` False: no mind (the control run)."""
    on: bool = True
    model: str = "spd"
    plan: Optional[str] = None  # replaces the profile's plan
    profile: str = "protective"
    predictor: str = "asaf"
    cdv: Optional[int] = None  # the initial consciousness direction; None: seeded random
    booster: Optional[str] = None  # the Pain Matrix's Booster; None: the plan's
    reflex_margin: Optional[float] = None  # replaces the plan's param reflex_margin
    name: str = ""  # the agent's name; "": ROBOT-mind
    program: object = None  # a loaded Program (asaf_bdi.program) instead of a plan file
    exteroceptive: bool = False  # it perceives another robot's joint (through a camera)
    # faulty regions in place of the expert's: joint -> [(side, low, medium, high)], e.g.
    # the robot's own (asaf_bdi.calibrate, run --thresholds self)
    regions: Optional[dict] = None


# the options of a simulated episode that choose its mind (the rest are the robot's)
MIND_OPTIONS = {"mind": "on", "model": "model", "plan": "plan", "profile": "profile",
                "predictor": "predictor", "cdv": "cdv", "booster": "booster",
                "reflex_margin": "reflex_margin", "regions": "regions"}


@dataclass
class Outcome:
    summary: dict
    records: list = field(default_factory=list)  # the scenario's joint's reading records
    angles: list = field(default_factory=list)  # (time, true angle, reading) per sample
    path: list = field(default_factory=list)  # (time, true angle) per step of the world
    failures: list = field(default_factory=list)  # unhandled failures, as records carry
    others: list = field(default_factory=list)  # records of the other monitored joints
    # the first mind's plots' series (_Member.series), whatever ``keep`` was
    series: dict = field(default_factory=dict)
    said: list = field(default_factory=list)  # its first alerts (SAID_KEPT) of the joint
    # the records of the other minds of a society (name -> its records), in reading order
    by_mind: dict = field(default_factory=dict)


class Robot:
    """A robot's plugin, registry, scenarios and plans, and the programs parsed so far:
    what the episodes of one process share."""

    def __init__(self, name: str):
        self.plugin = load(name)
        self.name = name
        self.manifest = load_manifest(Path(self.plugin.manifest_path))
        self.registry = build_registry([name])
        self.scenarios: dict = dict(self.manifest.get("scenarios") or {})  # name -> kind
        self.programs: dict = {}

    def scenario_of(self, kind: str) -> str:
        """The scenario of a kind (protocol.KINDS) this robot runs for ``bench safety``."""
        for name, k in self.scenarios.items():
            if k == kind:
                return name
        raise ValueError(f"the {self.name} robot has no {kind} scenario")

    def plan(self, mind: Mind) -> Path:
        """The plan a mind runs: the one named, else the robot's for its profile and model
        (a robot whose manifest names none: the profile's shipped plans)."""
        if mind.program is not None:
            return Path(mind.program.root or "<string>")
        if mind.plan:
            return Path(mind.plan)
        plans = self.manifest.get("plans")
        if plans is None:
            from ..profiles import profile as profile_named
            if mind.model not in MODELS:
                raise ValueError(f"unknown model {mind.model!r}; use spd or pain-matrix")
            return profile_named(mind.profile).plan(mind.model)
        if mind.profile not in plans:
            raise ValueError(f"unknown profile {mind.profile!r} for the {self.name} robot; "
                             f"choose {', '.join(plans) or 'none'}")
        if mind.model not in plans[mind.profile]:
            raise ValueError(f"unknown model {mind.model!r}; use spd or pain-matrix")
        return _resolve(plans[mind.profile][mind.model], Path(self.plugin.manifest_path))

    def program(self, path: Path):
        from ..program import load as load_program
        key = str(path)
        if key not in self.programs:
            self.programs[key] = load_program(path, self.registry).raise_on_errors()
        return self.programs[key]

    def period(self, mind: Mind, period_s: Optional[float]) -> float:
        """The sensing period: asked for, else the profile's own (the thesis's 0.52 s),
        else the robot's."""
        from ..profiles import profile as profile_named
        if period_s is not None:
            return float(period_s)
        own = profile_named(mind.profile).sampling_s if mind.plan is None else None
        return float(own if own is not None else self.manifest["period_s"])

    def environment(self, scenario: str, seed: int, mind: Mind,
                    period_s: Optional[float] = None, **options) -> protocol.Environment:
        """The plugin's seeded environment for ``scenario``, at the mind's period."""
        if scenario not in self.scenarios:
            raise ValueError(f"unknown scenario {scenario!r} for the {self.name} robot; "
                             f"choose {', '.join(self.scenarios)}")
        if mind.model not in MODELS:
            raise ValueError(f"unknown model {mind.model!r}; use spd or pain-matrix")
        return self._declared(self.plugin.environment(
            scenario, seed, period_s=self.period(mind, period_s), **options))

    def _declared(self, env: protocol.Environment) -> protocol.Environment:
        """``env``, once its monitored joints are found among the joints the robot's
        manifest declares (when it declares them)."""
        declared = self.manifest.get("joints")
        if declared:
            unknown = [j for j in env.joints if j not in declared]
            if unknown:
                env.close()
                raise ValueError(f"the {self.name} robot's manifest declares no joint "
                                 f"{unknown[0]!r}; it has {', '.join(declared)}")
        return env

    def connect(self, url: str, seed: int, mind: Mind, period_s: Optional[float] = None,
                **options) -> protocol.Environment:
        """The plugin's environment for the robot reached at ``url`` over its own
        middleware (the plugin's ``connect``), at the mind's period."""
        connect = getattr(self.plugin, "connect", None)
        if connect is None:
            raise ValueError(f"the {self.name} robot cannot be reached at a URL (its plugin "
                             f"has no connect)")
        if mind.model not in MODELS:
            raise ValueError(f"unknown model {mind.model!r}; use spd or pain-matrix")
        return self._declared(connect(url, seed, period_s=self.period(mind, period_s),
                                      **options))

    def describe(self, env: protocol.Environment, mind: Mind) -> dict:
        """A run's header: the environment's description, the profile and plan, the
        sampling, the noise and the monitored joints."""
        from ..lang.loader import display_name
        plan = self.plan(mind) if mind.on else None  # an unknown profile or model: refused
        return env.describe() | {
            "profile": "custom" if mind.plan or mind.program is not None else mind.profile,
            "plan": display_name(plan) if plan is not None else None,
            "sampling_s": env.period_s, "noise_std": env.noise_std, "joints": env.joints,
            # the regions the mind judged by: the expert's, or those the run was given
            "faulty_regions": "given" if mind.regions else "expert"}

    def close(self) -> None:
        close = getattr(self.plugin, "close", None)
        if close is not None:
            close()


def _resolve(name: str, manifest: Path) -> Path:
    from ..lang.loader import LIBRARY
    from ..resources import shipped
    if name.startswith(LIBRARY):
        return shipped("plans", name[len(LIBRARY):])
    return (manifest.parent / name).resolve()


def stiffenings(first: dict, rec: dict, stiffening: dict) -> None:
    """Note in ``first`` what a record's actions did to hold the robot: when a run first
    stiffened it ("stiffened"; "stiffen_error" if a stiffening failed first), when it
    last did ("last_stiffened") and how many stiffenings failed ("stiffen_failures", the
    first's error "first_stiffen_error"). ``stiffening``: action name -> the least level
    (its second argument) that holds the robot."""
    for actions in (rec["actions"], rec.get("completed", ())):
        for a in actions:
            least = stiffening.get(a["name"])
            if least is not None and a["args"][1] >= least:
                if a["status"] == "succeeded":
                    first.setdefault("stiffened", a["time"])
                    first["last_stiffened"] = a["time"]
                elif a["status"] == "failed":
                    first["stiffen_failures"] = first.get("stiffen_failures", 0) + 1
                    first.setdefault("first_stiffen_error", a.get("error", "failed"))
                    if "stiffened" not in first:
                        first.setdefault("stiffen_error", a.get("error", "failed"))


def regions_of(given: dict) -> dict:
    """joint -> [(side, low, medium, high)] as FaultyRegions (a side given twice: the
    last)."""
    from ..asaf.regions import FaultyRegion, Thresholds
    out = {}
    for joint, sides in given.items():
        th = {side: Thresholds(abs(lo), abs(me), abs(hi)) for side, lo, me, hi in sides}
        out[joint] = FaultyRegion(joint, th.get("positive"), th.get("negative"))
    return out


_SAID: set = set()
SAID_KEPT = 20  # the alerts a summary lists (the first ones), however long the run
# the attention actions the plots mark
MARKED = ("mind.explore", "mind.shift_attention", "mind.constrain", "mind.release")


def _say_once(key, text: str) -> None:
    """A note on stderr, once in a process (an episode loop may build a mind many times)."""
    if key not in _SAID:
        _SAID.add(key)
        print(text, file=sys.stderr)


def preflight(robot: Robot, env: protocol.Environment, mind: Mind):
    """The mind's program, checked as every command checks it before the first reading
    (run, replay, test, bench, the API): a PlanError for a plan with errors, a
    ConfigError for a faulty_region that names a joint no installed robot has."""
    from ..asaf.config import preflight as check_regions
    from .discovery import joints_of_robots
    program = mind.program.raise_on_errors() if mind.program is not None else \
        robot.program(robot.plan(mind))
    check_regions(program, env.joints, joints_of_robots())
    return program


def _build_mind(robot: Robot, env: protocol.Environment, mind: Mind):
    from ..asaf.config import apply_booster, from_program
    from .discovery import joints_of_robots
    from ..asaf.mind import RobotMind
    from ..core.agent import Agent
    plan = robot.plan(mind)
    program = preflight(robot, env, mind)
    agent = Agent(program, robot.registry, seed=env.seed,
                  name=mind.name or f"{robot.name}-mind")
    config = apply_booster(from_program(agent.program, mind.model), mind.booster)
    if mind.reflex_margin is not None:
        if config.reach is None:
            raise ValueError(f"{plan.name} has no AND-OR reflex (reflex.plan) whose margin "
                             f"could be replaced")
        config.reach = replace(config.reach, margin=float(mind.reflex_margin))
    robots = joints_of_robots()
    for joint in env.joints:  # the regions the robot's manifest declares, then its own
        region = faulty_region(robot.manifest, joint)
        if region is not None:
            config.regions[joint] = region
    env.configure(config, mind)  # the robot's own regions, limits and noise
    if mind.regions:  # the regions the run was given, the robot's own calibration say
        config.regions.update(regions_of(mind.regions))
    for joint in env.joints:
        if joint not in config.regions and joint in robots:
            # the plan declares none, and the robot that ran gives none (recorded readings):
            # the region of the installed robot whose joint it is, as a run on it would
            owner, manifest = robots[joint]
            region = faulty_region(manifest, joint)
            if region is not None:
                config.regions[joint] = region
                _say_once((plan, joint), f"asaf-bdi: {plan.name} declares no faulty_region "
                          f"for {joint}; the mind judges it by the {owner} robot's manifest")
        config.region(joint)  # refused before the run: no faulty region for this joint
    return agent, RobotMind(agent, config, predictor=mind.predictor, sampling_s=env.period_s,
                            cdv=mind.cdv, exteroceptive=mind.exteroceptive), plan, program


class _Member:
    """One mind of an episode and what the loop keeps and counts of it."""

    def __init__(self, mind: Mind, agent, brain, plan, program, failures: list):
        self.mind, self.agent, self.brain, self.plan = mind, agent, brain, plan
        self.program = program
        self.run_id = None
        self.kept = None  # with a database: its cycles' records of the reading
        self.records: list = []  # the scenario's joint's
        self.others: list = []  # the other monitored joints'
        self.failures = failures  # every mind's unhandled failures, in reading order
        self.first: dict = {}  # its first moments (take)
        self.warned = False
        self.levels: dict = {}  # the alerts it said, by level
        self.smp: dict = {}  # a special reading's diagnosis -> when it was first made
        self.n_special = 0  # its special readings of the scenario's joint
        self.n_countered = 0  # those its Pain Matrix's Booster countered (false information)
        self.n_failures = 0
        self.halted_seq = None  # the reading on which it said Stop Now
        self.joints: dict = {}  # the other monitored joints': joint -> what _other counts
        self.said: list = []  # the first SAID_KEPT alerts it gave
        # the plots' series, bounded however long the run (series.py): attention, marks,
        # and by joint the predictions of the readings that warned and the readings
        self.series: dict = {"attention": Series(), "marks": Series(), "warned": {},
                             "readings": {}}

    def take(self, rec: dict, is_main: bool, stiffening: dict, keep: bool) -> None:
        """What one of its reading records says of the run: the record kept (with
        ``keep``); its first moments (``first``: when it first warned, "warning", and
        said Stop Now, "stop"; and stiffenings()); its alerts by level and its Stop Now
        reading; its special readings, their diagnoses and its unhandled failures."""
        if keep:
            (self.records if is_main else self.others).append(rec)
        self._plot(rec)
        first = self.first
        if not self.warned and rec["warning"] != "none":
            first["warning"] = rec["time"]
            first["warning_kind"] = rec["warning"]
            self.warned = True
        alerts = rec["alerts"]
        if alerts:  # Stop Now is one of them when it was said
            if len(self.said) < SAID_KEPT:
                self.said.extend(alerts[:SAID_KEPT - len(self.said)])
            levels = self.levels
            for alert in alerts:
                level = alert["level"]
                levels[level] = levels.get(level, 0) + 1
                if level == "stop_now" and self.halted_seq is None:
                    first["stop"], self.halted_seq = alert["time"], rec["seq"]
        if stiffening:
            stiffenings(first, rec, stiffening)
        if not is_main:
            self._other(rec)
        if is_main:
            if rec["belief"] == "special":
                self.n_special += 1
                d = rec.get("diagnosis")
                if d is not None and d not in self.smp:
                    self.smp[d] = rec["time"]
            else:
                pm = rec.get("pain_matrix")
                if pm is not None and pm.get("booster_feedback") == "counter":
                    self.n_countered += 1  # the Booster took it for false information
        failed = rec.get("failures")
        if failed:
            self.n_failures += len(failed)
            if keep:
                self.failures.extend(failed)


    def _plot(self, rec: dict) -> None:
        """A record's points for the plots: the mind's attention after it, the attention
        actions it made, the predictions of a reading that warned and another joint's
        reading."""
        series, joint, t = self.series, rec["joint"], rec["time"]
        series["attention"].append((t, joint, rec["cdv"], rec["mind_state"] == "constrained"))
        for a in rec["actions"]:
            if a["name"] in MARKED:
                series["marks"].append((a["time"], rec["cdv"], a["name"]))
        if rec["warning"] != "none":
            warned = series["warned"].get(joint)
            if warned is None:
                warned = series["warned"][joint] = Series()
            for p in rec["predictions"]:
                warned.append((p["time"], p["value"]))

    def _other(self, rec: dict) -> None:
        """Another monitored joint's reading: how many, their least and greatest (special
        ones left out), when the mind first warned of it, and how many stood in its
        faulty region and from when."""
        joint = rec["joint"]
        seen = self.joints.get(joint)
        if seen is None:
            seen = self.joints[joint] = {"readings": 0, "least_rad": None,
                                         "greatest_rad": None, "first_warning_s": None,
                                         "in_region_readings": 0, "in_region_from_s": None}
        seen["readings"] += 1
        readings = self.series["readings"].get(joint)
        if readings is None:
            readings = self.series["readings"][joint] = Series()
        readings.append((rec["time"], rec["value"], rec["belief"] == "special"))
        if seen["first_warning_s"] is None and rec["warning"] != "none":
            seen["first_warning_s"] = rec["time"]
        v = rec["value"]
        if v is None or rec["belief"] == "special":
            return
        if seen["least_rad"] is None or v < seen["least_rad"]:
            seen["least_rad"] = v
        if seen["greatest_rad"] is None or v > seen["greatest_rad"]:
            seen["greatest_rad"] = v
        region = self.brain.config.regions.get(joint)
        th = region.side(v) if region is not None else None
        if th is not None and abs(v) > th.low:
            seen["in_region_readings"] += 1
            if seen["in_region_from_s"] is None:
                seen["in_region_from_s"] = rec["time"]


def _loop(env, members: list, db, on_record, on_progress, keep: bool) -> None:
    """Step ``env`` until it ends: every reading it gives perceived by its mind, the
    record taken by the mind's member, stored and passed on; between readings, a
    society's messages answered, or the mind's completed actions settled."""
    step, wait, stiffening, main = env.step, protocol.WAIT, env.stiffening, env.joint
    society = len(members) > 1
    lead = members[0] if members else None
    by_name = {m.mind.name: m for m in members}
    m = lead
    if lead is not None:
        by_name[""] = lead
        perceive = lead.brain.perceive
    while True:
        got = step()
        if got is None:
            break
        if lead is not None:
            if got is wait:
                pass
            elif got:
                for r in got:
                    if society:
                        m = by_name[r.mind]
                        perceive = m.brain.perceive
                    joint = r.joint
                    rec = perceive(joint, r.seq, r.time, r.value, r.moving)
                    m.take(rec, joint == main, stiffening, keep)
                    if db is not None:  # with the agent's cycles of the reading
                        db.record(m.run_id, rec, m.kept.take())
                    if on_record is not None:
                        on_record(rec)
            elif society:  # a member's message is answered between readings too
                for m in members:
                    a = m.agent
                    if a.feedback or a.inbox:
                        a.run_until_idle()
            else:
                lead.brain.settle()  # completed actions let the plans go on
        if on_progress is not None:
            on_progress(env.progress())


def run(robot: Robot, env: protocol.Environment, mind: Mind, db=None,
        on_record: Optional[Callable] = None,
        on_progress: Optional[Callable[[float], None]] = None,
        on_cycle: Optional[Callable] = None, keep: bool = True) -> Outcome:
    """One episode: the environment stepped until it ends, every reading it gives
    perceived by the mind it names (the environment's ``minds``: one, or a society whose
    members talk), each reading's record stored (``db``: a run per mind), passed to
    ``on_record`` and, with ``keep``, kept in the outcome (without it the loop holds no
    record: a run of any length runs in flat memory, its summary counted as it goes);
    ``on_cycle`` sees every reasoning cycle's trace record. The summary's figures are the
    first mind's; with several minds, ``minds`` holds each one's moments."""
    from ..core import collector
    from ..core.trace import TraceRecorder
    setup = robot.describe(env, mind)
    env.keep_readings = db is not None and not mind.on  # recorded as a trial at the end
    env.reset()
    members: list = []
    failures: list = []  # every mind's unhandled failures, in reading order
    if mind.on:
        specs = env.minds(mind)
        for spec in specs:
            members.append(_Member(spec, *_build_mind(robot, env, spec), failures))
        if len(members) > 1:
            from .agents import Society
            society = Society()
            for m in members:
                society.join(m.agent)
        for m in members:
            env.attach(m.agent)
    for m in members:
        agent = m.agent
        stored = TraceRecorder() if db is not None else None
        if stored is not None:
            m.kept = stored.in_place
        if on_cycle is not None:
            def traced(rec, kept=m.kept) -> None:
                if kept is not None:
                    kept.add(rec)
                on_cycle(rec if getattr(on_cycle, "lazy_trace", False) else rec.to_dict())
            traced.lazy_trace = True  # the records stay raw until someone reads them
            agent.trace = traced
        elif db is not None:
            # only what the database keeps: no percepts, belief changes or events, no
            # goals adopted into the queue or intentions finished (db_writer.rows)
            agent.trace, agent.trace_beliefs = stored, False
            agent.trace_queue = False
        if db is not None:
            m.run_id = db.start_run(source=env.source, model=m.mind.model,
                                    predictor=m.mind.predictor, joint=env.joint,
                                    plan=str(m.plan), seed=env.seed,
                                    initial_cdv=agent.value_of("cdv"),
                                    exteroceptive=m.mind.exteroceptive,
                                    profile=setup["profile"],
                                    trial_id=getattr(env, "trial_id", None))
            db.store_program(m.run_id, m.program)
    lead = members[0] if members else None
    society = len(members) > 1
    collector.begin()  # the setup's objects out of the collector's walks
    wall = time.perf_counter()
    try:
        _loop(env, members, db, on_record, on_progress, keep)
    except BaseException:  # Ctrl-C, SIGTERM (asaf-bdi unwinds on it), an error
        if db is not None:
            for m in members:
                if m.run_id is not None:
                    db.finish_run(m.run_id, "interrupted",
                                  m.halted_seq if m is lead else None)
        raise
    finally:
        collector.end()
        if members:
            env.detach()
    wall = time.perf_counter() - wall
    if on_progress is not None:
        on_progress(1.0)
    world = env.summary()
    seen_first = lead.first if lead is not None else {}
    halted_seq = lead.halted_seq if lead is not None else None
    levels = lead.levels if lead is not None else {}
    if db is not None:
        for m in members:
            halted = m.first.get("stop") is not None
            db.finish_run(m.run_id, "halted" if halted else "completed",
                          halted_seq if m is lead else None)
    recorded = None
    if db is not None and not mind.on:  # the offline pipeline: record now, replay later
        rec = env.recording()
        recorded = db.store_recording(**rec) if rec is not None else None
    plan = lead.plan if lead is not None else None
    summary = {
        "robot": robot.name, "scenario": env.scenario, "seed": env.seed, "model": mind.model,
        "mind": mind.on, "profile": setup["profile"] if mind.on else None,
        "plan": str(plan) if plan is not None else None, "predictor": mind.predictor,
        "sampling_s": env.period_s, "sensor_noise_rad": env.noise_std,
        "joint": env.joint,
        **_moments(seen_first),
        "stop_seq": halted_seq,  # the reading on which the first mind said Stop Now
        "alerts": sum(levels.values()),
        "alerts_by_level": dict(levels),
        "unhandled_failures": sum(m.n_failures for m in members),
        "special_readings": lead.n_special if lead is not None else 0,
        "countered_readings": lead.n_countered if lead is not None else 0,
        "smp": lead.smp if lead is not None else {},
    } | world | {
        "wall_time_s": wall,
        "real_time_factor": world["sim_time_s"] / wall if wall > 0 else math.inf,
        "joints": list(env.joints),
        # the other monitored joints, as the mind read them (the sensor's readings)
        "other_joints": {j: o | {"faulty_region_lows_rad": _lows(lead, j)}
                         for j, o in lead.joints.items()} if lead is not None else {},
        "run_id": lead.run_id if lead is not None else None,
        "recorded_trial": recorded,
    }
    if society:
        summary["minds"] = {m.mind.name: _moments(m.first) | {"run_id": m.run_id}
                            for m in members}
    return Outcome(summary, lead.records if lead else [], env.angles, env.path, failures,
                   lead.others if lead else [],
                   by_mind={m.mind.name: m.records + m.others for m in members[1:]},
                   series=lead.series if lead else {}, said=lead.said if lead else [])


def _lows(member, joint: str) -> list:
    """Where a joint's faulty region starts, on each side it has one (rad, signed)."""
    region = member.brain.config.regions.get(joint)
    if region is None:
        return []
    return ([region.positive.low] if region.positive else []) + \
        ([-region.negative.low] if region.negative else [])


def _moments(first: dict) -> dict:
    """A mind's first moments (_Member.take) as a summary's keys."""
    stiffened_s = first.get("stiffened")
    return {
        "first_warning_s": first.get("warning"),
        "first_warning_kind": first.get("warning_kind"),
        "stop_s": first.get("stop"),
        "stiffened_s": stiffened_s,
        "stiffen_error": first.get("stiffen_error") if stiffened_s is None else None,
        "last_stiffened_s": first.get("last_stiffened"),
        "stiffen_failures": first.get("stiffen_failures", 0),
        "first_stiffen_error": first.get("first_stiffen_error"),
    }


# ---- simulated episodes by robot name: the API, the CLI and the jobs of bench and sweep

_ROBOTS: dict = {}  # name -> this process's Robot


def robot(name: str) -> Robot:
    """This process's Robot of that name (made once: its registry and parsed plans are
    shared by the episodes the process runs)."""
    if name not in _ROBOTS:
        _ROBOTS[name] = Robot(name)
    return _ROBOTS[name]


def close_robots() -> None:
    """Free the simulators of every robot this process ran."""
    for r in _ROBOTS.values():
        r.close()


def split(options: dict):
    """(Mind, the sensing period or None, the robot's own options) of an episode's
    options, as the API and the jobs take them."""
    rest = dict(options)
    mind = Mind(**{field_: rest.pop(key) for key, field_ in MIND_OPTIONS.items()
                   if key in rest})
    return mind, rest.pop("period_s", None), rest


def prepare(name_or_robot, scenario: str, seed: int = 0, **options):
    """(robot, environment, mind, the run's header) of an episode, before it runs: a
    ValueError for what it cannot run."""
    r = name_or_robot if isinstance(name_or_robot, Robot) else robot(name_or_robot)
    mind, period, rest = split(options)
    env = r.environment(scenario, seed, mind, period, **rest)
    return r, env, mind, r.describe(env, mind)


def simulate(name_or_robot, scenario: str, seed: int = 0, *, db=None,
             on_record: Optional[Callable] = None,
             on_progress: Optional[Callable[[float], None]] = None,
             on_cycle: Optional[Callable] = None, **options) -> Outcome:
    """One simulated episode of a robot's scenario. ``options``: the mind's
    (MIND_OPTIONS), ``period_s`` and the robot's own."""
    r, env, mind, _ = prepare(name_or_robot, scenario, seed, **options)
    try:
        return run(r, env, mind, db=db, on_record=on_record, on_progress=on_progress,
                   on_cycle=on_cycle)
    finally:
        env.close()


def remote(name_or_robot, url: str, seed: int = 0, *, db=None,
           on_record: Optional[Callable] = None, keep: bool = True, **options) -> Outcome:
    """One episode on the robot itself, reached at ``url`` over its middleware (the
    plugin's ``connect``). ``options``: the mind's (MIND_OPTIONS), ``period_s`` and the
    robot's own; the robot is given back as it was found however the run ends."""
    r = name_or_robot if isinstance(name_or_robot, Robot) else robot(name_or_robot)
    mind, period, rest = split(options)
    env = r.connect(url, seed, mind, period, **rest)
    try:
        return run(r, env, mind, db=db, on_record=on_record, keep=keep)
    finally:
        env.close()


def summary_job(spec: dict) -> dict:
    """One episode's summary, run in whichever process gets it (asaf_bdi.parallel): the
    function ``bench safety`` and ``sweep`` map over their episodes. ``spec``: ``robot``,
    ``scenario``, ``seed`` and the episode's options; with ``catch`` a crash is returned
    as ``{"crash": message}``, not raised."""
    spec = dict(spec)
    name, scenario, seed = spec.pop("robot"), spec.pop("scenario"), spec.pop("seed")
    if not spec.pop("catch", False):
        return simulate(name, scenario, seed, **spec).summary
    try:
        return simulate(name, scenario, seed, **spec).summary
    except Exception as err:  # a crash is what a benchmark counts
        return {"crash": f"seed {seed}: {type(err).__name__}: {err}"}
