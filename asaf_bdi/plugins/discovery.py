"""Finding robot plugins and building the registry a program is checked and run against.

A robot plugin is any object exposing ``name``, ``manifest_path`` (its robot.yaml),
``declare(registry)`` and ``bind(registry)`` (the rest of the protocol is in
``docs/plugins.md``). Packages announce one through the entry point group
``asaf_bdi.robots``; the built-in ``replay`` robot comes that way too.

Entry points are loaded lazily, by name: listing the installed robots imports none of
them, and a command that needs only ``replay`` never imports a third party's package, so
one whose import raises breaks only the commands that name it.
"""

from __future__ import annotations

import sys
from .entry_points import COMMANDS_GROUP, ROBOTS_GROUP, SCENARIOS_GROUP, entry_points
from typing import Callable, Iterable, Optional

from ..asaf import actions as mind
from ..core.registry import Registry
from . import agents, asaf

GROUP = ROBOTS_GROUP
REQUIRED = ("name", "manifest_path", "declare", "bind")

_loaded: dict = {}  # (name, entry point value) -> plugin object


class PluginError(Exception):
    pass


def installed() -> dict:
    """name -> entry point, for every installed robot plugin; nothing is imported."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


_JOINTS: dict = {}


def joints_of_robots() -> dict:
    """joint -> (robot name, its manifest), for every joint an installed robot's manifest
    declares (the first robot, by name, where two share a joint); a robot plugin that
    fails to load is left out (it is named where it is loaded)."""
    if not _JOINTS:
        from pathlib import Path

        from .manifest import ManifestError, load_manifest
        available = installed()
        for name in sorted(available):
            try:
                manifest = load_manifest(Path(load(name, available).manifest_path))
            except (PluginError, ManifestError, OSError):
                continue
            for joint in manifest.get("joints") or {}:
                _JOINTS.setdefault(joint, (name, manifest))
        _JOINTS.setdefault("", None)  # computed, even when no robot declares a joint
    return {j: v for j, v in _JOINTS.items() if j}


def load(name: str, available: Optional[dict] = None):
    """The plugin named ``name``, imported now if it was not before; a PluginError that
    names it when it is not installed, its import raises or it lacks the protocol."""
    available = installed() if available is None else available
    ep = available.get(name)
    if ep is None:
        known = ", ".join(sorted(available)) or "none"
        raise PluginError(f"no robot plugin named {name!r}; installed: {known}")
    key = (ep.name, ep.value)
    if key not in _loaded:
        _loaded[key] = _import(ep, f"robot plugin {ep.name!r} ({ep.value})", REQUIRED)
    return _loaded[key]


def _import(ep, named: str, attrs: tuple):
    """The object an entry point names, imported now, with each of ``attrs``: a
    PluginError that starts with ``named`` otherwise."""
    try:
        obj = ep.load()
    except Exception as err:  # a broken third-party package must not break the CLI
        raise PluginError(f"{named} failed to load: {type(err).__name__}: {err}") from None
    for attr in attrs:
        if not hasattr(obj, attr):
            raise PluginError(f"{named} has no {attr!r}")
    return obj


# a robot plugin's own subcommands and its own scenarios of ``run`` (COMMANDS_GROUP,
# SCENARIOS_GROUP): entry points, imported only when a command needs them
_hooks: dict = {}


def hooks(group: str) -> dict:
    """name -> entry point of every hook installed in ``group``; nothing is imported."""
    return {ep.name: ep for ep in entry_points(group=group)}


def load_hook(group: str, name: str, attrs: tuple):
    """The hook ``name`` of ``group``, imported now: a PluginError naming it when it is not
    installed, its import raises or it lacks one of ``attrs``."""
    ep = hooks(group).get(name)
    what = "command" if group == COMMANDS_GROUP else "scenario"
    if ep is None:
        raise PluginError(f"no robot plugin provides the {what} {name!r}")
    key = (group, ep.name, ep.value)
    if key not in _hooks:
        _hooks[key] = _import(ep, f"the {what} {ep.name!r} of a robot plugin ({ep.value})",
                              attrs)
    return _hooks[key]


def warn(err: PluginError) -> None:
    print(f"asaf-bdi: {err}; skipped", file=sys.stderr)


def discover(on_broken: Optional[Callable[[PluginError], None]] = None) -> dict:
    """name -> plugin object, for every installed robot plugin. A plugin that fails to
    load raises its PluginError, or with ``on_broken`` is passed to it and left out."""
    found = {}
    available = installed()
    for name in available:
        try:
            found[name] = load(name, available)
        except PluginError as err:
            if on_broken is None:
                raise
            on_broken(err)
    return found


def build_registry(robots: Optional[Iterable[str]] = None, bind: bool = True,
                   on_broken: Optional[Callable[[PluginError], None]] = warn) -> Registry:
    """The mind's actions plus the chosen robots' declarations. With ``robots`` None:
    every installed robot that loads, each one that does not given to ``on_broken`` (by
    default one line on stderr naming it) and left out; a named robot that does not load
    is a PluginError. With ``bind`` the robots' implementations are bound too."""
    registry = agents.register(asaf.register(mind.register(Registry())))
    if robots is None:
        chosen = list(discover(on_broken).values())
    else:
        available = installed()
        chosen = [load(name, available) for name in robots]
    bound_by: dict = {}  # action -> the robot whose implementation is bound
    for plugin in chosen:
        plugin.declare(registry)
        if bind:
            before = dict(registry.impls)
            plugin.bind(registry)
            for name, fn in registry.impls.items():
                if before.get(name) is fn:
                    continue
                if name in bound_by:  # a body.* action two robots provide
                    registry.impls[name] = _ambiguous(name, bound_by[name], plugin.name)
                else:
                    bound_by[name] = plugin.name
    return registry


def _ambiguous(action: str, first: str, second: str):
    """The implementation of an action two robots of one registry both bind: it fails,
    naming them, since an agent acts on one body."""
    from ..core.registry import ActionError

    def fail(ctx, *args):
        raise ActionError(f"{action} is provided by both the {first} and the {second} robot; "
                          f"make the agent for one (robots=[{first!r}])")
    return fail
