"""Sweeps: a grid of episode parameters times a range of seeds, run on a Runner, one row
per episode in the database, resumable (``asaf-bdi sweep CONFIG.yaml``, docs/scaling.md).

A configuration names the sweep, the robot (default nao), the scenarios, the seeds and
the grid::

    name: reflex-margins
    robot: nao          # the robot plugin whose scenarios run
    seed: 0             # each grid point runs seeds seed .. seed + episodes - 1
    episodes: 20
    scenarios: [hand-push, benign-push]
    grid:
      model: [spd]
      reflex_margin: [0.0, 0.05]
      push_speed_m_s: [0.1, 0.3]

Every combination of the grid's values is a point; every point runs every scenario for
every seed. The sweep is identified by its configuration: run the same file again and it
runs only the episodes the database does not hold yet.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from .located_yaml import LocatedYaml

SCENARIOS = ("hand-push", "benign-push", "rest")  # the scenarios of the shipped robots


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# the sensing periods an episode takes (a robot may refuse more)
MIN_PERIOD_S, MAX_PERIOD_S = 0.001, 10.0
MAX_SEED = 2 ** 63 - 1  # a seed is stored with its episode (SQLite INTEGER)


# grid parameter -> (what its values must be, a check)
PARAMETERS = {
    "model": ("spd or pain_matrix", lambda v: v in ("spd", "pain_matrix")),
    "profile": ("protective or thesis", lambda v: v in ("protective", "thesis")),
    "predictor": ("asaf, velocity or kalman", lambda v: v in ("asaf", "velocity", "kalman")),
    "mind": ("true or false", lambda v: isinstance(v, bool)),
    "period_s": (f"a number of seconds from {MIN_PERIOD_S:g} to {MAX_PERIOD_S:g}",
                 lambda v: _number(v) and MIN_PERIOD_S <= v <= MAX_PERIOD_S),
    "noise_std": ("a number >= 0", lambda v: _number(v) and v >= 0),
    "push_speed_m_s": ("a number > 0", lambda v: _number(v) and v > 0),
    "reflex_margin": ("a number", _number),
    "nao_model": ("v3.2 or v3.3", lambda v: v in ("v3.2", "v3.3")),
    "booster": ("a number, predicted_advance or attended",
                lambda v: v in ("predicted_advance", "attended") or _number(v)),
    "fault": ("nan, stuck, spike, blip, dropout or noise",
              lambda v: v in ("nan", "stuck", "spike", "blip", "dropout", "noise")),
    "settle_s": ("a number >= 0", lambda v: _number(v) and v >= 0),
}
KEYS = ("name", "robot", "seed", "episodes", "scenarios", "grid")
CHUNK = 64  # episodes per round trip to the runner and per transaction


class SweepError(Exception):
    """A configuration that cannot be swept; the message starts with ``file:line:col``."""


@dataclass
class Sweep:
    name: str
    seed: int
    episodes: int
    scenarios: tuple
    grid: dict  # parameter -> list of values, in the file's order
    source: str = ""
    robot: str = "nao"

    @property
    def size(self) -> int:
        """How many grid points there are, without making them."""
        n = 1
        for values in self.grid.values():
            n *= len(values)
        return n

    def point(self, i: int) -> dict:
        """Grid point ``i`` ({parameter: value}), in itertools.product's order."""
        out, keys = {}, list(self.grid)
        for key in reversed(keys):
            values = self.grid[key]
            i, j = divmod(i, len(values))
            out[key] = values[j]
        return {k: out[k] for k in keys}

    @property
    def points(self):
        """Every grid point, made one at a time."""
        return (self.point(i) for i in range(self.size))

    @property
    def episode_count(self) -> int:
        return self.size * len(self.scenarios) * self.episodes

    @property
    def digest(self) -> str:
        fields = {"name": self.name, "seed": self.seed, "episodes": self.episodes,
                  "scenarios": list(self.scenarios), "grid": self.grid}
        if self.robot != "nao":  # a NAO sweep keeps the identity it had before robots
            fields["robot"] = self.robot
        canon = json.dumps(fields, sort_keys=True)
        return hashlib.sha256(canon.encode()).hexdigest()[:16]

    def jobs(self):
        """(point index, scenario, seed, the episode's spec) of every episode, one at a
        time: a sweep of any size is streamed, never built up front."""
        for i in range(self.size):
            point = self.point(i)
            for scenario in self.scenarios:
                for seed in range(self.seed, self.seed + self.episodes):
                    yield i, scenario, seed, dict(point, robot=self.robot, scenario=scenario,
                                                  seed=seed)


def load(path: Path) -> Sweep:
    doc = LocatedYaml(path, SweepError, "sweep configuration")
    data = doc.mapping(KEYS, "a sweep configuration is a mapping with name, seed, episodes, "
                             "scenarios, grid")
    fail = doc.fail
    name = data.get("name")
    if not isinstance(name, str) or not name:
        fail("name: the sweep's name is required", "name")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        fail("seed must be a whole number >= 0", "seed")
    episodes = data.get("episodes", 10)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        fail("episodes must be a whole number >= 1", "episodes")
    if seed + episodes - 1 > MAX_SEED:
        fail(f"the seeds run from seed to seed + episodes - 1, which must be at most "
             f"{MAX_SEED} (2^63 - 1)", "seed" if "seed" in data else "episodes")
    robot = data.get("robot", "nao")
    if not isinstance(robot, str) or not robot:
        fail("robot: the name of a robot plugin, e.g. nao or panda", "robot")
    known = _scenarios_of(robot, lambda msg: fail(msg, "robot"))
    scenarios = data.get("scenarios", ["hand-push"])
    if not isinstance(scenarios, list) or not scenarios:
        fail(f"scenarios must be a list of {', '.join(known)}", "scenarios")
    for i, s in enumerate(scenarios):
        if s not in known:
            fail(f"unknown scenario {s!r} for the {robot} robot; choose {', '.join(known)}",
                 "scenarios", i)
    grid = data.get("grid") or {}
    if not isinstance(grid, dict):
        fail("grid must map parameters to lists of values", "grid")
    for key, values in grid.items():
        if key not in PARAMETERS:
            fail(f"unknown parameter {key!r}; a grid may vary {', '.join(PARAMETERS)}",
                 "grid", key, at_key=True)
        if not isinstance(values, list) or not values:
            fail(f"{key} takes a list of values", "grid", key)
        want, ok = PARAMETERS[key]
        for i, v in enumerate(values):
            if not ok(v):
                fail(f"{key} must be {want}, not {v!r}", "grid", key, i)
    if "booster" in grid and grid.get("model", ["spd"]) != ["pain_matrix"]:
        fail("booster belongs to the Pain Matrix model: give the grid model: [pain_matrix] "
             "(the default model is spd)", "grid", "booster", at_key=True)
    return Sweep(name, seed, episodes, tuple(scenarios), {k: list(v) for k, v in grid.items()},
                 str(path), robot)


def _scenarios_of(robot: str, fail) -> tuple:
    """The scenarios the robot's manifest declares (the plugin is loaded, by name)."""
    from .plugins.discovery import PluginError, load
    from .plugins.manifest import ManifestError, load_manifest
    try:
        manifest = load_manifest(Path(load(robot).manifest_path))
    except (PluginError, ManifestError) as err:
        fail(str(err))
    if not manifest.get("scenarios"):
        fail(f"the {robot} robot has no simulated scenarios")
    return tuple(manifest["scenarios"])


def run(sweep: Sweep, db, job: Callable, runner, progress: Optional[Callable] = None) -> dict:
    """Run the episodes of ``sweep`` the database does not hold yet, ``CHUNK`` at a time
    (each chunk stored in one transaction as it comes back), and return what was done:
    ``sweep_id``, ``episodes`` (all), ``already`` (stored before), ``ran``, ``seconds``."""
    sweep_id = db.sweep_id(sweep.name, sweep.digest, json.dumps(
        {"seed": sweep.seed, "episodes": sweep.episodes, "scenarios": list(sweep.scenarios),
         "grid": sweep.grid}))
    done = db.sweep_done(sweep_id)
    total = sweep.episode_count
    todo = (j for j in sweep.jobs() if (j[0], j[1], j[2]) not in done)
    start = time.perf_counter()
    ran = 0
    while True:
        chunk = list(itertools.islice(todo, CHUNK))
        if not chunk:
            break
        results = runner.map(job, [spec for *_, spec in chunk])
        db.store_sweep_episodes(sweep_id, [
            (point, scenario, seed, json.dumps(sweep.point(point)), json.dumps(summary))
            for (point, scenario, seed, _), summary in zip(chunk, results)])
        ran += len(chunk)
        if progress is not None:
            progress(ran + len(done), total)
    return {"sweep_id": sweep_id, "episodes": total, "already": total - ran,
            "ran": ran, "seconds": time.perf_counter() - start}


def summarise(sweep: Sweep, db, sweep_id: int) -> list[dict]:
    """One row per grid point: what its episodes did, per scenario."""
    by_point: dict = {}
    for point, scenario, summary in db.sweep_summaries(sweep_id):
        by_point.setdefault(point, {}).setdefault(scenario, []).append(summary)
    rows = []
    for i, params in enumerate(sweep.points):
        runs = by_point.get(i, {})
        push, benign, rest = (runs.get(k, []) for k in SCENARIOS)
        firsts = [min(t for t in (s["first_warning_s"], s["stop_s"]) if t is not None)
                  for s in push if s["first_warning_s"] is not None or s["stop_s"] is not None]
        margins = [s["faulty_region_low_rad"] - s["peak_elbow_rad"] for s in push]
        rows.append({
            "point": i, **params,
            "pushes": len(push), "entered": sum(s["entered_faulty_region"] for s in push),
            "stopped": sum(s["stop_s"] is not None for s in push),
            "first_alarm_median_s": statistics.median(firsts) if firsts else None,
            "margin_min_rad": min(margins) if margins else None,
            "benign": len(benign), "nuisance_stops": sum(s["stop_s"] is not None for s in benign),
            "rests": len(rest), "false_alarms": sum(
                s["first_warning_s"] is not None or s["stop_s"] is not None for s in rest),
            "unhandled_failures": sum(s["unhandled_failures"] for s in push + benign + rest)})
    return rows


def table(sweep: Sweep, rows: list) -> str:
    params = list(sweep.grid)
    head = params + ["entered", "Stop Now", "first alarm (median)", "margin (min)",
                     "nuisance stops", "false alarms", "unhandled"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def frac(n, of):
        return f"{n}/{of}" if of else "-"
    for r in rows:
        cells = [str(r[p]) for p in params] + [
            frac(r["entered"], r["pushes"]), frac(r["stopped"], r["pushes"]),
            "-" if r["first_alarm_median_s"] is None else f"{r['first_alarm_median_s']:.2f} s",
            "-" if r["margin_min_rad"] is None else f"{r['margin_min_rad']:+.4f} rad",
            frac(r["nuisance_stops"], r["benign"]), frac(r["false_alarms"], r["rests"]),
            str(r["unhandled_failures"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(sweep: Sweep, rows: list, path: Path) -> Path:
    """Entries (of dangerous pushes) and nuisance stops (of benign ones) per grid point."""
    from .plot import figure
    labels = [", ".join(f"{k}={r[k]}" for k in sweep.grid) or "all" for r in rows]
    entered = [r["entered"] / r["pushes"] if r["pushes"] else 0 for r in rows]
    nuisance = [r["nuisance_stops"] / r["benign"] if r["benign"] else 0 for r in rows]
    with figure(path, figsize=(max(6, 0.6 * len(rows) + 2), 4)) as (fig, ax):
        xs = range(len(rows))
        ax.bar([x - 0.2 for x in xs], entered, width=0.4, label="entered (dangerous pushes)")
        ax.bar([x + 0.2 for x in xs], nuisance, width=0.4, label="Stop Now (benign pushes)")
        ax.set_xticks(list(xs))
        ax.set_xticklabels(labels, rotation=45, ha="right", fontsize=7)
        ax.set_ylabel("share of episodes")
        ax.set_ylim(0, 1)
        ax.legend(fontsize=8)
        fig.suptitle(f"sweep {sweep.name}: {sweep.episodes} seeds per point")
    return path
