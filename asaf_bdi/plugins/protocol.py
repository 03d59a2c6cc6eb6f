"""The robot protocol: what a robot plugin gives the framework, and what one seeded
episode of one of its scenarios does in the framework's episode loop (episode.py).

It is modelled on Gymnasium's ``Env`` (``reset(seed)``, ``step()``, ``close()``: a seeded
environment stepped by a driver that owns the loop) and on Jason's agent architecture
(the robot's perception and its actions are bound to the agent, not called by it). The
environment owns the world (a simulator, a person, the sensors); the loop owns the mind,
the sinks (database, console, JSON lines, report) and the facts every robot's run
reports. ``docs/plugins.md`` describes each part and how to write a plugin.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple, Optional, Protocol


class RobotError(Exception):
    """The robot cannot be reached, or refuses the run as it stands (e.g. its arm is
    already held stiff); the message says what to do. A plugin raises it (or a subclass)
    from ``connect`` or ``reset``; the command says it and exits, without a traceback."""


class Reading(NamedTuple):
    """One joint position reading, as the robot's sensor gave it: ``value`` None when the
    read failed (the link is down); ``moving`` what the motor's own measurement says of
    the joint's motion (None: the robot cannot tell)."""
    joint: str
    seq: int
    time: float
    value: Optional[float]
    moving: Optional[bool] = None
    mind: str = ""  # the mind that perceives it (Environment.minds); "": the first


class _Wait:
    """step(): nothing was sampled, and the mind must not settle its actions (the robot
    has not answered a read yet, so nothing it did can be known)."""

    def __repr__(self) -> str:
        return "WAIT"


WAIT = _Wait()


class Sweep(NamedTuple):
    """What a robot reports of one slow sweep of a joint towards one end of its range and
    past it (the plugin's optional ``sweep``, for ``asaf-bdi calibrate``): the commanded
    and the read angle at every sample, the encoder's quantum, and the range the robot
    declares for the joint."""
    joint: str
    end: str  # upper | lower
    commands: tuple
    angles: tuple
    quantum: float
    declared: tuple  # (lower, upper) rad

KINDS = ("dangerous", "benign", "rest")  # what a scenario is, for `asaf-bdi bench safety`


class Environment(ABC):
    """One episode of one scenario of a robot, made by its plugin's ``environment()``.

    The loop calls, in order: ``configure(config)`` (before the mind starts),
    ``reset()``, ``attach(agent)`` when a mind runs, then ``step()`` until it returns
    None, then ``detach()``, ``summary()`` and, when the environment is not needed
    again, ``close()``. Attributes the loop reads:

    - ``robot``, ``scenario``, ``seed``; ``source``: the run's source in the database;
    - ``joint``: the joint the scenario acts on, the one the summary's figures are of;
      ``joints``: every monitored joint, ``joint`` first;
    - ``period_s``: the sensing period; ``noise_std``: the sensor noise (rad);
    - ``stiffening``: action name -> the least level (its second argument) that holds the
      robot, for the run's "stiffened" moments;
    - ``angles``: (time, true angle, reading) of ``joint`` at every sample; ``path``:
      (time, true angle) at every step of the world.
    """

    robot: str = ""
    scenario: str = ""
    seed: int = 0
    joint: str = ""
    joints: tuple = ()
    period_s: float = 0.0
    noise_std: float = 0.0
    stiffening: dict = {}

    @abstractmethod
    def describe(self) -> dict:
        """What the episode runs on, for a run's header and summary: at least ``robot``
        (e.g. "NAO v3.2"); robot-specific keys may follow."""

    @abstractmethod
    def configure(self, config, mind=None) -> None:
        """Give the mind's configuration (asaf_bdi.asaf.config.MindConfig) the robot's
        faulty regions, sensor limits and noise before the mind starts; a ValueError for
        a monitored joint the mind cannot protect. ``mind``: the episode.Mind configured
        (its ``name`` says which of ``minds`` it is)."""

    @abstractmethod
    def reset(self) -> None:
        """Put the world in its starting state for the episode's seed."""

    @abstractmethod
    def attach(self, agent) -> None:
        """Bind the plugin's actions to this world for ``agent`` and push what the robot
        reports as the mind starts (e.g. the stiffness its motors hold)."""

    @abstractmethod
    def detach(self) -> None:
        """Unbind what ``attach`` bound: the world's actions refuse from now on."""

    @abstractmethod
    def step(self):
        """Advance the world one step. Returns the Readings sampled at this step, the
        scenario's joint first: a tuple (empty when none was due: the mind may settle its
        completed actions) or an iterator, which the loop takes one reading at a time,
        each perceived before the next is taken (a replay gives all its readings so, and
        stops after the one on which the mind said Stop Now); ``WAIT`` (none sampled, and
        the mind must not settle) or None (the episode is over; the world did not move).
        A reading is a Reading, or any object with a Reading's attributes."""

    @abstractmethod
    def progress(self) -> float:
        """The fraction of the episode done, 0 to 1."""

    @abstractmethod
    def summary(self) -> dict:
        """What the world did, measured: at least ``entered_faulty_region``,
        ``faulty_region_entry_s``, ``faulty_region_low_rad`` (the threshold whose crossing
        is an entry), ``faulty_region_side`` (positive: entering means rising past it,
        negative: falling past it), ``peak_elbow_rad`` (the scenario's joint's extreme
        towards the region: its highest angle, or its lowest on the negative side),
        ``push``, ``push_start_s``, ``person_let_go_s``, ``sim_time_s`` and
        ``readings`` (the sampling slots that passed); robot-specific keys may follow."""

    def minds(self, mind) -> list:
        """The minds of the episode (episode.Mind), made from the one asked for: that
        one alone, or a society (e.g. the NAO's empathy scenario: an Observer and a
        Mediator that talk), each with its own ``name`` for its readings' ``mind``.
        ``attach`` is called once for each of their agents."""
        return [mind]

    # set by the episode loop before reset(): whether the run will store its readings as
    # a trial (recording), so that an environment keeps every reading only then
    keep_readings: bool = False

    def recording(self) -> Optional[dict]:
        """A run without the mind, stored: the readings as a trial (the arguments of
        Database.store_recording), or None when this robot stores none."""
        return None

    def close(self) -> None:
        """Free the world (a simulator reused by later episodes may stay open)."""


class RobotPlugin(Protocol):
    """The object a robot package announces through the ``asaf_bdi.robots`` entry point
    (a description for plugin authors: the loader checks the four required attributes).

    Required: ``name``, ``manifest_path`` (its robot.yaml), ``declare(registry)`` and
    ``bind(registry)``. For ``asaf-bdi run``, ``bench safety``, ``sweep`` and the API's
    simulated episodes also ``environment(...)``, and the manifest's ``period_s``,
    ``scenarios`` and ``plans``. Optional: ``connect(url, ...)`` (the robot itself, over
    its middleware: ``asaf-bdi run --robot-url``), ``close()``, ``bench_names`` with
    ``bench(which, ...)`` (the robot's own benchmarks), ``write_report(outcome, out,
    db)`` (a report other than the framework's), ``sweep(joint, end, *, speed_rad_s,
    seed)`` (a ``Sweep``: the joint moved slowly past one end of its range, for
    ``asaf-bdi calibrate``). A robot package may also announce its
    own subcommands (entry point group ``asaf_bdi.commands``: an object with ``help`` and
    ``add(subparsers)``) and its own scenarios of ``asaf-bdi run`` (group
    ``asaf_bdi.run_scenarios``: an object with ``robot``, ``help``, ``add_options(group)``
    and ``run(args)``), each imported only when a command needs it (docs/plugins.md).
    """

    name: str
    manifest_path: object

    def declare(self, registry) -> None:
        """Put the manifest's percepts, sensors and actions in ``registry``."""

    def bind(self, registry) -> None:
        """Bind the declared actions' implementations in ``registry``."""

    def environment(self, scenario: str, seed: int, *, period_s: float,
                    **options) -> Environment:
        """A seeded environment for a named scenario; ``options`` are the robot's own
        (a ValueError names one it does not take, and any value it refuses)."""

    def connect(self, url: str, seed: int, *, period_s: float, **options) -> Environment:
        """Optional: the robot at ``url`` over its own middleware, as an environment
        whose ``step`` paces itself by the robot's clock."""
