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
from typing import Callable, Optional

from asaf_bdi.plugins.registry import ActionError, ActionHandle
from asaf_bdi.resources import install_hint

from .faults import BACKOFF_S, CALL_TIMEOUT_S, CONNECT_RETRY_S
from asaf_bdi.plugins import protocol

from .scenario import (CHAIN, JOINT, MAX_PERIOD_S, MIN_PERIOD_S, STIFF, STIFFENING,
                       check_joints, report_link)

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


class NaoqiError(protocol.RobotError):
    """What keeps a run from starting on the robot; the message says what to do."""


def _qi():
    try:
        import qi
    except ImportError:
        raise NaoqiError(f"the NAOqi backend needs libqi's Python bindings: "
                         f"{install_hint('naoqi')}; wheels for CPython 3.11 and 3.12") from None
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


def check_posture(link: Link, region_low: float, until_done: bool = True) -> dict:
    """The arm's state before the mind acts; refused (NaoqiError) when the scenario cannot
    start from it, or (``until_done``: the run follows the virtual NAO's scenario) when the
    scenario is over."""
    if link.scenario is not None and until_done:  # the virtual NAO plays its scenario once
        try:
            status = link.call("scenario", "status")
        except ConnectionError as err:
            raise NaoqiError(f"cannot read the scenario's state from {link.url}: "
                             f"{err}") from None
        if status.get("done"):
            raise NaoqiError(f"the virtual NAO at {link.url} has finished its scenario "
                             f"({status['scenario']}, seed {status['seed']}; it plays it "
                             f"once): start `asaf-bdi sim serve` again for another run")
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


def _median_us(counts: dict) -> int:
    """The median of values counted as value -> how many (the upper one of an even count,
    as sorted(values)[n // 2] gives it)."""
    n, seen = sum(counts.values()), 0
    for value in sorted(counts):
        seen += counts[value]
        if seen > n // 2:
            return value
    raise ValueError("no values")


class NaoqiEnvironment(protocol.Environment):
    """The NAO at a NAOqi URL as the episode loop's environment (protocol.Environment):
    ``step`` waits for the next sampling slot of a fixed schedule, reads the joints and
    hands the readings to the loop; the step after them lets the mind settle what the
    robot has answered. The run ends after ``duration_s``, when the virtual NAO's scenario
    is over (``until_done``), or, without a duration, once the robot has not answered for
    ``gone_after_s``. ``say`` hears what the run has to tell (the link lost and back, the
    stiffness given back)."""

    robot = "nao"
    scenario = "naoqi"
    stiffening = STIFFENING

    def __init__(self, url: str, seed: int = 0, *, period_s: float,
                 duration_s: Optional[float] = None, joints: tuple = (JOINT,),
                 nao_model: Optional[str] = None, say: Callable[[str], None] = print,
                 until_done: bool = True, gone_after_s: float = ROBOT_GONE_S):
        from . import load_config
        from .scenario import _faulty_region
        self.cfg = cfg = load_config()
        self.nao_model = nao_model or cfg["default_model"]
        if self.nao_model not in cfg["models"]:
            raise ValueError(f"unknown NAO model {self.nao_model!r}; choose "
                             f"{', '.join(cfg['models'])}")
        joints = check_joints(cfg, self.nao_model, joints)
        if duration_s is not None and not (duration_s > 0 and math.isfinite(duration_s)):
            raise ValueError(f"the duration must be a number of seconds above 0, not "
                             f"{duration_s:g}")
        self.url, self.seed, self.period_s = url, int(seed), float(period_s)
        if not (MIN_PERIOD_S <= self.period_s <= MAX_PERIOD_S):
            raise ValueError(f"the sensing period must be from {MIN_PERIOD_S:g} to "
                             f"{MAX_PERIOD_S:g} s, not {self.period_s:g}")
        self.joint, self.joints = JOINT, (JOINT,) + tuple(j for j in joints if j != JOINT)
        self.noise_std = 0.0  # the robot's own: its readings are what they are
        self.source = f"naoqi:{url}"
        self.duration_s, self.say = duration_s, say
        self.until_done, self.gone_after_s = until_done, gone_after_s
        self.region = _faulty_region(cfg, self.nao_model)
        self.link: Optional[Link] = None
        self.posture: Optional[dict] = None
        self.agent = None
        self.angles: list = []  # nothing of the arm's true angle is known over NAOqi
        self.path: list = []

    def describe(self) -> dict:
        return {"robot": f"NAO {self.nao_model} over NAOqi", "url": self.url,
                "nao_model": self.nao_model}

    def configure(self, config, mind=None) -> None:
        from . import sensor_limits
        config.regions[JOINT] = self.region
        config.limits = sensor_limits(self.cfg, self.nao_model,
                                      self.cfg["sensor"]["range_tolerance"])

    def reset(self) -> None:
        """Connect and read the arm's state (refused, NaoqiError, when the scenario cannot
        start from it); the schedule starts at the first step."""
        self.link = link = Link(self.url)
        link.connect()
        region = self.region
        self.posture = check_posture(link, region.positive.low if region.positive else math.inf,
                                     self.until_done)
        self.start = None  # the run's time 0, monotonic
        self.seq, self.late, self.skipped, self.worst = 0, 0, 0, 0.0
        # the sampling intervals, counted by the microsecond: their median whatever the
        # run's length, in memory bounded by their spread
        self.intervals: dict = {}
        self.outage_readings = 0
        self.last_read = None
        self.reported_events = 0
        self.last_poll = 0.0  # when the arm's stiffness was last read back
        self.last_status_poll, self.status, self.status_at = 0.0, None, None
        self.robot_t0 = None
        self.gone = None
        self.raw: list = []  # (seq, time, values or None): a run without the mind, recorded
        self.settle_next = False
        self.over = False
        self.t = 0.0

    def attach(self, agent) -> None:
        from asaf_nao import plugin
        self.agent = agent
        link = self.link
        agent.clock = lambda: round(time.monotonic() - (self.start or time.monotonic()), 6)
        plugin.attach_remote(Actions(link))
        agent.on_output = speaker(link, agent.on_output)
        report_stiffness(agent, link)  # what the robot holds as the mind starts
        report_link(agent, True)
        self.last_poll = time.monotonic()

    def detach(self) -> None:
        from asaf_nao import plugin
        plugin.attach_remote(None)
        self.agent = None

    def progress(self) -> float:
        if self.duration_s is None or self.start is None:
            return 0.0
        return min(1.0, (time.monotonic() - self.start) / self.duration_s)

    def _begin(self) -> None:
        link = self.link
        if link.scenario is not None:
            link.call("scenario", "start")
            self.robot_t0 = link.call("scenario", "status")["time_s"]
        realtime()
        self.start = time.monotonic()
        if self.agent is not None:
            self.last_poll = self.start

    def _ended(self) -> bool:
        """After a sample: whether the run is over."""
        link = self.link
        if time.monotonic() - self.last_status_poll > 0.5 and link.scenario is not None \
                and link.up:  # the virtual NAO's own account (its elbow, its scenario)
            self.last_status_poll = time.monotonic()
            try:
                self.status = link.call("scenario", "status")
                self.status_at = round(time.monotonic() - self.start, 3)
            except ConnectionError as err:
                link.lost(str(err))
            if self.until_done and self.status and self.status.get("done"):
                return True
        if self.duration_s is not None and self.t >= self.duration_s:
            return True
        events = link.events
        down = events[-1][0] if events and events[-1][1] == "lost" else None
        if self.duration_s is None and down is not None and \
                time.monotonic() - down > self.gone_after_s:
            self.gone = round(down - self.start, 3)
            self.say(f"  the robot has not answered for {self.gone_after_s:g} s since "
                     f"t={self.gone:.2f} s: the run ends (give --duration to wait longer)")
            return True
        return False

    def step(self):
        if self.over:
            return None
        if self.settle_next:  # the mind settles what the robot answered to the readings
            self.settle_next = False
            return ()
        if self.start is None:
            self._begin()
        elif self._ended():
            self.over = True
            return None
        link, period, start = self.link, self.period_s, self.start
        self.seq += 1
        due = start + self.seq * period
        now = time.monotonic()
        if now > due + period:  # this slot passed while the last one ran: skip it
            missed = int((now - due) // period)
            self.seq += missed
            self.skipped += missed
            due = start + self.seq * period
        wait_until(due)
        t_read = time.monotonic()
        error = t_read - due
        self.worst = max(self.worst, abs(error))
        if error > period / 2:
            self.late += 1
        try:
            values = link.call("motion", "getAngles", list(self.joints), True)
        except ConnectionError as err:
            values = None
            link.lost(str(err))
        if values is None:
            self.outage_readings += 1
        if self.last_read is not None:
            us = round((t_read - self.last_read) * 1e6)
            self.intervals[us] = self.intervals.get(us, 0) + 1
        self.last_read = t_read
        self.t = t = round(t_read - start, 6)
        agent = self.agent
        while self.reported_events < len(link.events):
            when, what, why = link.events[self.reported_events]
            self.reported_events += 1
            self.say(f"  t={when - start:.2f} s the link to {link.url} was "
                     + ("lost: " + why if what == "lost" else "back, " + why))
            if agent is not None:  # the robot's state read back as the link comes back
                if what == "back":
                    report_stiffness(agent, link)
                    self.last_poll = time.monotonic()
                report_link(agent, what == "back")
        if agent is None:  # recording: every sample, for the trial it is stored as
            if self.keep_readings:
                self.raw.append((self.seq, t, values))
            return ()
        if link.up and t_read - self.last_poll >= STIFFNESS_POLL_S:
            self.last_poll = time.monotonic()
            report_stiffness(agent, link)  # the robot may have changed it (a reboot)
        self.settle_next = True
        return tuple(protocol.Reading(j, self.seq, t, None if values is None
                                      else float(values[i]))
                     for i, j in enumerate(self.joints))

    def summary(self) -> dict:
        link, status, intervals = self.link, self.status, self.intervals
        start = self.start if self.start is not None else time.monotonic()
        out = {
            "url": self.url, "nao_model": self.nao_model,
            "initial_posture": self.posture, "robot_time_at_start_s": self.robot_t0,
            "readings": self.seq - self.skipped,
            "late_samples": self.late, "skipped_samples": self.skipped,
            "largest_period_error_ms": self.worst * 1e3,
            "interval_ms_median": _median_us(intervals) / 1e3 if intervals else None,
            "outage_readings": self.outage_readings,
            "link_events": [(round(w - start, 3), what, why) for w, what, why in link.events],
            "robot_status": status,
            # when ``robot_status`` was read (it may be older than the end)
            "robot_status_at_s": self.status_at,
            "robot_gone_s": self.gone,
            "entered_faulty_region": None, "faulty_region_entry_s": None,
            "peak_elbow_rad": None,
            "faulty_region_low_rad": self.region.positive.low if self.region.positive else None,
            "faulty_region_side": "positive",
            "push": None, "push_start_s": None, "person_let_go_s": None,
            "sim_time_s": self.t,
        }
        if status:  # what the virtual NAO measured of its own arm
            out.update(entered_faulty_region=status.get("entered_faulty_region"),
                       faulty_region_entry_s=status.get("faulty_region_entry_s"),
                       peak_elbow_rad=status.get("peak_elbow_rad"),
                       faulty_region_low_rad=status.get("faulty_region_low_rad"))
        return out

    def recording(self) -> Optional[dict]:
        """A run without the mind stores the elbow's samples as a trial (``run-N``)."""
        if not self.raw:
            return None
        return dict(source=self.source, joint=JOINT, seed=self.seed, interaction="push",
                    described=f"asaf-bdi run --no-mind --robot-url {self.url}",
                    rows=[(seq, t, None if values is None else values[0])
                          for seq, t, values in self.raw])

    def close(self) -> None:
        """Give the arm back the stiffness it had on connect, however the run ended."""
        link, self.link = self.link, None
        if link is None:
            return
        try:
            restored = _restore(link, self.posture)
            if restored:
                self.say(f"  the arm's stiffness is back to what it was on connect "
                         f"({restored})")
        finally:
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
