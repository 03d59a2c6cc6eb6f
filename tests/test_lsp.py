"""The language server, driven as an editor drives it: ``asaf-bdi lsp`` in its own process,
JSON-RPC over its stdin and stdout, through pygls's own client."""

from __future__ import annotations

import asyncio
import sys
from pathlib import Path

import pytest

pytest.importorskip("pygls")
from lsprotocol import types as T  # noqa: E402
from pygls.lsp.client import LanguageClient  # noqa: E402
from pygls.uris import from_fs_path  # noqa: E402

PART = """\
# part.plan: declared here, used by main.plan
belief door(State);
goal greet(Who);

plan greet(W) {
    mind.alert(future_pain, "hello");
}
"""

MAIN = """\
include "part.plan";

on +door(open) => greet(someone);
on +door(shut) => greet(nobody);
on +door(ajar) => wave;

goal wave;

plan wave {
    body.set_stiffness("RArm", 1.0);
    !greet(me);
}
"""


def spot(text: str, needle: str, nth: int = 0, offset: int = 0) -> tuple[int, int]:
    """(line, character), 0-based, of the nth ``needle`` in ``text``, plus ``offset``."""
    i = -1
    for _ in range(nth + 1):
        i = text.index(needle, i + 1)
    i += offset
    return text.count("\n", 0, i), i - (text.rfind("\n", 0, i) + 1)


class Session:
    """One server process and an editor's view of it: what it published, per document."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.client = LanguageClient("asaf-bdi-tests", "1")
        self.diagnostics: dict[str, list] = {}
        self.changed = asyncio.Event()

        @self.client.feature(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def published(params: T.PublishDiagnosticsParams):
            self.diagnostics[params.uri] = params.diagnostics
            self.changed.set()

    async def start(self):
        await self.client.start_io(sys.executable, "-m", "asaf_bdi", "lsp", "--robot", "nao",
                                   cwd=str(self.folder))
        result = await self.client.initialize_async(T.InitializeParams(
            capabilities=T.ClientCapabilities(),
            root_uri=from_fs_path(str(self.folder))))
        self.client.initialized(T.InitializedParams())
        return result

    def uri(self, name: str) -> str:
        return from_fs_path(str((self.folder / name).resolve()))

    async def open(self, name: str, text: str):
        self.changed.clear()
        self.client.text_document_did_open(T.DidOpenTextDocumentParams(
            text_document=T.TextDocumentItem(uri=self.uri(name), language_id="asaf",
                                             version=1, text=text)))
        return await self.published(name)

    async def change(self, name: str, text: str, version: int):
        self.changed.clear()
        self.client.text_document_did_change(T.DidChangeTextDocumentParams(
            text_document=T.VersionedTextDocumentIdentifier(uri=self.uri(name),
                                                            version=version),
            content_changes=[T.TextDocumentContentChangeWholeDocument(text=text)]))
        return await self.published(name)

    async def published(self, name: str):
        await asyncio.wait_for(self.changed.wait(), 30)
        return self.diagnostics.get(self.uri(name), [])

    def at(self, name: str, place: tuple[int, int]) -> dict:
        line, character = place
        return dict(text_document=T.TextDocumentIdentifier(uri=self.uri(name)),
                    position=T.Position(line=line, character=character))

    async def stop(self):
        await self.client.shutdown_async(None)
        self.client.exit(None)
        await asyncio.wait_for(self.client.stop(), 30)


def session(folder: Path, body):
    """Run ``body(session)`` against a fresh server whose working folder is ``folder``."""
    async def go():
        s = Session(folder)
        init = await s.start()
        try:
            return init, await body(s)
        finally:
            await s.stop()
    return asyncio.run(go())


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "part.plan").write_text(PART)
    (tmp_path / "main.plan").write_text(MAIN)
    return tmp_path


def test_a_session_diagnoses_hovers_jumps_and_completes(folder, monkeypatch):
    broken = MAIN.replace("!greet(me);", "!greet(me, you);\n    nao.wave();")
    (folder / "broken.plan").write_text(broken)

    async def body(s: Session):
        diags = await s.open("broken.plan", broken)
        hover = await s.client.text_document_hover_async(
            T.HoverParams(**s.at("broken.plan", spot(broken, "set_stiffness"))))
        goto = await s.client.text_document_definition_async(
            T.DefinitionParams(**s.at("broken.plan", spot(broken, "greet(someone)", offset=1))))
        done = [await s.client.text_document_completion_async(
            T.CompletionParams(**s.at("broken.plan", place)))
            for place in (spot(broken, "set_stiffness"), spot(broken, "body."),
                          spot(broken, "greet(me", offset=0))]
        return diags, hover, goto, done

    init, (diags, hover, goto, done) = session(folder, body)
    caps = init.capabilities
    assert caps.hover_provider and caps.definition_provider and caps.references_provider
    assert caps.document_formatting_provider and caps.document_symbol_provider
    assert set(caps.completion_provider.trigger_characters) == {".", "!", '"'}
    # the checker's messages, at its places (0-based here, 1-based in asaf-bdi check)
    found = sorted((d.range.start.line, d.range.start.character, d.message) for d in diags)
    assert [(line, col) for line, col, _ in found] == [spot(broken, "greet(me"),
                                                       spot(broken, "nao.wave")], found
    assert "greet" in found[0][2] and "argument" in found[0][2]
    assert "nao.wave" in found[1][2]
    import asaf_bdi  # what asaf-bdi check says of the same file, in the same words and places
    monkeypatch.chdir(folder)
    checked = asaf_bdi.check("broken.plan", robots=["nao"]).diagnostics
    assert [(d.line - 1, d.column - 1, d.message + (f"\nhint: {d.hint}" if d.hint else ""))
            for d in checked] == found
    assert all(d.severity == T.DiagnosticSeverity.Error for d in diags)
    assert diags[0].source == "asaf-bdi"
    # hover on body.set_stiffness: the plugin's signature and doc
    assert "body.set_stiffness(" in hover.contents.value and "plugin" in hover.contents.value
    assert hover.range.start == T.Position(*spot(broken, "body.set_stiffness"))
    # the pair's goal greet -> its plan in the included file
    (where,) = goto
    assert where.uri.endswith("/part.plan")
    assert (where.range.start.line, where.range.start.character) == spot(PART, "greet(W)")
    after_dot, anywhere, after_bang = ({i.label for i in d.items} for d in done)
    assert {"body.set_stiffness", "mind.alert", "nao.say"} <= after_dot
    assert all("." in label for label in after_dot)  # after "body." only actions
    assert {"body.set_stiffness", "door", "greet", "wave", "all", "let"} <= anywhere
    assert after_bang == {"greet", "wave"}  # after "!" only goals
    edit = done[0].items[0].text_edit  # replaces the whole qualified name typed so far
    assert (edit.range.start.character, edit.range.end.character) == (4, 9)  # "body."


def test_diagnostics_follow_the_typing_and_unsaved_includes(folder):
    async def body(s: Session):
        first = await s.open("main.plan", MAIN)
        typed = await s.change("main.plan", MAIN.replace("+door(open)", "+door(open, now)"), 2)
        fixed = await s.change("main.plan", MAIN, 3)
        await s.open("part.plan", PART)
        # an unsaved edit of the included file: main.plan sees it, disk does not have it
        s.changed.clear()
        s.client.text_document_did_change(T.DidChangeTextDocumentParams(
            text_document=T.VersionedTextDocumentIdentifier(uri=s.uri("part.plan"), version=2),
            content_changes=[T.TextDocumentContentChangeWholeDocument(
                text=PART.replace("goal greet(Who);", "goal greet(Who, When);"))]))
        for _ in range(10):
            await s.published("main.plan")
            main = s.diagnostics.get(s.uri("main.plan"), [])
            if main:
                break
            s.changed.clear()
        return first, typed, fixed, main

    _, (first, typed, fixed, main) = session(folder, body)
    assert len(first) == 0 and len(fixed) == 0
    (d,) = typed
    assert (d.range.start.line, d.range.start.character) == spot(MAIN, "door(open)") \
        and "door" in d.message
    assert main and any("greet" in d.message for d in main)
    assert (folder / "part.plan").read_text() == PART


def test_a_problem_in_an_included_file_shows_there_and_at_the_include(folder):
    (folder / "part.plan").write_text(PART.replace("future_pain", "future_pain, 3"))

    async def body(s: Session):
        own = await s.open("main.plan", MAIN)
        for _ in range(5):
            if s.uri("part.plan") in s.diagnostics:
                break
            s.changed.clear()
            await s.published("main.plan")
        return own, s.diagnostics.get(s.uri("part.plan"))

    _, (own, part) = session(folder, body)
    (summary,) = own
    assert summary.range.start.line == 0 and "included files have 1 error(s)" in summary.message
    line, col = spot(PART, "mind.alert")
    assert f"part.plan:{line + 1}:{col + 1}" in summary.message
    (d,) = part
    assert (d.range.start.line, d.range.start.character) == (line, col)
    assert "mind.alert" in d.message


def test_references_symbols_formatting_and_hover_on_declarations(folder):
    messy = MAIN.replace("on +door(shut)", "on   +door( shut )")

    async def body(s: Session):
        await s.open("main.plan", messy)
        refs = await s.client.text_document_references_async(T.ReferenceParams(
            context=T.ReferenceContext(include_declaration=True),
            **s.at("main.plan", spot(messy, "greet"))))
        syms = await s.client.text_document_document_symbol_async(T.DocumentSymbolParams(
            text_document=T.TextDocumentIdentifier(uri=s.uri("main.plan"))))
        edits = await s.client.text_document_formatting_async(T.DocumentFormattingParams(
            text_document=T.TextDocumentIdentifier(uri=s.uri("main.plan")),
            options=T.FormattingOptions(tab_size=4, insert_spaces=True)))
        inc = await s.client.text_document_hover_async(
            T.HoverParams(**s.at("main.plan", spot(messy, "part"))))
        goto = await s.client.text_document_definition_async(
            T.DefinitionParams(**s.at("main.plan", spot(messy, "part"))))
        belief = await s.client.text_document_hover_async(
            T.HoverParams(**s.at("main.plan", spot(messy, "door"))))
        return refs, syms, edits, inc, goto, belief

    _, (refs, syms, edits, inc, goto, belief) = session(folder, body)
    places = sorted((Path(r.uri).name, r.range.start.line, r.range.start.character)
                    for r in refs)
    assert places == sorted([("main.plan", *spot(messy, "greet", n)) for n in range(3)]
                            + [("part.plan", *spot(PART, "greet", n)) for n in range(2)])
    assert [s.name for s in syms] == ["on +door(open) => greet(someone)",
                                      "on +door(shut) => greet(nobody)",
                                      "on +door(ajar) => wave", "goal wave", "plan wave"]
    (edit,) = edits
    assert edit.new_text == MAIN
    assert "loads `part.plan`" in inc.contents.value
    assert goto[0].uri.endswith("/part.plan")
    assert "belief door(State);" in belief.contents.value and "part.plan:2:1" in belief.contents.value


def test_without_pygls_the_command_says_what_to_install(monkeypatch, capsys):
    import builtins

    from asaf_bdi.cli import main
    real = builtins.__import__

    def no_pygls(name, *args, **kwargs):
        if name.startswith("pygls") or name.startswith("lsprotocol"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", no_pygls)
    for mod in [m for m in sys.modules if m.startswith(("asaf_bdi.lsp.server", "pygls"))]:
        monkeypatch.delitem(sys.modules, mod)
    assert main(["lsp"]) == 1
    assert "pip install -e '.[lsp]' in the asaf-bdi clone" in capsys.readouterr().err


def test_a_problem_with_a_whole_plan_is_marked_on_its_first_line(folder):
    text = "goal lonely;\n\nplan lonely {\n    mind.constrain();\n}\n"

    async def body(s: Session):
        return await s.open("lonely.plan", text)

    _, diags = session(folder, body)
    (d,) = diags
    assert "unreachable" in d.message and d.severity == T.DiagnosticSeverity.Warning
    assert (d.range.start.line, d.range.start.character) == (2, 0)
    assert (d.range.end.line, d.range.end.character) == (2, len("plan lonely {"))
