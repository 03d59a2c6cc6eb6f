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

from ..asaf.config import (apply_booster, booster_for, from_program, thesis_boosters,
                     thesis_initial_cdvs)
from ..asaf.mind import RobotMind
from ..core.agent import Agent
from ..core.collector import steady_collector
from ..lang.loader import display_name
from ..profiles import profile as profile_named
from ..program import Program, load
from ..resources import shipped
from . import replay as replay_sensor
from .discovery import build_registry

MODELS = ("spd", "pain_matrix")
DEFAULT_JOINT = "RElbowRoll"  # a CSV that names no joint: the thesis's non-empathy trials' joint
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


def replay(ref: str, model: Optional[str] = None, plan: Optional[Path] = None,
           joint: Optional[str] = None, exteroceptive: bool = False, predictor: str = "asaf",
           seed: int = 0, cdv: Optional[int] = None, halt: bool = True, db=None,
           on_record: Optional[Callable[[dict], None]] = None,
           booster: Optional[str] = None, profile: str = "thesis",
           on_start: Optional[Callable] = None, keep_records: bool = True,
           on_cycle: Optional[Callable[[dict], None]] = None,
           sampling_s: Optional[float] = None) -> ReplayResult:
    """``booster``: the Pain Matrix's Booster instead of the plan's (a number or
    predicted_advance); a thesis trial replayed with the thesis's plans uses the Booster
    the thesis printed for it, when it printed one. ``profile``: whose plans answer (asaf_bdi/profiles.py); the
    thesis's by default, because a replay is there to reproduce; ``plan`` replaces it.
    ``on_start`` is called with the result, before the first reading. With
    ``keep_records`` False the result keeps only the last record and the Stop Now one, so
    that a replay of any length runs in flat memory (the readings stream from the CSV).
    ``plan`` is a file or a loaded Program; ``on_cycle`` sees every reasoning cycle's trace
    record; ``sampling_s`` times readings given as bare numbers."""
    source = resolve(ref, joint, db, sampling_s)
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
    profile = "custom" if plan else chosen.name
    registry = build_registry(["replay"])
    if isinstance(plan, Program):
        program, plan_path = plan.raise_on_errors(), Path(plan.root or "<string>")
    else:
        plan_path = Path(plan) if plan else chosen.plan(model)
        program = load(plan_path, registry).raise_on_errors()
    cycles: list = []

    def traced(rec) -> None:
        cycles.append(rec)
        if on_cycle is not None:
            on_cycle(rec if getattr(on_cycle, "lazy_trace", False) else rec.to_dict())
    traced.lazy_trace = True  # the records stay raw until someone reads them
    agent = Agent(program, registry, seed=seed, name="robot-mind",
                  trace=traced if db is not None or on_cycle is not None else None,
                  trace_beliefs=on_cycle is not None)
    config = apply_booster(from_program(agent.program, model), booster)
    if cdv is None and trial is not None:
        cdv = trial.get("initial_cdv")
    mind = RobotMind(agent, config, predictor=predictor, exteroceptive=exteroceptive, cdv=cdv,
                     sampling_s=source.readings.sampling_s
                     if isinstance(source.readings, replay_sensor.CsvReadings)
                     else replay_sensor.median_interval(r.time for r in source.readings))
    result = ReplayResult(source=source, model=model, plan=display_name(plan_path),
                          profile=profile)
    if db is not None:
        result.run_id = db.start_run(source=source.name,
                                     trial_id=trial["id"] if trial else None,
                                     model=model, predictor=predictor,
                                     joint=next(iter(source.readings)).joint
                                     if len(source.readings) else None,
                                     plan=str(plan_path), profile=profile, seed=seed,
                                     initial_cdv=agent.value_of("cdv"),
                                     exteroceptive=exteroceptive)
        db.store_program(result.run_id, program)
    if on_start is not None:
        on_start(result)
    with steady_collector():  # the setup's objects out of the collector's walks
        try:
            for r in source.readings:
                rec = mind.perceive(r.joint, r.seq, r.time, r.value)
                result.count += 1
                records = result.records
                if not keep_records and records and records[-1]["seq"] != result.stop_seq:
                    records.pop()  # only the Stop Now record and the last one are kept
                records.append(rec)
                if db is not None:
                    db.record(result.run_id, rec, cycles)
                cycles.clear()
                if on_record is not None:
                    on_record(rec)
                if rec["stop_now"]:
                    result.stop_seq = rec["seq"] if result.stop_seq is None else result.stop_seq
                    if halt:
                        break
        except BaseException:  # Ctrl-C, SIGTERM (asaf-bdi unwinds on it), an error
            if db is not None:
                db.finish_run(result.run_id, "interrupted", result.stop_seq)
            raise
        finally:
            if db is not None:
                db.flush()  # a stopped run keeps every completed reading
    if db is not None:
        db.finish_run(result.run_id, "halted" if result.stop_seq else "completed", result.stop_seq)
    return result
