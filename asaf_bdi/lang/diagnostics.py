"""Diagnostics: located, plain-language reports with a caret excerpt."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, Optional

if TYPE_CHECKING:
    from .ast import Pos


@dataclass(frozen=True)
class Diagnostic:
    severity: str  # "error" | "warning"
    message: str
    file: str
    line: int
    column: int
    source_line: str = ""
    hint: str = ""
    end_line: int = 0  # where the text it is about ends (0: not known; end_column exclusive)
    end_column: int = 0

    @classmethod
    def at(cls, severity: str, message: str, pos: Optional[Pos], sources: "SourceMap",
           hint: str = "") -> "Diagnostic":
        if pos is None:
            return cls(severity, message, "<unknown>", 0, 0, "", hint)
        return cls(severity, message, pos.file, pos.line, pos.column,
                   sources.line(pos.file, pos.line), hint, pos.end_line, pos.end_column)

    @property
    def is_error(self) -> bool:
        return self.severity == "error"

    def render(self) -> str:
        head = f"{self.file}:{self.line}:{self.column}: {self.severity}: {self.message}"
        parts = [head]
        if self.source_line:
            text = self.source_line.rstrip("\n").expandtabs(4)
            parts.append(f"    {text}")
            parts.append("    " + " " * max(self.column - 1, 0) + "^")
        if self.hint:
            parts.append(f"    hint: {self.hint}")
        return "\n".join(parts)

    def sort_key(self):
        return (self.file, self.line, self.column, self.message)


class SourceMap:
    """The text of every file loaded, so diagnostics can quote their line."""

    def __init__(self) -> None:
        self._lines: dict[str, list[str]] = {}

    def add(self, file: str, text: str) -> None:
        self._lines[file] = text.split("\n")  # only \n ends a line (not U+2028), as in the parser

    def root(self) -> str:
        """The first file loaded: the program's own (its includes come after)."""
        return next(iter(self._lines), "")

    def text_lines(self, file: str) -> list[str]:
        """The lines of one file loaded (the list kept, not a copy: do not change it)."""
        return self._lines.get(file, [])

    def files(self) -> dict[str, str]:
        """file -> its whole text, in the order the files were loaded."""
        return {file: "\n".join(lines) for file, lines in self._lines.items()}

    def line(self, file: str, line: int) -> str:
        lines = self._lines.get(file)
        if not lines or line < 1 or line > len(lines):
            return ""
        return lines[line - 1]


def render_all(diags: Iterable[Diagnostic]) -> str:
    return "\n".join(d.render() for d in sorted(diags, key=Diagnostic.sort_key))


class PlanError(Exception):
    """Raised by the loader when a program has errors; carries every diagnostic."""

    def __init__(self, diagnostics: list[Diagnostic]):
        self.diagnostics = diagnostics
        super().__init__(render_all(diagnostics))
