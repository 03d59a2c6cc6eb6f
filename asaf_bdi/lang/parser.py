"""Text -> AST: Lark's LALR tables for ``grammar/asaf.lark``, run by ``lalr.Engine``, with
one callback per grammar rule that builds the frozen dataclasses of ``ast``.

Syntax errors are reported with ``file:line:col`` and what was expected. After an
error the parser resynchronises at the next top-level keyword that starts a line, so
one run lists every syntax error in a file, not only the first.
"""

from __future__ import annotations

import hashlib
import math
import re
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from ..resources import cache_dir, keep_cached, read_cached, shipped
from . import ast as A
from .diagnostics import Diagnostic, SourceMap
from .lalr import TABLES_FORMAT, Engine, SyntaxProblem as _SyntaxProblem, tables

if TYPE_CHECKING:
    from lark import Lark

TOP_KEYWORDS = ("include", "belief", "initial", "goal", "on", "plan", "param", "pain",
                "faulty_region", "awareness_region")
_RESYNC = re.compile(r"^(?:%s)\b" % "|".join(TOP_KEYWORDS), re.M)
MAX_SYNTAX_ERRORS = 100  # distinct syntax errors listed for one file

# What a user should read for each terminal Lark may expect.
_TOKEN_WORDS = {
    "NAME": "a name (lower-case first letter)",
    "VAR": "a variable (capital first letter)",
    "QNAME": "an action name such as mind.alert",
    "NUMBER": "a number",
    "INT": "a whole number",
    "STRING": 'a string in "double quotes"',
    "SEMICOLON": "';'",
    "LPAR": "'('",
    "RPAR": "')'",
    "LBRACE": "'{'",
    "RBRACE": "'}'",
    "LSQB": "'['",
    "RSQB": "']'",
    "COMMA": "','",
    "EQUAL": "'='",
    "BANG": "'!'",
    "PLUS": "'+'",
    "MINUS": "'-'",
    "TILDE": "'~'",
    "$END": "the end of the file",
}


def grammar_text() -> str:
    return shipped("grammar", "asaf.lark").read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def _lark() -> "Lark":
    """Lark's parser for the grammar: the source of the engine's tables (and, in the tests,
    the reference the engine is compared with)."""
    from lark import Lark
    return Lark(grammar_text(), parser="lalr", lexer="contextual", propagate_positions=True,
                maybe_placeholders=False)


def tables_path(text: str) -> tuple[Path, str]:
    """The cache file of the parse tables for a grammar text, and the key it must hold:
    the hash of the text and of the tables' layout. Any LALR table of the same grammar
    parses the same way, so Lark's version is not part of it."""
    key = hashlib.sha256(f"{TABLES_FORMAT}\n{text}".encode()).hexdigest()
    return cache_dir() / f"grammar-{key[:20]}.json", key


@lru_cache(maxsize=1)
def _engine() -> Engine:
    """The engine for the shipped grammar. Its tables come from the user cache when it
    holds them for this grammar text; otherwise Lark builds them (the slow part of a
    command's start) and they are kept for the next process."""
    build = _Build()
    callbacks = {name: getattr(build, name) for name in dir(build) if not name.startswith("_")}
    text = grammar_text()
    path, key = tables_path(text)
    data = read_cached(path, key, "tables")
    if data is not None:
        try:
            return Engine(data, callbacks)
        except (KeyError, TypeError, ValueError, IndexError):  # a damaged cache file
            pass
    data = tables(_lark())
    engine = Engine(data, callbacks)
    keep_cached(path, key, "tables", data)
    return engine


MAX_DIGITS = 18  # a whole number has at most this many digits (it fits in 64 bits)
MAX_NESTING = 64  # blocks, brackets and unary operators nest at most this deep


def _whole(token) -> int:
    """A whole-number token as an int, refused past MAX_DIGITS digits."""
    text = str(token)
    if len(text) > MAX_DIGITS:
        raise _SyntaxProblem(f"the number {text[:12]}... has {len(text)} digits; a whole "
                             f"number has at most {MAX_DIGITS}", token.line, token.column)
    return int(text)


_NEST_OPEN, _NEST_CLOSE = "{([", "})]"


_NESTING_TOKENS = re.compile(r'"(?:[^"\\\n]++|\\.)*+"?|#[^\n]*|[{(\[})\]]|-|\bnot\b')


def _too_deep(text: str) -> Optional[tuple[int, int, int]]:
    """(line, column, depth) where the text first nests deeper than MAX_NESTING, counting
    brackets and runs of unary minus or `not` (strings and comments skipped); None when it
    does not. Checked before parsing, so that no recursive pass meets a deeper tree.

    Only brackets, minus signs, `not`, strings and comments are matched; any other text
    between two of them ends a run of unary operators."""
    depth = run = 0
    after = 0  # where the previous match ended
    for m in _NESTING_TOKENS.finditer(text):
        start = m.start()
        if run and start > after and not text[after:start].isspace():
            run = 0
        after = m.end()
        first = text[start]
        if first in _NEST_OPEN:
            depth += 1
            run = 0
            if depth > MAX_NESTING:
                return _line_col(text, start) + (depth,)
        elif first in _NEST_CLOSE:
            depth = max(0, depth - 1)
            run = 0
        elif first == "-" or first == "n":
            run += 1
            if depth + run > MAX_NESTING:
                return _line_col(text, start) + (depth + run,)
        else:  # a string or a comment
            run = 0
    return None


def _line_col(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def _describe_expected(expected) -> str:
    texts = _engine().texts
    words = []
    for name in sorted(expected):
        if name in _TOKEN_WORDS:
            words.append(_TOKEN_WORDS[name])
        elif name in texts:  # a keyword or a symbol, e.g. PLAN or "=>"
            words.append(f"'{texts[name]}'")
        else:
            words.append(name)
    words = list(dict.fromkeys(words))
    if len(words) > 8:
        words = words[:8] + ["..."]
    return ", ".join(words)


class _Build:
    """One method per grammar rule (named after its alias, else the rule): each takes the
    rule's position and its kept children and returns a frozen AST dataclass."""

    # ---- top level
    def start(self, pos, c):
        return list(c)

    def include(self, pos, c):
        return A.Include(c[0], pos=pos)

    def params(self, pos, c):
        return tuple(c)

    def belief_decl(self, pos, c):
        return A.BeliefDecl(c[0], c[1] if len(c) > 1 else (), pos=pos)

    def initial(self, pos, c):
        return A.Initial(c[0], pos=pos)

    def retry(self, pos, c):
        return ("retry", _whole(c[0]))

    def achieve(self, pos, c):
        return ("achieve", c[0], c[1][1] if len(c) > 1 else None)

    def goal_decl(self, pos, c):
        name, params, achieve, retry, maintain = c[0], (), None, None, None
        for x in c[1:]:
            if isinstance(x, tuple) and x and x[0] == "achieve":
                achieve, retry = x[1], x[2]
            elif isinstance(x, tuple) and x and x[0] == "maintain":
                maintain = x[1]
            else:
                params = x
        return A.GoalDecl(name, params, achieve, retry, pos=pos, maintain=maintain)

    def maintain(self, pos, c):
        return ("maintain", c[0])

    def condition(self, pos, c):
        return ("condition", c[0])

    def priority(self, pos, c):
        return ("priority", c[0])

    def pair(self, pos, c):
        trigger, goal = c[0], None
        condition = priority = None
        for x in c[1:]:
            if isinstance(x, tuple) and x[0] == "condition":
                condition = x[1]
            elif isinstance(x, tuple) and x[0] == "priority":
                priority = x[1]
            else:
                goal = x
        return A.Pair(trigger, goal, condition, priority, pos=pos)

    def belief_op(self, pos, c):
        return c[0]

    goal_op = update_op = state = cmp_op = add_op = mul_op = belief_op

    def belief_trigger(self, pos, c):
        return A.Trigger(c[0], c[1], pos=pos)

    def failure(self, pos, c):
        return ("error", c[0])

    def sender(self, pos, c):
        return ("sender", c[0])

    def goal_trigger(self, pos, c):
        error = c[2][1] if len(c) > 2 else None
        return A.Trigger(c[0], c[1], error=error, pos=pos)

    def pain_trigger(self, pos, c):
        return A.Trigger("pain", c[0], pos=pos)

    def message_trigger(self, pos, c):
        sender = c[1][1] if len(c) > 1 else None
        return A.Trigger("message", c[0], sender=sender, pos=pos)

    def plan(self, pos, c):
        goal, body = c[0], c[-1]
        parts = dict(c[1:-1])  # ("condition", expr), ("maintain", expr)
        return A.Plan(goal, body, parts.get("condition"), pos=pos,
                      maintain=parts.get("maintain"))

    def block(self, pos, c):
        return tuple(c)

    # ---- nodes
    def guarded(self, pos, c):
        guard, node = c
        return _with_guard(node, guard, pos)

    def all_node(self, pos, c):
        return A.Block("all", c[0], pos=pos)

    def any_node(self, pos, c):
        return A.Block("any", c[0], pos=pos)

    def subgoal(self, pos, c):
        return A.SubGoal(c[0], pos=pos)

    def update(self, pos, c):
        return A.Update(c[0], c[1], pos=pos)

    def action(self, pos, c):
        return A.Action(c[0], c[1], pos=pos)

    def let(self, pos, c):
        return A.Let(c[0], c[1], pos=pos)

    def succeed(self, pos, c):
        return A.Succeed(pos=pos)

    def fail(self, pos, c):
        return A.Fail(c[0] if c else None, pos=pos)

    # ---- ASAF declarations
    def param(self, pos, c):
        return A.Param(c[0], c[1], pos=pos)

    def level_names(self, pos, c):
        return tuple(c)

    def pain_decl(self, pos, c):
        return A.PainDecl(c[0], c[1], c[2], c[3], pos=pos)

    def faulty_region(self, pos, c):
        return A.FaultyRegion(c[0], c[1], c[2], c[3], c[4], pos=pos)

    def awareness_region(self, pos, c):
        return A.AwarenessRegion(_whole(c[0]), c[1], _whole(c[2]), _whole(c[3]),
                                 pos=pos)

    # ---- literals and expressions
    def literal(self, pos, c):
        # state? NAME args?: args is a tuple, the state and the name are strings
        state = args = None
        if len(c) == 3:
            state, name, args = c
        elif len(c) == 2 and isinstance(c[1], tuple):
            name, args = c
        elif len(c) == 2:
            state, name = c
        else:
            name = c[0]
        return A.Lit(name, args, state, pos=pos)

    def args(self, pos, c):
        return tuple(c)

    def number(self, pos, c):
        text = c[0]
        if text.isdigit():
            value = _whole(text)
        else:
            value = float(text)
            if not math.isfinite(value):
                raise _SyntaxProblem(f"the number {text} is too large", text.line, text.column)
        return A.Num(value, pos=pos)

    def string(self, pos, c):
        return A.Str(c[0], pos=pos)

    def var(self, pos, c):
        return A.Var(c[0], pos=pos)

    def anon(self, pos, c):
        return A.Var("_", pos=pos)

    def true(self, pos, c):
        return A.Bool(True, pos=pos)

    def false(self, pos, c):
        return A.Bool(False, pos=pos)

    def neg(self, pos, c):
        return A.Unary("-", c[0], pos=pos)

    def not_op(self, pos, c):
        return A.Unary("not", c[0], pos=pos)

    def binary(self, pos, c):
        return A.Binary(c[1], c[0], c[2], pos=pos)

    def or_op(self, pos, c):
        return A.Binary("or", c[0], c[1], pos=pos)

    def and_op(self, pos, c):
        return A.Binary("and", c[0], c[1], pos=pos)


def _with_guard(node, guard, pos):
    from dataclasses import replace
    return replace(node, guard=guard, pos=pos)


def _parse_once(text: str, file: str, line0: int = 0):
    """Parse ``text``, whose first line is line ``line0 + 1`` of ``file``: (items, None),
    or (None, (message, line, column)) for its first error."""
    def make_pos(line, column, end_line, end_column):
        return A.Pos(file, line + line0, column, end_line + line0, end_column)
    try:
        return _engine().parse(text, make_pos), None
    except _SyntaxProblem as err:
        msg = err.message or f"unexpected {err.found}; expected {_describe_expected(err.expected)}"
        line, col = err.line, err.column
    except RecursionError:
        msg, line, col = "the text nests too deeply to parse", 1, 1
    return None, (msg, line + line0, col)


_AT_END = "unexpected end of file"


def _pieces(text: str):
    """(start, end, lines before start) of each top-level item: the text from one line
    that starts with a top-level keyword to the next."""
    starts = [m.start() for m in _RESYNC.finditer(text)]
    if not starts or starts[0] > 0:
        starts.insert(0, 0)
    line0, last = 0, 0
    for a, b in zip(starts, starts[1:] + [len(text)]):
        line0 += text.count("\n", last, a)
        last = a
        yield a, b, line0


def parse(text: str, file: str = "<string>", sources: Optional[SourceMap] = None,
          comments: Optional[list] = None) -> tuple[Optional[A.Module], list[Diagnostic]]:
    """Parse one file. Returns (module or None, diagnostics). Never raises on bad text.

    A file with syntax errors is parsed again item by item (each top-level item from its
    keyword to the next), so that every item's first error is reported and the cost stays
    one pass over the file however many errors it has. Each distinct error is listed
    once, at most MAX_SYNTAX_ERRORS of them."""
    sources = sources if sources is not None else SourceMap()
    sources.add(file, text)
    deep = _too_deep(text)
    if deep is not None:
        line, col, depth = deep
        return None, [Diagnostic("error", f"the text nests {depth} deep here; blocks, "
                                 f"brackets and unary operators nest at most {MAX_NESTING} "
                                 "deep", file, line, col, sources.line(file, line))]
    items, first = _parse_once(text, file)
    if first is None:
        if comments is not None:
            comments.extend(_comments(text))
        return A.Module(tuple(items), file=file), []
    problems: list = []
    for a, b, line0 in _pieces(text):
        _, problem = _parse_once(text[a:b], file, line0)
        if problem is not None and problem[0].startswith(_AT_END) and b < len(text):
            # the item runs on into the next one: say so where the next one starts
            word = _RESYNC.match(text, b).group(0)
            problem = (f"unexpected {word!r}" + problem[0][len(_AT_END):],
                       line0 + text.count("\n", a, b) + 1, 1)
        if problem is not None and problem not in problems:
            problems.append(problem)
            if len(problems) >= MAX_SYNTAX_ERRORS:
                break
    if not problems:  # an error no single item shows (e.g. one that spans two)
        problems.append(first)
    return None, [Diagnostic("error", msg, file, line, col, sources.line(file, line))
                  for msg, line, col in problems]


_COMMENT = re.compile(r'"(?:[^"\\\n]++|\\.)*+"|(#[^\n]*)')


def _comments(text: str) -> list[tuple[int, int, str]]:
    """(line, column, text) of every comment, skipping '#' inside strings."""
    out = []
    for lineno, line in enumerate(text.split("\n"), 1):  # as the parser counts lines
        for m in _COMMENT.finditer(line):
            if m.group(1):
                out.append((lineno, m.start(1) + 1, m.group(1)))
    return out
