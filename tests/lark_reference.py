"""Lark's own parser and tree, turned into the AST by the same callbacks as the engine.

The tests compare ``asaf_bdi.lang.lalr.Engine`` with it: Lark's LALR parser over the same
grammar is the reference for what a text means and where each node stands."""

from __future__ import annotations

import dataclasses

from lark import Token
from lark.exceptions import UnexpectedInput, VisitError

from asaf_bdi.lang import ast as A
from asaf_bdi.lang import parser as P
from asaf_bdi.lang.lalr import Located, SyntaxProblem, unescape


def reference(text: str, file: str = "f"):
    """The items of ``text`` as Lark parses them; raises Lark's UnexpectedInput or the
    callbacks' SyntaxProblem."""
    build = P._Build()

    def walk(node):
        if isinstance(node, Token):
            if node.type == "STRING":
                return unescape(str(node))
            if node.type in ("INT", "NUMBER"):
                value = Located(str(node))
                value.line, value.column = node.line, node.column
                return value
            return str(node)
        kids = [walk(c) for c in node.children]
        m = node.meta
        pos = None if getattr(m, "empty", True) else A.Pos(file, m.line, m.column,
                                                          m.end_line, m.end_column)
        return getattr(build, node.data)(pos, kids)
    return walk(P._lark().parse(text))


def engine(text: str, file: str = "f"):
    return P._engine().parse(text, lambda *span: A.Pos(file, *span))


def positions(node, out=None) -> list:
    """Every node's type and full position, depth first (equality of the AST ignores
    positions; this does not)."""
    out = [] if out is None else out
    if dataclasses.is_dataclass(node):
        pos = node.pos
        out.append((type(node).__name__, pos and (pos.line, pos.column, pos.end_line,
                                                  pos.end_column)))
        for f in dataclasses.fields(node):
            if f.name != "pos":
                positions(getattr(node, f.name), out)
    elif isinstance(node, (list, tuple)):
        for x in node:
            positions(x, out)
    return out


def outcome(fn, text: str):
    """("ok", items, positions) or ("error", line, column) of one parser on ``text``."""
    try:
        items = fn(text)
    except SyntaxProblem as err:
        return ("error", err.line, err.column)
    except VisitError as err:
        return ("error", err.orig_exc.line, err.orig_exc.column)
    except UnexpectedInput as err:
        return ("error", err.line, err.column)
    return ("ok", items, positions(items))
