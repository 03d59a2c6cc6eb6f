"""The TextMate grammar for ``.plan`` files (``editors/asaf.tmLanguage.json``), generated
from the Lark grammar so that the two cannot disagree on keywords.

The keywords are the grammar's own: every terminal Lark makes of a quoted word in
``grammar/asaf.lark``. Each belongs to one highlighting scope below; a keyword added to the
grammar without a scope here stops the generation (and the test that compares the shipped
file with a fresh one) until it is given one.

    python -m asaf_bdi.lsp.textmate > editors/asaf.tmLanguage.json
"""

from __future__ import annotations

import json
import re
from functools import lru_cache

# scope -> the keywords highlighted with it
SCOPES = {
    "keyword.other.declaration.asaf": ("include", "belief", "initial", "goal", "param", "pain",
                                       "faulty_region", "awareness_region", "plan", "on",
                                       "message"),
    "keyword.control.asaf": ("all", "any", "let", "succeed", "fail", "if", "priority",
                             "achieve", "retry", "while", "with", "error", "from"),
    "keyword.other.asaf": ("levels", "low", "medium", "high", "cdv", "to"),
    "storage.modifier.state.asaf": ("current", "prediction", "special"),
    "keyword.operator.logical.asaf": ("and", "or", "not"),
    "constant.language.boolean.asaf": ("true", "false"),
}


@lru_cache(maxsize=1)
def grammar_keywords() -> frozenset[str]:
    """Every word the Lark grammar writes in quotes (its keywords)."""
    from lark.lexer import PatternStr

    from ..lang.parser import _lark
    return frozenset(t.pattern.value for t in _lark().terminals
                     if isinstance(t.pattern, PatternStr)
                     and re.fullmatch(r"[a-z_]+", t.pattern.value) and t.pattern.value != "_")


def _words(words) -> str:
    return r"\b(?:" + "|".join(sorted(words, key=lambda w: (-len(w), w))) + r")\b"


def grammar() -> dict:
    words = grammar_keywords()
    scoped = {w for ws in SCOPES.values() for w in ws}
    if words - scoped:
        raise ValueError(f"keywords of grammar/asaf.lark with no highlighting scope: "
                         f"{', '.join(sorted(words - scoped))}; add them to SCOPES")
    if scoped - words:
        raise ValueError(f"SCOPES names words the grammar does not have: "
                         f"{', '.join(sorted(scoped - words))}")
    keywords = [{"name": scope, "match": _words(ws)} for scope, ws in SCOPES.items()]
    return {
        "$schema": "https://raw.githubusercontent.com/martinring/tmlanguage/master/"
                   "tmlanguage.json",
        "name": "asaf-bdi plan",
        "scopeName": "source.asaf",
        "fileTypes": ["plan"],
        "comment": "Generated from grammar/asaf.lark by python -m asaf_bdi.lsp.textmate; "
                   "do not edit by hand.",
        "patterns": [{"include": "#comment"}, {"include": "#string"},
                     {"include": "#action"}, {"include": "#keyword"},
                     {"include": "#number"}, {"include": "#variable"},
                     {"include": "#operator"}],
        "repository": {
            "comment": {"name": "comment.line.number-sign.asaf", "match": "#.*$"},
            "string": {"name": "string.quoted.double.asaf", "begin": '"', "end": '"|$',
                       "patterns": [{"name": "constant.character.escape.asaf",
                                     "match": r'\\[nt"\\]'}]},
            "action": {"name": "entity.name.function.action.asaf",
                       "match": r"\b[a-z][A-Za-z0-9_]*(?:\.[a-z][A-Za-z0-9_]*)+\b"},
            "keyword": {"patterns": keywords},
            "number": {"name": "constant.numeric.asaf",
                       "match": r"\b[0-9]+(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?\b"},
            "variable": {"name": "variable.other.asaf",
                         "match": r"\b(?:[A-Z][A-Za-z0-9_]*|_[A-Za-z0-9_]*)\b"},
            "operator": {"name": "keyword.operator.asaf",
                         "match": r"=>|==|!=|<=|>=|-\+|\+!|-!|[-+*/%<>=!~]"},
        },
    }


def text() -> str:
    return json.dumps(grammar(), indent=2) + "\n"


if __name__ == "__main__":
    import sys
    sys.stdout.write(text())
