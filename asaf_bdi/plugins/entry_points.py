"""The installed packages' entry points of a group, read from their ``entry_points.txt``.

``importlib.metadata.entry_points`` gives the same answer, but importing it pulls in the
e-mail parser and more, which costs more than the rest of ``asaf-bdi --help`` together.
This reader walks the folders on ``sys.path`` for ``*.dist-info`` and ``*.egg-info``
metadata and reads only the entry points file, with the rules of importlib.metadata:
the first distribution of a name on the path wins (names compared as the packaging
standard normalises them), and a value is ``module:attribute.chain``. Any path entry
that is not a plain folder (a zip file, a custom finder's) sends the whole question to
importlib.metadata, so nothing it would find is missed.
"""

from __future__ import annotations

import os
import re
import sys
from typing import NamedTuple

# the groups asaf-bdi reads (docs/plugins.md): robot plugins, their own subcommands
# (``asaf-bdi NAME``) and their own scenarios of ``asaf-bdi run --scenario NAME``
ROBOTS_GROUP = "asaf_bdi.robots"
COMMANDS_GROUP = "asaf_bdi.commands"
SCENARIOS_GROUP = "asaf_bdi.run_scenarios"

_NORMAL = re.compile(r"[-_.]+")
_META = (".dist-info", ".egg-info")


class EntryPoint(NamedTuple):
    name: str
    value: str
    group: str

    def load(self):
        """The object the entry point names, imported now."""
        import importlib
        module, _, attrs = self.value.partition(":")
        obj = importlib.import_module(module.strip())
        for attr in filter(None, attrs.strip().split(".")):
            obj = getattr(obj, attr)
        return obj


def _normalised(stem: str) -> str:
    name = stem.split("-", 1)[0] if stem.count("-") else stem
    return _NORMAL.sub("_", name).lower()


def _parse(text: str) -> dict:
    """group -> [(name, value)] of one entry_points.txt."""
    groups: dict = {}
    group = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("[") and line.endswith("]"):
            group = groups.setdefault(line[1:-1].strip(), [])
        elif group is not None and "=" in line:
            name, value = line.split("=", 1)
            group.append((name.strip(), value.strip()))
    return groups


def _from_folders(group: str):
    """The entry points of ``group`` from plain folders on sys.path; None when a path
    entry is something else (left to importlib.metadata)."""
    seen: set = set()
    found = []
    for entry in sys.path:
        folder = entry or "."
        if not os.path.isdir(folder):
            if os.path.exists(folder):  # a zip or another kind of path entry
                return None
            continue
        try:
            names = sorted(os.listdir(folder))
        except OSError:
            continue
        for name in names:
            if not name.endswith(_META):
                continue
            key = _normalised(name.rsplit(".", 1)[0])
            if key in seen:
                continue
            seen.add(key)
            try:
                with open(os.path.join(folder, name, "entry_points.txt"),
                          encoding="utf-8") as f:
                    text = f.read()
            except (OSError, UnicodeDecodeError):
                continue
            found.extend(EntryPoint(n, v, group) for n, v in _parse(text).get(group, ()))
    return found


def entry_points(group: str) -> list:
    """Every installed entry point of ``group``: objects with ``name``, ``value`` and
    ``load()``."""
    from importlib.machinery import PathFinder
    if any(hasattr(finder, "find_distributions") and finder is not PathFinder
           for finder in sys.meta_path):  # a finder with distributions of its own
        return _from_metadata(group)
    found = _from_folders(group)
    return _from_metadata(group) if found is None else found


def _from_metadata(group: str) -> list:
    from importlib.metadata import entry_points as metadata_entry_points
    return list(metadata_entry_points(group=group))

