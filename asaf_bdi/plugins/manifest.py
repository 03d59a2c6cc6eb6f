"""Robot manifests (``robot.yaml``): what a plugin declares, checked with located errors."""

from __future__ import annotations

import copy
from pathlib import Path

from ..core.registry import ARG_TYPES, Registry, SensorSpec


BODY = "body."  # actions any robot may provide under one name, e.g. body.set_stiffness


class ManifestError(Exception):
    """A manifest that cannot be used; the message starts with ``file:line:col``."""


_CACHE: dict = {}


def load_manifest(path: Path) -> dict:
    """The checked manifest (cached per file and modification time in the process, and
    across processes in the user cache: see _cached)."""
    path = Path(path)
    try:
        stamp = (str(path.resolve()), path.stat().st_mtime_ns)
    except OSError:
        stamp = None
    if stamp in _CACHE:
        return copy.deepcopy(_CACHE[stamp])
    data = _cached(path) if stamp is not None else None
    if data is None:
        data = _load_manifest(path)
        if stamp is not None:
            _keep(path, data)
    if stamp is not None:
        _CACHE[stamp] = copy.deepcopy(data)
    return data


def _cache_file(path: Path) -> tuple:
    """(the cache file of a manifest, the key it must hold): one file a manifest's path;
    the key is the hash of its text and of this module's source, so an edited manifest,
    or a new version of the checks, is read and checked again."""
    import hashlib
    from ..resources import cache_dir
    text = path.read_bytes()
    checks = Path(__file__).read_bytes()
    key = hashlib.sha256(hashlib.sha256(checks).digest() + text).hexdigest()
    name = hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:20]
    return cache_dir() / f"manifest-{name}.json", key


def _cached(path: Path):
    """The checked manifest the user cache holds for this text, or None: a command's start
    then needs no YAML reader (its import is a good part of what `check` costs)."""
    from ..resources import read_cached
    try:
        file, key = _cache_file(path)
    except OSError:
        return None
    return read_cached(file, key, "data")


def _keep(path: Path, data: dict) -> None:
    """Keep a checked manifest in the user cache, when JSON gives it back as it is."""
    import json
    from ..resources import keep_cached
    try:
        if json.loads(json.dumps(data)) != data:
            return
        file, key = _cache_file(path)
    except (OSError, TypeError, ValueError):
        return
    keep_cached(file, key, "data", data)


def _load_manifest(path: Path) -> dict:
    from ..located_yaml import LocatedYaml  # only when the user cache cannot answer
    doc = LocatedYaml(path, ManifestError, "manifest")
    data = doc.mapping(("robot", "doc", "percepts", "sensors", "actions", "joints",
                        "period_s", "scenarios", "plans", "config"),
                       "a manifest is a mapping with robot, percepts, sensors and actions")
    fail = doc.fail
    if not isinstance(data.get("robot"), str):
        fail("robot: the plugin's name is required", "robot")
    _check_episodes(data, fail)
    for section in ("percepts", "sensors", "actions"):
        value = data.setdefault(section, [])
        if value is None:
            data[section] = []
        elif not isinstance(value, list):
            fail(f"{section} must be a list", section)
    for i, p in enumerate(data["percepts"]):
        if not isinstance(p, dict) or not isinstance(p.get("name"), str):
            fail("a percept needs a name", "percepts", i)
        params = p.get("params", [])
        if not isinstance(params, list) or not all(isinstance(x, str) for x in params):
            fail("params must be a list of names", "percepts", i, "params")
        key = p.get("key", 0)
        if not isinstance(key, int) or isinstance(key, bool) or \
                not 0 <= key <= len(p.get("params", [])):
            fail("key must be a whole number from 0 to the number of params", "percepts", i, "key")
        values = p.get("values", {})
        if not isinstance(values, dict) or not set(values) <= set(params) or \
                not all(_atoms(v) for v in values.values()):
            fail("values maps a param's name to the atoms it can be, a list of lower-case "
                 "names", "percepts", i, "values")
    names = {p["name"] for p in data["percepts"]}
    for i, s in enumerate(data["sensors"]):
        if not isinstance(s, dict) or not isinstance(s.get("name"), str):
            fail("a sensor needs a name", "sensors", i)
        if not isinstance(s.get("percepts", []), list):
            fail("a sensor's percepts must be a list of percept names", "sensors", i, "percepts")
        for j, pname in enumerate(s.get("percepts", [])):
            if not isinstance(pname, str) or pname not in names:
                fail(f"sensor {s['name']} pushes {pname!r}, which no percept declares",
                     "sensors", i, "percepts", j)
    for i, a in enumerate(data["actions"]):
        if not isinstance(a, dict) or not isinstance(a.get("name"), str):
            fail("an action needs a name", "actions", i)
        if not a["name"].startswith((data["robot"] + ".", BODY)):
            fail(f"action {a['name']!r} must be named {data['robot']}.<action> or "
                 f"{BODY}<action> (the body interface every robot may provide)",
                 "actions", i, "name")
        if not isinstance(a.get("params", []) or [], list):
            fail("an action's params must be a list of {name: ..., type: ...}", "actions", i,
                 "params")
        for j, prm in enumerate(a.get("params", []) or []):
            if not isinstance(prm, dict) or prm.get("type") not in ARG_TYPES or "name" not in prm \
                    or not set(prm) <= {"name", "type", "range", "values", "known", "doc"}:
                fail(f"an action parameter is {{name: ..., type: {'|'.join(ARG_TYPES)}}}, "
                     f"optionally with range: [least, greatest] (a number's), values or "
                     f"known: [atoms] (an atom's) and doc", "actions", i, "params", j)
            for sets in ("values", "known"):
                if sets in prm and (prm["type"] != "atom" or not _atoms(prm[sets])
                                    or ("values" in prm and "known" in prm)):
                    fail(f"parameter {prm['name']}: {sets} is a list of the atoms an atom "
                         f"parameter takes (values: only those; known: those with a "
                         f"meaning), one of the two", "actions", i, "params", j, sets)
            if "range" in prm and (prm["type"] != "number" or not _pair(prm["range"])):
                fail(f"parameter {prm['name']}: range is [least, greatest], two numbers, "
                     f"least first, of a number parameter", "actions", i, "params", j, "range")
        if not isinstance(a.get("doc", ""), str) or not a.get("doc"):
            fail(f"action {a['name']} needs a one-line doc", "actions", i)
    _check_joints(data, fail)
    return data


def _atoms(v) -> bool:
    """A non-empty list of atom names."""
    return isinstance(v, list) and bool(v) and all(
        isinstance(a, str) and a[:1].islower() and a.replace("_", "a").isalnum() for a in v)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and v == v \
        and abs(v) != float("inf")


def _pair(v) -> bool:
    return isinstance(v, list) and len(v) == 2 and all(map(_number, v)) and v[0] <= v[1]


SIDES = ("positive", "negative", "both")


def _check_joints(data: dict, fail) -> None:
    """``joints``: the robot's joints, each with its ``range`` ([least, greatest] angle,
    rad), optionally its ``velocity`` (the motor's limit, rad/s) and its
    ``faulty_region`` ({side, low, medium, high}: the thresholds' distances from 0 rad,
    low <= medium <= high, docs/rules.md)."""
    joints = data.get("joints")
    if joints is None:
        return
    if not isinstance(joints, dict) or not joints:
        fail("joints: a mapping of joint names to {range, velocity, faulty_region}", "joints")
    for name, spec in joints.items():
        if not isinstance(spec, dict) or not set(spec) <= {"range", "velocity",
                                                           "faulty_region", "doc"}:
            fail(f"joint {name}: {{range: [least, greatest], velocity: RAD_S, "
                 f"faulty_region: {{side, low, medium, high}}}}", "joints", name)
        if not _pair(spec.get("range")) or spec["range"][0] == spec["range"][1]:
            fail(f"joint {name}: range is [least, greatest] in radians, least first",
                 "joints", name, "range")
        if "velocity" in spec and not (_number(spec["velocity"]) and spec["velocity"] > 0):
            fail(f"joint {name}: velocity is the motor's limit in rad/s, above 0",
                 "joints", name, "velocity")
        region = spec.get("faulty_region")
        if region is None:
            continue
        if not isinstance(region, dict) or set(region) != {"side", "low", "medium", "high"}:
            fail(f"joint {name}: faulty_region is {{side, low, medium, high}}",
                 "joints", name, "faulty_region")
        if region["side"] not in SIDES:
            fail(f"joint {name}: a faulty region's side is one of {', '.join(SIDES)}",
                 "joints", name, "faulty_region", "side")
        th = [region[k] for k in ("low", "medium", "high")]
        if not all(map(_number, th)) or not 0 <= th[0] <= th[1] <= th[2]:
            fail(f"joint {name}: a faulty region's low, medium and high are distances from "
                 f"0 rad, 0 <= low <= medium <= high", "joints", name, "faulty_region")


SCENARIO_KINDS = ("dangerous", "benign", "rest")  # protocol.KINDS
PLAN_MODELS = ("spd", "pain_matrix")


def _check_episodes(data: dict, fail) -> None:
    """What a robot with simulated episodes declares: its sensing period, its scenarios
    (name: kind) and its plans (profile: {spd: FILE, pain_matrix: FILE}, each relative to
    the manifest or asaf:NAME for a shipped one)."""
    if "period_s" in data:
        v = data["period_s"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= 10:
            fail("period_s: the sensing period, in seconds, more than 0 and at most 10",
                 "period_s")
    scenarios = data.get("scenarios")
    if scenarios is not None:
        if not isinstance(scenarios, dict) or not scenarios:
            fail("scenarios: a mapping of scenario names to their kind", "scenarios")
        for name, kind in scenarios.items():
            if kind not in SCENARIO_KINDS:
                fail(f"scenario {name}: its kind is one of {', '.join(SCENARIO_KINDS)}, "
                     f"not {kind!r}", "scenarios", name)
    plans = data.get("plans")
    if plans is not None:
        if not isinstance(plans, dict) or not plans:
            fail("plans: a mapping of profiles to {spd: FILE, pain_matrix: FILE}", "plans")
        for profile, files in plans.items():
            if not isinstance(files, dict) or set(files) != set(PLAN_MODELS) or \
                    not all(isinstance(f, str) and f for f in files.values()):
                fail(f"plans: profile {profile}: a plan file for each of "
                     f"{', '.join(PLAN_MODELS)}", "plans", profile)
    if (scenarios is None) != (plans is None) or (scenarios is not None and "period_s" not in data):
        fail("a robot with simulated episodes declares period_s, scenarios and plans "
             "together", *[k for k in ("scenarios", "plans", "period_s") if k in data][:1])


def declare(registry: Registry, manifest: dict) -> None:
    """Put a manifest's declarations into a registry."""
    robot = manifest["robot"]
    for p in manifest["percepts"]:
        registry.declare_percept(p["name"], tuple(p.get("params", [])), p.get("doc", ""), robot,
                                 key=p.get("key", 0), values=p.get("values") or None)
    for s in manifest["sensors"]:
        registry.sensors[f"{robot}.{s['name']}"] = SensorSpec(
            s["name"], robot, s.get("doc", ""), tuple(s.get("percepts", [])))
    for joint in manifest.get("joints") or {}:
        registry.joints.setdefault(joint, robot)
    for a in manifest["actions"]:
        params = a.get("params", []) or []
        registry.declare_action(a["name"], [(prm["name"], prm["type"]) for prm in params],
                                a["doc"], robot,
                                [tuple(prm["range"]) if "range" in prm else None
                                 for prm in params],
                                values={prm["name"]: prm["values"] for prm in params
                                        if "values" in prm} or None,
                                known={prm["name"]: prm["known"] for prm in params
                                       if "known" in prm} or None)


def joints(manifest: dict) -> dict:
    """Joint name -> {range: (least, greatest), velocity, faulty_region} as the manifest
    declares them ({} when it declares none)."""
    return {name: dict(spec) for name, spec in (manifest.get("joints") or {}).items()}


def faulty_region(manifest: dict, joint: str):
    """The faulty region the manifest declares for ``joint`` (asaf.regions.FaultyRegion),
    or None."""
    from ..asaf.regions import FaultyRegion, Thresholds
    spec = (manifest.get("joints") or {}).get(joint) or {}
    r = spec.get("faulty_region")
    if r is None:
        return None
    th = Thresholds(float(r["low"]), float(r["medium"]), float(r["high"]))
    return FaultyRegion(joint, th if r["side"] in ("positive", "both") else None,
                        th if r["side"] in ("negative", "both") else None)
