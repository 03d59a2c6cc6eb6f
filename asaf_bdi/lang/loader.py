"""Loading a program: a root ``.plan`` file and everything it includes.

An ``include`` path is resolved against the including file's folder and must stay
inside that folder's tree; ``include "asaf:spd.plan";`` names a plan shipped with
asaf-bdi (its ``plans/`` folder), and ``include "NAME:file.plan";`` one in another named
root (a robot plugin's plans, or a folder the user names: plan_roots), never out of it. Cycles are reported. A file included twice is read once,
at its first include. Included items take the place of the include statement, so
plan order (which decides the first applicable plan) reads top to bottom.
"""

from __future__ import annotations

import errno
import os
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
    # (path, root) -> (text, why): read_source; root is the folder an include is confined to
    read: Callable = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return not any(d.is_error for d in self.diagnostics)


def display_name(path: Path) -> str:
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


MAX_SOURCE_BYTES = 10_000_000  # a .plan file larger than this is refused, not read
MAX_INCLUDE_DEPTH = 64  # files an include chain may nest (each level recurses here)


_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)  # a FIFO opened to be refused must not block
_DIRECTORY = getattr(os, "O_DIRECTORY", 0)


def _open_confined(path: Path, root: Path) -> int:
    """A descriptor of ``path``, opened one component at a time from ``root`` without
    following a symbolic link anywhere below it: a link swapped into the tree after the
    path was checked is refused (OSError ELOOP or ENOTDIR), not followed out of it."""
    parts = path.relative_to(root).parts
    if not parts or not _NOFOLLOW or os.open not in os.supports_dir_fd:
        return os.open(path, os.O_RDONLY | _NOFOLLOW | _NONBLOCK)
    fd = os.open(root, os.O_RDONLY | _DIRECTORY)
    try:
        for part in parts[:-1]:
            nxt = os.open(part, os.O_RDONLY | _DIRECTORY | _NOFOLLOW, dir_fd=fd)
            os.close(fd)
            fd = nxt
        return os.open(parts[-1], os.O_RDONLY | _NOFOLLOW | _NONBLOCK, dir_fd=fd)
    finally:
        os.close(fd)


def read_source(path: Path, root: Optional[Path] = None) -> tuple[Optional[str], Optional[str]]:
    """(text, None) or (None, reason). The file is opened once and what was opened is
    checked (fstat) and read: only a regular file with one hard link, at most
    MAX_SOURCE_BYTES (a FIFO or a device would block or never end). With ``root`` (the
    folder an include is confined to) no symbolic link below it is followed."""
    path = Path(path)
    try:
        fd = _open_confined(path, root) if root is not None else \
            os.open(path, os.O_RDONLY | _NONBLOCK)
    except FileNotFoundError:
        return None, "no such file"
    except IsADirectoryError:
        return None, "is a folder, not a .plan file"
    except OSError as err:
        if err.errno in (errno.ELOOP, errno.ENOTDIR, errno.EMLINK) and root is not None:
            return None, "is a symbolic link, or is reached through one (not followed)"
        return None, err.strerror or str(err)
    except ValueError as err:  # a NUL byte in the path
        return None, str(err)
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            return None, "is a folder, not a .plan file"
        if not stat.S_ISREG(st.st_mode):
            return None, "is not a regular file (a FIFO, socket or device is not read)"
        if root is not None and st.st_nlink > 1:
            return None, (f"has {st.st_nlink} hard links, so it may be a file from outside "
                          "the include tree")
        if st.st_size > MAX_SOURCE_BYTES:
            return None, f"is larger than {MAX_SOURCE_BYTES // 1_000_000} MB"
        chunks, size = [], 0
        while True:  # what was opened, up to the limit (it may grow while it is read)
            chunk = os.read(fd, min(1 << 20, MAX_SOURCE_BYTES + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
            if size > MAX_SOURCE_BYTES:
                return None, f"is larger than {MAX_SOURCE_BYTES // 1_000_000} MB"
        data = b"".join(chunks)
    except OSError as err:
        return None, err.strerror or str(err)
    finally:
        os.close(fd)
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError as err:
        return None, f"is not UTF-8 text (byte {err.start})"


def load_text(text: str, file: str = "<string>", base: Optional[Path] = None,
              read: Optional[Callable] = None) -> Loaded:
    """Load a program from text; includes resolve against ``base`` (default: none allowed).
    ``read(path, root) -> (text, why)`` reads an included file, confined to ``root``
    (default :func:`read_source`); an editor passes one that gives its unsaved buffers."""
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

# Named roots: ``include "NAME:path";`` resolves path inside the root NAME's folder, and
# never out of it. The roots: asaf (the plans shipped with asaf-bdi), each installed robot
# plugin that ships a plans/ folder (by its name: "panda:panda.plan"), and those a user
# names: ASAF_BDI_PLANS="lab=/shared/plans:mine=~/plans" (os.pathsep between them), or
# ``asaf-bdi --plans lab=DIR`` (add_root).
PLANS_ENV = "ASAF_BDI_PLANS"
_ROOT_NAME = __import__("re").compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")
_added: dict = {}


class RootError(ValueError):
    """A root that cannot be named: a bad name, or no such folder."""


def add_root(name: str, folder) -> None:
    """Name a folder as a root plans include from (``include "NAME:file.plan"``)."""
    if not _ROOT_NAME.match(name):
        raise RootError(f"a plan root's name is letters, digits, _ and -, not {name!r}")
    path = Path(folder).expanduser()
    if not path.is_dir():
        raise RootError(f"plan root {name}: no folder {path}")
    _added[name] = path.resolve()


def parse_roots(text: str) -> list:
    """``NAME=DIR`` entries (os.pathsep between them) as (name, folder) pairs."""
    out = []
    for entry in filter(None, (e.strip() for e in text.split(os.pathsep))):
        name, eq, folder = entry.partition("=")
        if not eq or not folder:
            raise RootError(f"a plan root is NAME=DIR, not {entry!r}")
        out.append((name.strip(), folder.strip()))
    return out


def plan_roots() -> dict:
    """name -> folder of every root an include may name."""
    from ..resources import shipped
    roots = {"asaf": shipped("plans").resolve()}
    roots.update(_robot_roots())
    for name, folder in parse_roots(os.environ.get(PLANS_ENV, "")):
        path = Path(folder).expanduser()
        if _ROOT_NAME.match(name) and path.is_dir():
            roots.setdefault(name, path.resolve())
    for name, path in _added.items():
        roots.setdefault(name, path)
    return roots


_ROBOT_ROOTS: dict = {}


def _robot_roots() -> dict:
    """The plans/ folders of the installed robot plugins, by robot name; nothing is
    imported (the packages are found, not loaded)."""
    if not _ROBOT_ROOTS:
        import importlib.util
        from importlib.metadata import entry_points
        for ep in entry_points(group="asaf_bdi.robots"):
            try:
                spec = importlib.util.find_spec(ep.value.split(":")[0].split(".")[0])
            except (ImportError, ValueError):
                continue
            for where in (spec.submodule_search_locations or []) if spec else []:
                folder = Path(where) / "plans"
                if folder.is_dir() and _ROOT_NAME.match(ep.name):
                    _ROBOT_ROOTS.setdefault(ep.name, folder.resolve())
        _ROBOT_ROOTS.setdefault("", None)
    return {k: v for k, v in _ROBOT_ROOTS.items() if k}


def _include(out: Loaded, item: A.Include, folder: Optional[Path], stack: list, seen: set):
    def report(msg: str, hint: str = "") -> None:
        out.diagnostics.append(Diagnostic.at("error", msg, item.pos, out.sources, hint))

    path = item.path
    root, colon, rest = path.partition(":")
    if colon and _ROOT_NAME.match(root):
        roots = plan_roots()
        if root not in roots:
            report(f"no plan root {root!r} to include {item.path!r} from",
                   f"roots: {', '.join(sorted(roots))}; name a folder one with "
                   f"{PLANS_ENV}={root}=DIR or asaf-bdi --plans {root}=DIR")
            return
        folder, path, named = roots[root], rest, root
    else:
        named = None
    if folder is None:
        report(f"cannot include {item.path!r}: this program has no folder to resolve it in")
        return
    try:
        target = (folder / path).resolve()
    except (OSError, ValueError) as err:  # ValueError: a NUL byte in the path
        report(f"cannot include {item.path!r}: {err}")
        return
    if not target.is_relative_to(folder):
        report(f"include {item.path!r} leaves " + (f"the plan root {named}" if named else
                                                   "the folder of the including file"),
               f"includes are confined to {folder}")
        return
    if target in stack:
        chain = " -> ".join(display_name(p) for p in stack[stack.index(target):] + [target])
        report(f"include cycle: {chain}")
        return
    if len(stack) >= MAX_INCLUDE_DEPTH:
        report(f"cannot include {item.path!r}: includes nest more than {MAX_INCLUDE_DEPTH} "
               "files deep here", "include the files from one file instead of a chain")
        return
    if target in seen:
        return
    text, why = out.read(target, folder)  # opened once, below folder, no link followed
    if text is None:
        report(f"cannot include {item.path!r}: {why}",
               "include a plain copy of the file" if "hard links" in why else "")
        return
    seen.add(target)
    name = display_name(target)
    out.includes.setdefault(item.pos.file if item.pos else "", []).append((item, name))
    _load_module(out, text, name, target.parent, stack + [target], seen)
