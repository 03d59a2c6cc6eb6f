"""A virtual NAO that speaks NAOqi: the simulated arm, the person pushing its hand and
its joint encoders, served as NAOqi services over TCP with libqi (``qi``).

``asaf-bdi sim serve`` runs it. Any NAOqi client (a ``qi`` script, Choregraphe, the
mind's NAOqi backend, ``robots/nao/naoqi.py``) connects to its URL and finds:

- ``ALMotion``: ``getAngles(names, useSensors)``, ``setStiffnesses(names, stiffnesses)``,
  ``getStiffnesses(names)``, ``moveTo(x, y, theta)``, ``getBodyNames(name)``;
- ``ALMemory``: ``getData(key)`` and ``getListData(keys)`` for the keys
  ``Device/SubDeviceList/<Joint>/Position/Sensor/Value`` (the encoder) and
  ``.../Position/Actuator/Value`` (the posture the motor holds);
- ``ALTextToSpeech``: ``say(text)``, which takes as long as saying it would;
- ``ASAFScenario``, this simulator's own: ``status()``, what the scenario did so far (the
  push, the elbow's peak, whether it entered its faulty region), and ``start()``.

A link fault (``serve(link_fault=...)``, ``sim serve --link-fault``) makes the robot fail
its clients at a moment of the scenario, while its body goes on: ``freeze`` (its services
stop answering, the connections stay open; what was asked meanwhile is answered when it
thaws), ``drop`` (it closes every connection and refuses new ones; its state is kept) and
``reboot`` (as ``drop``, and its motors restart with the stiffness they boot with).

Names, argument orders and return shapes follow the NAOqi 2.x API documentation; a name
it does not know fails as it would on a NAO (the object has no such method, or the
service is not in the directory). The physics runs in real time (``rate`` times real
time), in a thread of its own; the person starts pushing ``onset_s`` after the
scenario starts: at the first call a client makes, or at once with ``start_now``.
"""

from __future__ import annotations

import math
import random
import threading
import time
from collections import deque
from typing import Callable, Optional

from . import load_config, sensing_period
from .scenario import JOINT, Context, Episode, NaoEnvironment
from .sim import JointSensor

SPEECH_S_PER_CHAR = 0.07
KEY_SENSOR = "Device/SubDeviceList/{}/Position/Sensor/Value"
KEY_ACTUATOR = "Device/SubDeviceList/{}/Position/Actuator/Value"


def memory_key(key: str, joints) -> tuple:
    """(joint, sensed) of an ALMemory key this simulator serves: True for the encoder's
    Sensor/Value, False for the Actuator/Value the motor holds; RuntimeError otherwise."""
    for template, sensed in ((KEY_SENSOR, True), (KEY_ACTUATOR, False)):
        head, tail = template.split("{}")
        if key.startswith(head) and key.endswith(tail):
            joint = key[len(head):len(key) - len(tail)]
            if joint in joints:
                return joint, sensed
    raise RuntimeError(f"ALMemory.getData: no data for key {key!r}")


def _names(names) -> list:
    return [str(n) for n in names] if isinstance(names, (list, tuple)) else [str(names)]


def read_angles(sim, sensors: dict, names, use_sensors: bool) -> list:
    """ALMotion.getAngles on one arm: its encoders, or the posture its motors hold."""
    joints = [j for n in _names(names) for j in sim.joints_of(n)]
    if use_sensors:
        return [float(sensors[j].read()) for j in joints]
    return [float(sim.target[j]) for j in joints]


def stiffness_per_joint(sim, names, stiffnesses) -> dict:
    """ALMotion.setStiffnesses' arguments as joint -> stiffness: one value for every name,
    or one per name, each from 0 to 1 (RuntimeError otherwise, as NAOqi raises)."""
    names = _names(names)
    values = stiffnesses if isinstance(stiffnesses, (list, tuple)) else [stiffnesses] * len(names)
    if len(values) != len(names):
        raise RuntimeError("setStiffnesses: give one stiffness, or one per name")
    per_joint = {}
    for n, v in zip(names, values):
        v = float(v)
        if not 0.0 <= v <= 1.0:  # NaN too: it compares false
            raise RuntimeError(f"setStiffnesses: a stiffness is from 0 to 1, not {v}")
        for j in sim.joints_of(n):
            per_joint[j] = v
    return per_joint


def read_stiffnesses(sim, names) -> list:
    return [float(sim.stiffness[j]) for n in _names(names) for j in sim.joints_of(n)]


class VirtualNao:
    """The world: one arm, one person, the encoders; every public method is thread-safe."""

    def __init__(self, scenario: str = "hand-push", seed: int = 0, rate: float = 1.0,
                 nao_model: Optional[str] = None, noise_std: Optional[float] = None):
        if scenario not in ("hand-push", "benign-push", "rest"):
            raise ValueError(f"unknown scenario {scenario!r}; choose hand-push, benign-push "
                             "or rest")
        if not (rate > 0 and math.isfinite(rate)):
            raise ValueError(f"the rate must be a number above 0, not {rate:g}")
        self.cfg = cfg = load_config()
        self.model = nao_model or cfg["default_model"]
        self.episode = Episode(scenario=scenario, seed=seed, nao_model=self.model,
                               noise_std=noise_std)
        self.rate = float(rate)
        self.lock = threading.RLock()
        # the simulated episode's world, with nobody's mind in it: the same arm, person
        # and push as `asaf-bdi run --scenario SCENARIO --seed SEED`
        self.context = Context()
        self.world = NaoEnvironment(self.context, self.episode, sensing_period())
        self.world.reset()
        self.world.path = deque(maxlen=1)  # a server runs for as long as it is asked to
        self.sim = self.world.sim
        noise = self.world.noise_std
        bits = int(cfg["sensor"]["bits"])
        self.sensors = {j: JointSensor(self.sim, j, bits, noise, random.Random(f"{j}-{seed}"))
                        for j in cfg["models"][self.model]["limits"]}
        self.started: Optional[float] = None  # wall clock when the scenario started
        self.stiffened_s: Optional[float] = None
        self.said: list = []
        self.calls = 0
        self.answering = threading.Event()  # cleared while the robot is frozen
        self.answering.set()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None

    # ---- the physics thread
    def start(self) -> None:
        """Start the scenario's clock (the first client call does it too)."""
        with self.lock:
            if self.started is None:
                self.started = time.monotonic()

    def run(self) -> None:
        self._thread = threading.Thread(target=self._loop, name="virtual-nao", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        sim = self.sim
        while not self._stop.is_set():
            with self.lock:
                due = 0.0 if self.started is None else (time.monotonic() - self.started) * self.rate
                steps = 0
                while sim.time + sim.dt <= due + 1e-12 and steps < 200:
                    self.world.advance()
                    steps += 1
            time.sleep(sim.dt / self.rate / 2)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self.context.close()

    # ---- what the services call
    def touched(self) -> None:
        self.calls += 1
        if self.started is None:
            self.start()

    def reboot(self) -> None:
        """The motors restart with the stiffness the robot boots with."""
        with self.lock:
            self.sim.set_stiffness(self.cfg["collaborative_stiffness"])

    def angles(self, names, use_sensors: bool) -> list:
        self.answering.wait()
        with self.lock:
            self.touched()
            return read_angles(self.sim, self.sensors, names, use_sensors)

    def set_stiffness(self, names, stiffnesses) -> None:
        self.answering.wait()
        with self.lock:
            self.touched()
            per_joint = stiffness_per_joint(self.sim, names, stiffnesses)
            self.sim.set_stiffness(per_joint)
            if per_joint.get(JOINT, 0.0) >= 0.9 and self.stiffened_s is None:
                self.stiffened_s = self.sim.time

    def stiffnesses(self, names) -> list:
        self.answering.wait()
        with self.lock:
            self.touched()
            return read_stiffnesses(self.sim, names)

    def memory(self, key: str):
        joint, sensed = memory_key(key, self.sim.joint_index)
        return self.angles([joint], sensed)[0]

    def status(self) -> dict:
        with self.lock:
            sim, world = self.sim, self.world
            profile = world.profile
            return {"scenario": self.episode.scenario, "seed": self.episode.seed,
                    "nao_model": self.model, "time_s": sim.time,
                    "started": self.started is not None,
                    "push_start_s": profile.onset_s if profile else None,
                    "person_let_go_s": world.human.released_at,
                    "peak_elbow_rad": world.peak if world.peak > -math.inf
                    else sim.angle(JOINT),
                    "faulty_region_low_rad": world.entry_threshold,
                    "entered_faulty_region": world.entry_s is not None,
                    "faulty_region_entry_s": world.entry_s,
                    "stiffened_s": self.stiffened_s,
                    "said": [text for _, text in self.said],
                    "done": world.over(),
                    "calls": self.calls}


# ---- the NAOqi services: plain objects whose public methods libqi serves

class ALMotion:
    def __init__(self, nao: VirtualNao):
        self._nao = nao

    def getAngles(self, names, useSensors):
        return self._nao.angles(names, bool(useSensors))

    def setStiffnesses(self, names, stiffnesses):
        self._nao.set_stiffness(names, stiffnesses)

    def getStiffnesses(self, names):
        return self._nao.stiffnesses(names)

    def getBodyNames(self, name):
        return self._nao.sim.joints_of(str(name))

    def moveTo(self, x, y, theta):
        self._nao.touched()  # the virtual NAO's legs are not simulated: it arrives at once
        return True


class ALMemory:
    def __init__(self, nao: VirtualNao):
        self._nao = nao

    def getData(self, key):
        return self._nao.memory(str(key))

    def getListData(self, keys):
        return [self._nao.memory(str(k)) for k in keys]


class _Speech:
    """ALTextToSpeech: the future ``say`` returns completes once the words would have been
    said, one utterance at a time; ``stopAll`` cuts the one being said and drops those
    waiting, as a NAO's does. The saying happens on this object's own thread: a method that
    blocked would hold one of libqi's few worker threads for the whole utterance, and every
    other call to this robot (the encoders' reads among them) would wait for a free one
    (libqi adds a thread only every half second)."""

    def __init__(self, rate: float, echo: bool, label: str, heard: Callable[[str], None]):
        import queue
        self._rate, self._echo, self._label, self._heard = rate, echo, label, heard
        self._queue: "queue.Queue" = queue.Queue()
        self._cut = threading.Event()
        self._generation = 0
        threading.Thread(target=self._speak, name=f"virtual-{label}-tts", daemon=True).start()

    def say(self, text):
        import qi
        promise = qi.Promise()
        self._queue.put((str(text), self._generation, promise))
        return promise.future()

    def stopAll(self):
        self._generation += 1
        self._cut.set()

    def _speak(self) -> None:
        while True:
            text, generation, promise = self._queue.get()
            if generation == self._generation:  # no stopAll came after it was asked for
                self._cut.clear()
                self._heard(text)
                if self._echo:
                    print(f"  virtual {self._label} says: {text}", flush=True)
                self._cut.wait(SPEECH_S_PER_CHAR * len(text) / self._rate)
            promise.setValue(None)


def _after(seconds: float, value):
    """A qi future that completes with ``value`` after ``seconds``, holding no thread of
    libqi's while it waits."""
    import qi
    promise = qi.Promise()
    timer = threading.Timer(seconds, promise.setValue, (value,))
    timer.daemon = True
    timer.start()
    return promise.future()


def ALTextToSpeech(nao: VirtualNao, echo: bool = True):
    def heard(text: str) -> None:
        with nao.lock:
            nao.touched()
            nao.said.append((nao.sim.time, text))
    return _Speech(nao.rate, echo, "NAO", heard)


class ASAFScenario:
    """This simulator's own service: what the scenario did so far, and its start."""

    def __init__(self, world):
        self._world = world  # a VirtualNao or a VirtualPair

    def status(self):
        return self._world.status()

    def start(self):
        self._world.start()
        return True


class _Shifted:
    """An arm whose clock reads from ``t0``: the push's times count from its start."""

    def __init__(self, sim, t0: float):
        self._sim, self._t0 = sim, t0

    @property
    def time(self) -> float:
        return self._sim.time - self._t0

    def __getattr__(self, name):
        return getattr(self._sim, name)


class VirtualPair:
    """The empathy scene (robots/nao/empathy.py): the Mediator, whose arm a person moves by
    its fingertips, and the Observer, whose head camera watches the Mediator's hand, in one
    world. Each robot is served as a NAO of its own; the Observer's also has a camera."""

    def __init__(self, direction: str = "up", seed: int = 0, rate: float = 1.0,
                 light: str = "default"):
        from .empathy import JOINT as SHOULDER
        from .empathy import EmpathyRun, World, _Push
        if direction not in ("up", "down"):
            raise ValueError(f"direction must be up or down, not {direction!r}")
        if not (rate > 0 and math.isfinite(rate)):
            raise ValueError(f"the rate must be a number above 0, not {rate:g}")
        self.cfg = cfg = load_config()
        self.emp = cfg["empathy"]
        self.world = World(cfg)
        self.world.pose(0.0)
        self.shoulder = SHOULDER
        self.push = _Push(EmpathyRun(direction=direction, seed=seed), self.emp)
        self.direction, self.seed, self.rate, self.light = direction, seed, float(rate), light
        self.lock = threading.RLock()
        bits = int(cfg["sensor"]["bits"])
        self.sims = {"mediator": self.world.mediator, "observer": self.world.observer}
        self.sensors = {name: {j: JointSensor(sim, j, bits, 0.0, random.Random(f"{name}-{j}-{seed}"))
                               for j in cfg["models"]["v3.2"]["limits"]}
                        for name, sim in self.sims.items()}
        self.started: Optional[float] = None
        self.heard: Optional[float] = None  # when the person heard "Stop now"
        self.said: list = []
        self.calls = 0
        self.frames = 0
        self.peak = 0.0
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.subscribers: dict = {}

    def start(self) -> None:
        """The person starts: their push's onset counts from now. Before it the physics runs
        (a client can pose the arm, e.g. for the camera's calibration) and nobody pushes."""
        with self.lock:
            if self.started is None:
                self.started = self.world.mediator.time

    def touched(self) -> None:
        self.calls += 1

    def run(self) -> None:
        self._thread = threading.Thread(target=self._loop, name="virtual-nao-pair", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        med = self.world.mediator
        human = self.push.human
        reaction = float(self.emp["human"]["reaction_s"])
        epoch = time.monotonic()
        while not self._stop.is_set():
            with self.lock:
                due = (time.monotonic() - epoch) * self.rate
                steps = 0
                while med.time + med.dt <= due + 1e-12 and steps < 200:
                    if self.started is not None and med.time - self.started < self.push.horizon:
                        self.push.step(_Shifted(med, self.started))
                    else:
                        med.step(None)
                    if self.heard is not None and human.released_at is None and \
                            med.time >= self.heard + reaction:
                        human.released_at = med.time - (self.started or 0.0)
                    self.peak = max(self.peak, abs(med.angle(self.shoulder)))
                    steps += 1
            time.sleep(med.dt / self.rate / 2)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self.world.close()

    # ---- per robot
    def angles(self, robot: str, names, use_sensors: bool) -> list:
        with self.lock:
            self.touched()
            return read_angles(self.sims[robot], self.sensors[robot], names, use_sensors)

    def set_angles(self, robot: str, names, angles) -> None:
        with self.lock:
            self.touched()
            sim = self.sims[robot]
            names = _names(names)
            values = angles if isinstance(angles, (list, tuple)) else [angles] * len(names)
            if len(values) != len(names):
                raise RuntimeError("setAngles: give one angle, or one per name")
            targets = {}
            for n, v in zip(names, values):
                v = float(v)
                if not math.isfinite(v):  # a NaN target would break the world's physics
                    raise RuntimeError(f"setAngles: an angle is a finite number of radians, "
                                       f"not {v}")
                for j in sim.joints_of(n):
                    targets[j] = v
            sim.target.update(targets)  # all or none: a refused call changes nothing
            sim.set_stiffness({})  # the motors take the new targets

    def set_stiffness(self, robot: str, names, stiffnesses) -> None:
        with self.lock:
            self.touched()
            sim = self.sims[robot]
            sim.set_stiffness(stiffness_per_joint(sim, names, stiffnesses))

    def stiffnesses(self, robot: str, names) -> list:
        with self.lock:
            self.touched()
            return read_stiffnesses(self.sims[robot], names)

    def memory(self, robot: str, key: str):
        joint, sensed = memory_key(key, self.sims[robot].joint_index)
        return self.angles(robot, [joint], sensed)[0]

    def say(self, robot: str, text: str) -> None:
        with self.lock:
            self.touched()
            self.said.append((self.world.mediator.time, robot, text))
            if robot == "observer" and "stop" in text.lower() and self.heard is None:
                self.heard = self.world.mediator.time

    def image(self) -> list:
        """One camera frame as ALVideoDevice.getImageRemote returns it: [width, height,
        layers, colour space, seconds, microseconds, pixels, camera id, left, top, right,
        bottom angle (rad)]."""
        with self.lock:
            self.touched()
            rgb = self.world.camera.render(self.emp["lighting"][self.light])
            stamp = self.world.mediator.time
            self.frames += 1
        cam = self.emp["camera"]
        h, w = rgb.shape[:2]
        half_h, half_v = math.radians(float(cam["hfov_deg"])) / 2, \
            math.radians(float(cam["vfov_deg"])) / 2
        sec = int(stamp)
        return [w, h, 3, K_RGB, sec, int((stamp - sec) * 1e6), rgb.tobytes(), 0,
                half_h, -half_v, -half_h, half_v]

    def status(self) -> dict:
        with self.lock:
            med = self.world.mediator
            human = self.push.human
            since = med.time - self.started if self.started is not None else 0.0
            return {"scenario": f"empathy-{self.direction}", "seed": self.seed,
                    "time_s": since, "started": self.started is not None,
                    "push_start_s": self.push.profile.onset_s,
                    "person_let_go_s": human.released_at,
                    "mediator_shoulder_rad": med.angle(self.shoulder),
                    "peak_shoulder_rad": self.peak,
                    "heard_stop_s": (self.heard - self.started if self.heard is not None
                                     and self.started is not None else None),
                    "frames": self.frames,
                    "said": [f"{robot}: {text}" for _, robot, text in self.said],
                    "done": self.started is not None and since >= self.push.horizon,
                    "calls": self.calls}


K_RGB = 11  # NAOqi's kRGBColorSpace
RESOLUTIONS = {0: (160, 120), 1: (320, 240), 2: (640, 480), 3: (1280, 960)}  # kQQVGA .. k4VGA


class _PairMotion:
    def __init__(self, pair: VirtualPair, robot: str):
        self._pair, self._robot = pair, robot

    def getAngles(self, names, useSensors):
        return self._pair.angles(self._robot, names, bool(useSensors))

    def setAngles(self, names, angles, fractionMaxSpeed):
        self._pair.set_angles(self._robot, names, angles)

    def setStiffnesses(self, names, stiffnesses):
        self._pair.set_stiffness(self._robot, names, stiffnesses)

    def getStiffnesses(self, names):
        return self._pair.stiffnesses(self._robot, names)

    def getBodyNames(self, name):
        return self._pair.sims[self._robot].joints_of(str(name))

    def moveTo(self, x, y, theta):
        self._pair.touched()
        walk = self._pair.emp["approach"]  # the Observer walks; its future completes on arrival
        return _after(float(walk["duration_s"]) / self._pair.rate, True)


class _PairMemory:
    def __init__(self, pair: VirtualPair, robot: str):
        self._pair, self._robot = pair, robot

    def getData(self, key):
        return self._pair.memory(self._robot, str(key))

    def getListData(self, keys):
        return [self._pair.memory(self._robot, str(k)) for k in keys]


def _pair_speech(pair: VirtualPair, robot: str, echo: bool) -> "_Speech":
    return _Speech(pair.rate, echo, robot, lambda text: pair.say(robot, text))


def _bind(signature: str):
    """libqi's type annotation of a method's return value (a raw buffer must be declared,
    or it is sent as text)."""
    import qi
    return qi.bind(signature)


class ALVideoDevice:
    """The Observer's head camera. The frame size is the camera's (robot.yaml,
    empathy.camera); a subscription asking for another resolution or colour space is
    refused, as a NAO refuses what its camera cannot do."""

    def __init__(self, pair: VirtualPair):
        self._pair = pair

    def subscribeCamera(self, name, cameraIndex, resolution, colorSpace, fps):
        cam = self._pair.emp["camera"]
        want = RESOLUTIONS.get(int(resolution))
        if want != (int(cam["width"]), int(cam["height"])):
            raise RuntimeError(f"subscribeCamera: resolution {resolution} is not served; this "
                               f"camera gives {cam['width']}x{cam['height']} (kQVGA, 1)")
        if int(colorSpace) != K_RGB:
            raise RuntimeError(f"subscribeCamera: colour space {colorSpace} is not served; "
                               f"use kRGBColorSpace ({K_RGB})")
        handle = f"{name}_{len(self._pair.subscribers)}"
        self._pair.subscribers[handle] = (int(cameraIndex), int(fps))
        return handle

    # NAOqi's image array: width, height, layers, colour space, seconds, microseconds, the
    # pixels as a binary buffer, camera id, and the field of view's four angles
    @_bind("(iiiiiiriffff)")
    def getImageRemote(self, handle):
        if str(handle) not in self._pair.subscribers:
            raise RuntimeError(f"getImageRemote: no subscriber {handle!r}")
        return self._pair.image()

    def unsubscribe(self, handle):
        return self._pair.subscribers.pop(str(handle), None) is not None


def serve_pair(port: int = 9559, observer_port: int = 9560, host: str = "127.0.0.1",
               direction: str = "up", seed: int = 0, rate: float = 1.0,
               start_now: bool = False, echo: bool = True, on_ready=None,
               stop: Optional[threading.Event] = None) -> dict:
    """The empathy scene as two NAOs: the Mediator at ``port``, the Observer (with its
    camera) at ``observer_port``. ``on_ready(mediator_url, observer_url)``."""
    import qi

    from .naoqi import quiet, realtime
    quiet(qi)
    pair = VirtualPair(direction, seed, rate)
    realtime()
    sessions, urls = [], []
    for robot, p_ in (("mediator", port), ("observer", observer_port)):
        session = qi.Session()
        session.listenStandalone(f"tcp://{host}:{p_}")
        session.registerService("ALMotion", _PairMotion(pair, robot))
        session.registerService("ALMemory", _PairMemory(pair, robot))
        session.registerService("ALTextToSpeech", _pair_speech(pair, robot, echo))
        session.registerService("ASAFScenario", ASAFScenario(pair))
        if robot == "observer":
            session.registerService("ALVideoDevice", ALVideoDevice(pair))
        sessions.append(session)
        urls.append(next(e for e in session.endpoints() if e.startswith("tcp://")))
    pair.run()
    if start_now:
        pair.start()
    try:
        if on_ready is not None:
            on_ready(*urls)
        stop = stop or threading.Event()
        while not stop.wait(0.1):
            pass
    finally:
        status = pair.status()
        for session in sessions:
            session.close()
        pair.close()
    return status


class Served:
    """`asaf-bdi sim serve ARGS` in a child process, for benchmarks and tests: its URLs as
    it printed them (``url``; with ``--robots 2``, ``mediator_url`` and ``observer_url``).
    A context manager: leaving it stops the server (SIGINT, then SIGKILL)."""

    def __init__(self, *args: str, port: int = 0, timeout_s: float = 30.0):
        import os
        import re
        import subprocess
        import sys
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "asaf_bdi.cli", "sim", "serve", "--port", str(port), *args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=dict(os.environ, PYTHONUNBUFFERED="1"))
        deadline = time.monotonic() + timeout_s
        self.urls: list = []
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if "serving NAOqi" in line:
                self.urls = re.findall(r"tcp://[0-9.]+:\d+", line)
                break
            if not line and self.proc.poll() is not None:
                break
        if not self.urls:
            self.kill()
            raise RuntimeError("the virtual NAO did not start")
        self.url = self.mediator_url = self.urls[0]
        self.observer_url = self.urls[1] if len(self.urls) > 1 else None

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)

    def stop(self) -> None:
        import signal
        import subprocess
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.kill()

    def __enter__(self) -> "Served":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def serve(port: int = 9559, host: str = "127.0.0.1", scenario: str = "hand-push",
          seed: int = 0, rate: float = 1.0, start_now: bool = False, echo: bool = True,
          on_ready=None, stop: Optional[threading.Event] = None, link_fault=None) -> dict:
    """Serve one virtual NAO until ``stop`` is set (or the process is interrupted).
    ``on_ready(url)`` is called once the services are listening. ``link_fault``
    (faults.LinkFault) fails the clients from its ``at_s`` (scenario time) for its
    ``duration_s``. Returns the last status."""
    import qi

    from .naoqi import quiet, realtime
    quiet(qi)
    nao = VirtualNao(scenario, seed, rate)
    realtime()
    services = (("ALMotion", ALMotion(nao)), ("ALMemory", ALMemory(nao)),
                ("ALTextToSpeech", ALTextToSpeech(nao, echo)),
                ("ASAFScenario", ASAFScenario(nao)))

    def listen(where: str):
        session = qi.Session()
        session.listenStandalone(where)
        for name, service in services:
            session.registerService(name, service)
        return session
    session = listen(f"tcp://{host}:{port}")
    url = next((e for e in session.endpoints() if e.startswith("tcp://")), session.endpoints()[0])
    nao.run()
    if start_now:
        nao.start()
    fault, phase = link_fault, "before"  # before, during, over
    try:
        if on_ready is not None:
            on_ready(url)
        stop = stop or threading.Event()
        while not stop.wait(0.005 if fault is not None and phase != "over" else 0.1):
            if fault is None or phase == "over" or nao.started is None:
                continue
            t = nao.sim.time
            if phase == "before" and t >= fault.at_s:
                phase = "during"
                if fault.kind == "freeze":
                    nao.answering.clear()
                else:
                    session.close()
                    session = None
                    if fault.kind == "reboot":
                        nao.reboot()
            elif phase == "during" and t >= fault.end_s:
                phase = "over"
                if fault.kind == "freeze":
                    nao.answering.set()
                else:
                    session = listen(url)
    finally:
        nao.answering.set()
        status = nao.status()
        if session is not None:
            session.close()
        nao.close()
    return status
