"""The modules a reading passes through, built as C extensions where the machine can
build them.

Installing the package (``pip install .``, ``pip install -e .``, ``make test``) compiles
MODULES with Cython when Cython and a C compiler are there (setup.py): the interpreter's
core, the ASAF kernels and the Robot Mind, the episode loop, the replay's environment and
sensor, the trace's
records and the database's and JSON lines' run side and helpers. The same modules'
Python source is always installed beside them and is what runs when they could not be
built. Nothing in them depends on being compiled: the ``.pxd`` files beside some of them
(core/bodies.pxd, core/intentions.pxd, core/agent.pxd, asaf/mind.pxd,
plugins/episode.pxd and others) give the compiler the attribute types of the
instructions, frames, intentions, the executor, the agent, the Robot Mind and the
episode loop's minds, and the Python source reads the same either way
(docs/performance.md, "The compiled core").

The source runs instead of a built module when

- ``ASAF_BDI_PURE=1`` is set (the tests run the reference tests so too), or
- the module's source is not the one it was built from (an edited file in a clone
  installed with ``pip install -e .``): the build records each source's SHA-256 in a
  ``built_from.json`` beside the modules, a warning says so once, and ``make test`` (or
  ``pip install -e .``) builds it again. (Not file times: an installed wheel's files all
  have the time they were unpacked at, in any order.) Or
- a module whose types it was built with (its ``.pxd`` cimports them: the agent holds
  the intentions' ``Intention``) runs as its source or was not built: the build's
  struct layouts would not match, and its import would fail.

``in_use()`` says which modules run compiled.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import re
import sys
import warnings
from typing import Optional

# the modules setup.py compiles (and the order it lists them in): the core, then what a
# replayed or simulated reading runs through beside it
MODULES = (
    "asaf_bdi.core.agent", "asaf_bdi.core.beliefs", "asaf_bdi.core.bodies",
    "asaf_bdi.core.compile", "asaf_bdi.core.cycle", "asaf_bdi.core.expressions",
    "asaf_bdi.core.intentions", "asaf_bdi.core.queries", "asaf_bdi.core.values",
    "asaf_bdi.asaf.mind", "asaf_bdi.asaf.spd", "asaf_bdi.asaf.predict", "asaf_bdi.asaf.reflex",
    "asaf_bdi.asaf.regions", "asaf_bdi.asaf.special", "asaf_bdi.asaf.pattern",
    "asaf_bdi.asaf.pain_matrix", "asaf_bdi.plugins.replay_episode", "asaf_bdi.asaf.actions",
    "asaf_bdi.plugins.replay", "asaf_bdi.core.trace", "asaf_bdi.trace_writer",
    "asaf_bdi.db_writer", "asaf_bdi.database", "asaf_bdi.core.registry",
    "asaf_bdi.plugins.episode",
)
PURE_ENV = "ASAF_BDI_PURE"


RECORD = "built_from.json"  # beside the built modules: module -> its source's SHA-256


def built_file(source: str):
    """The extension module built from ``source`` (a ``.py`` path) beside it, or None."""
    stem = source[:-3]
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        if os.path.exists(stem + suffix):
            return stem + suffix
    return None


def source_digest(source: str) -> str:
    with open(source, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


_records: dict = {}  # folder -> its RECORD, read once


def built_from(folder: str) -> dict:
    """The folder's record of the sources its modules were built from ({} if none)."""
    record = _records.get(folder)
    if record is None:
        try:
            with open(os.path.join(folder, RECORD), encoding="utf-8") as f:
                record = json.load(f)
        except (OSError, ValueError):
            record = {}
        _records[folder] = record if isinstance(record, dict) else {}
    return _records[folder]


def source_changed(name: str, source: str) -> bool:
    """Whether a built module's ``source`` is not the one its build recorded."""
    recorded = built_from(os.path.dirname(source)).get(name)
    try:
        return recorded != source_digest(source)
    except OSError:
        return False


_CIMPORT = re.compile(r"^\s*(?:from\s+([\w.]+)\s+cimport\b|cimport\s+([\w.]+))", re.M)


def cimported(source: str) -> list:
    """The MODULES whose types the build of ``source`` holds: those its ``.pxd``
    cimports."""
    try:
        with open(source[:-3] + ".pxd", encoding="utf-8") as f:
            text = f.read()
    except OSError:
        return []
    return [m for pair in _CIMPORT.findall(text) for m in pair if m in MODULES]


def why_source(name: str, source: str, pure: bool) -> Optional[str]:
    """Why the built module ``name`` (of ``source``) cannot run and its source runs
    instead, or None when the build runs: asked for the source, the source changed since
    the build, or a module whose types the build holds runs as its source or was not
    built (its struct layout would not be the build's)."""
    if pure:
        return "asked"
    if source_changed(name, source):
        return "its source is not the one its compiled module was built from"
    root = source
    for _ in name.split("."):
        root = os.path.dirname(root)
    for other in cimported(source):
        other_source = os.path.join(root, *other.split(".")) + ".py"
        if built_file(other_source) is None or why_source(other, other_source, False):
            return (f"it was built with the types of {other}, which runs as its source "
                    f"(its source changed since its build, or it was not built)")
    return None


class _SourceWhenAsked:
    """A meta path finder ahead of the standard ones: for MODULES, the Python source's
    spec when it is to run (``why_source``); otherwise it leaves the module to the
    standard finders, which take the built extension first."""

    warned: set = set()

    def find_spec(self, name, path, target=None):
        if name not in MODULES or not path:
            return None
        leaf = name.rpartition(".")[2]
        for folder in path:
            source = os.path.join(folder, leaf + ".py")
            if not os.path.exists(source):
                continue
            pure = os.environ.get(PURE_ENV, "") not in ("", "0")
            why = why_source(name, source, pure) if built_file(source) is not None else None
            if why is None:
                return None
            if not pure and name not in self.warned:
                self.warned.add(name)
                warnings.warn(f"{name}: {why}; running the source (build it again: make "
                              f"test, or pip install -e .)", RuntimeWarning, stacklevel=2)
            return importlib.util.spec_from_file_location(name, source)
        return None


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _SourceWhenAsked) for f in sys.meta_path):
        sys.meta_path.insert(0, _SourceWhenAsked())


def load_all() -> list:
    """Import every one of MODULES; the ones that run compiled (``in_use``)."""
    for name in MODULES:
        importlib.import_module(name)
    return in_use()


def in_use() -> list:
    """The MODULES imported so far that run as compiled extensions."""
    out = []
    for name in MODULES:
        module = sys.modules.get(name)
        if module is not None and not str(getattr(module, "__file__", "")).endswith(".py"):
            out.append(name)
    return out
