"""Load and check a program: the front end's entry point.

``load(path, registry)`` parses the file and its includes, runs the program-level
checks and the compiler's clause checks, and returns a :class:`Program` with every
diagnostic sorted by place. The interpreter accepts only programs without errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from .core.compile import compile_program
from .lang.checker import check_items
from .lang.diagnostics import Diagnostic, PlanError, SourceMap
from .lang.loader import Loaded, display_name, load_file, load_text
from .lang.lalr import gc_paused
from .core.registry import Registry


@dataclass
class Program:
    items: list
    sources: SourceMap
    diagnostics: list = field(default_factory=list)
    loaded: Optional[Loaded] = None
    root: Optional[str] = None  # the root file's name as diagnostics show it

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.is_error]

    @property
    def ok(self) -> bool:
        return not self.errors

    def files(self) -> dict[str, str]:
        """Every source file of the program (the root and what it includes) -> its text."""
        return self.sources.files()

    def raise_on_errors(self) -> "Program":
        if not self.ok:
            raise PlanError(self.errors)
        return self


def _check(loaded: Loaded, registry: Registry, root: str) -> Program:
    diags = list(loaded.diagnostics)
    if loaded.ok:
        with gc_paused():
            diags += check_items(loaded.items, loaded.sources)
            _, clause = compile_program(loaded.items, registry, loaded.sources, runtime=None)
        diags += clause
    diags = sorted(set(diags), key=Diagnostic.sort_key)
    return Program(loaded.items, loaded.sources, diags, loaded, root)


def load(path, registry: Registry, read: Optional[Callable] = None) -> Program:
    """``read(path) -> (text, why)`` reads the files (default: from disk); the language
    server passes one that gives an editor's unsaved buffers."""
    return _check(load_file(Path(path), read), registry, display_name(Path(path)))


def load_string(text: str, registry: Registry, file: str = "<string>",
                base: Optional[Path] = None, read: Optional[Callable] = None) -> Program:
    return _check(load_text(text, file, base, read), registry, file)


def flattened(program: "Program") -> str:
    """The whole program as one self-contained text: every included item in the place of
    its include, in canonical form. Loading it gives the same items in the same order."""
    from .lang import ast as A
    from .lang.formatter import fmt
    return fmt(A.Module(tuple(i for i in program.items if not isinstance(i, A.Include))))


def pairs_of(program: "Program") -> list[tuple]:
    """(text, file:line:col, priority) of each event-goal pair, in program order."""
    from .lang import ast as A
    from .lang.formatter import fmt_expr, fmt_literal, fmt_trigger
    out = []
    for it in program.items:
        if isinstance(it, A.Pair):
            text = f"on {fmt_trigger(it.trigger)}"
            if it.condition is not None:
                text += f" if {fmt_expr(it.condition)}"
            text += f" => {fmt_literal(it.goal)}"
            prio = it.priority.value if isinstance(it.priority, A.Num) else 0
            out.append((text, str(it.pos) if it.pos else "", float(prio)))
    return out
