"""The mind on a NAO over NAOqi: a real robot, or the virtual NAO of ``asaf-bdi sim serve``.

``asaf-bdi run --robot-url tcp://HOST:9559`` runs it. Through libqi (``qi``):

- **sensors**: ``ALMotion.getAngles(joints, True)`` on a fixed schedule, one sample every
  ``period_s`` from the start (a slow call never shifts the samples after it); each reading
  carries the time it was really read; a sample that comes late is counted as late, and
  one whose slot had already passed is skipped and shows in the mind as a dropout;
- **actions**: ``body.set_stiffness`` / ``nao.set_stiffness`` -> ``ALMotion.setStiffnesses``,
  ``nao.say`` -> ``ALTextToSpeech.say``, ``nao.approach`` -> ``ALMotion.moveTo``, each
  asynchronous (a qi future), so its action handle reports what the robot's call did; a
  stiffening the robot has not answered in CALL_TIMEOUT_S has failed;
- **what the robot did**: the stiffness its motors hold, read back with
  ``ALMotion.getStiffnesses``, is the percept ``stiffness(Chain, Value)``: as the mind
  starts, after every stiffening (before its handle succeeds), every STIFFNESS_POLL_S and
  when the link comes back; the link's state is the percept ``link(up)`` / ``link(down)``;
- **a broken link is a sensor fault**: a read that fails or times out is a missing
  reading (special: SMP 3.1, then 3.2 while the link stays down); the link is reconnected
  in the background with backoff, and the run says when it was lost and when it was back;
- **safety on connect**: the arm's stiffness and the elbow's angle are read before the
  mind acts; a run is refused when the arm is already held stiff or the elbow already sits
  in its faulty region. When the run ends, however it ends, the arm's stiffness goes back
  to what it was on connect.
"""

from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from asaf_bdi.plugins.registry import ActionError, ActionHandle

from .faults import BACKOFF_S, CALL_TIMEOUT_S, CONNECT_RETRY_S
from .scenario import CHAIN, JOINT, STIFF, first_moments, report_link

SPIN_S = 0.0005  # the last half millisecond before a sample is waited for by spinning
SPIN_CALL_S = 0.005  # how long a call's reply is waited for by spinning, before sleeping
CONNECT_TIMEOUT_S = 3.0
STIFFNESS_POLL_S = 0.2  # how often the loop reads the arm's stiffness back
ROBOT_GONE_S = 10.0  # a link down this long ends a run that has no --duration


_yield = getattr(os, "sched_yield", lambda: None)  # POSIX; elsewhere a plain spin


def wait_until(due: float) -> None:
    """Sleep until ``due`` (time.monotonic), the last SPIN_S of it spinning: a plain sleep
    wakes up to a millisecond late on a loaded machine."""
    pause = due - time.monotonic() - SPIN_S
    if pause > 0:
        time.sleep(pause)
    while time.monotonic() < due:
        pass


class NaoqiError(Exception):
    """What keeps a run from starting on the robot; the message says what to do."""


def _qi():
    try:
        import qi
    except ImportError:
        raise NaoqiError("the NAOqi backend needs libqi's Python bindings: pip install "
                         "'asaf-bdi[naoqi]' (wheels for CPython 3.11 and 3.12)") from None
    quiet(qi)
    return qi


def quiet(qi) -> None:
    """libqi logs every service it registers and every path it deduces: only its errors
    are shown (ASAF_BDI_QI_LOG=info shows the rest)."""
    import os
    level = os.environ.get("ASAF_BDI_QI_LOG", "error").upper()
    qi.logging.setLevel(getattr(qi.logging, level, qi.logging.ERROR))


def failure(qi, future, state, unanswered: str) -> str:
    """Why a future that ``wait`` left in ``state`` did not give a value. (Never ask a
    future that is still running whether it has an error: libqi's ``hasError()`` waits for
    it to finish, so a call to a frozen robot that had timed out would block until the
    robot answers.)"""
    if state == qi.FutureState.FinishedWithError:
        return future.error()
    if state == qi.FutureState.Canceled:
        return "canceled"
    return unanswered


class Link:
    """One NAOqi session and the services the mind uses, reconnected on failure."""

    def __init__(self, url: str, call_timeout_s: float = CALL_TIMEOUT_S):
        self.url = url
        self.call_timeout_ms = int(call_timeout_s * 1000)
        self.qi = _qi()
        self.session = None
        self.motion = self.tts = self.scenario = None
        self.up = False
        self._lock = threading.Lock()
        self._reconnecting: Optional[threading.Thread] = None
        self.closed = False  # closed by the run: no reconnection after it
        self.events: list = []  # (monotonic time, "lost" | "back", detail)

    def connect(self, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
        qi = self.qi
        session = qi.Session()
        future = session.connect(self.url, _async=True)
        state = future.wait(int(timeout_s * 1000))
        if state != qi.FutureState.FinishedWithValue:
            detail = failure(qi, future, state, f"no answer in {timeout_s:g} s")
            session.close()
            raise NaoqiError(f"cannot reach a NAO at {self.url}: {detail}; is the robot on "
                             "(or `asaf-bdi sim serve` running) and the URL right?")
        try:
            motion, tts = session.service("ALMotion"), session.service("ALTextToSpeech")
        except RuntimeError as err:
            session.close()
            raise NaoqiError(f"{self.url} is not a NAO: {err}") from None
        try:
            scenario = session.service("ASAFScenario")  # only the virtual NAO has it
        except RuntimeError:
            scenario = None
        with self._lock:
            if self.closed:  # the run ended while this connection was being made
                old = session
            else:
                old, self.session = self.session, session
                self.motion, self.tts, self.scenario = motion, tts, scenario
                self.up = True
        if old is not None:
            old.close()

    def call(self, service: str, method: str, *args, timeout_ms: Optional[int] = None):
        """A synchronous call with a timeout; raises ConnectionError when the link fails.
        The first SPIN_CALL_S of the wait spins, giving the core away on every turn
        (sched_yield): a thread that sleeps while it waits wakes up late for the reply,
        and one that spins without yielding keeps libqi's own threads, here and in a
        server on the same machine, off the core that would carry the reply."""
        obj = getattr(self, service)
        if obj is None or not self.up:
            raise ConnectionError("the link is down")
        future = getattr(obj, method)(*args, _async=True)
        limit = timeout_ms if timeout_ms is not None else self.call_timeout_ms
        spin_until = time.monotonic() + min(SPIN_CALL_S, limit / 1000)
        while not future.isFinished() and time.monotonic() < spin_until:
            _yield()
        state = future.wait(limit) if not future.isFinished() else future.wait(0)
        if state != self.qi.FutureState.FinishedWithValue:
            raise ConnectionError(f"{method}: {failure(self.qi, future, state, 'timed out')}")
        return future.value()

    def call_async(self, service: str, method: str, *args, handle: Optional[ActionHandle] = None,
                   on_done: Optional[Callable[[str], None]] = None) -> Optional[ActionHandle]:
        """Start a call; its future completes the action handle, or calls ``on_done`` with
        why it failed ("" when it did not)."""
        finish = on_done or (lambda why: handle.fail(why) if why else handle.succeed())
        obj = getattr(self, service)
        if obj is None or not self.up:
            finish(f"the link to {self.url} is down")
            return handle

        def done(future):
            finish(f"{method}: {future.error()}" if future.hasError() else "")
        try:
            getattr(obj, method)(*args, _async=True).addCallback(done)
        except RuntimeError as err:
            finish(f"{method}: {err}")
        return handle

    def lost(self, why: str) -> None:
        """The link failed: reconnect in the background, with backoff."""
        with self._lock:
            if not self.up:
                return
            self.up = False
            self.events.append((time.monotonic(), "lost", why))
            self._reconnecting = threading.Thread(target=self._reconnect, daemon=True,
                                                  name="naoqi-reconnect")
            self._reconnecting.start()

    def _reconnect(self) -> None:
        attempt = 0
        while not self.closed:
            time.sleep(BACKOFF_S[min(attempt, len(BACKOFF_S) - 1)])
            attempt += 1
            try:
                self.connect(timeout_s=CONNECT_RETRY_S)
            except NaoqiError:
                continue
            if not self.closed:
                self.events.append((time.monotonic(), "back", f"after {attempt} attempt(s)"))
            return

    def close(self) -> None:
        """End the session, and the reconnection if one is trying (it is waited for: a
        thread still making libqi sessions as the interpreter exits can crash it)."""
        with self._lock:
            self.closed = True
            session, self.session, self.up = self.session, None, False
            trying = self._reconnecting
        if session is not None:
            session.close()
        if trying is not None and trying is not threading.current_thread():
            trying.join(timeout=CONNECT_RETRY_S + 1.0)


def speaker(link: Link, then: Optional[Callable] = None) -> Callable:
    """An agent's ``on_output``: every ``mind.alert`` is said aloud through the robot's
    ``ALTextToSpeech`` (the people near it hear the warning), then ``then`` sees it."""
    def out(entry: dict) -> None:
        if entry.get("kind") == "alert":
            if entry.get("level") == "stop_now":  # it goes before whatever is being said
                try:
                    link.call("tts", "stopAll")
                except (ConnectionError, AttributeError):
                    pass
            link.call_async("tts", "say", str(entry["text"]), handle=ActionHandle())
        if then is not None:
            then(entry)
    return out


def report_stiffness(agent, link: Link, chain: str = CHAIN) -> bool:
    """Read the chain's stiffness back from the robot and report it to the mind (the least
    of its joints'); False when the robot could not be read (a call that failed is a
    broken link, as a failed read of the sensors is)."""
    try:
        values = link.call("motion", "getStiffnesses", chain)
    except ConnectionError as err:
        link.lost(str(err))
        return False
    except RuntimeError:
        return False
    if values:
        agent.push_percept("stiffness", (chain, float(min(values))))
    return True


class Actions:
    """The robot's actions, bound into the registry in place of the simulator's: each on
    the link of the agent that runs it (``links``: agent name -> Link), or on ``link`` for
    every agent. A stiffening succeeds once the robot has answered and its stiffness has
    been read back and reported; one not answered in ``timeout_s`` fails."""

    def __init__(self, link: Optional[Link] = None, links: Optional[dict] = None,
                 timeout_s: float = CALL_TIMEOUT_S):
        self.link, self.links = link, links or {}
        self.timeout_s = timeout_s
        self._lock = threading.Lock()  # the call's answer and its timeout race to complete

    def bind(self, registry) -> None:
        registry.bind("body.set_stiffness", self.set_stiffness)
        registry.bind("nao.set_stiffness", self.set_stiffness)
        registry.bind("nao.say", self.say)
        registry.bind("nao.approach", self.approach)

    def _link(self, ctx) -> Link:
        link = self.links.get(ctx.agent.name, self.link)
        if link is None:
            raise ActionError(f"no NAOqi link for {ctx.agent.name}")
        return link

    def set_stiffness(self, ctx, names, stiffness):
        if not 0.0 <= stiffness <= 1.0:
            raise ActionError(f"stiffness must be from 0 to 1, not {stiffness}")
        link, agent, chain = self._link(ctx), ctx.agent, str(names)
        handle = ActionHandle()

        def complete(ok: bool, why: str = "") -> None:
            with self._lock:
                if handle.done:
                    return
                if ok:
                    handle.succeed()
                else:
                    handle.fail(why)

        def answered(why: str) -> None:  # on libqi's thread: read what the motors hold
            if why:
                complete(False, why)
                return
            obj = link.motion
            if obj is None:
                complete(False, f"the link to {link.url} is down")
                return

            def read(future) -> None:
                if not future.hasError() and future.value():
                    agent.push_percept("stiffness", (chain, float(min(future.value()))))
                complete(True)
            try:
                obj.getStiffnesses(chain, _async=True).addCallback(read)
            except RuntimeError:
                complete(True)  # it answered; the next poll reads what it holds

        link.call_async("motion", "setStiffnesses", chain, float(stiffness), on_done=answered)
        if not handle.done:
            timer = threading.Timer(self.timeout_s, complete,
                                    (False, f"setStiffnesses: no answer in {self.timeout_s:g} s"))
            timer.daemon = True
            timer.start()
        return handle

    def say(self, ctx, text):
        return self._link(ctx).call_async("tts", "say", str(text), handle=ActionHandle())

    def approach(self, ctx, target):
        return self._link(ctx).call_async("motion", "moveTo", 0.2, 0.0, 0.0,
                                          handle=ActionHandle())


@dataclass
class RemoteOutcome:
    summary: dict
    records: list = field(default_factory=list)
    others: list = field(default_factory=list)
    failures: list = field(default_factory=list)
    raw: list = field(default_factory=list)  # (seq, time, values or None) of every sample


def check_posture(link: Link, region_low: float) -> dict:
    """The arm's state before the mind acts; refused (NaoqiError) when the scenario cannot
    start from it."""
    try:
        stiffness = link.call("motion", "getStiffnesses", CHAIN)
        elbow = link.call("motion", "getAngles", [JOINT], True)[0]
    except ConnectionError as err:
        raise NaoqiError(f"cannot read the arm's state from {link.url}: {err}") from None
    try:
        names = link.call("motion", "getBodyNames", CHAIN)
    except (ConnectionError, AttributeError, RuntimeError):
        names = None
    by_joint = dict(zip(names, stiffness)) if names and len(names) == len(stiffness) else {}
    elbow_stiff = by_joint.get(JOINT, max(stiffness) if stiffness else 0.0)
    if elbow_stiff >= STIFF:
        raise NaoqiError(f"the arm is held stiff ({JOINT} stiffness {elbow_stiff:.2f}); the "
                         "hand-push needs a compliant arm: set it with "
                         f"ALMotion.setStiffnesses('{CHAIN}', 0.15) and run again")
    if elbow > region_low:
        raise NaoqiError(f"the elbow already stands at {elbow:.4f} rad, in its faulty region "
                         f"(from {region_low:g} rad): move the arm out of it first")
    return {"stiffness": stiffness, "names": names, "elbow_rad": elbow}


def run(url: str, mind_on: bool = True, model: str = "spd", profile: str = "protective",
        plan: Optional[str] = None, predictor: str = "asaf", period_s: Optional[float] = None,
        seed: int = 0, duration_s: Optional[float] = None, joints: tuple = (JOINT,),
        nao_model: Optional[str] = None, db=None, on_record: Optional[Callable] = None,
        say: Callable[[str], None] = print, until_done: bool = True,
        keep_records: bool = True, gone_after_s: float = ROBOT_GONE_S) -> RemoteOutcome:
    """The hand-push, or whatever the person does, on the NAO at ``url``, until
    ``duration_s`` has passed or (``until_done``) the virtual NAO's scenario is over.
    Without ``keep_records`` the outcome keeps no reading records (they go to ``on_record``
    and the database), so that a run of any length runs in flat memory. Without
    ``duration_s``, a run whose robot has not answered for ``gone_after_s`` ends."""
    from asaf_bdi.asaf.config import apply_booster, from_program
    from asaf_bdi.asaf.mind import RobotMind
    from asaf_bdi.core.agent import Agent
    from asaf_bdi.core.collector import steady_collector
    from asaf_bdi.core.trace import collecting
    from asaf_bdi.plugins.discovery import build_registry
    from asaf_bdi.profiles import profile as profile_named
    from asaf_bdi.program import load

    from . import load_config, sensing_period, sensor_limits
    from .scenario import _faulty_region

    cfg = load_config()
    model_name = nao_model or cfg["default_model"]
    region = _faulty_region(cfg, model_name)
    period = float(period_s if period_s is not None else sensing_period())
    link = Link(url)
    link.connect()
    epoch = [time.monotonic()]  # the run's time 0: reset when the sampling starts
    clock = lambda: round(time.monotonic() - epoch[0], 6)  # noqa: E731
    agent = mind = None
    run_id = None
    cycles: list = []  # the agent's trace records of the reading being stored
    posture = None  # the arm's state on connect, given back at the end
    chosen = profile_named(profile)
    plan_path = Path(plan) if plan else chosen.plan(model)
    try:
        posture = check_posture(link, region.positive.low if region.positive else math.inf)
        if mind_on:
            registry = build_registry(["nao"], bind=False)
            Actions(link).bind(registry)
            program = load(plan_path, registry).raise_on_errors()
            agent = Agent(program, registry, seed=seed, name="nao-mind")
            agent.clock = clock
            config = apply_booster(from_program(agent.program, model), None)
            config.regions[JOINT] = region
            config.limits = sensor_limits(cfg, model_name, cfg["sensor"]["range_tolerance"])
            for joint in joints:
                config.region(joint)
            mind = RobotMind(agent, config, predictor=predictor, sampling_s=period)
            agent.on_output = speaker(link, agent.on_output)
            report_stiffness(agent, link)  # what the robot holds as the mind starts
            report_link(agent, True)
            if db is not None:
                agent.trace, agent.trace_beliefs = collecting(cycles), False
                run_id = db.start_run(source=f"naoqi:{url}", model=model, predictor=predictor,
                                      joint=JOINT, plan=str(plan_path), seed=seed,
                                      initial_cdv=agent.value_of("cdv"), exteroceptive=False,
                                      profile="custom" if plan else chosen.name)
                db.store_program(run_id, program)
        robot_t0 = None  # the virtual NAO's scenario time at the run's time 0
        if link.scenario is not None:
            link.call("scenario", "start")
            robot_t0 = link.call("scenario", "status")["time_s"]
        realtime()
        epoch[0] = time.monotonic()
        with steady_collector():  # the setup's objects out of the collector's walks
            out = _loop(link, mind, joints, period, duration_s, epoch[0], db, run_id, cycles,
                        on_record, say, until_done, keep_records, gone_after_s)
        out.summary.update(initial_posture=posture, profile=("custom" if plan else chosen.name)
                           if mind_on else None, plan=str(plan_path) if mind_on else None,
                           model=model, mind=mind_on, url=url, sampling_s=period,
                           run_id=run_id, joints=list(joints), robot_time_at_start_s=robot_t0)
        if db is not None and run_id is not None:
            db.finish_run(run_id, "halted" if out.summary["stop_s"] is not None else "completed",
                          None)
        return out
    except BaseException:
        if db is not None and run_id is not None:
            db.finish_run(run_id, "interrupted", None)
        raise
    finally:
        restored = _restore(link, posture)
        if restored:
            say(f"  the arm's stiffness is back to what it was on connect ({restored})")
        link.close()


def _restore(link: Link, posture: Optional[dict]) -> str:
    """Never leave the chain stiff: give it back its stiffness from connect time."""
    if posture is None or not link.up:
        return ""
    names = posture.get("names") or []
    values = posture["stiffness"]
    try:
        if names and len(names) == len(values):
            link.call("motion", "setStiffnesses", list(names), list(values), timeout_ms=2000)
        else:
            link.call("motion", "setStiffnesses", CHAIN, min(values), timeout_ms=2000)
    except ConnectionError:
        return ""
    return ", ".join(f"{v:g}" for v in values)


def realtime() -> None:
    """Settle the process for a real-time loop: what was allocated so far is frozen out of
    the garbage collector's generations (no collection walks it again), and a thread that
    waits for the interpreter lock gets it within 0.2 ms, not the default 5 ms (libqi's
    threads deliver the replies)."""
    import gc
    import sys
    gc.collect()
    gc.freeze()
    sys.setswitchinterval(0.0002)


def _loop(link: Link, mind, joints, period, duration_s, start, db, run_id, cycles,
          on_record, say, until_done=True, keep_records=True,
          gone_after_s=ROBOT_GONE_S) -> RemoteOutcome:
    records, others, failures, raw = [], [], [], []
    counts = {"readings": 0, "alerts": 0, "special": 0}
    first = {}
    late, skipped, worst = 0, 0, 0.0
    intervals: list = []
    outage_readings = 0
    seq = 0
    last_status_poll, status, status_at = 0.0, None, None
    gone = None  # when the robot vanished for longer than ROBOT_GONE_S
    last_read = None
    reported_events = 0
    last_poll = time.monotonic()  # when the arm's stiffness was last read back
    while True:
        seq += 1
        due = start + seq * period
        now = time.monotonic()
        if now > due + period:  # this slot passed while the last one ran: skip it
            missed = int((now - due) // period)
            seq += missed
            skipped += missed
            due = start + seq * period
        wait_until(due)
        t_read = time.monotonic()
        error = t_read - due
        worst = max(worst, abs(error))
        if error > period / 2:
            late += 1
        try:
            values = link.call("motion", "getAngles", list(joints), True)
        except ConnectionError as err:
            values = None
            link.lost(str(err))
        if values is None:
            outage_readings += 1
        if last_read is not None:
            intervals.append(t_read - last_read)
        last_read = t_read
        t = round(t_read - start, 6)
        if mind is None:  # recording: every sample, for the trial it is stored as
            raw.append((seq, t, values))
        while reported_events < len(link.events):
            when, what, why = link.events[reported_events]
            reported_events += 1
            say(f"  t={when - start:.2f} s the link to {link.url} was "
                + ("lost: " + why if what == "lost" else "back, " + why))
            if mind is not None:  # the robot's state read back as the link comes back
                if what == "back":
                    report_stiffness(mind.agent, link)
                    last_poll = time.monotonic()
                report_link(mind.agent, what == "back")
        if mind is not None and link.up and t_read - last_poll >= STIFFNESS_POLL_S:
            last_poll = time.monotonic()
            report_stiffness(mind.agent, link)  # the robot may have changed it (a reboot)
        if mind is not None:
            for i, joint in enumerate(joints):
                value = None if values is None else float(values[i])
                rec = mind.perceive(joint, seq, t, value)
                if keep_records:
                    (records if joint == JOINT else others).append(rec)
                counts["readings"] += joint == JOINT
                counts["alerts"] += len(rec["alerts"])
                counts["special"] += rec["belief"] == "special"
                first_moments(first, rec)
                failures += rec.get("failures", [])
                if db is not None and run_id is not None:
                    db.record(run_id, rec, cycles)
                    cycles.clear()
                if on_record is not None:
                    on_record(rec)
            mind.settle()
        if until_done and time.monotonic() - last_status_poll > 0.5 and \
                link.scenario is not None and link.up:
            last_status_poll = time.monotonic()
            try:
                status = link.call("scenario", "status")
                status_at = round(time.monotonic() - start, 3)
            except ConnectionError as err:
                link.lost(str(err))
            if status and status.get("done"):
                break
        if duration_s is not None and t >= duration_s:
            break
        down = link.events[-1][0] if link.events and link.events[-1][1] == "lost" else None
        if duration_s is None and down is not None and time.monotonic() - down > gone_after_s:
            gone = round(down - start, 3)
            say(f"  the robot has not answered for {gone_after_s:g} s since t={gone:.2f} s: "
                "the run ends (give --duration to wait longer)")
            break
    summary = {
        "readings": counts["readings"] if mind is not None else len(raw),
        "late_samples": late, "skipped_samples": skipped,
        "largest_period_error_ms": worst * 1e3,
        "interval_ms_median": (sorted(intervals)[len(intervals) // 2] * 1e3
                               if intervals else None),
        "outage_readings": outage_readings,
        "link_events": [(round(w - start, 3), what, why) for w, what, why in link.events],
        "first_warning_s": first.get("warning"), "stop_s": first.get("stop"),
        "stiffened_s": first.get("stiffened"),
        "alerts": counts["alerts"],
        "special_readings": counts["special"],
        "unhandled_failures": len(failures),
        "robot": status,
        "robot_status_at_s": status_at,  # when ``robot`` was read (it may be older than the end)
        "robot_gone_s": gone,
    }
    if status:
        summary.update(entered_faulty_region=status.get("entered_faulty_region"),
                       faulty_region_entry_s=status.get("faulty_region_entry_s"),
                       peak_elbow_rad=status.get("peak_elbow_rad"),
                       faulty_region_low_rad=status.get("faulty_region_low_rad"))
    return RemoteOutcome(summary, records, others, failures, raw)


def store_recording(db, url: str, raw: list, joints: tuple) -> str:
    """A run without the mind stores the elbow's samples as a trial (``run-N``)."""
    i = list(joints).index(JOINT) if JOINT in joints else 0
    return db.store_recording(f"naoqi:{url}", joints[i], 0, "push",
                              f"asaf-bdi run --no-mind --robot-url {url}",
                              [(seq, t, None if values is None else values[i])
                               for seq, t, values in raw])
