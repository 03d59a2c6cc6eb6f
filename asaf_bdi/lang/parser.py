"""Text -> AST. Lark LALR parser plus a transformer into the frozen dataclasses of ``ast``.

Syntax errors are reported with ``file:line:col`` and what was expected. After an
error the parser resynchronises at the next top-level keyword that starts a line, so
one run lists every syntax error in a file, not only the first.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Optional

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import (UnexpectedCharacters, UnexpectedEOF, UnexpectedInput,
                             UnexpectedToken, VisitError)

from ..resources import shipped
from . import ast as A
from .diagnostics import Diagnostic, SourceMap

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
def _lark() -> Lark:
    return Lark(grammar_text(), parser="lalr", lexer="contextual", propagate_positions=True,
                maybe_placeholders=False)


class _SyntaxProblem(Exception):
    def __init__(self, message: str, line: int, column: int):
        super().__init__(message)
        self.message, self.line, self.column = message, line, column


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


_NESTING_TOKENS = re.compile(r'"(?:\\.|[^"\\\n])*"?|#[^\n]*|[{(\[]|[})\]]|-|\bnot\b|'
                             r'[^\s{}()\[\]"#-]+')


def _too_deep(text: str) -> Optional[tuple[int, int, int]]:
    """(line, column, depth) where the text first nests deeper than MAX_NESTING, counting
    brackets and runs of unary minus or `not` (strings and comments skipped); None when it
    does not. Checked before parsing, so that no recursive pass meets a deeper tree."""
    depth = run = 0
    for m in _NESTING_TOKENS.finditer(text):
        tok = m.group()
        first = tok[0]
        if first in _NEST_OPEN:
            depth += 1
            run = 0
            if depth > MAX_NESTING:
                return _line_col(text, m.start()) + (depth,)
        elif first in _NEST_CLOSE:
            depth = max(0, depth - 1)
            run = 0
        elif tok == "-" or tok == "not":
            run += 1
            if depth + run > MAX_NESTING:
                return _line_col(text, m.start()) + (depth + run,)
        elif first not in '"#':
            run = 0
        else:
            run = 0
    return None


def _line_col(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def _describe_expected(expected) -> str:
    words = []
    for name in sorted(expected):
        if name in _TOKEN_WORDS:
            words.append(_TOKEN_WORDS[name])
        elif name.isupper() and "__ANON" not in name:
            # keyword terminals are named after their text by Lark, e.g. PLAN
            words.append(f"'{name.lower()}'")
        else:
            words.append(name)
    words = list(dict.fromkeys(words))
    if len(words) > 8:
        words = words[:8] + ["..."]
    return ", ".join(words)


def _describe_token(tok: Token) -> str:
    if tok.type == "$END":
        return "end of file"
    return repr(str(tok))


class _ToAst(Transformer):
    """One method per grammar rule; each returns a frozen dataclass with its position."""

    def __init__(self, file: str, line0: int = 0):
        super().__init__()
        self.file, self.line0 = file, line0  # line0: lines of the file before this text

    def _p(self, meta) -> Optional[A.Pos]:
        if getattr(meta, "empty", True):
            return None
        return A.Pos(self.file, meta.line + self.line0, meta.column,
                     meta.end_line + self.line0, meta.end_column)

    # tokens
    def STRING(self, tok):
        body = str(tok)[1:-1]
        out, i = [], 0
        while i < len(body):
            ch = body[i]
            if ch == "\\":
                nxt = body[i + 1]
                out.append({"n": "\n", "t": "\t"}.get(nxt, nxt))
                i += 2
            else:
                out.append(ch)
                i += 1
        return "".join(out)

    # ---- top level
    def start(self, items):
        return list(items)

    @v_args(meta=True)
    def include(self, meta, c):
        return A.Include(c[0], pos=self._p(meta))

    def params(self, c):
        return tuple(str(t) for t in c)

    @v_args(meta=True)
    def belief_decl(self, meta, c):
        return A.BeliefDecl(str(c[0]), c[1] if len(c) > 1 else (), pos=self._p(meta))

    @v_args(meta=True)
    def initial(self, meta, c):
        return A.Initial(c[0], pos=self._p(meta))

    def retry(self, c):
        return ("retry", _whole(c[0]))

    def achieve(self, c):
        return ("achieve", c[0], c[1][1] if len(c) > 1 else None)

    @v_args(meta=True)
    def goal_decl(self, meta, c):
        name, params, achieve, retry = str(c[0]), (), None, None
        for x in c[1:]:
            if isinstance(x, tuple) and x and x[0] == "achieve":
                achieve, retry = x[1], x[2]
            else:
                params = x
        return A.GoalDecl(name, params, achieve, retry, pos=self._p(meta))

    def condition(self, c):
        return ("condition", c[0])

    def priority(self, c):
        return ("priority", c[0])

    @v_args(meta=True)
    def pair(self, meta, c):
        trigger, goal = c[0], None
        condition = priority = None
        for x in c[1:]:
            if isinstance(x, tuple) and x[0] == "condition":
                condition = x[1]
            elif isinstance(x, tuple) and x[0] == "priority":
                priority = x[1]
            else:
                goal = x
        return A.Pair(trigger, goal, condition, priority, pos=self._p(meta))

    def belief_op(self, c):
        return str(c[0])

    goal_op = update_op = state = cmp_op = add_op = mul_op = belief_op

    @v_args(meta=True)
    def belief_trigger(self, meta, c):
        return A.Trigger(c[0], c[1], pos=self._p(meta))

    def failure(self, c):
        return ("error", c[0])

    def sender(self, c):
        return ("sender", str(c[0]))

    @v_args(meta=True)
    def goal_trigger(self, meta, c):
        error = c[2][1] if len(c) > 2 else None
        return A.Trigger(c[0], c[1], error=error, pos=self._p(meta))

    @v_args(meta=True)
    def pain_trigger(self, meta, c):
        return A.Trigger("pain", c[0], pos=self._p(meta))

    @v_args(meta=True)
    def message_trigger(self, meta, c):
        sender = c[1][1] if len(c) > 1 else None
        return A.Trigger("message", c[0], sender=sender, pos=self._p(meta))

    @v_args(meta=True)
    def plan(self, meta, c):
        goal, condition, body = c[0], None, c[-1]
        if len(c) == 3:
            condition = c[1][1]
        return A.Plan(goal, body, condition, pos=self._p(meta))

    def block(self, c):
        return tuple(c)

    # ---- nodes
    @v_args(meta=True)
    def guarded(self, meta, c):
        guard, node = c
        return _with_guard(node, guard, self._p(meta))

    @v_args(meta=True)
    def all_node(self, meta, c):
        return A.Block("all", c[0], pos=self._p(meta))

    @v_args(meta=True)
    def any_node(self, meta, c):
        return A.Block("any", c[0], pos=self._p(meta))

    @v_args(meta=True)
    def subgoal(self, meta, c):
        return A.SubGoal(c[0], pos=self._p(meta))

    @v_args(meta=True)
    def update(self, meta, c):
        return A.Update(c[0], c[1], pos=self._p(meta))

    @v_args(meta=True)
    def action(self, meta, c):
        return A.Action(str(c[0]), c[1], pos=self._p(meta))

    @v_args(meta=True)
    def let(self, meta, c):
        return A.Let(str(c[0]), c[1], pos=self._p(meta))

    @v_args(meta=True)
    def succeed(self, meta, c):
        return A.Succeed(pos=self._p(meta))

    @v_args(meta=True)
    def fail(self, meta, c):
        return A.Fail(c[0] if c else None, pos=self._p(meta))

    # ---- ASAF declarations
    @v_args(meta=True)
    def param(self, meta, c):
        return A.Param(str(c[0]), c[1], pos=self._p(meta))

    def level_names(self, c):
        return tuple(str(t) for t in c)

    @v_args(meta=True)
    def pain_decl(self, meta, c):
        return A.PainDecl(c[0], str(c[1]), c[2], c[3], pos=self._p(meta))

    @v_args(meta=True)
    def faulty_region(self, meta, c):
        return A.FaultyRegion(c[0], str(c[1]), c[2], c[3], c[4], pos=self._p(meta))

    @v_args(meta=True)
    def awareness_region(self, meta, c):
        return A.AwarenessRegion(_whole(c[0]), c[1], _whole(c[2]), _whole(c[3]),
                                 pos=self._p(meta))

    # ---- literals and expressions
    @v_args(meta=True)
    def literal(self, meta, c):
        state = args = None
        rest = list(c)
        if not isinstance(rest[0], Token):  # the state rule gives a plain str
            state = rest.pop(0)
        name = str(rest.pop(0))
        if rest:
            args = rest[0]
        return A.Lit(name, args, state, pos=self._p(meta))

    def args(self, c):
        return tuple(c)

    @v_args(meta=True)
    def number(self, meta, c):
        text = str(c[0])
        if re.fullmatch(r"[0-9]+", text):
            value = _whole(c[0])
        else:
            value = float(text)
            if not math.isfinite(value):
                raise _SyntaxProblem(f"the number {text} is too large", meta.line, meta.column)
        return A.Num(value, pos=self._p(meta))

    @v_args(meta=True)
    def string(self, meta, c):
        return A.Str(c[0], pos=self._p(meta))

    @v_args(meta=True)
    def var(self, meta, c):
        return A.Var(str(c[0]), pos=self._p(meta))

    @v_args(meta=True)
    def anon(self, meta, c):
        return A.Var("_", pos=self._p(meta))

    @v_args(meta=True)
    def true(self, meta, c):
        return A.Bool(True, pos=self._p(meta))

    @v_args(meta=True)
    def false(self, meta, c):
        return A.Bool(False, pos=self._p(meta))

    @v_args(meta=True)
    def neg(self, meta, c):
        return A.Unary("-", c[0], pos=self._p(meta))

    @v_args(meta=True)
    def not_op(self, meta, c):
        return A.Unary("not", c[0], pos=self._p(meta))

    @v_args(meta=True)
    def binary(self, meta, c):
        return A.Binary(c[1], c[0], c[2], pos=self._p(meta))

    @v_args(meta=True)
    def or_op(self, meta, c):
        return A.Binary("or", c[0], c[1], pos=self._p(meta))

    @v_args(meta=True)
    def and_op(self, meta, c):
        return A.Binary("and", c[0], c[1], pos=self._p(meta))


def _with_guard(node, guard, pos):
    from dataclasses import replace
    return replace(node, guard=guard, pos=pos)


def _syntax_message(err: UnexpectedInput) -> tuple[str, int, int]:
    if isinstance(err, UnexpectedCharacters):
        ch = err.char
        shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
        return f"unexpected character {shown}", err.line, err.column
    if isinstance(err, UnexpectedToken):
        tok = err.token
        expected = _describe_expected(err.accepts or err.expected)
        msg = f"unexpected {_describe_token(tok)}; expected {expected}"
        line = tok.line if tok.line is not None else getattr(err, "line", 1)
        col = tok.column if tok.column is not None else getattr(err, "column", 1)
        if tok.type == "$END":
            line, col = err.line if err.line and err.line > 0 else line, err.column
        return msg, line or 1, col or 1
    if isinstance(err, UnexpectedEOF):
        return f"unexpected end of file; expected {_describe_expected(err.expected)}", \
            err.line if err.line > 0 else 1, err.column if err.column > 0 else 1
    return str(err), getattr(err, "line", 1) or 1, getattr(err, "column", 1) or 1


def _parse_once(text: str, file: str, line0: int = 0):
    """Parse ``text``, whose first line is line ``line0 + 1`` of ``file``: (items, None),
    or (None, (message, line, column)) for its first error."""
    try:
        return _ToAst(file, line0).transform(_lark().parse(text)), None
    except UnexpectedInput as err:
        msg, line, col = _syntax_message(err)
    except VisitError as err:
        inner = err.orig_exc
        if isinstance(inner, RecursionError):
            msg, line, col = "the text nests too deeply to parse", 1, 1
        elif not isinstance(inner, _SyntaxProblem):
            raise
        else:
            msg, line, col = inner.message, inner.line, inner.column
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


_COMMENT = re.compile(r'"(?:\\.|[^"\\\n])*"|(#[^\n]*)')


def _comments(text: str) -> list[tuple[int, int, str]]:
    """(line, column, text) of every comment, skipping '#' inside strings."""
    out = []
    for lineno, line in enumerate(text.split("\n"), 1):  # as the parser counts lines
        for m in _COMMENT.finditer(line):
            if m.group(1):
                out.append((lineno, m.start(1) + 1, m.group(1)))
    return out
