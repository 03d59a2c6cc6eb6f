"""AST -> canonical source (``asaf-bdi fmt``). Comments from the original text are kept.

The output always parses back to an equal AST: ``parse(fmt(ast)) == ast``.
"""

from __future__ import annotations

from typing import Iterable, Optional, Sequence

from . import ast as A
from .ast import fmt_string

INDENT = "    "

# Binding strength of each operator; a child is parenthesised when it binds less tightly.
_PREC = {"or": 1, "and": 2, "not": 3,
         "==": 4, "!=": 4, "<": 4, "<=": 4, ">": 4, ">=": 4,
         "+": 5, "-": 5, "*": 6, "/": 6, "%": 6}
_UNARY_MINUS = 7
_ATOM = 8


def fmt_number(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exp = text.split("e")
        text = f"{mantissa}.0e{exp}"
    return text


def _prec(e: A.Expr) -> int:
    if isinstance(e, A.Binary):
        return _PREC[e.op]
    if isinstance(e, A.Unary):
        return _PREC["not"] if e.op == "not" else _UNARY_MINUS
    return _ATOM


def fmt_expr(e: A.Expr, need: int = 0) -> str:
    text = _expr(e)
    return f"({text})" if _prec(e) < need else text


def _expr(e: A.Expr) -> str:
    if isinstance(e, A.Num):
        return fmt_number(e.value)
    if isinstance(e, A.Str):
        return fmt_string(e.value)
    if isinstance(e, A.Bool):
        return "true" if e.value else "false"
    if isinstance(e, A.Var):
        return e.name
    if isinstance(e, A.Lit):
        return fmt_literal(e)
    if isinstance(e, A.Unary):
        if e.op == "not":
            return "not " + fmt_expr(e.operand, _PREC["not"])
        return "-" + fmt_expr(e.operand, _UNARY_MINUS)
    if isinstance(e, A.Binary):
        p = _PREC[e.op]
        if p == 4:  # comparisons do not chain
            return f"{fmt_expr(e.left, 5)} {e.op} {fmt_expr(e.right, 5)}"
        # a chain of operators of one precedence (``V + V - V``) is a left spine: walked
        # in a loop, so that a chain of any length is formatted without recursing down it
        rights = []
        while isinstance(e, A.Binary) and _PREC[e.op] == p:
            rights.append((e.op, e.right))
            e = e.left
        parts = [fmt_expr(e, p)]
        for op, right in reversed(rights):
            parts.append(f"{op} {fmt_expr(right, p + 1)}")
        return " ".join(parts)
    raise TypeError(f"not an expression: {e!r}")


def fmt_args(args: Optional[Sequence[A.Expr]]) -> str:
    if args is None:
        return ""
    return "(" + ", ".join(fmt_expr(a) for a in args) + ")"


def fmt_literal(lit: A.Lit) -> str:
    head = f"{lit.state} " if lit.state else ""
    return f"{head}{lit.name}{fmt_args(lit.args)}"


def fmt_trigger(t: A.Trigger) -> str:
    if t.kind == "pain":
        return "pain " + fmt_literal(t.literal)
    if t.kind == "message":
        return "message " + fmt_literal(t.literal) + (f" from {t.sender}" if t.sender else "")
    text = t.kind + fmt_literal(t.literal)
    if t.error is not None:
        text += " with error" + fmt_args(t.error)
    return text


class _Writer:
    def __init__(self, comments: Iterable[tuple[int, int, str]]):
        self.lines: list[str] = []
        self.comments = sorted(comments)
        self.next = 0
        self.last_src: Optional[int] = None  # the source line written last

    def emit(self, depth: int, text: str) -> None:
        self.lines.append(INDENT * depth + text if text else "")

    def blank(self) -> None:
        if self.lines and self.lines[-1] != "":
            self.lines.append("")

    def leading(self, depth: int, before_line: Optional[int]) -> None:
        """Write the comments that stand before ``before_line``. Where the source had
        blank lines (between code and comments, or code and code) one blank line stays."""
        while self.next < len(self.comments) and (
                before_line is None or self.comments[self.next][0] < before_line):
            line, _, text = self.comments[self.next]
            if self.last_src is not None and line - self.last_src > 1:
                self.blank()
            self.emit(depth, text)
            self.last_src = line
            self.next += 1
        if before_line is not None and self.last_src is not None and before_line - self.last_src > 1:
            self.blank()

    def opened(self, pos: Optional[A.Pos]) -> None:
        """A block's first line is written: blank lines inside count from it."""
        if pos is not None:
            self.last_src = pos.line

    def done(self, pos: Optional[A.Pos]) -> None:
        if pos is not None:
            self.last_src = pos.end_line

    def trailing(self, pos: Optional[A.Pos]) -> None:
        """Append a comment that followed the node on its last line."""
        if pos is None or not self.lines:
            return
        if self.next < len(self.comments):
            line, col, text = self.comments[self.next]
            if line == pos.end_line and col >= pos.end_column:
                self.lines[-1] += "  " + text
                self.next += 1


def _guard(node) -> str:
    return f"[{fmt_expr(node.guard)}] " if node.guard is not None else ""


def _stmt(w: _Writer, node: A.Node, depth: int) -> None:
    pos = node.pos
    w.leading(depth, pos.line if pos else None)
    g = _guard(node)
    if isinstance(node, A.Block):
        w.emit(depth, f"{g}{node.kind} {{")
        w.opened(pos)
        _body(w, node.body, depth + 1, pos)
        w.emit(depth, "}")
        w.trailing(pos)
        w.done(pos)
        return
    elif isinstance(node, A.SubGoal):
        w.emit(depth, f"{g}!{fmt_literal(node.goal)};")
    elif isinstance(node, A.Update):
        w.emit(depth, f"{g}{node.op}{fmt_literal(node.belief)};")
    elif isinstance(node, A.Action):
        w.emit(depth, f"{g}{node.name}{fmt_args(node.args)};")
    elif isinstance(node, A.Let):
        w.emit(depth, f"{g}let {node.var} = {fmt_expr(node.value)};")
    elif isinstance(node, A.Succeed):
        w.emit(depth, f"{g}succeed;")
    elif isinstance(node, A.Fail):
        msg = f"({fmt_expr(node.message)})" if node.message is not None else ""
        w.emit(depth, f"{g}fail{msg};")
    else:
        raise TypeError(f"not a plan node: {node!r}")
    w.trailing(pos)
    w.done(pos)


def _body(w: _Writer, body: Sequence[A.Node], depth: int, owner: Optional[A.Pos]) -> None:
    for node in body:
        _stmt(w, node, depth)
    if owner is not None:
        w.leading(depth, owner.end_line)


def _params(params: Sequence[str]) -> str:
    return "(" + ", ".join(params) + ")" if params else ""


def fmt_item(w: _Writer, item: A.Item) -> None:
    pos = item.pos
    w.leading(0, pos.line if pos else None)
    if isinstance(item, A.Include):
        w.emit(0, f"include {fmt_string(item.path)};")
    elif isinstance(item, A.BeliefDecl):
        w.emit(0, f"belief {item.name}{_params(item.params)};")
    elif isinstance(item, A.Initial):
        w.emit(0, f"initial {fmt_literal(item.belief)};")
    elif isinstance(item, A.GoalDecl):
        text = f"goal {item.name}{_params(item.params)}"
        if item.achieve is not None:
            text += f" achieve {fmt_expr(item.achieve)}"
            if item.retry is not None:
                text += f" retry {item.retry}"
        if item.maintain is not None:
            text += f" while {fmt_expr(item.maintain)}"
        w.emit(0, text + ";")
    elif isinstance(item, A.Pair):
        text = f"on {fmt_trigger(item.trigger)}"
        if item.condition is not None:
            text += f" if {fmt_expr(item.condition)}"
        text += f" => {fmt_literal(item.goal)}"
        if item.priority is not None:
            text += f" priority {fmt_expr(item.priority)}"
        w.emit(0, text + ";")
    elif isinstance(item, A.Plan):
        head = f"plan {fmt_literal(item.goal)}"
        if item.condition is not None:
            head += f" if {fmt_expr(item.condition)}"
        if item.maintain is not None:
            head += f" while {fmt_expr(item.maintain)}"
        w.emit(0, head + " {")
        w.opened(pos)
        _body(w, item.body, 1, pos)
        w.emit(0, "}")
    elif isinstance(item, A.Param):
        w.emit(0, f"param {item.name} = {fmt_expr(item.value)};")
    elif isinstance(item, A.PainDecl):
        w.emit(0, f"pain {fmt_string(item.code)} {item.pain_class} levels "
                  f"{', '.join(item.levels)} {fmt_string(item.meaning)};")
    elif isinstance(item, A.FaultyRegion):
        w.emit(0, f"faulty_region {fmt_string(item.joint)} {item.side} low {fmt_expr(item.low)} "
                  f"medium {fmt_expr(item.medium)} high {fmt_expr(item.high)};")
    elif isinstance(item, A.AwarenessRegion):
        w.emit(0, f"awareness_region {item.number} {fmt_string(item.name)} "
                  f"cdv {item.cdv_from} to {item.cdv_to};")
    else:
        raise TypeError(f"not a top-level item: {item!r}")
    w.trailing(pos)
    w.done(pos)


def fmt(module: A.Module, comments: Iterable[tuple[int, int, str]] = ()) -> str:
    """Canonical text of a module. A blank line separates plans and kinds of declaration."""
    w = _Writer(comments)
    previous = None
    for item in module.items:
        kind = type(item)
        if previous is not None and (kind is A.Plan or previous is A.Plan or kind is not previous):
            w.blank()
        fmt_item(w, item)
        previous = kind
    w.leading(0, None)
    text = "\n".join(w.lines)
    return text + "\n" if text else ""
