"""``asaf-bdi actions``: what plans may call and perceive, by plugin."""

from __future__ import annotations

from asaf_bdi.commands.common import registry_for_checking


def add(sub) -> None:
    a = sub.add_parser("actions", help="list the actions and percepts plugins register")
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
            print(f"  {spec.signature()}\n      {spec.doc}")
    print("percepts (beliefs plugins provide):")
    for (name, arity), spec in sorted(registry.percepts.items()):
        print(f"  {name}({', '.join(spec.params)})  [{spec.plugin}] {spec.doc}")
    return 0
