"""The ASAF's pre-defined values, read from a checked program's declarations (``param``,
``pain``, ``faulty_region``, ``awareness_region``) and the joint table (data/joints.yaml).
No threshold or constant lives in code."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import yaml

from ..core.values import Atom
from ..resources import shipped
from .consciousness import AwarenessRegion, ConsciousnessDirection
from .pain_matrix import Booster
from .reflex import ReachBounds
from .regions import FaultyRegion, PainDictionary, PainKind, Thresholds
from .special import SensorLimits

MODELS = ("spd", "pain_matrix")


class ConfigError(Exception):
    """A program that lacks what the ASAF needs; the message says what to declare."""


@dataclass
class AsafConfig:
    model: str
    c: int
    horizon: int
    prediction_period_s: float
    eps: float
    smp_persistent: int
    booster: Booster
    extero: tuple
    regions: dict  # joint -> FaultyRegion
    pains: PainDictionary
    awareness: ConsciousnessDirection
    limits: dict = field(default_factory=dict)  # joint -> SensorLimits
    reach: Optional[ReachBounds] = None  # the reflex's bounds (plans/reflex.plan), if declared
    # the Pain Matrix Booster's counter-feedback: a reading further than this from the
    # mind's own first prediction of it is false information (0: off, as in the thesis)
    booster_false_rad: float = 0.0
    # readings in a row whose predictions must have warned before the Pain Matrix acts on
    # current data (1: the thesis's, the previous reading; 0: act on the first detection)
    pm_confirm: int = 1
    # whether a Pain Matrix prediction in danger "low" warns Future Pain (False: only
    # danger "medium" does, as in the thesis, Table 6.64)
    pm_warn_low: bool = False
    # the code of the SPD's Inflammatory Pain on a current reading in the region: 2.2
    # (real hardware damage), or 2.1 at Slight as the thesis's SPD experiments (Table 5.3)
    spd_current_pain: str = "2.2"
    # the direction prediction takes when the first readings show none: +1 (the thesis's),
    # or towards a joint's faulty region when it has one only below 0 rad
    at_rest_towards_region: bool = False
    # which of the two exteroceptive terms of Eq. 3.2-3.3 the program asks to be computed
    # from the camera's evidence (`param booster_exteroceptive = camera;`): an environment
    # with a camera sets them in ``extero`` from its calibration (robots/nao/empathy.py)
    extero_camera: tuple = (False, False)
    # how many times the step before it a reading's step must be for the change to count
    # as instant (the percept change/2; Sec. 4.1.3's AND-OR override)
    instant_factor: float = 2.0

    def region(self, joint: str) -> FaultyRegion:
        try:
            return self.regions[joint]
        except KeyError:
            known = ", ".join(sorted(self.regions)) or "none"
            raise ConfigError(f"no faulty_region is declared for joint {joint!r} "
                              f"(declared: {known})") from None


def preflight(program, monitored, known) -> None:
    """What every command that runs a mind plan (run, replay, test, bench, the API)
    refuses before the first reading: a faulty_region of the user's own plans naming a
    joint that neither an installed robot nor the run has (``known``: those joints), said
    at the declaration with the closest joint. Shipped plans declare regions for every
    robot they serve, and are not held to it. A ConfigError."""
    from ..core.compile import _near, _shipped_plan
    from ..lang import ast as A
    known = set(known) | set(monitored)
    for it in program.items:
        if isinstance(it, A.FaultyRegion) and it.joint not in known \
                and not _shipped_plan(it.pos):
            near = _near(it.joint, known)
            raise ConfigError(
                f"{it.pos}: faulty_region {it.joint!r} names no joint of an installed robot "
                f"or of this run; " + (f"did you mean {near!r}?" if near else
                                        f"this run monitors {', '.join(monitored)}"))


def _param(params: dict, name: str, kind, default=None):
    value = params.get(name, default)
    if value is None:
        raise ConfigError(f"the program needs `param {name} = ...;`")
    if kind is int and (not isinstance(value, int) or isinstance(value, bool)):
        raise ConfigError(f"param {name} must be a whole number, not {value!r}")
    if kind is float and not isinstance(value, (int, float)):
        raise ConfigError(f"param {name} must be a number, not {value!r}")
    return kind(value)


REACH_PARAMS = ("reflex_acceleration", "reflex_speed", "actuation_latency_s", "reflex_margin",
                "reflex_velocity_window_s", "impossible_margin", "stuck_margin")


def reach_bounds(params: dict) -> Optional[ReachBounds]:
    """The reflex's bounds when the program declares them (all or none)."""
    given = [n for n in REACH_PARAMS if n in params]
    if not given:
        return None
    missing = [n for n in REACH_PARAMS if n not in params]
    if missing:
        raise ConfigError(f"the reflex needs every one of its params; declare "
                          f"{', '.join(f'`param {n} = ...;`' for n in missing)} "
                          f"(or include asaf:reflex.plan)")
    values = [_param(params, n, float) for n in REACH_PARAMS]
    for name, v in zip(REACH_PARAMS, values):
        if v < 0 and name != "reflex_margin":
            raise ConfigError(f"param {name} must not be negative, not {v:g}")
    return ReachBounds(*values)


def parse_booster(value) -> Booster:
    """The Pain Matrix Booster from ``param booster`` or a command line: a number (a
    constant), ``predicted_advance`` or ``attended``."""
    name = value.name if isinstance(value, Atom) else value
    if isinstance(name, str):
        if name in ("predicted_advance", "attended"):
            return Booster(name)
        try:
            return Booster("constant", float(name))
        except ValueError:
            pass
    elif isinstance(name, (int, float)) and not isinstance(name, bool):
        return Booster("constant", float(name))
    raise ConfigError(f"the booster must be a number, predicted_advance or attended, not "
                      f"{name!r}")


def booster_for(model: str, value) -> Optional[Booster]:
    """A Booster asked for on a command line (None: the plan's), for a run of ``model``."""
    if value is None:
        return None
    if model != "pain_matrix":
        raise ConfigError("a Booster belongs to the Pain Matrix model; add --model pain-matrix")
    return parse_booster(value)


def apply_booster(config: AsafConfig, value) -> AsafConfig:
    """Replace the plan's Booster with ``value`` when one is given."""
    booster = booster_for(config.model, value)
    if booster is not None:
        config.booster = booster
    return config


def _shipped_yaml(name: str) -> dict:
    return yaml.safe_load(shipped("data", name).read_text()) or {}


def thesis_initial_cdvs() -> dict:
    """Trial id -> the CDV the thesis's run started from (data/trials.yaml, docs/rules.md §9)."""
    return dict(_shipped_yaml("trials.yaml").get("initial_cdv") or {})


def thesis_boosters() -> dict:
    """Trial id -> the Booster the thesis's tables print for that Pain Matrix trial
    (data/trials.yaml)."""
    return {trial: float(value)
            for trial, value in (_shipped_yaml("trials.yaml").get("booster") or {}).items()}


def thesis_figures() -> dict:
    """What the thesis printed of its trials, shown beside our measures
    (data/thesis_figures.yaml)."""
    return _shipped_yaml("thesis_figures.yaml")


def load_limits(path: Optional[Path] = None) -> dict:
    """Joint -> SensorLimits, from ``path`` or the shipped data/joints.yaml (read once
    per process: every episode of a sweep asks for it)."""
    if path is None:
        return dict(_shipped_limits())
    return _limits(yaml.safe_load(Path(path).read_text()))


@functools.lru_cache(maxsize=1)
def _shipped_limits() -> dict:
    return _limits(yaml.safe_load(shipped("data", "joints.yaml").read_text()))


def _limits(data: dict) -> dict:
    tol = float(data.get("tolerance", 0.1))
    out = {}
    for joint, spec in (data.get("joints") or {}).items():
        lo, hi = spec.get("range", (None, None))
        out[joint] = SensorLimits(lo, hi, tol, spec.get("max_speed"))
    return out


def from_program(program, model: Optional[str] = None, limits: Optional[dict] = None) -> AsafConfig:
    """``program`` is a CompiledProgram (``Agent.program``). A ConfigError names the
    program's file."""
    try:
        return _from_program(program, model, limits)
    except ConfigError as err:
        root = getattr(program, "root", "")
        if root and not str(err).startswith(root):
            raise ConfigError(f"{root}: {err}") from None
        raise


def _from_program(program, model: Optional[str], limits: Optional[dict]) -> AsafConfig:
    params = program.params
    declared = params.get("model")
    declared = declared.name if isinstance(declared, Atom) else declared
    model = model or declared or "spd"
    if model not in MODELS:
        raise ConfigError(f"unknown model {model!r}; use spd or pain_matrix")
    if declared is not None and declared != model:
        raise ConfigError(f"the plan declares `param model = {declared};` but the run asks for "
                          f"{model}; use the plan of that model or include it")
    sides: dict = {}
    for joint, side, low, medium, high in program.faulty_regions:
        th = Thresholds(abs(low), abs(medium), abs(high))
        for s in (("positive", "negative") if side == "both" else (side,)):
            sides.setdefault(joint, {})[s] = th
    regions = {j: FaultyRegion(j, s.get("positive"), s.get("negative")) for j, s in sides.items()}
    if not program.pains:
        raise ConfigError("the program declares no pain dictionary (`pain ...;`, Table 3.1); "
                          'include "asaf:asaf.plan"; (or a model\'s plan, such as '
                          '"asaf:spd.plan")')
    pains = PainDictionary(PainKind(code, cls, tuple(levels), meaning)
                           for code, cls, levels, meaning in program.pains)
    for needed in ("1.0", "2.2", "3.1", "3.2"):
        if needed not in pains:
            raise ConfigError(f"the pain dictionary lacks code {needed} (Table 3.1)")
    awareness = ConsciousnessDirection(tuple(AwarenessRegion(*a) for a in program.awareness))
    return AsafConfig(
        model=model,
        c=_param(params, "pattern_constant", int),
        horizon=_param(params, "prediction_horizon", int),
        prediction_period_s=_param(params, "prediction_period_s", float, 0.52),
        eps=_param(params, "similarity_epsilon", float, 0),
        smp_persistent=_param(params, "smp_persistent", int, 3),
        booster=parse_booster(params.get("booster", 0)) if model == "pain_matrix" else Booster(),
        extero=tuple(0.0 if _is_camera(params, name) else _param(params, name, float, 0)
                     for name in EXTERO_PARAMS),
        extero_camera=tuple(_is_camera(params, name) for name in EXTERO_PARAMS),
        instant_factor=_param(params, "instant_factor", float, 2.0),
        regions=regions, pains=pains, awareness=awareness,
        limits=load_limits() if limits is None else limits,
        reach=reach_bounds(params),
        booster_false_rad=_param(params, "booster_false_rad", float, 0),
        pm_confirm=_param(params, "pm_confirm", int, 1),
        # the least danger zone of a Pain Matrix prediction that warns: medium (the
        # thesis's) or low
        pm_warn_low=_either("pm_warn_from", params.get("pm_warn_from"), "medium", "low"),
        spd_current_pain=_current_pain(params.get("spd_current_pain"), pains),
        at_rest_towards_region=_either("prediction_at_rest", params.get("prediction_at_rest"),
                                       "up", "towards_region"))


EXTERO_PARAMS = ("booster_exteroceptive", "signal_exteroceptive")


def _is_camera(params: dict, name: str) -> bool:
    value = params.get(name)
    return (value.name if isinstance(value, Atom) else value) == "camera"


def _current_pain(value, pains) -> str:
    """``param spd_current_pain``: an Inflammatory Pain code of the program's dictionary
    (default 2.2)."""
    code = "2.2" if value is None else str(value)
    kind = pains.kinds.get(code)
    if kind is None or kind.pain_class != "IP":
        raise ConfigError(f"param spd_current_pain must be an Inflammatory Pain code of the "
                          f"pain dictionary, not {value!r}")
    return code


def _either(name: str, value, off: str, on: str) -> bool:
    """A param that names one of two atoms: False for ``off`` (and when it is not
    declared), True for ``on``."""
    chosen = value.name if isinstance(value, Atom) else value
    if chosen in (None, off):
        return False
    if chosen == on:
        return True
    raise ConfigError(f"param {name} must be {off} or {on}, not {chosen!r}")
