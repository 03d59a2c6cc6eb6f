"""Files shipped with the package: the grammar, the plans, the recorded trials, schemas.

An installed wheel carries them as package data (``asaf_bdi.grammar``, ``asaf_bdi.plans``);
an editable checkout finds them in the repository's own ``grammar/`` and ``plans/``.
Nothing here reads outside the package or the repository.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
_REPO = _PACKAGE.parent

# data kind -> (package holding it when installed, folder in a source checkout)
_KINDS = {
    "grammar": ("asaf_bdi.grammar", _REPO / "grammar"),
    "plans": ("asaf_bdi.plans", _REPO / "plans"),
    "data": ("asaf_bdi.data", _PACKAGE / "data"),
    "schema": ("asaf_bdi", _PACKAGE),
}


def shipped(kind: str, *parts: str) -> Path:
    """Path of a shipped file, e.g. ``shipped("plans", "examples", "elbow_guard.plan")``."""
    package, folder = _KINDS[kind]
    if kind == "schema":
        parts = ("schema",) + parts
    try:
        base = resources.files(package)
        candidate = Path(str(base.joinpath(*parts)))
        if candidate.exists():
            return candidate
    except (ModuleNotFoundError, TypeError):
        pass
    return folder.joinpath(*parts)
