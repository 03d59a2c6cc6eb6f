"""Load and check a program: the front end's entry point.

``load(path, registry)`` parses the file and its includes, runs the program-level
checks and the compiler's clause checks, and returns a :class:`Program` with every
diagnostic sorted by place. The interpreter accepts only programs without errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from .core.compile import compile_program
from .lang.checker import check_items
from .lang.diagnostics import Diagnostic, PlanError, SourceMap
from .lang.loader import Loaded, load_file, load_text
from .lang.lalr import gc_paused
from .plugins.registry import Registry


@dataclass
class Program:
    items: list
    sources: SourceMap
    diagnostics: list = field(default_factory=list)
    loaded: Optional[Loaded] = None

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.is_error]

    @property
    def ok(self) -> bool:
        return not self.errors

    def raise_on_errors(self) -> "Program":
        if not self.ok:
            raise PlanError(self.errors)
        return self


def _check(loaded: Loaded, registry: Registry) -> Program:
    diags = list(loaded.diagnostics)
    if loaded.ok:
        with gc_paused():
            diags += check_items(loaded.items, loaded.sources)
            _, clause = compile_program(loaded.items, registry, loaded.sources, runtime=None)
        diags += clause
    diags = sorted(set(diags), key=Diagnostic.sort_key)
    return Program(loaded.items, loaded.sources, diags, loaded)


def load(path, registry: Registry) -> Program:
    return _check(load_file(Path(path)), registry)


def load_string(text: str, registry: Registry, file: str = "<string>",
                base: Optional[Path] = None) -> Program:
    return _check(load_text(text, file, base), registry)
