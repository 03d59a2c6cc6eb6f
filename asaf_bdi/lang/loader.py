"""Loading a program: a root ``.plan`` file and everything it includes.

An ``include`` path is resolved against the including file's folder and must stay
inside that folder's tree; ``include "asaf:spd.plan";`` names a plan shipped with
asaf-bdi (its ``plans/`` folder). Cycles are reported. A file included twice is read once,
at its first include. Included items take the place of the include statement, so
plan order (which decides the first applicable plan) reads top to bottom.
"""

from __future__ import annotations

import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from . import ast as A
from .diagnostics import Diagnostic, SourceMap
from .parser import parse


@dataclass
class Loaded:
    items: list = field(default_factory=list)
    modules: dict = field(default_factory=dict)  # file -> Module
    comments: dict = field(default_factory=dict)  # file -> [(line, col, text)]
    sources: SourceMap = field(default_factory=SourceMap)
    diagnostics: list = field(default_factory=list)
    # file -> [(include item, the included file's name)]: the include statements that
    # loaded a file, in order (a file included twice is listed at its first include)
    includes: dict = field(default_factory=dict)
    read: Callable = field(default=None, repr=False)  # Path -> (text, why): read_source

    @property
    def ok(self) -> bool:
        return not any(d.is_error for d in self.diagnostics)


def display_name(path: Path) -> str:
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


MAX_SOURCE_BYTES = 10_000_000  # a .plan file larger than this is refused, not read


def read_source(path: Path) -> tuple[Optional[str], Optional[str]]:
    """(text, None) or (None, reason). Only a regular file is read: a FIFO or a device
    would block or never end."""
    try:
        mode = path.stat().st_mode
        if stat.S_ISDIR(mode):
            return None, "is a folder, not a .plan file"
        if not stat.S_ISREG(mode):
            return None, "is not a regular file (a FIFO, socket or device is not read)"
        if path.stat().st_size > MAX_SOURCE_BYTES:
            return None, f"is larger than {MAX_SOURCE_BYTES // 1_000_000} MB"
        data = path.read_bytes()
    except FileNotFoundError:
        return None, "no such file"
    except (OSError, ValueError) as err:  # ValueError: a NUL byte in the path
        return None, getattr(err, "strerror", None) or str(err)
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError as err:
        return None, f"is not UTF-8 text (byte {err.start})"


def load_text(text: str, file: str = "<string>", base: Optional[Path] = None,
              read: Optional[Callable] = None) -> Loaded:
    """Load a program from text; includes resolve against ``base`` (default: none allowed).
    ``read(path) -> (text, why)`` reads an included file (default :func:`read_source`); an
    editor passes one that gives its unsaved buffers."""
    out = Loaded(read=read or read_source)
    _load_module(out, text, file, base, [], set())
    return out


def load_file(path, read: Optional[Callable] = None) -> Loaded:
    """Load a program from its root file; ``read`` as for :func:`load_text`."""
    path = Path(path)
    out = Loaded(read=read or read_source)
    text, why = out.read(path)
    name = display_name(path)
    if text is None:
        out.diagnostics.append(Diagnostic("error", f"cannot read {name}: {why}", name, 1, 1))
        return out
    _load_module(out, text, name, path.resolve().parent, [path.resolve()], {path.resolve()})
    return out


def _load_module(out: Loaded, text: str, name: str, folder: Optional[Path], stack: list,
                 seen: set) -> None:
    comments: list = []
    module, diags = parse(text, name, out.sources, comments)
    out.diagnostics.extend(diags)
    if module is None:
        return
    out.modules[name] = module
    out.comments[name] = comments
    for item in module.items:
        if not isinstance(item, A.Include):
            out.items.append(item)
            continue
        out.items.append(item)
        _include(out, item, folder, stack, seen)


LIBRARY = "asaf:"  # include "asaf:spd.plan"; names a plan shipped with asaf-bdi


def _include(out: Loaded, item: A.Include, folder: Optional[Path], stack: list, seen: set):
    def report(msg: str, hint: str = "") -> None:
        out.diagnostics.append(Diagnostic.at("error", msg, item.pos, out.sources, hint))

    path = item.path
    if path.startswith(LIBRARY):
        from ..resources import shipped
        folder, path = shipped("plans").resolve(), path[len(LIBRARY):]
    if folder is None:
        report(f"cannot include {item.path!r}: this program has no folder to resolve it in")
        return
    try:
        target = (folder / path).resolve()
    except (OSError, ValueError) as err:  # ValueError: a NUL byte in the path
        report(f"cannot include {item.path!r}: {err}")
        return
    if not target.is_relative_to(folder):
        report(f"include {item.path!r} leaves the folder of the including file",
               f"includes are confined to {folder}")
        return
    if target in stack:
        chain = " -> ".join(display_name(p) for p in stack[stack.index(target):] + [target])
        report(f"include cycle: {chain}")
        return
    if target in seen:
        return
    try:
        links = target.stat().st_nlink
    except OSError:
        links = 1  # read_source says what is wrong with it
    if links > 1:
        report(f"cannot include {item.path!r}: it has {links} hard links, so it may be a file "
               "from outside the include tree", "include a plain copy of the file")
        return
    text, why = out.read(target)
    if text is None:
        report(f"cannot include {item.path!r}: {why}")
        return
    seen.add(target)
    name = display_name(target)
    out.includes.setdefault(item.pos.file if item.pos else "", []).append((item, name))
    _load_module(out, text, name, target.parent, stack + [target], seen)
