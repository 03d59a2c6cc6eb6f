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
from typing import Optional

from . import load_config
from .scenario import JOINT, Episode, _faulty_region, draw_push
from .sim import ArmSim, Human, JointSensor

SPEECH_S_PER_CHAR = 0.07
KEY_SENSOR = "Device/SubDeviceList/{}/Position/Sensor/Value"
KEY_ACTUATOR = "Device/SubDeviceList/{}/Position/Actuator/Value"


def _names(names) -> list:
    return [str(n) for n in names] if isinstance(names, (list, tuple)) else [str(names)]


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
        self.episode = Episode(scenario=scenario, seed=seed)
        self.rate = float(rate)
        self.lock = threading.RLock()
        self.sim = ArmSim(cfg, self.model)
        self.profile, push_rng = draw_push(self.episode, cfg)
        pose = dict(cfg["initial_pose"])
        if self.profile is not None and self.profile.direction == "vertical":
            pose["RElbowYaw"] = float(cfg["human"]["vertical_elbow_yaw"])
        self.sim.reset(pose, cfg["collaborative_stiffness"])
        self.human = Human(self.profile, cfg["human"], push_rng, reach_m=self.sim.lever(JOINT),
                           start_rad=self.sim.angle(JOINT))
        noise = float(noise_std if noise_std is not None else cfg["sensor"]["noise_std"])
        bits = int(cfg["sensor"]["bits"])
        self.sensors = {j: JointSensor(self.sim, j, bits, noise, random.Random(f"{j}-{seed}"))
                        for j in cfg["models"][self.model]["limits"]}
        region = _faulty_region(cfg, self.model)
        self.entry_at = region.positive.low if region.positive else math.inf
        self.started: Optional[float] = None  # wall clock when the scenario started
        self.peak = -math.inf
        self.entry_s: Optional[float] = None
        self.stiffened_s: Optional[float] = None
        self.said: list = []
        self.calls = 0
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.horizon = (self.profile.onset_s + self.profile.duration_s + self.human.release
                        + self.episode.settle_s if self.profile else self.episode.rest_s)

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
                    self._step()
                    steps += 1
            time.sleep(sim.dt / self.rate / 2)

    def _step(self) -> None:
        sim, profile = self.sim, self.profile
        force = None
        if profile is not None and sim.time >= profile.onset_s and sim.time < self.horizon:
            pos, vel = sim.marker_state()
            force = self.human.force(sim.time, sim.arc_tangent(pos, JOINT), vel, sim.dt)
        sim.step(force)
        angle = sim.angle(JOINT)
        self.peak = max(self.peak, angle)
        if self.entry_s is None and angle > self.entry_at:
            self.entry_s = sim.time

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self.sim.close()

    # ---- what the services call
    def touched(self) -> None:
        self.calls += 1
        if self.started is None:
            self.start()

    def angles(self, names, use_sensors: bool) -> list:
        with self.lock:
            self.touched()
            joints = [j for n in _names(names) for j in self.sim.joints_of(n)]
            if use_sensors:
                return [float(self.sensors[j].read()) for j in joints]
            return [float(self.sim.target[j]) for j in joints]

    def set_stiffness(self, names, stiffnesses) -> None:
        with self.lock:
            self.touched()
            names = _names(names)
            values = stiffnesses if isinstance(stiffnesses, (list, tuple)) else \
                [stiffnesses] * len(names)
            if len(values) != len(names):
                raise RuntimeError("setStiffnesses: give one stiffness, or one per name")
            per_joint = {}
            for n, v in zip(names, values):
                v = float(v)
                if not 0.0 <= v <= 1.0:
                    raise RuntimeError(f"setStiffnesses: a stiffness is from 0 to 1, not {v}")
                for j in self.sim.joints_of(n):
                    per_joint[j] = v
            self.sim.set_stiffness(per_joint)
            if per_joint.get(JOINT, 0.0) >= 0.9 and self.stiffened_s is None:
                self.stiffened_s = self.sim.time

    def stiffnesses(self, names) -> list:
        with self.lock:
            self.touched()
            return [float(self.sim.stiffness[j]) for n in _names(names)
                    for j in self.sim.joints_of(n)]

    def memory(self, key: str):
        with self.lock:
            self.touched()
            for template, sensed in ((KEY_SENSOR, True), (KEY_ACTUATOR, False)):
                head, tail = template.split("{}")
                if key.startswith(head) and key.endswith(tail):
                    joint = key[len(head):len(key) - len(tail)]
                    if joint in self.sim.joint_index:
                        return self.angles([joint], sensed)[0]
            raise RuntimeError(f"ALMemory.getData: no data for key {key!r}")

    def status(self) -> dict:
        with self.lock:
            sim = self.sim
            return {"scenario": self.episode.scenario, "seed": self.episode.seed,
                    "nao_model": self.model, "time_s": sim.time,
                    "started": self.started is not None,
                    "push_start_s": self.profile.onset_s if self.profile else None,
                    "person_let_go_s": self.human.released_at,
                    "peak_elbow_rad": self.peak if self.peak > -math.inf else sim.angle(JOINT),
                    "faulty_region_low_rad": self.entry_at,
                    "entered_faulty_region": self.entry_s is not None,
                    "faulty_region_entry_s": self.entry_s,
                    "stiffened_s": self.stiffened_s,
                    "said": [text for _, text in self.said],
                    "done": sim.time >= self.horizon or (
                        self.human.released_at is not None and sim.time > self.human.released_at
                        + self.human.release + self.episode.settle_s),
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


class ALTextToSpeech:
    def __init__(self, nao: VirtualNao, echo: bool = True):
        self._nao, self._echo = nao, echo

    def say(self, text):
        nao = self._nao
        with nao.lock:
            nao.touched()
            nao.said.append((nao.sim.time, str(text)))
        if self._echo:
            print(f"  virtual NAO says: {text}", flush=True)
        time.sleep(SPEECH_S_PER_CHAR * len(str(text)) / nao.rate)


class ASAFScenario:
    def __init__(self, nao: VirtualNao):
        self._nao = nao

    def status(self):
        return self._nao.status()

    def start(self):
        self._nao.start()
        return True


def serve(port: int = 9559, host: str = "127.0.0.1", scenario: str = "hand-push",
          seed: int = 0, rate: float = 1.0, start_now: bool = False, echo: bool = True,
          on_ready=None, stop: Optional[threading.Event] = None) -> dict:
    """Serve one virtual NAO until ``stop`` is set (or the process is interrupted).
    ``on_ready(url)`` is called once the services are listening. Returns the last status."""
    import qi

    from .naoqi import quiet
    quiet(qi)
    nao = VirtualNao(scenario, seed, rate)
    session = qi.Session()
    session.listenStandalone(f"tcp://{host}:{port}")
    for name, service in (("ALMotion", ALMotion(nao)), ("ALMemory", ALMemory(nao)),
                          ("ALTextToSpeech", ALTextToSpeech(nao, echo)),
                          ("ASAFScenario", ASAFScenario(nao))):
        session.registerService(name, service)
    url = next((e for e in session.endpoints() if e.startswith("tcp://")), session.endpoints()[0])
    nao.run()
    if start_now:
        nao.start()
    try:
        if on_ready is not None:
            on_ready(url)
        stop = stop or threading.Event()
        while not stop.wait(0.1):
            pass
    finally:
        status = nao.status()
        session.close()
        nao.close()
    return status
