"""Files shipped with the package: the grammar, the plans, the recorded trials, schemas.

An installed wheel carries them inside the package (``asaf_bdi/grammar``,
``asaf_bdi/plans``, ...); a source checkout keeps the grammar and plans at the top of
the repository (``grammar/``, ``plans/``). Nothing here reads outside those two places.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
_REPO = _PACKAGE.parent

# kind -> (folder inside the installed package, folder in a source checkout)
_KINDS = {
    "grammar": (_PACKAGE / "grammar", _REPO / "grammar"),
    "plans": (_PACKAGE / "plans", _REPO / "plans"),
    "data": (_PACKAGE / "data", _PACKAGE / "data"),
    "schema": (_PACKAGE / "schema", _PACKAGE / "schema"),
}


def shipped(kind: str, *parts: str) -> Path:
    """Path of a shipped file, e.g. ``shipped("plans", "examples", "elbow_guard.plan")``."""
    installed, source = _KINDS[kind]
    base = installed if installed.is_dir() else source
    return base.joinpath(*parts)


def cache_dir() -> Path:
    """Where asaf-bdi keeps what it can rebuild: ``$XDG_CACHE_HOME/asaf-bdi``, by default
    ``~/.cache/asaf-bdi``. Anything in it may be deleted at any time."""
    import os
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "asaf-bdi"


def read_cached(path: Path, key: str, field: str):
    """The mapping ``field`` of the cache file ``path`` when that file holds ``key``
    (what it was made from), else None: a missing, damaged or foreign file is no answer."""
    import json
    try:
        held = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(held, dict) or held.get("key") != key or \
            not isinstance(held.get(field), dict):
        return None
    return held[field]


def keep_cached(path: Path, key: str, field: str, value: dict) -> None:
    """Write ``{"key": key, field: value}`` to the cache file ``path``, whole or not at
    all (a temporary file renamed over the old one, so two processes never read half of
    one); a cache that cannot be written is left alone, and the next process does the
    work again."""
    import json
    import os
    part = path.with_name(f"{path.name}.{os.getpid()}.part")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        part.write_text(json.dumps({"key": key, field: value}), encoding="utf-8")
        os.replace(part, path)
    except OSError:
        try:
            part.unlink()
        except OSError:
            pass


def in_shipped_plans(pos) -> bool:
    """Whether a plan position (``pos.file``) is in one of the plans the package ships
    (``include "asaf:NAME"``)."""
    if pos is None:
        return False
    try:
        return Path(pos.file).resolve().parent == shipped("plans").resolve()
    except (OSError, ValueError):
        return False


def install_hint(extra: str) -> str:
    """How to get an optional extra, for a message: asaf-bdi is installed from its clone
    (it is not on PyPI), and ``make`` installs every extra into the clone's .venv."""
    return (f"pip install -e '.[{extra}]' in the asaf-bdi clone (`make` installs every "
            f"extra into its .venv)")
