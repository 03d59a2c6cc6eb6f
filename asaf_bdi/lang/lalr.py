"""A table-driven LALR(1) engine for the plan grammar.

Lark builds the parse tables from ``grammar/asaf.lark``, which stays the one definition of
the syntax. This module runs those tables in one tight loop with its own lexer, instead of
Lark's general parser and tree builder: no parse tree is built, a chain of single-child
rules (``expr`` -> ``or_e`` -> ... -> ``primary``) costs a table look-up each, and a rule's
value is built directly by the callback named after it. It is about four times faster than
Lark's LALR parser plus a Transformer on the same tables.

It keeps Lark's conventions, so that the callbacks see what a Lark Transformer would:
- anonymous string terminals (keywords, punctuation) are dropped from a rule's children,
  except in ``!`` rules, which keep every token;
- a ``?rule`` without an alias is replaced by its child when it has exactly one;
- the children of ``_``-prefixed rules (Lark's ``x*`` helpers) are spliced into the parent;
- a node's position runs from the start of its first token to the end of its last one,
  including the brackets around an inlined child.

The lexer is contextual like Lark's: a word is a keyword only where the parser state
accepts that keyword, and a name everywhere else. Unlike Lark's, it always reads a whole
word, so ``beliefx`` is one (wrong) word and never ``belief x``.
"""

from __future__ import annotations

import gc
import re
from contextlib import contextmanager
from typing import TYPE_CHECKING, Callable, Optional

if TYPE_CHECKING:
    from lark import Lark

# The regular terminals this lexer knows, with the patterns the grammar must give them.
# The engine refuses a grammar whose regular terminals differ, so the two cannot drift.
KNOWN_PATTERNS = {
    "QNAME": r"[a-z][A-Za-z0-9_]*(\.[a-z][A-Za-z0-9_]*)+",
    "NAME": r"[a-z][A-Za-z0-9_]*",
    "VAR": r"[A-Z][A-Za-z0-9_]*|_[A-Za-z0-9_]+",
    "INT": r"[0-9]+",
    "NUMBER": r"[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?",
    "STRING": '"(\\\\[nt"\\\\\\\\]|[^"\\\\\\\\\n])*"',
    "COMMENT": "#[^\n]*",
    "WS": "[ \t\r\n\f]+",
}  # as Lark holds them: the grammar's escapes of newline, tab and so on already read

# Blanks and comments before a token, and a string's characters, possessive (*+, ++,
# Python 3.11), so that a failed match never backtracks into them, and a long string is
# matched in memory of its own size (an alternation repeated per character keeps a
# backtracking entry for each; docs/performance.md has the measurement).
_SKIP = re.compile(r"(?:[ \t\r\n\f]++|#[^\n]*+)*+")
_LEX = re.compile(r'''
    (?:[ \t\r\n\f]++|\#[^\n]*+)*+
    (?: (?P<word>[a-z][A-Za-z0-9_]*(?:\.[a-z][A-Za-z0-9_]*)*|[A-Z][A-Za-z0-9_]*|_[A-Za-z0-9_]*)
  | (?P<number>[0-9]+(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?)
  | (?P<string>"(?:[^"\\\n]++|\\[nt"\\])*+")
  | (?P<punct>=>|\+!|-!|-\+|==|!=|<=|>=|[;,(){}\[\]=!+\-~<>*/%]))
''', re.X)

END = "$END"


class SyntaxProblem(Exception):
    """The first syntax error of a text: a message and where (line, column; 1-based)."""

    def __init__(self, message: str, line: int, column: int, found: str = "",
                 expected: tuple = ()):
        super().__init__(message)
        self.message, self.line, self.column = message, line, column
        self.found, self.expected = found, expected


class Located(str):
    """A token's text that remembers where it stood (numbers only: their errors are
    reported at the number, not at the rule around it)."""

    line: int
    column: int


def unescape(literal: str) -> str:
    """The value of a STRING token: the text between the quotes, with \\n, \\t, \\" and
    \\\\ replaced."""
    body = literal[1:-1]
    if "\\" not in body:
        return body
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


@contextmanager
def gc_paused():
    """Pause the cyclic garbage collector for a block that allocates hundreds of thousands
    of long-lived objects and next to no cycles (parsing, compiling a program): each
    collection would walk them all, a fifth of the time on a 1 MB plan."""
    paused = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if paused:
            gc.enable()


# rule kinds
_UNIT, _EXPAND, _SPLICE, _BUILD, _EMPTY = range(5)


TABLES_FORMAT = 1  # the layout of :func:`tables`; a cache of another layout is rebuilt


def tables(lark: "Lark") -> dict:
    """What the engine needs of Lark's parser for a grammar, as plain data (strings, whole
    numbers, lists and mappings, so that it can be kept as JSON): the terminals, the LALR
    action and goto tables, and each rule's shape."""
    table = lark.parser.parser._parse_table
    rules: list = []
    index: dict = {}
    actions, goto = [], []
    for state, acts in table.states.items():
        act_row, goto_row = {}, {}
        for sym, (action, arg) in acts.items():
            sym = str(sym)  # Lark's names are Token objects, slower as dict keys
            if action.name == "Shift":
                (act_row if sym.isupper() or sym == END else goto_row)[sym] = arg
            elif sym.isupper() or sym == END:
                if arg not in index:
                    index[arg] = len(rules)
                    rules.append(arg)
                act_row[sym] = ~index[arg]
        actions.append([state, act_row])
        goto.append([state, goto_row])
    (start,) = table.start_states.values()

    def shape(rule) -> list:
        keep_all = rule.options.keep_all_tokens
        keep = [2 if (not s.is_term and s.name.startswith("_")) else
                0 if (s.is_term and s.filter_out and not keep_all) else 1
                for s in rule.expansion]
        return [len(rule.expansion), str(rule.origin.name), keep,
                bool(rule.options.expand1 and not rule.alias),
                str(rule.alias) if rule.alias else None]

    return {"format": TABLES_FORMAT,
            "terminals": [[t.name, t.pattern.type, t.pattern.value] for t in lark.terminals],
            "start": start, "accept": next(iter(table.end_states.values())),
            "actions": actions, "goto": goto, "rules": [shape(r) for r in rules]}


class Engine:
    """LALR tables for one grammar (from :func:`tables`), run by :meth:`parse`."""

    def __init__(self, data: dict, callbacks: dict[str, Callable]):
        terminals = {name: (kind, value) for name, kind, value in data["terminals"]}
        regular = {name: value for name, (kind, value) in terminals.items() if kind == "re"}
        if regular != KNOWN_PATTERNS:
            raise ValueError("the grammar's regular terminals are not the ones the lexer "
                             f"reads: {sorted(set(regular.items()) ^ set(KNOWN_PATTERNS.items()))}")
        self.keywords: dict[str, str] = {}  # word -> terminal name
        self.puncts: dict[str, str] = {}  # punctuation -> terminal name
        for name, (kind, value) in terminals.items():
            if kind == "str" and value != "_":
                (self.keywords if re.fullmatch(r"[a-z_]+", value) else self.puncts)[value] = name
        self.texts = {name: text for table in (self.keywords, self.puncts)
                      for text, name in table.items()}  # terminal name -> its text
        for text in self.puncts:
            if not _LEX.fullmatch(text):
                raise ValueError(f"the lexer cannot read the grammar's terminal {text!r}")
        # the shorter punctuation to try when the longer is not expected: "=>" -> "="
        self.fallback = {p: [p[:k] for k in range(len(p), 0, -1) if p[:k] in self.puncts]
                         for p in self.puncts}
        self.start = data["start"]
        self.accept_state = data["accept"]
        self.actions: dict[int, dict[str, int]] = {s: row for s, row in data["actions"]}
        self.goto: dict[int, dict[str, int]] = {s: row for s, row in data["goto"]}
        self.rules = [self._rule(r, callbacks) for r in data["rules"]]

    @staticmethod
    def _rule(shape, callbacks):
        """(kind, length, origin, keep, callback) for one grammar rule. ``keep`` lists, for
        each symbol of the expansion, 0 (drop), 1 (keep) or 2 (splice its children)."""
        n, origin, keep, expand1, alias = shape
        keep = tuple(keep)
        if n == 0:
            kind = _EMPTY
        elif origin.startswith("_"):
            kind = _SPLICE
        elif expand1 and n == 1 and keep == (1,):
            kind = _UNIT
        elif expand1 and keep.count(1) == 1 and 2 not in keep:
            kind = _EXPAND
        else:
            kind = _BUILD
        name = alias or origin
        callback = callbacks.get(name)
        if kind in (_BUILD, _EMPTY) and callback is None:
            raise ValueError(f"no callback for the grammar rule {name!r}")
        return kind, n, origin, keep, callback

    # ---- the loop

    def parse(self, text: str, make_pos: Callable):
        """The value of the start rule for ``text``. ``make_pos(line, column, end_line,
        end_column)`` gives a node's position. Raises :class:`SyntaxProblem` at the first
        error; the callbacks may raise it too.

        The cyclic garbage collector is paused meanwhile (see :func:`gc_paused`)."""
        with gc_paused():
            return self._parse(text, make_pos)

    def _parse(self, text: str, make_pos: Callable):
        actions, goto, rules = self.actions, self.goto, self.rules
        keywords, puncts, fallback = self.keywords, self.puncts, self.fallback
        lex, skip = _LEX.match, _SKIP.match
        states = [self.start]
        values: list = []
        spans: list = []  # (line, column, end_line, end_column) of each value
        pos, size = 0, len(text)
        line, line_start = 1, 0
        last = None  # span of the last token read
        while True:
            # ---- read one token: (kind, value, span), skipping blanks and comments first
            m = lex(text, pos)
            if m is None:  # nothing but blanks and comments, or a character of no token
                pos = skip(text, pos).end()
                newlines = text.count("\n", 0, pos) - line + 1
                if newlines:
                    line += newlines
                    line_start = text.rfind("\n", 0, pos) + 1
                if pos < size:
                    ch = text[pos]
                    shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
                    raise SyntaxProblem(f"unexpected character {shown}", line,
                                        pos - line_start + 1)
                kind, value, width = END, "", 0
                span = (last[0], last[1], last[0], last[1]) if last else (1, 1, 1, 1)
            else:
                group = m.lastgroup
                start = m.start(group)
                if start > pos:
                    newlines = text.count("\n", pos, start)
                    if newlines:
                        line += newlines
                        line_start = text.rfind("\n", pos, start) + 1
                    pos = start
                value = m.group(group)
                width = len(value)
                row = actions[states[-1]]
                if group == "word":
                    first = value[0]
                    if "." in value:
                        kind = "QNAME"
                    elif first == "_":
                        kind = "UNDERSCORE" if width == 1 else "VAR"
                    elif first.isupper():
                        kind = "VAR"
                    else:
                        kind = keywords.get(value)
                        if kind is None or kind not in row:
                            kind = "NAME"
                elif group == "number":
                    kind = "INT" if "INT" in row and value.isdigit() else "NUMBER"
                    value = Located(value)
                    value.line, value.column = line, pos - line_start + 1
                elif group == "string":
                    kind = "STRING"
                else:
                    for candidate in fallback[value]:
                        if puncts[candidate] in row:
                            value = candidate
                            break
                    width = len(value)
                    kind = puncts[value]
                column = pos - line_start + 1
                span = (line, column, line, column + width)
            # ---- feed it: reduce while the table says so, then shift
            while True:
                code = actions[states[-1]].get(kind)
                if code is None:
                    raise self._unexpected(states, kind, value, span)
                if code >= 0:
                    states.append(code)
                    values.append(unescape(value) if kind == "STRING" else value)
                    spans.append(span)
                    break
                rkind, n, origin, keep, callback = rules[~code]
                if rkind == _UNIT:  # the value and its span stay; only the state moves
                    del states[-1]
                    states.append(goto[states[-1]][origin])
                    continue
                if n:
                    kids = values[-n:]
                    first_span, last_span = spans[-n], spans[-1]
                    rspan = (first_span[0], first_span[1], last_span[2], last_span[3])
                    del values[-n:], spans[-n:], states[-n:]
                else:
                    kids, rspan = [], None
                if rkind == _EXPAND:
                    result = kids[keep.index(1)]
                elif rkind == _SPLICE and keep[0] == 2:  # x* grows one item at a time
                    result = kids[0]
                    for k, v in zip(keep[1:], kids[1:]):
                        if k == 1:
                            result.append(v)
                        elif k == 2:
                            result.extend(v)
                else:
                    children = []
                    for k, v in zip(keep, kids):
                        if k == 1:
                            children.append(v)
                        elif k == 2:
                            children.extend(v)
                    if rkind == _SPLICE:
                        result = children
                    else:
                        result = callback(make_pos(*rspan) if rspan else None, children)
                if rspan is None:
                    rspan = last or (1, 1, 1, 1)
                states.append(goto[states[-1]][origin])
                values.append(result)
                spans.append(rspan)
                if kind == END and states[-1] == self.accept_state:
                    return result
            last = span
            pos += width

    # ---- errors

    def accepts(self, states: list, kind: str) -> bool:
        """Whether the parser in ``states`` would shift a token of type ``kind``."""
        states = list(states)
        while True:
            code = self.actions[states[-1]].get(kind)
            if code is None:
                return False
            if code >= 0:
                return True
            _, n, origin, _, _ = self.rules[~code]
            if n:
                del states[-n:]
            states.append(self.goto[states[-1]][origin])
            if kind == END and states[-1] == self.accept_state:
                return True

    def _unexpected(self, states, kind, value, span) -> SyntaxProblem:
        row = self.actions[states[-1]]
        expected = tuple(sorted(t for t in row if self.accepts(states, t))) or tuple(sorted(row))
        found = "end of file" if kind == END else repr(str(value))
        return SyntaxProblem("", span[0], span[1], found, expected)
