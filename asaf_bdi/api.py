"""asaf-bdi's Python API: what ``import asaf_bdi`` gives (docs/python-api.md).

One function per job, named as the CLI names it:

- ``check(path)`` / ``check(text=...)``: a plan checked, its diagnostics as objects;
  ``load_plan`` the same, raising PlanError when the plan has errors;
- ``registry()``: the actions, percepts and pain codes of the installed robot plugins,
  bound to their implementations;
- ``agent(plan)``: a BDI agent running a plan; feed it percepts and messages, run it, read
  its beliefs, intentions, outputs and unhandled failures;
- ``replay(source)``: the Robot Mind over readings (a list, a CSV, a shipped trial, a
  stored run), as ``asaf-bdi replay``; a :class:`MindRun` back;
- ``simulate(scenario, seed, robot=...)``, and for short ``hand_push(seed)``,
  ``benign_push(seed)``, ``rest(seed)``: a robot plugin's simulated scenarios, as
  ``asaf-bdi run --robot NAME --scenario ...``; ``empathy(direction, seed)``: the NAO's
  empathy scenario.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional, Union

from .core.agent import Agent
from .lang.diagnostics import Diagnostic, PlanError
from .core.registry import Registry
from .program import Program

PlanSource = Union[str, Path, Program]


def registry(robots: Optional[Iterable[str]] = None, manifests: Iterable = ()) -> Registry:
    """The mind's own actions plus the robot plugins' (every installed one when
    ``robots`` is None), bound to their implementations; ``manifests``: more robot.yaml
    files whose declarations a plan may use (checked against, not run)."""
    return _registry(robots, manifests)


def _registry(robots: Optional[Iterable[str]] = None, manifests: Iterable = ()) -> Registry:
    from .plugins.discovery import build_registry
    from .plugins.manifest import declare, load_manifest
    reg = build_registry(None if robots is None else list(robots), bind=True)
    for path in manifests:
        declare(reg, load_manifest(Path(path)))
    return reg


def _source(path, text, name: str, reg: Registry) -> Program:
    from .program import load, load_string
    if (path is None) == (text is None):
        raise TypeError("give a plan's path or its text=, not both")
    if text is not None:
        return load_string(text, reg, file=name)
    return load(path, reg)


def check(path: Union[str, Path, None] = None, *, text: Optional[str] = None,
          name: str = "<string>", robots: Optional[Iterable[str]] = None,
          registry: Optional[Registry] = None) -> Program:
    """A plan (a file and what it includes, or ``text``) parsed and checked. Nothing is
    raised for the plan's mistakes: ``program.diagnostics`` lists them (each with
    ``file``, ``line``, ``column``, ``severity``, ``message`` and ``render()``), and
    ``program.ok`` says whether it can run."""
    return _source(path, text, name, registry or _registry(robots))


def load_plan(path: Union[str, Path, None] = None, *, text: Optional[str] = None,
              name: str = "<string>", robots: Optional[Iterable[str]] = None,
              registry: Optional[Registry] = None) -> Program:
    """As :func:`check`, raising PlanError (its ``diagnostics``) when the plan has errors."""
    return check(path, text=text, name=name, robots=robots,
                 registry=registry).raise_on_errors()


def agent(plan: PlanSource, *, seed: int = 0, name: str = "agent",
          robots: Optional[Iterable[str]] = None, registry: Optional[Registry] = None,
          trace: Optional[Callable[[dict], None]] = None) -> Agent:
    """A BDI agent running ``plan`` (a Program, or a path) against the robots'
    registry. ``agent.push_percept(name, args)``, ``agent.tell(sender, name, args)``,
    ``agent.run_until_idle()``; then ``agent.beliefs_of(name)``, ``agent.intentions()``,
    ``agent.outputs``, ``agent.unhandled_failures``. ``trace`` sees one record per
    cycle."""
    reg = registry or _registry(robots)
    program = plan if isinstance(plan, Program) else load_plan(plan, registry=reg)
    return Agent(program.raise_on_errors(), reg, seed=seed, name=name, trace=trace)


@dataclass
class MindRun:
    """What the Robot Mind did over a run: one record per reading (the keys of
    ``asaf-bdi replay --json``), the reasoning cycles' trace records (when asked for) and
    a summary. The queries below read the records."""

    records: list = field(default_factory=list)
    trace: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    # ---- queries
    def at(self, seq: int) -> Optional[dict]:
        """The record of reading ``seq``."""
        return next((r for r in self.records if r["seq"] == seq), None)

    def first(self, what: str) -> Optional[dict]:
        """The first record whose warning is ``what`` (``future_pain``, ``next_pain``,
        ``current_pain``), or that raised an alert of level ``what`` (``stop_now`` is
        also a record's own flag), or whose mind state is ``what`` (``constrained``)."""
        for r in self.records:
            if r.get("warning") == what or r.get("mind_state") == what or \
                    any(a.get("level") == what for a in r.get("alerts", ())) or \
                    (what == "stop_now" and r.get("stop_now")):
                return r
        return None

    def warnings(self, level: Optional[str] = None) -> list:
        """Records that warned (any warning but ``none``, or only ``level``)."""
        return [r for r in self.records if r.get("warning", "none") != "none"
                and (level is None or r["warning"] == level)]

    def alerts(self, level: Optional[str] = None, within: Optional[tuple] = None) -> list:
        """Every alert the mind raised (``level``, ``text``, ``time``, and the ``seq`` of
        its reading), of ``level`` only, from ``within[0]`` to ``within[1]`` s."""
        return [dict(a, seq=r["seq"]) for r in self.records for a in r.get("alerts", ())
                if (level is None or a.get("level") == level) and _within(a["time"], within)]

    def actions(self, name: Optional[str] = None, within: Optional[tuple] = None) -> list:
        """Every action the mind's plans dispatched (``name``, ``args``, ``status``,
        ``time``, ``seq``), of ``name`` only, from ``within[0]`` to ``within[1]`` s."""
        return [dict(a, seq=r["seq"]) for r in self.records for a in r.get("actions", ())
                if (name is None or a["name"] == name) and _within(a["time"], within)]

    @property
    def unhandled_failures(self) -> list:
        """Every failure no plan handled, as the records carry them."""
        return [f for r in self.records for f in r.get("failures", ())]

    @property
    def stop_now(self) -> Optional[dict]:
        """The record whose responses decided Stop Now, if any did."""
        return self.first("stop_now")

    def to_csv(self) -> str:
        """The readings of this run as a CSV that ``asaf-bdi replay`` reads (a special
        reading's value is left empty)."""
        from .plugins.replay import to_csv
        return to_csv((r["seq"], r["time"], r["value"], r["joint"]) for r in self.records)


def _within(t: float, window: Optional[tuple]) -> bool:
    return window is None or window[0] <= t <= window[1]


def replay(source, *, model: Optional[str] = None, plan: Optional[PlanSource] = None,
           profile: str = "thesis", joint: Optional[str] = None,
           sampling_s: Optional[float] = None, seed: int = 0, predictor: str = "asaf",
           cdv: Optional[int] = None, booster: Optional[str] = None,
           exteroceptive: bool = False, halt: bool = True, trace: bool = False,
           db=None, on_record: Optional[Callable[[dict], None]] = None,
           on_start: Optional[Callable] = None, keep_records: bool = True,
           source_db=None) -> MindRun:
    """The Robot Mind over recorded readings, as ``asaf-bdi replay``. ``source``: a
    shipped trial's id (``asaf-bdi trials``), a CSV path, ``run:N`` (with ``db``), or the
    readings themselves: numbers (None for a reading that did not come) taken every
    ``sampling_s`` (10 ms unless given), ``(time, value)`` or ``(seq, time, value)``
    tuples. ``plan`` (a path or a Program) replaces the ``profile``'s plan for the
    ``model`` (spd or pain_matrix). With ``halt`` it stops after the reading that decided
    Stop Now. With ``trace`` the result keeps every reasoning cycle's trace record.

    For long runs: ``on_record`` sees each reading's record as it is made, and with
    ``keep_records`` False the result keeps only the last record and the Stop Now one (the
    summary still counts every reading). ``on_start`` is called once the source and the
    plan are known, before the first reading, with an object naming them (``source``,
    ``model``, ``profile``, ``plan``). ``source_db``: the database the trial or run is
    read from when it is not ``db``, where the replay is stored (None: ``db``). ``db``: a
    Database or a database file's path."""
    from .plugins.replay_episode import replay as run
    if isinstance(db, (str, Path)):
        db = _database(db)
    cycles: list = []
    counts = {"first_warning_seq": None, "alerts": 0, "unhandled_failures": 0}

    def seen(rec: dict) -> None:
        if counts["first_warning_seq"] is None and rec["warning"] != "none":
            counts["first_warning_seq"] = rec["seq"]
        counts["alerts"] += len(rec["alerts"])
        counts["unhandled_failures"] += len(rec.get("failures", ()))
        if on_record is not None:
            on_record(rec)
    result = run(source, model=model, plan=plan, joint=joint, exteroceptive=exteroceptive,
                 predictor=predictor, seed=seed, cdv=cdv, halt=halt, db=db,
                 booster=booster, profile=profile, sampling_s=sampling_s,
                 on_cycle=cycles.append if trace else None, on_record=seen,
                 on_start=on_start, keep_records=keep_records, source_db=source_db)
    return MindRun(result.records, cycles, {
        "source": result.source.name, "model": result.model, "profile": result.profile,
        "plan": result.plan, "seed": seed, "readings": result.count,
        "stop_seq": result.stop_seq, "run_id": result.run_id} | counts)


@dataclass
class SimRun(MindRun):
    """A simulated episode: the elbow's records, the trace, the summary (as ``asaf-bdi
    run --json`` prints it), and the arm: ``angles`` (time, true angle, reading) per
    sample, ``path`` (time, true angle) per physics step."""

    angles: list = field(default_factory=list)
    path: list = field(default_factory=list)
    others: list = field(default_factory=list)  # records of the other monitored joints


def _scenario(name: str):
    """A robot plugin's own scenario (entry point group asaf_bdi.run_scenarios)."""
    from .plugins.discovery import SCENARIOS_GROUP, PluginError, load_hook
    try:
        return load_hook(SCENARIOS_GROUP, name, ("robot", "simulate"))
    except PluginError as err:
        raise RuntimeError(f"the {name} scenario cannot run: {err}") from None


def simulate(scenario: str = "hand-push", seed: int = 0, *, robot: str = "nao",
             trace: bool = False, db=None, **options) -> SimRun:
    """One simulated episode of a robot plugin's scenario (``asaf-bdi run --robot NAME
    --scenario NAME``). ``options``: the mind's (mind, model, plan, profile, predictor,
    cdv, booster, reflex_margin, regions: joint -> [(side, low, medium, high)] in place
    of the expert's faulty regions), period_s, and the robot's own (the NAO: noise_std,
    nao_model, fault, fault_at_s, link_fault, joints, push_speed_m_s, settle_s, rest_s,
    gui, speech_dir; docs/plugins.md lists each robot's). Also the CLI's live hooks:
    ``on_record`` (each reading's record as it is made) and ``on_progress`` (the fraction
    done). A ValueError names what the robot cannot run."""
    from .plugins import episode
    cycles: list = []
    outcome = episode.simulate(robot, scenario, seed, db=db,
                               on_cycle=cycles.append if trace else None, **options)
    return SimRun(outcome.records, cycles, outcome.summary, outcome.angles, outcome.path,
                  outcome.others)


def hand_push(seed: int = 0, *, robot: str = "nao", trace: bool = False, db=None,
              **options) -> SimRun:
    """The simulated hand push (``asaf-bdi run``): a person pushes the robot's arm
    towards its faulty region, the mind (protective profile, SPD, the robot's sensing
    period) protects it. ``options`` as for :func:`simulate`."""
    return simulate("hand-push", seed, robot=robot, trace=trace, db=db, **options)


def benign_push(seed: int = 0, *, robot: str = "nao", trace: bool = False, db=None,
                **options) -> SimRun:
    """A push that stays short of the faulty region: the mind should let it be."""
    return simulate("benign-push", seed, robot=robot, trace=trace, db=db, **options)


def rest(seed: int = 0, *, robot: str = "nao", trace: bool = False, db=None,
         **options) -> SimRun:
    """The arm at rest, nobody touching it."""
    return simulate("rest", seed, robot=robot, trace=trace, db=db, **options)


def empathy(direction: str = "up", seed: int = 0, *, db=None, **options):
    """The empathy scenario (``asaf-bdi run --scenario empathy``): the Observer watches
    the Mediator's arm through its camera and feels its pain. Returns the outcome with
    ``summary``, ``observer`` and ``mediator`` (each mind's per-frame records).
    ``options``: model, setting, light, predictor, booster, cdv, settle_s."""
    return _scenario("empathy").simulate(direction, seed, db=db, **options)


__all__ = ["Agent", "Diagnostic", "MindRun", "PlanError", "Program", "Registry", "SimRun",
           "agent", "benign_push", "check", "empathy", "hand_push", "load_plan", "registry",
           "replay", "rest", "simulate"]


# ---- what the other commands do: the stored runs, their reports, the canonical form

def _database(db):
    """A Database: ``db`` itself, or the one at a path (None: the default one)."""
    from .database import Database
    if db is None or isinstance(db, (str, Path)):
        return Database(Path(db) if db is not None else None)
    return db


def runs(db=None, *, profile: Optional[str] = None, model: Optional[str] = None,
         source: Optional[str] = None, status: Optional[str] = None,
         limit: Optional[int] = None) -> list:
    """The stored runs, newest first, as ``asaf-bdi runs`` lists them: dicts of the runs
    table with ``readings`` (how many it stored). Filters as the command's; ``db`` a
    Database or a path (None: the default database)."""
    return _database(db).runs(profile=profile, model=model, source=source, status=status,
                              limit=limit)


def delete_runs(ids: Iterable[int], db=None) -> list:
    """Delete stored runs with all they stored (``asaf-bdi runs --delete``); the ids that
    were there. A run still under way raises DatabaseError."""
    return _database(db).delete_runs(ids)


def _stored_run(database, run):
    found = database.run(str(run))
    if found is None:
        raise ValueError(f"no run {run!r} in {database.path}")
    if found["model"] == "none":
        raise ValueError(f"run {found['id']} ran without the mind: it stored its readings as "
                         f"trial run-{found['id']}, which replay feeds to the mind")
    return found


def report_run(run="last", out: Union[str, Path, None] = None, db=None) -> list:
    """A stored run's tables (Markdown, HTML) and plots (PNG), as ``asaf-bdi report``:
    ``run`` an id or ``last``; written to ``out`` (default out/run-N). The files written."""
    from .report import write_report
    database = _database(db)
    found = _stored_run(database, run)
    return write_report(database, found, Path(out) if out is not None
                        else Path("out") / f"run-{found['id']}")


def plot_run(run="last", path: Union[str, Path, None] = None, db=None) -> Path:
    """A stored run's readings and predictions as one PNG (the report's plot), at
    ``path`` (default out/run-N/joint_predictions.png)."""
    from .report import plot as draw
    database = _database(db)
    found = _stored_run(database, run)
    path = Path(path) if path is not None else \
        Path("out") / f"run-{found['id']}" / "joint_predictions.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    return draw(database, found, path)


def fmt(path: Union[str, Path, None] = None, *, text: Optional[str] = None) -> str:
    """The canonical form of a plan (``asaf-bdi fmt``), its comments kept: from ``path``
    or ``text``. Raises PlanError (its diagnostics) when the plan does not parse."""
    from .lang.formatter import fmt as canonical
    from .lang.loader import display_name, read_source
    from .lang.parser import parse
    if (path is None) == (text is None):
        raise TypeError("give a path or text=")
    name = "<string>"
    if path is not None:
        name = display_name(Path(path))
        text, why = read_source(Path(path))
        if text is None:
            raise OSError(f"{name}: cannot read: {why}")
    comments: list = []
    module, diags = parse(text, name, comments=comments)
    if module is None:
        raise PlanError(diags)
    return canonical(module, comments)
