"""The language server's model of a plan (asaf_bdi.lsp.index), without a server: what must
hold of it for any program."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings

from asaf_bdi.lang.formatter import fmt
from asaf_bdi.lsp.index import Index, written_as
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.program import load, load_string
from asaf_bdi.resources import shipped

from strategies import modules

REGISTRY = build_registry(None, bind=False)


def _text_at(program, occ) -> str:
    line = program.sources.line(occ.file, occ.line)
    return line[occ.column - 1:occ.end_column - 1]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(modules)
def test_every_occurrence_stands_where_its_name_is_written(module):
    """For any program that parses: each name the index records is written, letter for
    letter (a string's escapes and all), at the range it gives; the index finds it again at its first character; and a
    name's references include that occurrence."""
    program = load_string(fmt(module), REGISTRY)
    if not (program.loaded and program.loaded.ok):
        return
    index = Index(program, REGISTRY)
    for occ in index.occurrences:
        assert _text_at(program, occ) == written_as(occ.kind, occ.name), occ
        found = index.at(occ.file, occ.line, occ.column)
        assert found is not None and (found.kind, found.name) == (occ.kind, occ.name)
        assert occ in index.references(occ)


def test_every_shipped_plans_names_are_found_and_their_goals_have_plans():
    for path in sorted(shipped("plans").rglob("*.plan")):
        program = load(path, REGISTRY)
        index = Index(program, REGISTRY)
        assert index.occurrences, path
        for occ in index.occurrences:
            assert _text_at(program, occ) == occ.name, occ
            if occ.kind == "action":
                assert occ.name in REGISTRY.actions, occ
            if occ.kind == "goal" and occ.role == "use":
                assert index.definitions(occ), occ  # a shipped goal always has a plan
            assert index.hover(occ)
