"""Finding robot plugins and building the registry a program is checked and run against.

A robot plugin is any object exposing ``name``, ``manifest_path`` (its robot.yaml),
``declare(registry)`` and ``bind(registry)``. Packages announce one through the entry
point group ``asaf_bdi.robots``; the built-in ``replay`` robot comes that way too.
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Iterable, Optional

from . import agents, asaf, mind
from .registry import Registry

GROUP = "asaf_bdi.robots"


class PluginError(Exception):
    pass


def discover() -> dict:
    """name -> plugin object, for every installed robot plugin."""
    found = {}
    for ep in entry_points(group=GROUP):
        try:
            obj = ep.load()
        except Exception as err:  # a broken third-party package must not break the CLI
            raise PluginError(f"robot plugin {ep.name!r} ({ep.value}) failed to load: "
                              f"{type(err).__name__}: {err}") from None
        for attr in ("name", "manifest_path", "declare", "bind"):
            if not hasattr(obj, attr):
                raise PluginError(f"robot plugin {ep.name!r} ({ep.value}) has no {attr!r}")
        found[ep.name] = obj
    return found


def build_registry(robots: Optional[Iterable[str]] = None, bind: bool = True) -> Registry:
    """The mind's actions plus the chosen robots' declarations (all installed robots
    when ``robots`` is None). With ``bind`` the robots' implementations are bound too."""
    registry = agents.register(asaf.register(mind.register(Registry())))
    available = discover()
    names = list(available) if robots is None else list(robots)
    for name in names:
        if name not in available:
            known = ", ".join(sorted(available)) or "none"
            raise PluginError(f"no robot plugin named {name!r}; installed: {known}")
        plugin = available[name]
        plugin.declare(registry)
        if bind:
            plugin.bind(registry)
    return registry
