"""The offline scenario: recorded readings fed one by one into the Robot Mind.

``replay`` takes a recorded trial (by id, from the database or the shipped data) or a
CSV file, runs the chosen model's plan, and returns one record per reading. It stops
after the reading whose responses decided Stop Now, unless ``halt`` is False.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..asaf.config import booster_for, thesis_boosters, thesis_initial_cdvs
from ..asaf.mind import STOP_LEVEL
from ..lang.loader import display_name
from ..profiles import profile as profile_named
from ..program import Program, load
from ..resources import shipped
from . import protocol
from . import replay as replay_sensor

MODELS = ("spd", "pain_matrix")
DEFAULT_JOINT = replay_sensor.DEFAULT_JOINT  # a CSV that names no joint
DEFAULT_SAMPLING_S = 0.01  # readings given as bare numbers: the NAO's encoder period


class ReplayInputError(Exception):
    """A source that cannot be replayed; the message says where and why."""


@dataclass
class Source:
    name: str
    readings: list
    trial: Optional[dict] = None


@dataclass
class ReplayResult:
    records: list = field(default_factory=list)
    run_id: Optional[int] = None
    stop_seq: Optional[int] = None
    source: Optional[Source] = None
    model: str = "spd"
    plan: str = ""
    profile: str = "thesis"  # custom: the user's --plan
    count: int = 0  # readings replayed


def shipped_trials() -> dict:
    """Trial id -> metadata and readings, from the data shipped in the package."""
    cdvs, boosters = thesis_initial_cdvs(), thesis_boosters()
    trials: dict = {}
    with shipped("data", "thesis_trials.csv").open(newline="") as fh:
        for r in csv.DictReader(fh):
            t = trials.setdefault(r["trial"], {
                "id": r["trial"], "scenario": r["scenario"], "interaction": r["interaction"],
                "model": r["model"], "joint": r["joint"], "source": r["source"],
                "initial_cdv": cdvs.get(r["trial"]), "booster": boosters.get(r["trial"]),
                "rows": []})
            t["rows"].append((int(r["seq"]), float(r["time_s"]) if r["time_s"] else None,
                              float(r["value_rad"])))
    return trials


RUN_PREFIX, TRIAL_PREFIX = "run:", "trial:"


def in_memory(readings, joint: Optional[str], sampling_s: Optional[float]) -> Source:
    """Readings given as Python values, in order: each a number (or None for a reading
    that did not come: a special one), taken at ``seq * sampling_s``; a ``(time, value)``
    or ``(seq, time, value)`` tuple; or a replay Reading."""
    joint = joint or DEFAULT_JOINT
    period = float(sampling_s) if sampling_s else DEFAULT_SAMPLING_S
    out: list = []
    for i, item in enumerate(readings, 1):
        if isinstance(item, replay_sensor.Reading):
            r = item
        elif isinstance(item, (tuple, list)) and len(item) in (2, 3):
            seq, t, v = (i, *item) if len(item) == 2 else item
            r = replay_sensor.Reading(int(seq), float(t), _value(v, i), joint, i)
        elif item is None or isinstance(item, (int, float)) and not isinstance(item, bool):
            r = replay_sensor.Reading(i, round(i * period, 9), _value(item, i), joint, i)
        else:
            raise ReplayInputError(f"reading {i}: {item!r} is not a number, a (time, value) "
                                   f"or (seq, time, value) tuple, or a Reading")
        if out and (r.seq <= out[-1].seq or r.time < out[-1].time):
            raise ReplayInputError(f"reading {i}: seq {r.seq} at {r.time:g} s does not come "
                                   f"after seq {out[-1].seq} at {out[-1].time:g} s")
        out.append(r)
    if not out:
        raise ReplayInputError("no readings to replay")
    return Source(f"<{len(out)} readings>", out)


def _value(v, i: int) -> float:
    if v is None:
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ReplayInputError(f"reading {i}: value {v!r} is not a number") from None


def resolve(ref, joint: Optional[str], db=None, sampling_s: Optional[float] = None) -> Source:
    """A trial id (``trial:NAME`` too), ``run:N`` (the readings stored run N perceived),
    a CSV path, or the readings themselves (a list: see in_memory)."""
    if not isinstance(ref, (str, Path)):
        return in_memory(ref, joint, sampling_s)
    ref = str(ref)
    if ref.startswith(RUN_PREFIX):
        return _stored_run(ref, joint, db)
    if ref.startswith(TRIAL_PREFIX):
        ref = ref[len(TRIAL_PREFIX):]
    path = Path(ref)
    if path.suffix.lower() == ".csv" or path.exists():
        try:
            readings = replay_sensor.CsvReadings(path, joint=joint, default_joint=DEFAULT_JOINT)
        except replay_sensor.ReplayError as err:
            raise ReplayInputError(str(err)) from None
        return Source(str(path), readings)
    if db is not None:
        trial = db.trial(ref)
        rows = db.trial_readings(ref) if trial else []
    else:
        trial = shipped_trials().get(ref)
        rows = trial["rows"] if trial else []
    if trial is None:
        raise ReplayInputError(f"no trial {ref!r} and no such file; `asaf-bdi trials` lists "
                               f"the recorded trials")
    return Source(ref, replay_sensor.readings_from_rows(rows, joint or trial["joint"]), trial)


def _stored_run(ref: str, joint: Optional[str], db) -> Source:
    if db is None:
        raise ReplayInputError(f"{ref}: a stored run needs the database (not --no-db)")
    run = db.run(ref[len(RUN_PREFIX):])
    if run is None:
        raise ReplayInputError(f"no run {ref[len(RUN_PREFIX):]!r} in {db.path}")
    joints = db.joints(run["id"])
    joint = joint or run["joint"] or (joints[0] if joints else None)
    recorded = f"run-{run['id']}"
    if not joints and db.trial(recorded) is not None:
        raise ReplayInputError(f"run {run['id']} ran with no mind: it stored its readings as "
                               f"trial {recorded}; replay that: asaf-bdi replay {recorded}")
    if joint not in joints:
        raise ReplayInputError(f"run {run['id']} stored no readings of {joint!r}"
                               + (f"; it has {', '.join(joints)}" if joints else ""))
    rows = db.run_readings(run["id"], joint)
    model = run["model"] if run["model"] in MODELS else "spd"
    trial = {"id": None, "joint": joint, "model": model, "initial_cdv": None,
             "source": f"run {run['id']}"}
    return Source(f"run:{run['id']}", replay_sensor.readings_from_rows(rows, joint), trial)


def plan_of(run_ref: str, db, folder: Path) -> Path:
    """The program stored run ``run_ref`` ran with, written to ``folder`` as one
    self-contained .plan file (``replay --plan-of N``)."""
    run = db.run(run_ref)
    if run is None:
        raise ReplayInputError(f"no run {run_ref!r} in {db.path}")
    library = db.plan_library(run["id"])
    if not library["program"]:
        raise ReplayInputError(f"run {run['id']} stored no plan library (it ran before "
                               "asaf-bdi kept them, or with no mind)")
    path = Path(folder) / f"run-{run['id']}-{library['sha256'][:12]}.plan"
    path.write_text(library["program"], encoding="utf-8")
    return path


class ReplayEnvironment(protocol.Environment):
    """Recorded readings as the episode loop's environment (protocol.Environment): its
    one step gives them one at a time, until they run out or, with ``halt``, after the
    reading on which the mind said Stop Now (it is heard as it is said)."""

    robot = "replay"
    scenario = "replay"
    stiffening: dict = {}  # the replay robot has no motors to hold a joint

    def __init__(self, source: Source, seed: int = 0, halt: bool = True):
        self.src, self.seed, self.halt = source, int(seed), halt
        readings = source.readings
        first = next(iter(readings)) if len(readings) else None
        self.joint = first.joint if first is not None else None
        self.joints = (self.joint,) if first is not None else ()
        self.period_s = (readings.sampling_s if isinstance(readings, replay_sensor.CsvReadings)
                         else replay_sensor.median_interval(r.time for r in readings))
        self.noise_std = 0.0
        self.source = source.name
        self.trial_id = source.trial["id"] if source.trial else None
        self.angles: list = []
        self.path: list = []

    def describe(self) -> dict:
        return {"robot": "replay", "source": self.source}

    def configure(self, config, mind=None) -> None:
        pass  # recorded readings: the plan's regions and no sensor limits

    def reset(self) -> None:
        self.count = 0
        self.halted = False
        self.last = None
        self.given = False

    def attach(self, agent) -> None:
        if not self.halt:
            return  # nothing the mind says ends the replay
        then = agent.on_output

        def heard(entry: dict) -> None:
            if entry.get("level") == STOP_LEVEL:
                self.halted = True
            if then is not None:
                then(entry)
        agent.on_output = heard

    def detach(self) -> None:
        pass

    def progress(self) -> float:
        n = len(self.src.readings)
        return min(1.0, self.count / n) if n else 1.0

    def step(self):
        if self.given:
            return None
        self.given = True
        return self._readings()

    def _readings(self):
        """The readings, one at a time: the loop perceives each before it takes the next,
        so none is given after the one on which the mind said Stop Now (with ``halt``)."""
        n, r, halt = 0, None, self.halt
        try:
            for r in self.src.readings:
                n += 1
                self.count = n
                yield r  # a replay Reading has a protocol.Reading's attributes
                if halt and self.halted:
                    return
        finally:
            self.last = r

    def summary(self) -> dict:
        return {"entered_faulty_region": None, "faulty_region_entry_s": None,
                "faulty_region_low_rad": None, "faulty_region_side": None,
                "peak_elbow_rad": None, "push": None, "push_start_s": None,
                "person_let_go_s": None,
                "sim_time_s": self.last.time if self.last is not None else 0.0,
                "readings": self.count}


def replay(ref: str, model: Optional[str] = None, plan: Optional[Path] = None,
           joint: Optional[str] = None, exteroceptive: bool = False, predictor: str = "asaf",
           seed: int = 0, cdv: Optional[int] = None, halt: bool = True, db=None,
           on_record: Optional[Callable[[dict], None]] = None,
           booster: Optional[str] = None, profile: str = "thesis",
           on_start: Optional[Callable] = None, keep_records: bool = True,
           on_cycle: Optional[Callable[[dict], None]] = None,
           sampling_s: Optional[float] = None, source_db=None) -> ReplayResult:
    """Recorded readings through the episode loop (ReplayEnvironment). ``booster``: the
    Pain Matrix's Booster instead of the plan's (a number or predicted_advance); a thesis
    trial replayed with the thesis's plans uses the Booster the thesis printed for it,
    when it printed one. ``profile``: whose plans answer (asaf_bdi/profiles.py); the
    thesis's by default, because a replay is there to reproduce; ``plan`` replaces it.
    ``on_start`` is called with the result, before the first reading. With
    ``keep_records`` False the result keeps only the last record and the Stop Now one, so
    that a replay of any length runs in flat memory (the readings stream from the CSV).
    ``plan`` is a file or a loaded Program; ``on_cycle`` sees every reasoning cycle's trace
    record; ``sampling_s`` times readings given as bare numbers. ``source_db``: the
    database the trial or run is read from, when it is not ``db``, the one the replay is
    stored in (``replay --no-db`` reads the user's trials and stores nothing)."""
    from . import episode
    source = resolve(ref, joint, source_db if source_db is not None else db, sampling_s)
    trial = source.trial
    own = (trial["model"] or "").replace("-", "_") if trial else ""
    model = (model or (own if own in MODELS else "spd")).replace("-", "_")
    if model not in MODELS:
        raise ReplayInputError(f"unknown model {model!r}; use spd or pain-matrix")
    booster_for(model, booster)  # refused before anything is stored
    chosen = profile_named(profile)
    if (booster is None and plan is None and chosen.name == "thesis" and trial is not None
            and trial.get("booster") is not None and model == "pain_matrix"):
        booster = repr(trial["booster"])
    robot = episode.robot("replay")
    program = None  # the profile's shipped plan, parsed once in a process
    if isinstance(plan, Program):
        program, plan_path = plan.raise_on_errors(), Path(plan.root or "<string>")
    elif plan:  # a user's plan is read afresh every time: it may have been edited
        plan_path = Path(plan)
        program = load(plan_path, robot.registry).raise_on_errors()
    else:
        plan_path = chosen.plan(model)
    if cdv is None and trial is not None:
        cdv = trial.get("initial_cdv")
    mind = episode.Mind(model=model, program=program, profile=chosen.name,
                        predictor=predictor, cdv=cdv, booster=booster, name="robot-mind",
                        exteroceptive=exteroceptive)
    result = ReplayResult(source=source, model=model, plan=display_name(plan_path),
                          profile="custom" if plan else chosen.name)
    env = ReplayEnvironment(source, seed, halt)
    if on_start is not None:
        on_start(result)
    records = result.records
    if keep_records:  # every record, in reading order
        seen = records.append
        if on_record is not None:
            def seen(rec: dict) -> None:
                records.append(rec)
                on_record(rec)
    else:
        def seen(rec: dict) -> None:
            if records and records[-1]["seq"] != result.stop_seq:
                records.pop()  # only the Stop Now record and the last one are kept
            records.append(rec)
            if rec["stop_now"] and result.stop_seq is None:
                result.stop_seq = rec["seq"]
            if on_record is not None:
                on_record(rec)
    out = episode.run(robot, env, mind, db=db, on_record=seen, on_cycle=on_cycle, keep=False)
    result.run_id, result.count = out.summary["run_id"], env.count
    result.stop_seq = out.summary["stop_seq"]
    return result
