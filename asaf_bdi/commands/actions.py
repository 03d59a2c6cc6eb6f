"""``asaf-bdi actions``: what plans may call, perceive and answer (pain events), by plugin,
and the joints each robot declares."""

from __future__ import annotations

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import registry_for_checking


def add(sub) -> None:
    a = sub.add_parser("actions", help=SUMMARIES["actions"])
    a.add_argument("--robot", action="append", metavar="NAME")
    a.set_defaults(func=run)


def run(args) -> int:
    registry = registry_for_checking(args.robot)
    by_plugin: dict = {}
    for spec in registry.actions.values():
        by_plugin.setdefault(spec.plugin, []).append(spec)
    for plugin in sorted(by_plugin):
        print(f"{plugin}:")
        for spec in sorted(by_plugin[plugin], key=lambda s: s.name):
            known = spec.known()
            print(f"  {spec.signature()}\n      {spec.doc}" +
                  (f"\n      with a meaning: {known}" if known else ""))
    print("percepts (beliefs plugins provide):")
    for (name, arity), spec in sorted(registry.percepts.items()):
        closed = "".join(f"; {p}: {' | '.join(v)}" for p, v in zip(spec.params, spec.values)
                         if v)
        print(f"  {name}({', '.join(spec.params)})  [{spec.plugin}] {spec.doc}{closed}")
    print("pain events (plans answer them with `on pain name(...)`):")
    for (name, arity), spec in sorted(registry.pains.items()):
        print(f"  pain {name}({', '.join(spec.params)})  [{spec.plugin}] {spec.doc}")
    _joints(sorted({spec.plugin for spec in registry.actions.values()}
                   | {spec.plugin for spec in registry.percepts.values()}))
    return 0


def _joints(plugins: list) -> None:
    """The joints each robot's manifest declares: range, speed limit, faulty region."""
    from pathlib import Path

    from asaf_bdi.plugins.discovery import PluginError, installed, load
    from asaf_bdi.plugins.manifest import load_manifest
    names = set(installed())
    for name in plugins:
        if name not in names:
            continue
        try:
            joints = load_manifest(Path(load(name).manifest_path)).get("joints") or {}
        except PluginError:
            continue  # said once already, when the registry was made
        if not joints:
            continue
        print(f"joints of {name} (range rad, speed limit rad/s, faulty region):")
        for joint, spec in joints.items():
            lo, hi = spec["range"]
            speed = f", up to {spec['velocity']:g} rad/s" if "velocity" in spec else ""
            r = spec.get("faulty_region")
            region = "" if r is None else (f"; faulty region {r['side']}: low {r['low']:g}, "
                                           f"medium {r['medium']:g}, high {r['high']:g}")
            print(f"  {joint}: {lo:g} .. {hi:g}{speed}{region}")
