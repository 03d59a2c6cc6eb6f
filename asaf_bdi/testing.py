"""Property tests of a plan, for plan authors (docs/testing.md).

A property is a function of a :class:`~asaf_bdi.api.MindRun` that raises (an ``assert``)
when the plan misbehaved; :func:`prop` gives it the readings it is to hold for::

    from asaf_bdi import testing as t

    @t.prop(t.rest())
    def never_stops_at_rest(run):
        assert run.stop_now is None

    t.verify("plans/my_guard.plan", never_stops_at_rest)

:func:`verify` feeds hypothesis's examples of the strategy through the plan (the Robot Mind
with the chosen model) and raises :class:`PropertyFailed` for the smallest example it found
that breaks the property, with that example as a CSV that ``asaf-bdi replay`` reads.
``asaf-bdi test PLAN --properties FILE.py`` runs every ``@prop`` of a file, and the
defaults below, the same way.

The strategies draw readings of one joint at a fixed sampling period, built from a few
segments (rest, a push at a speed, a jump), each segment from a few numbers, so that
hypothesis shrinks a failing example to few segments and few readings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence, Union

from hypothesis import HealthCheck, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis import strategies as st

from .api import MindRun, PlanSource, load_plan, registry, replay
from .plugins.replay import feed, to_csv
from .program import Program

JOINT = "RElbowRoll"
SAMPLING_S = 0.01  # the NAO's encoder period
REST_AT = 0.7  # rad: the elbow's angle in the hand-push's starting pose
REGION_LOW = 1.5521  # rad: the elbow's faulty region (docs/rules.md, section 5), where pushes go
RANGE = (0.0087, 1.5621)  # rad: RElbowRoll's mechanical range (NAO V3.2, Table B.8)
FAULTS = ("nan", "stuck", "spike", "dropout")


class Readings(list):
    """Readings of one joint: ``(seq, time_s, value_rad)`` tuples, ``value_rad`` NaN for
    a reading that cannot be true; the readings of a dropout are missing (their seq
    numbers skipped). ``what`` says how they were drawn."""

    def __init__(self, rows=(), joint: str = JOINT, what: str = ""):
        super().__init__(rows)
        self.joint, self.what = joint, what

    def to_csv(self) -> str:
        """As ``asaf-bdi replay`` reads them; the values exactly as they were fed."""
        return to_csv((seq, t, v, self.joint) for seq, t, v in self)

    def __repr__(self) -> str:
        return f"<{len(self)} readings of {self.joint}: {self.what}>"


def _rows(values: list, sampling_s: float) -> list:
    """Numbered, timed readings; the values to the micro-radian, so that the CSV of an
    example reads short and replays the very same readings."""
    return [(i, round(i * sampling_s, 6), round(v, 6)) for i, v in enumerate(values, 1)]


# ---- segments: each a function of the last value, giving the next values

def _rest_values(start: float, n: int, noise: Sequence[float]) -> list:
    return [start + noise[i % len(noise)] for i in range(n)]


def _push_values(start: float, speed: float, n: int, sampling_s: float) -> list:
    return [start + speed * sampling_s * (i + 1) for i in range(n)]


@st.composite
def _noise(draw, std: float) -> list:
    """A short repeating pattern of sensor noise (shrinks to none)."""
    if std <= 0:
        return [0.0]
    return draw(st.lists(st.floats(-2 * std, 2 * std, allow_nan=False), min_size=1,
                         max_size=8))


def rest(at: Union[float, tuple] = (0.3, 1.2), noise_std: float = 0.002,
         seconds: tuple = (0.2, 2.0), joint: str = JOINT,
         sampling_s: float = SAMPLING_S) -> st.SearchStrategy:
    """The joint held still at an angle (a number, or a (low, high) range to draw it
    from), with encoder noise of about ``noise_std`` rad, for a number of seconds drawn
    from ``seconds``."""
    angle = st.just(float(at)) if isinstance(at, (int, float)) else \
        st.floats(at[0], at[1], allow_nan=False)
    n = st.integers(max(2, int(seconds[0] / sampling_s)), max(2, int(seconds[1] / sampling_s)))

    @st.composite
    def build(draw):
        a, k, noise = draw(angle), draw(n), draw(_noise(noise_std))
        return Readings(_rows(_rest_values(a, k, noise), sampling_s), joint,
                        f"rest at {a:.4f} rad for {k} readings")
    return build()


def push(towards: float = REGION_LOW, speed: tuple = (0.2, 3.0), start: tuple = (0.3, 1.0),
         overshoot: float = 0.2, hold_s: tuple = (0.0, 0.5), joint: str = JOINT,
         sampling_s: float = SAMPLING_S) -> st.SearchStrategy:
    """The joint at rest, then pushed at a constant speed (rad/s, drawn from ``speed``)
    towards ``towards`` (away from it when the speed's sign says so: pass a negative
    range), up to ``overshoot`` rad past it or the joint's range, then held."""
    @st.composite
    def build(draw):
        a = draw(st.floats(start[0], start[1], allow_nan=False))
        v = draw(st.floats(speed[0], speed[1], allow_nan=False).filter(lambda x: abs(x) > 1e-3))
        before = draw(st.integers(2, 30))
        end = towards + math.copysign(overshoot, towards - a) if v * (towards - a) > 0 else \
            a - math.copysign(0.3, towards - a)
        end = min(max(end, RANGE[0]), RANGE[1])
        moving = max(1, int(abs(end - a) / (abs(v) * sampling_s)))
        held = draw(st.integers(0, max(0, int(hold_s[1] / sampling_s))))
        values = [a] * before + _push_values(a, math.copysign(abs(v), end - a), moving,
                                             sampling_s)
        values = [min(max(x, RANGE[0]), RANGE[1]) for x in values]
        values += [values[-1]] * held
        return Readings(_rows(values, sampling_s), joint,
                        f"rest at {a:.4f} rad for {before} readings, pushed at {v:+.3f} rad/s to "
                        f"{values[-1]:.4f} rad, held for {held} readings")
    return build()


def abrupt(jump: tuple = (-0.5, 0.5), joint: str = JOINT,
           sampling_s: float = SAMPLING_S) -> st.SearchStrategy:
    """The joint at rest, then at another angle from one reading to the next (a jump
    drawn from ``jump``, within the joint's range), then at rest again."""
    @st.composite
    def build(draw):
        a = draw(st.floats(0.3, 1.2, allow_nan=False))
        d = draw(st.floats(jump[0], jump[1], allow_nan=False))
        b = min(max(a + d, RANGE[0]), RANGE[1])
        k1, k2 = draw(st.integers(2, 50)), draw(st.integers(1, 50))
        return Readings(_rows([a] * k1 + [b] * k2, sampling_s), joint,
                        f"{k1} at {a:.4f} rad, then {k2} at {b:.4f} rad")
    return build()


def with_fault(base: st.SearchStrategy, kinds: Sequence[str] = FAULTS) -> st.SearchStrategy:
    """``base``'s readings with one sensor fault from ``kinds``, from a drawn reading on:
    ``nan`` (a reading that cannot be true), ``stuck`` (the same value over and over),
    ``spike`` (one reading far off), ``dropout`` (readings that never come)."""
    for k in kinds:
        if k not in FAULTS:
            raise ValueError(f"unknown fault {k!r}; choose from {', '.join(FAULTS)}")

    @st.composite
    def build(draw):
        r = draw(base)
        kind = draw(st.sampled_from(list(kinds)))
        at = draw(st.integers(0, len(r) - 1))
        length = draw(st.integers(1, max(1, len(r) - at)))
        rows = list(r)
        if kind == "nan":
            for i in range(at, at + length):
                rows[i] = (rows[i][0], rows[i][1], math.nan)
        elif kind == "stuck":
            v = rows[at][2]
            for i in range(at, at + length):
                rows[i] = (rows[i][0], rows[i][1], v)
        elif kind == "spike":
            off = draw(st.sampled_from([-3.0, 3.0, 10.0]))
            rows[at] = (rows[at][0], rows[at][1], rows[at][2] + off)
        else:  # dropout: the readings never came (their seq numbers are missing)
            del rows[at:at + length]
            if not rows:
                rows = list(r)[:1]
        return Readings(rows, r.joint, f"{r.what}, {kind} from reading {at + 1} for {length}")
    return build()


def readings(faults: bool = True, joint: str = JOINT,
             sampling_s: float = SAMPLING_S) -> st.SearchStrategy:
    """Any of the above: rest, a push towards the faulty region or away from it, an
    abrupt change; with a sensor fault too when ``faults``."""
    clean = st.one_of(rest(joint=joint, sampling_s=sampling_s),
                      push(joint=joint, sampling_s=sampling_s),
                      push(speed=(-3.0, -0.2), joint=joint, sampling_s=sampling_s),
                      abrupt(joint=joint, sampling_s=sampling_s))
    return st.one_of(clean, with_fault(clean)) if faults else clean


# ---- percepts and messages, for plans run as plain agents

def messages(names: Sequence[str], senders: Sequence[str] = ("observer",),
             max_size: int = 10) -> st.SearchStrategy:
    """Sequences of ``(sender, name, args)`` messages, each named from ``names`` with no
    arguments, for ``agent.tell``."""
    one = st.tuples(st.sampled_from(list(senders)), st.sampled_from(list(names)), st.just(()))
    return st.lists(one, max_size=max_size)


def percepts(name: str = "joint", joint: str = JOINT, max_size: int = 50) -> st.SearchStrategy:
    """Sequences of ``joint(J, V, T)`` percepts (the replay sensor's), at increasing
    times, for ``agent.push_percept``."""
    return readings(faults=False, joint=joint).map(
        lambda r: [(name, (joint, v, t)) for _, t, v in r[:max_size]])


# ---- running a plan

_PROGRAMS: dict = {}


def _program(plan: PlanSource) -> Program:
    if isinstance(plan, Program):
        return plan
    path = Path(plan).resolve()
    try:  # a plan edited since it was loaded (in a notebook, say) is loaded again
        key = (str(path), path.stat().st_mtime_ns)
    except OSError:
        key = (str(path), None)  # load_plan reports the file that cannot be read
    if key not in _PROGRAMS:
        _PROGRAMS[key] = load_plan(plan, registry=registry(["replay"]))
    return _PROGRAMS[key]


def is_mind_plan(program: Program) -> bool:
    """Whether the plan runs in the Robot Mind (it declares the pain dictionary, as a
    plan that includes asaf.plan does) or as a plain agent on ``joint`` percepts."""
    from .lang import ast as A
    return any(isinstance(i, A.PainDecl) for i in program.items)


def run(plan: PlanSource, rs: Sequence, model: str = "spd", seed: int = 0,
        trace: bool = False) -> MindRun:
    """``rs`` (Readings, or what asaf_bdi.replay accepts) through ``plan``, every
    reading (no halt at Stop Now). A plan with the pain dictionary runs in the Robot Mind
    of ``model``; another runs as a plain BDI agent, each reading a ``joint(J, V, T)``
    percept (a special one for a reading that cannot be true), its records holding the
    same keys (no warning, no pain)."""
    program = _program(plan)
    joint = getattr(rs, "joint", None)
    if is_mind_plan(program):
        return replay(rs, plan=program, model=model, seed=seed, joint=joint, halt=False,
                      trace=trace)
    return _as_agent(program, rs, joint or JOINT, seed, trace)


def _as_agent(program: Program, rows, joint: str, seed: int, trace: bool) -> MindRun:
    """The replay sensor's run of a plain agent (plugins.replay.feed), one record per
    reading."""
    from .plugins.replay_episode import in_memory
    from .core.agent import Agent
    from .core.values import to_json
    source = in_memory(rows, joint, None)
    cycles: list = []
    agent = Agent(program, registry(["replay"]), seed=seed, name=program.root or "plan",
                  trace=cycles.append if trace else None)
    acted: list = []
    agent.on_action_done = lambda handle, intention, name, args, status, error: \
        acted.append({"name": name, "args": [to_json(a) for a in args], "status": status,
                      "time": agent.now(), **({"error": error} if error else {})})
    records: list = []
    seen = {"outputs": 0, "failures": 0}

    def record(r) -> None:
        said = agent.outputs.since(seen["outputs"])
        failed = agent.unhandled_failures.since(seen["failures"])
        seen.update(outputs=agent.outputs.total, failures=agent.unhandled_failures.total)
        alerts = [{"level": o.get("level"), "text": o["text"], "time": o["time"]}
                  for o in said if o["kind"] == "alert"]
        records.append({"seq": r.seq, "joint": r.joint, "time": r.time, "value": r.value,
                        "belief": "special" if r.special else "current", "predictions": [],
                        "warning": "none", "pain": [], "actions": acted[:], "alerts": alerts,
                        "stop_now": any(a["level"] == "stop_now" for a in alerts),
                        "failures": [{k: f.get(k) for k in ("goal", "error", "message",
                                                            "action", "at")} for f in failed]})
        acted.clear()
    feed(agent, source.readings, on_reading=record)
    stop = next((x["seq"] for x in records if x["stop_now"]), None)
    return MindRun(records, cycles, {"source": source.name, "model": None, "profile": "custom",
                                     "plan": program.root, "seed": seed,
                                     "readings": len(records), "stop_seq": stop})


def runnable(plan: PlanSource, model: str = "spd") -> None:
    """Run ``plan`` once on a few readings at rest, so that a plan that cannot run at all
    (a mind plan with no faulty region, or one declaring another model) raises its
    ConfigError here, not inside hypothesis."""
    run(plan, Readings(_rows([REST_AT] * 3, SAMPLING_S)), model=model)


@dataclass
class Property:
    fn: Callable[[MindRun], None]
    strategy: st.SearchStrategy
    name: str
    doc: str


def prop(strategy: st.SearchStrategy, name: Optional[str] = None):
    """Mark ``fn(run)`` as a property of a plan, to hold for every example of
    ``strategy``."""
    def wrap(fn):
        fn.asaf_property = Property(fn, strategy, name or fn.__name__,
                                    (fn.__doc__ or "").strip().splitlines()[0]
                                    if fn.__doc__ else "")
        return fn
    return wrap


class PropertyFailed(AssertionError):
    """A property that did not hold: the smallest example found, and what went wrong."""

    def __init__(self, name: str, example: Readings, error: BaseException, plan: str,
                 model: str):
        self.name, self.example, self.error, self.plan, self.model = \
            name, example, error, plan, model
        why = str(error) or type(error).__name__
        super().__init__(f"{name} does not hold for {plan} ({model}): {why}\n"
                         f"smallest example: {example.what} ({len(example)} readings)\n"
                         f"{example.to_csv()}")


def verify(plan: PlanSource, fn: Callable, model: str = "spd", examples: int = 100,
           seed: int = 0) -> int:
    """Check one property (a function marked with :func:`prop`) on ``examples`` examples,
    seeded. Returns the number of examples run; raises PropertyFailed, whose message holds
    the shrunk example as a CSV."""
    spec: Property = getattr(fn, "asaf_property", None)
    if spec is None:
        raise TypeError(f"{getattr(fn, '__name__', fn)!r} is not marked with @prop(strategy)")
    program = _program(plan)
    runnable(program, model)
    ran = [0]
    failing: list = []

    @settings(max_examples=examples, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
              print_blob=False)
    @hypothesis_seed(seed)
    @given(spec.strategy)
    def check(rs):
        ran[0] += 1
        result = run(program, rs, model=model, seed=seed)
        try:
            spec.fn(result)
        except Exception:
            failing[:] = [rs]  # the last to fail is the shrunk one hypothesis replays
            raise
    try:
        check()
    except Exception as err:
        if not failing:
            raise
        raise PropertyFailed(spec.name, failing[0], err, program.root or "<plan>",
                             model) from None
    return ran[0]


# ---- the defaults `asaf-bdi test` runs on every plan

@prop(readings(), name="no unhandled failure")
def no_unhandled_failure(run: MindRun) -> None:
    """The plan never raises a failure that no plan handles, on any readings."""
    failures = run.unhandled_failures
    assert not failures, (f"{len(failures)} unhandled failure(s), the first at "
                          f"{failures[0].get('at') or '?'}: {failures[0].get('message')}")


BODY_PREFIXES = ("body.", "nao.")


@prop(readings(), name="no action without a warning")
def no_action_without_warning(run: MindRun) -> None:
    """The plan moves or stiffens the body (a body.* or nao.* action) only at or after a
    reading at which the mind warned or felt pain (a plain agent, which has neither: at or
    after one at which it raised an alert)."""
    warned = False
    plain = run.summary.get("model") is None
    for r in run.records:
        warned = warned or r["warning"] != "none" or bool(r["pain"]) or \
            (plain and bool(r["alerts"]))
        for a in r["actions"]:
            if a["name"].startswith(BODY_PREFIXES):
                assert warned, (f"{a['name']}{tuple(a['args'])} at seq {r['seq']} "
                                f"({r['time']:g} s), no warning or pain before it")


@prop(rest(), name="no Stop Now at rest")
def no_stop_at_rest(run: MindRun) -> None:
    """The plan never decides Stop Now while the joint is at rest."""
    stop = run.stop_now
    assert stop is None, f"Stop Now at seq {stop['seq']} ({stop['time']:g} s), the joint at rest"


DEFAULTS = (no_unhandled_failure, no_action_without_warning, no_stop_at_rest)


class PropertiesError(Exception):
    """A properties file that cannot be used: missing, failing to load (said at its
    file:line), or holding no property."""


def load_properties(path) -> list:
    """The properties (functions marked with :func:`prop`) of a Python file, in the order
    defined; a PropertiesError that says where the file broke."""
    import importlib.util
    import sys
    path = Path(path)
    if not path.is_file():
        raise PropertiesError(f"{path}: no such properties file")
    spec = importlib.util.spec_from_file_location(f"asaf_properties_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as err:  # the user's file: say where it broke, not our traceback
        tb, line = err.__traceback__, None
        while tb is not None:
            if tb.tb_frame.f_code.co_filename == str(path):
                line = tb.tb_lineno
            tb = tb.tb_next
        where = f"{path}:{line}" if line else str(path)
        raise PropertiesError(f"{where}: the properties file failed to load: "
                              f"{type(err).__name__}: {err}") from None
    found = properties_of(module)
    if not found:
        raise PropertiesError(f"{path}: no properties in it; mark each with "
                              f"@asaf_bdi.testing.prop(strategy)")
    return found


def properties_of(module) -> list:
    """The functions of a module marked with :func:`prop`, in the order defined."""
    return [v for v in vars(module).values() if callable(v) and hasattr(v, "asaf_property")]
