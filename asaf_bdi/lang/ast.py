"""Typed, frozen AST of the plan language.

Every node carries its source position in ``pos``; positions never take part in
equality, so ``parse(fmt(ast)) == ast`` compares structure only.

Invariants the parser guarantees (and the formatter relies on):
- ``Num.value`` is never negative: ``-1.5`` is ``Unary("-", Num(1.5))``.
- ``Var("_")`` is the anonymous variable.
- ``Lit`` is a literal *or* a bare name; what it means depends on where it stands
  (a belief query in a condition, an atom in a value position, a builtin call).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Union


@dataclass(frozen=True)
class Pos:
    file: str
    line: int
    column: int
    end_line: int
    end_column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


def _pos() -> Optional[Pos]:
    return field(default=None, compare=False, repr=False)




# ---- expressions ----------------------------------------------------------------------

@dataclass(frozen=True)
class Num:
    value: Union[int, float]
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Str:
    value: str
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Bool:
    value: bool
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Var:
    name: str
    pos: Optional[Pos] = _pos()

    @property
    def anonymous(self) -> bool:
        return self.name == "_"


@dataclass(frozen=True)
class Lit:
    """``state? name(args)?``: a belief literal, a goal, an atom or a builtin call."""

    name: str
    args: Optional[tuple["Expr", ...]] = None  # None: written without parentheses
    state: Optional[str] = None  # "current" | "prediction" | "special" | None (written without)
    pos: Optional[Pos] = _pos()

    @property
    def arity(self) -> int:
        return len(self.args) if self.args else 0


@dataclass(frozen=True)
class Unary:
    op: str  # "-" | "not"
    operand: "Expr"
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Binary:
    op: str  # or and == != < <= > >= + - * / %
    left: "Expr"
    right: "Expr"
    pos: Optional[Pos] = _pos()

    # Equality and hashing walk a chain's left spine (``V + V + ...``) in a loop: the
    # generated ones recurse once per operator, and a long chain would exhaust the stack.
    def spine(self) -> tuple:
        """(the leftmost operand, [(op, right), ...] from the last operator back)."""
        e, rights = self, []
        while isinstance(e, Binary):
            rights.append((e.op, e.right))
            e = e.left
        return e, rights

    def __eq__(self, other) -> bool:
        if other.__class__ is not Binary:
            return NotImplemented
        a, b = self, other
        while a.__class__ is Binary and b.__class__ is Binary:
            if a is b:
                return True
            if a.op != b.op or a.right != b.right:
                return False
            a, b = a.left, b.left
        return a == b

    def __hash__(self) -> int:
        first, rights = self.spine()
        h = hash(first)
        for op, right in reversed(rights):
            h = hash((h, op, right))
        return h


Expr = Union[Num, Str, Bool, Var, Lit, Unary, Binary]


# ---- intention nodes (plan bodies) ----------------------------------------------------

@dataclass(frozen=True)
class Block:
    kind: str  # "all" | "any"
    body: tuple["Node", ...]
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class SubGoal:
    goal: Lit
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Update:
    op: str  # "+" add, "-" remove, "-+" replace
    belief: Lit
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Action:
    name: str  # qualified: plugin.action
    args: tuple[Expr, ...]
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Let:
    var: str
    value: Expr
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Succeed:
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Fail:
    message: Optional[Expr] = None
    guard: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


Node = Union[Block, SubGoal, Update, Action, Let, Succeed, Fail]


# ---- top-level items ------------------------------------------------------------------

@dataclass(frozen=True)
class Include:
    path: str
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class BeliefDecl:
    name: str
    params: tuple[str, ...] = ()
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Initial:
    belief: Lit
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class GoalDecl:
    name: str
    params: tuple[str, ...] = ()
    achieve: Optional[Expr] = None  # declarative goal: held until this condition holds
    retry: Optional[int] = None  # extra plan attempts for an achieve goal (None: no limit)
    pos: Optional[Pos] = _pos()
    maintain: Optional[Expr] = None  # `while`: must hold while the goal is pursued


@dataclass(frozen=True)
class Trigger:
    kind: str  # "+" "-" "~" (belief), "+!" "-!" (goal), "pain", "message"
    literal: Lit
    error: Optional[tuple[Expr, ...]] = None  # -!g with error(Kind, Message, Action, Where)
    sender: Optional[str] = None  # message ... from Var
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Pair:
    trigger: Trigger
    goal: Lit
    condition: Optional[Expr] = None
    priority: Optional[Expr] = None
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class Plan:
    goal: Lit
    body: tuple[Node, ...]
    condition: Optional[Expr] = None
    pos: Optional[Pos] = _pos()
    maintain: Optional[Expr] = None  # `while`: must hold while the plan runs


@dataclass(frozen=True)
class Param:
    name: str
    value: Expr
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class PainDecl:
    code: str
    pain_class: str
    levels: tuple[str, ...]
    meaning: str
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class FaultyRegion:
    joint: str
    side: str  # positive | negative | both
    low: Expr
    medium: Expr
    high: Expr
    pos: Optional[Pos] = _pos()


@dataclass(frozen=True)
class AwarenessRegion:
    number: int
    name: str
    cdv_from: int
    cdv_to: int
    pos: Optional[Pos] = _pos()


Item = Union[Include, BeliefDecl, Initial, GoalDecl, Pair, Plan, Param, PainDecl,
             FaultyRegion, AwarenessRegion]


@dataclass(frozen=True)
class Module:
    """One parsed ``.plan`` file."""

    items: tuple[Item, ...]
    file: str = field(default="<string>", compare=False)


def fmt_string(value: str) -> str:
    """A string as the plan language writes it: quoted, with its escapes."""
    out = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{out}"'
