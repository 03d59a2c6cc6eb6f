"""What a checked program names, and where: the language server's model of a plan.

An :class:`Index` is built from a loaded :class:`~asaf_bdi.program.Program` and the
registry it was checked against. It lists every *occurrence* of a name the editor can
act on (a goal, a belief, an action, an include, a param, a pain code or pain event) with
its range, and answers the editor's questions in the program's own terms: what is here
(hover), where is it declared (definition), where else is it used (references), what
could be written here (completion), and what a file declares (document symbols).

Positions are the checker's: 1-based lines and columns counted in characters, an end
column one past the last character. The server converts them to the editor's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterator, Optional

from ..core.compile import BUILTINS, RANDOM_BUILTINS
from ..lang import ast as A
from ..lang.checker import ASAF_PARAMS, PARAM_DOCS
from ..lang.formatter import fmt, fmt_expr, fmt_literal, fmt_string, fmt_trigger
from .textmate import grammar_keywords

RESERVED = set(BUILTINS) | set(RANDOM_BUILTINS)

@dataclass(frozen=True)
class Occurrence:
    kind: str  # goal | belief | action | include | param | pain_code | pain_event
    name: str
    file: str
    line: int
    column: int
    end_line: int
    end_column: int
    role: str = "use"  # "decl" (a declaration), "plan" (a plan's head), "use"
    arity: int = 0
    target: str = ""  # an include: the file it loaded

    def covers(self, file: str, line: int, column: int) -> bool:
        if file != self.file or not (self.line <= line <= self.end_line):
            return False
        if line == self.line and column < self.column:
            return False
        return not (line == self.end_line and column > self.end_column)


def written_as(kind: str, name: str) -> str:
    """How a name is written in the source: a string's between its quotes, escaped."""
    return fmt_string(name)[1:-1] if kind in ("pain_code", "include") else name


class Index:
    """Occurrences and declarations of one program (its root file and every include)."""

    def __init__(self, program, registry) -> None:
        self.program = program
        self.registry = registry
        self.sources = program.sources
        self.occurrences: list[Occurrence] = []
        self.items_by_file: dict[str, list] = {}
        self.goal_decls: dict[str, A.GoalDecl] = {}
        self.belief_decls: dict[str, A.BeliefDecl] = {}
        self.params: dict[str, A.Param] = {}
        self.pain_codes: dict[str, A.PainDecl] = {}
        self.comments: dict[tuple[str, int], str] = {}
        self._include_targets: dict[tuple, str] = {}
        self._codes = {it.code for it in program.items if isinstance(it, A.PainDecl)}
        loaded = program.loaded
        if loaded is not None:
            for file, found in loaded.comments.items():
                for line, _col, text in found:
                    self.comments[(file, line)] = text.lstrip("#").strip()
            for file, edges in loaded.includes.items():
                for item, target in edges:
                    self._include_targets[(file, item.pos.line, item.pos.column)] = target
        for item in program.items:
            if item.pos is not None:
                self.items_by_file.setdefault(item.pos.file, []).append(item)
            self._item(item)

    # ---- building
    def _add(self, kind: str, name: str, pos: Optional[A.Pos], role: str = "use",
             arity: int = 0, after: str = "", target: str = "") -> None:
        """Record ``name`` at its place: the first time it is written at or after ``pos``'s
        start (after the word ``after``, when given), else the whole of ``pos``. A string's
        name (a pain code, an include's path) is looked for as written, escapes and all."""
        if pos is None:
            return
        written = written_as(kind, name)
        text = self.sources.line(pos.file, pos.line)
        start = pos.column - 1
        if after:
            m = re.compile(rf"\b{re.escape(after)}\b").search(text, start)
            if m:
                start = m.end()
        i = text.find(written, start)
        if i >= 0:
            occ = Occurrence(kind, name, pos.file, pos.line, i + 1, pos.line,
                             i + 1 + len(written), role, arity, target)
        else:
            occ = Occurrence(kind, name, pos.file, pos.line, pos.column, pos.end_line,
                             pos.end_column, role, arity, target)
        self.occurrences.append(occ)

    def _item(self, it) -> None:
        if isinstance(it, A.Include):
            key = (it.pos.file, it.pos.line, it.pos.column) if it.pos else None
            self._add("include", it.path, it.pos, target=self._include_targets.get(key, ""))
        elif isinstance(it, A.BeliefDecl):
            self.belief_decls.setdefault(it.name, it)
            self._add("belief", it.name, it.pos, "decl", len(it.params), after="belief")
        elif isinstance(it, A.Initial):
            self._lit("belief", it.belief)
        elif isinstance(it, A.GoalDecl):
            self.goal_decls.setdefault(it.name, it)
            self._add("goal", it.name, it.pos, "decl", len(it.params), after="goal")
            self._cond(it.achieve)
            self._cond(it.maintain)
        elif isinstance(it, A.Pair):
            self._trigger(it.trigger)
            self._cond(it.condition)
            self._lit("goal", it.goal)
            self._value(it.priority)
        elif isinstance(it, A.Plan):
            self._lit("goal", it.goal, "plan")
            self._cond(it.condition)
            self._cond(it.maintain)
            self._body(it.body)
        elif isinstance(it, A.Param):
            self.params.setdefault(it.name, it)
            self._add("param", it.name, it.pos, "decl", after="param")
            self._value(it.value)
        elif isinstance(it, A.PainDecl):
            self.pain_codes.setdefault(it.code, it)
            self._add("pain_code", it.code, it.pos, "decl", after="pain")

    def _trigger(self, t: A.Trigger) -> None:
        if t.kind in ("+", "-", "~"):
            self._lit("belief", t.literal)
        elif t.kind in ("+!", "-!"):
            self._lit("goal", t.literal)
        elif t.kind == "pain":
            self._add("pain_event", t.literal.name, t.literal.pos, arity=t.literal.arity)
            for a in t.literal.args or ():  # a string here is a pain code, known or not
                if isinstance(a, A.Str):
                    self._add("pain_code", a.value, a.pos)
                else:
                    self._value(a)
        else:
            self._args(t.literal.args)
        for e in t.error or ():
            self._value(e)

    def _lit(self, kind: str, lit: A.Lit, role: str = "use") -> None:
        self._add(kind, lit.name, lit.pos, role, lit.arity, after=lit.state or "")
        self._args(lit.args)

    def _args(self, args) -> None:
        for a in args or ():
            self._value(a)

    def _cond(self, e) -> None:
        """An expression where a literal is a belief query."""
        self._walk(e, True)

    def _value(self, e) -> None:
        """An expression where a literal is an atom or a builtin call."""
        self._walk(e, False)

    def _walk(self, e, query: bool) -> None:
        """Every name in an expression, left to right, with a stack of its own rather than
        a call per operator (a chain of any length); ``query``: a literal here is a
        belief query."""
        todo = [(e, query)]
        while todo:
            e, query = todo.pop()
            if e is None:
                continue
            if isinstance(e, A.Lit):
                if query and not (e.state is None and e.name in RESERVED):
                    self._lit("belief", e)
                else:
                    self._args(e.args)
            elif isinstance(e, A.Str):
                if e.value in self._codes:
                    self._add("pain_code", e.value, e.pos)
            elif isinstance(e, A.Unary):  # under not, a literal is a query again
                todo.append((e.operand, e.op == "not"))
            elif isinstance(e, A.Binary):  # under and/or too; under the others, values
                side = e.op in ("and", "or")
                todo.append((e.right, side))
                todo.append((e.left, side))

    def _body(self, body) -> None:
        for n in body:
            self._cond(getattr(n, "guard", None))
            if isinstance(n, A.Block):
                self._body(n.body)
            elif isinstance(n, A.SubGoal):
                self._lit("goal", n.goal)
            elif isinstance(n, A.Update):
                self._lit("belief", n.belief)
            elif isinstance(n, A.Action):
                self._add("action", n.name, n.pos, arity=len(n.args))
                self._args(n.args)
            elif isinstance(n, A.Let):
                self._value(n.value)
            elif isinstance(n, A.Fail):
                self._value(n.message)

    # ---- questions
    def at(self, file: str, line: int, column: int) -> Optional[Occurrence]:
        """The innermost occurrence at that place (None: nothing the editor can act on)."""
        best = None
        for occ in self.occurrences:
            if occ.covers(file, line, column):
                if best is None or (occ.end_column - occ.column) < (best.end_column - best.column):
                    best = occ
        return best

    def references(self, occ: Occurrence, include_declaration: bool = True) -> list[Occurrence]:
        out = [o for o in self.occurrences
               if o.kind == occ.kind and o.name == occ.name
               and (include_declaration or o.role == "use")]
        return sorted(out, key=lambda o: (o.file, o.line, o.column))

    def definitions(self, occ: Occurrence) -> list[Occurrence]:
        """A goal: its plans (their heads), else its declaration. Any other name: its
        declarations. An include: nothing here (the server opens the file)."""
        same = [o for o in self.occurrences if o.kind == occ.kind and o.name == occ.name]
        if occ.kind == "goal":
            plans = [o for o in same if o.role == "plan"]
            return plans or [o for o in same if o.role == "decl"]
        return [o for o in same if o.role == "decl"]

    def hover(self, occ: Occurrence) -> str:
        """Markdown: what the name at that place is, in the program's and plugins' words."""
        return getattr(self, f"_hover_{occ.kind}")(occ)

    def _code(self, text: str) -> str:
        return f"```asaf\n{text.rstrip()}\n```"

    def _declared_at(self, item) -> str:
        return f"declared at `{item.pos}`" if item.pos is not None else ""

    def _comment(self, item) -> str:
        return self.comments.get((item.pos.file, item.pos.line), "") if item.pos else ""

    def _hover_action(self, occ: Occurrence) -> str:
        spec = self.registry.actions.get(occ.name)
        if spec is None:
            return self._code(occ.name) + "\n\nno installed plugin declares this action"
        return f"{self._code(spec.signature())}\n\n{spec.doc}\n\naction of plugin `{spec.plugin}`"

    def _hover_belief(self, occ: Occurrence) -> str:
        decl = self.belief_decls.get(occ.name)
        parts = []
        if decl is not None:
            params = f"({', '.join(decl.params)})" if decl.params else ""
            text = self._code(f"belief {decl.name}{params};")
            note = self._comment(decl)
            parts.append(text + (f"\n\n{note}" if note else "") + f"\n\n{self._declared_at(decl)}")
        for (name, _arity), spec in sorted(self.registry.percepts.items()):
            if name == occ.name:
                params = ", ".join(spec.params)
                parts.append(f"{self._code(f'{name}({params})')}\n\n"
                             f"{spec.doc}\n\npercept of plugin `{spec.plugin}`")
        return "\n\n---\n\n".join(parts) or self._code(occ.name) + "\n\nnot declared"

    def _hover_goal(self, occ: Occurrence) -> str:
        decl = self.goal_decls.get(occ.name)
        plans = [o for o in self.occurrences
                 if o.kind == "goal" and o.name == occ.name and o.role == "plan"]
        head = (fmt(A.Module((decl,))) if decl is not None else f"goal {occ.name}")
        where = f"\n\n{self._declared_at(decl)}" if decl is not None else "\n\nnot declared"
        note = self._comment(decl) if decl is not None else ""
        where += f"\n\n{note}" if note else ""
        n = len(plans)
        listed = "".join(f"\n- `{o.file}:{o.line}:{o.column}`" for o in plans[:10])
        more = f"\n- and {n - 10} more" if n > 10 else ""
        return f"{self._code(head)}{where}\n\n{n} plan(s){':' if n else ''}{listed}{more}"

    def _hover_param(self, occ: Occurrence) -> str:
        decl = self.params.get(occ.name)
        parts = []
        if decl is not None:
            parts.append(self._code(f"param {decl.name} = {fmt_expr(decl.value)};"))
        if occ.name in PARAM_DOCS:
            want = ASAF_PARAMS[occ.name]
            want = " or ".join(want) if isinstance(want, tuple) else want
            parts.append(f"{PARAM_DOCS[occ.name]}\n\nmust be {want}; read by the ASAF")
        else:
            parts.append("not a parameter the ASAF reads: a plan may declare it for itself")
        if decl is not None:
            note = self._comment(decl)
            if note:
                parts.append(note)
            parts.append(self._declared_at(decl))
        return "\n\n".join(parts)

    def _hover_pain_code(self, occ: Occurrence) -> str:
        decl = self.pain_codes.get(occ.name)
        if decl is None:
            return self._code(f'"{occ.name}"') + "\n\nnot in this program's pain dictionary"
        levels = ", ".join(decl.levels)
        return (f"{self._code(fmt(A.Module((decl,))))}\n\n**{decl.meaning}**: "
                f"{decl.pain_class} pain, levels {levels}\n\n{self._declared_at(decl)}")

    def _hover_pain_event(self, occ: Occurrence) -> str:
        for (name, _arity), spec in sorted(self.registry.pains.items()):
            if name == occ.name:
                params = ", ".join(spec.params)
                return (f"{self._code(f'pain {name}({params})')}\n\n"
                        f"{spec.doc}\n\npain event of plugin `{spec.plugin}`")
        return self._code(f"pain {occ.name}") + "\n\nno installed plugin evokes this pain"

    def _hover_include(self, occ: Occurrence) -> str:
        if not occ.target:
            return self._code(f'include "{occ.name}";') + "\n\nnot loaded"
        return self._code(f'include "{occ.name}";') + f"\n\nloads `{occ.target}`"

    # ---- completion and symbols
    def completions(self, prefix_text: str) -> list[tuple[str, str, str]]:
        """(label, kind, detail) of what may be written where the text of the line before
        the cursor is ``prefix_text``; the editor filters them by the word typed."""
        if re.search(r'"[^"]*$', prefix_text):  # inside a string: a pain code
            return [(code, "pain_code", f"{d.pain_class}: {d.meaning}")
                    for code, d in sorted(self.pain_codes.items())]
        if re.search(r"!\s*[a-z][A-Za-z0-9_]*$|!\s*$", prefix_text):  # a sub-goal
            return self._goals()
        if re.search(r"\bpain\s+[a-z]?[A-Za-z0-9_]*$", prefix_text) and "on" in prefix_text:
            return [(n, "pain_event", s.doc) for (n, _a), s in sorted(self.registry.pains.items())]
        out = [(name, "action", spec.signature())
               for name, spec in sorted(self.registry.actions.items())]
        if "." in (re.search(r"[A-Za-z0-9_.]*$", prefix_text).group(0)):
            return out
        out += self._beliefs() + self._goals()
        out += [(w, "keyword", "") for w in sorted(grammar_keywords())]
        return out

    def _goals(self) -> list[tuple[str, str, str]]:
        return [(name, "goal", fmt(A.Module((d,))).strip())
                for name, d in sorted(self.goal_decls.items())]

    def _beliefs(self) -> list[tuple[str, str, str]]:
        out = {}
        for name, d in self.belief_decls.items():
            out[name] = f"belief {name}({', '.join(d.params)})" if d.params else f"belief {name}"
        for (name, _arity), spec in self.registry.percepts.items():
            out.setdefault(name, f"percept {name}({', '.join(spec.params)}) [{spec.plugin}]")
        return [(n, "belief", detail) for n, detail in sorted(out.items())]

    def symbols(self, file: str) -> Iterator[tuple[str, str, A.Pos]]:
        """(name, kind, place) of each top-level item of ``file`` an outline shows."""
        for it in self.items_by_file.get(file, []):
            if isinstance(it, A.GoalDecl):
                yield f"goal {it.name}", "goal", it.pos
            elif isinstance(it, A.Plan):
                yield f"plan {fmt_literal(it.goal)}", "plan", it.pos
            elif isinstance(it, A.Pair):
                yield (f"on {fmt_trigger(it.trigger)} => {fmt_literal(it.goal)}", "pair",
                       it.pos)
            elif isinstance(it, A.BeliefDecl):
                yield f"belief {it.name}", "belief", it.pos
            elif isinstance(it, A.Param):
                yield f"param {it.name}", "param", it.pos
            elif isinstance(it, A.PainDecl):
                yield f'pain "{it.code}"', "pain_code", it.pos
