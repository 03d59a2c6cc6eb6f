"""``asaf-bdi lsp``: the language server for ``.plan`` files, over stdio (pygls).

Every open document is checked as a program of its own, with the checker ``asaf-bdi
check`` runs, each time it changes. Its includes are read from the editor's buffers
when they are open and from disk otherwise, so an unsaved edit of an included file is
seen by the files that include it. What it serves (docs/editors.md):

- diagnostics: the checker's messages, at its positions, for the document; a problem in
  an included file is shown in that file (when it is not open itself) and summed up at the
  include statement that brought it in;
- hover, go to definition, find references, completion, document symbols
  (:mod:`asaf_bdi.lsp.index`);
- formatting: the canonical form ``asaf-bdi fmt`` writes, comments kept.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional

from lsprotocol import types as T
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path, to_fs_path

from .. import __version__
from ..lang.loader import read_source
from .index import Index

SEVERITY = {"error": T.DiagnosticSeverity.Error, "warning": T.DiagnosticSeverity.Warning}
SYMBOL_KIND = {"goal": T.SymbolKind.Interface, "plan": T.SymbolKind.Function,
               "pair": T.SymbolKind.Event, "belief": T.SymbolKind.Variable,
               "param": T.SymbolKind.Constant, "pain_code": T.SymbolKind.EnumMember}
COMPLETION_KIND = {"action": T.CompletionItemKind.Function,
                   "belief": T.CompletionItemKind.Variable,
                   "goal": T.CompletionItemKind.Interface,
                   "pain_code": T.CompletionItemKind.EnumMember,
                   "pain_event": T.CompletionItemKind.Event,
                   "keyword": T.CompletionItemKind.Keyword}
WORD = re.compile(r"[A-Za-z0-9_]")


class PlanServer(LanguageServer):
    """The server and what it knows: the registry plans are checked against, and for each
    open document its last check."""

    def __init__(self, registry) -> None:
        super().__init__("asaf-bdi", __version__)
        self.registry = registry
        self.programs: dict[str, object] = {}  # uri -> Program of its last check
        self.indexes: dict[str, Index] = {}  # uri -> Index of its last check that parsed
        self.published: dict[str, set] = {}  # root uri -> uris it published diagnostics to

    # ---- files and names
    def open_paths(self) -> dict[Path, str]:
        out = {}
        for uri in list(self.workspace.text_documents):
            path = to_fs_path(uri) if uri.startswith("file:") else None
            if path:
                out[Path(path).resolve()] = uri
        return out

    def read(self, path: Path, root: Optional[Path] = None):
        """An open document's buffer, else the file on disk (confined to ``root``, as the
        loader reads it): (text, why)."""
        uri = self.open_paths().get(Path(path).resolve())
        if uri is not None:
            return self.workspace.get_text_document(uri).source, None
        return read_source(Path(path), root)

    def uri_of(self, file: str, root_uri: str) -> str:
        """The URI of a file as diagnostics name it (relative to the working folder)."""
        if file.startswith("<") or file == root_uri:
            return root_uri
        return from_fs_path(str((Path.cwd() / file).resolve()))

    def lines_of(self, uri: str, file: str, program) -> list[str]:
        if uri in self.workspace.text_documents:
            return self.workspace.get_text_document(uri).source.split("\n")
        if program is not None:
            return program.sources.files().get(file, "").split("\n")
        return []

    # ---- checking
    def check(self, uri: str) -> None:
        from ..program import load, load_string
        doc = self.workspace.get_text_document(uri)
        path = to_fs_path(uri) if uri.startswith("file:") else None
        if path:
            program = load(path, self.registry, read=self.read)
        else:
            program = load_string(doc.source, self.registry, file=uri)
        self.programs[uri] = program
        if program.loaded is not None and program.loaded.ok:
            self.indexes[uri] = Index(program, self.registry)
        self.publish(uri, program)

    def check_with_includers(self, changed: str) -> None:
        """Check a changed document, and every open document that includes it."""
        self.check(changed)
        path = to_fs_path(changed) if changed.startswith("file:") else None
        if not path:
            return
        for uri, program in list(self.programs.items()):
            if uri != changed and uri in self.workspace.text_documents and _includes(
                    program, Path(path).resolve()):
                self.check(uri)

    def publish(self, uri: str, program) -> None:
        root = program.root
        open_uris = set(self.workspace.text_documents)
        by_uri: dict[str, list] = {uri: []}
        elsewhere: dict[str, list] = {}  # file -> its diagnostics, for a file not the root
        for d in program.diagnostics:
            if d.file in (root, "<unknown>"):
                by_uri[uri].append(self.diagnostic(d, uri, d.file, program))
            else:
                elsewhere.setdefault(d.file, []).append(d)
        for file, diags in elsewhere.items():
            target = self.uri_of(file, uri)
            if target not in open_uris:  # an open file shows its own check
                by_uri.setdefault(target, []).extend(
                    self.diagnostic(d, target, file, program) for d in diags)
        by_uri[uri] += self.include_summaries(program, elsewhere, uri)
        for stale in self.published.get(uri, set()) - set(by_uri):
            if stale not in open_uris:
                self.send(stale, [])
        self.published[uri] = set(by_uri)
        for target, diags in by_uri.items():
            self.send(target, diags)

    def send(self, uri: str, diagnostics: list) -> None:
        self.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=uri, diagnostics=diagnostics))

    def include_summaries(self, program, elsewhere: dict, uri: str) -> list:
        """One diagnostic on each include of the root that brings in files with problems."""
        loaded = program.loaded
        if loaded is None or not elsewhere:
            return []
        def reach(file: str, seen: set) -> set:
            seen.add(file)
            for _item, target in loaded.includes.get(file, []):
                if target not in seen:
                    reach(target, seen)
            return seen
        out = []
        for item, target in loaded.includes.get(program.root, []):
            found = [d for f in sorted(reach(target, set())) for d in elsewhere.get(f, [])]
            if not found:
                continue
            errors = sum(d.is_error for d in found)
            first = found[0]
            what = (f"{errors} error(s)" if errors else f"{len(found)} warning(s)")
            message = (f"the included files have {what}; the first: {first.file}:{first.line}:"
                       f"{first.column}: {first.message}")
            severity = "error" if errors else "warning"
            pos = item.pos
            out.append(T.Diagnostic(
                range=self.range(uri, program.root, program, pos.line, pos.column,
                                 pos.end_line, pos.end_column),
                message=message, severity=SEVERITY[severity], source="asaf-bdi"))
        return out

    def diagnostic(self, d, uri: str, file: str, program) -> T.Diagnostic:
        message = d.message + (f"\nhint: {d.hint}" if d.hint else "")
        line = max(d.line, 1)
        end_line, end_col = d.end_line, d.end_column
        text = ((self.lines_of(uri, file, program) or [""])[line - 1:line] or [""])[0]
        if not end_line:  # no end known: the word (or the one character) at the start
            i = max(d.column, 1) - 1
            j = i
            while j < len(text) and WORD.match(text[j]):
                j += 1
            end_line, end_col = line, max(j, i + 1) + 1
        elif end_line > line:  # a whole plan or block: its first line, not all of it
            end_line, end_col = line, len(text.rstrip()) + 1
        return T.Diagnostic(range=self.range(uri, file, program, line, max(d.column, 1),
                                             end_line, end_col),
                            message=message, severity=SEVERITY[d.severity], source="asaf-bdi")

    # ---- positions: the checker's (1-based, characters) <-> the editor's
    def position(self, uri: str, file: str, program, line: int, column: int) -> T.Position:
        lines = self.lines_of(uri, file, program)
        text = lines[line - 1] if 0 < line <= len(lines) else ""
        units = self.workspace.position_codec.client_num_units(text[:max(column - 1, 0)])
        return T.Position(line=max(line - 1, 0), character=units)

    def range(self, uri, file, program, line, column, end_line, end_column) -> T.Range:
        return T.Range(start=self.position(uri, file, program, line, column),
                       end=self.position(uri, file, program, end_line, end_column))

    def place(self, uri: str, position: T.Position) -> tuple[str, int, int]:
        """(file as the checker names it, line, column) of an editor position in a document."""
        doc = self.workspace.get_text_document(uri)
        at = self.workspace.position_codec.position_from_client_units(doc.lines, position)
        program = self.programs.get(uri)
        file = program.root if program is not None else uri
        return file, at.line + 1, at.character + 1

    def location(self, occ, from_uri: str) -> T.Location:
        program = self.programs.get(from_uri)
        uri = self.uri_of(occ.file, from_uri)
        return T.Location(uri=uri, range=self.range(uri, occ.file, program, occ.line,
                                                    occ.column, occ.end_line, occ.end_column))

    def occurrence(self, uri: str, position: T.Position):
        index = self.indexes.get(uri)
        if index is None or not self.fresh(uri):
            return None, None
        file, line, column = self.place(uri, position)
        return index, index.at(file, line, column)

    def fresh(self, uri: str) -> bool:
        """Whether the last index of the document is of its text as it now is."""
        program = self.programs.get(uri)
        return program is not None and program.loaded is not None and program.loaded.ok


def build(registry) -> PlanServer:
    """The language server, its features registered."""
    server = PlanServer(registry)

    @server.feature(T.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: PlanServer, params: T.DidOpenTextDocumentParams):
        ls.check(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: PlanServer, params: T.DidChangeTextDocumentParams):
        ls.check_with_includers(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: PlanServer, params: T.DidSaveTextDocumentParams):
        ls.check_with_includers(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: PlanServer, params: T.DidCloseTextDocumentParams):
        uri = params.text_document.uri
        for target in ls.published.pop(uri, set()):
            if target not in ls.workspace.text_documents or target == uri:
                ls.send(target, [])
        ls.programs.pop(uri, None)
        ls.indexes.pop(uri, None)

    @server.feature(T.TEXT_DOCUMENT_HOVER)
    def hover(ls: PlanServer, params: T.HoverParams) -> Optional[T.Hover]:
        uri = params.text_document.uri
        index, occ = ls.occurrence(uri, params.position)
        if occ is None:
            return None
        where = ls.location(occ, uri)
        return T.Hover(contents=T.MarkupContent(kind=T.MarkupKind.Markdown,
                                                value=index.hover(occ)),
                       range=where.range if where.uri == uri else None)

    @server.feature(T.TEXT_DOCUMENT_DEFINITION)
    def definition(ls: PlanServer, params: T.DefinitionParams):
        uri = params.text_document.uri
        index, occ = ls.occurrence(uri, params.position)
        if occ is None:
            return None
        if occ.kind == "include":
            if not occ.target:
                return None
            target = ls.uri_of(occ.target, uri)
            start = T.Position(line=0, character=0)
            return [T.Location(uri=target, range=T.Range(start=start, end=start))]
        return [ls.location(o, uri) for o in index.definitions(occ)] or None

    @server.feature(T.TEXT_DOCUMENT_REFERENCES)
    def references(ls: PlanServer, params: T.ReferenceParams):
        uri = params.text_document.uri
        index, occ = ls.occurrence(uri, params.position)
        if occ is None:
            return None
        found = index.references(occ, params.context.include_declaration)
        return [ls.location(o, uri) for o in found]

    @server.feature(T.TEXT_DOCUMENT_COMPLETION,
                    T.CompletionOptions(trigger_characters=[".", "!", '"']))
    def completion(ls: PlanServer, params: T.CompletionParams) -> T.CompletionList:
        uri = params.text_document.uri
        index = ls.indexes.get(uri)  # the last that parsed: still right while one types
        if index is None:
            return T.CompletionList(is_incomplete=False, items=[])
        doc = ls.workspace.get_text_document(uri)
        at = ls.workspace.position_codec.position_from_client_units(doc.lines, params.position)
        line = doc.lines[at.line] if at.line < len(doc.lines) else ""
        before = line[:at.character]
        in_string = re.search(r'"[^"]*$', before)
        word = in_string.group(0)[1:] if in_string else re.search(r"[A-Za-z0-9_.]*$",
                                                                   before).group(0)
        codec = ls.workspace.position_codec
        start = T.Position(line=params.position.line,
                           character=codec.client_num_units(before[:len(before) - len(word)]))
        span = T.Range(start=start, end=params.position)
        items = [T.CompletionItem(label=label, kind=COMPLETION_KIND[kind], detail=detail or None,
                                  text_edit=T.TextEdit(range=span, new_text=label))
                 for label, kind, detail in index.completions(before)]
        return T.CompletionList(is_incomplete=False, items=items)

    @server.feature(T.TEXT_DOCUMENT_FORMATTING)
    def formatting(ls: PlanServer, params: T.DocumentFormattingParams):
        from ..lang.formatter import fmt
        from ..lang.parser import parse
        doc = ls.workspace.get_text_document(params.text_document.uri)
        comments: list = []
        module, _ = parse(doc.source, "<document>", comments=comments)
        if module is None:
            return None  # syntax errors: left as it is, as asaf-bdi fmt does
        text = fmt(module, comments)
        if text == doc.source:
            return []
        end = T.Position(line=len(doc.lines), character=0)
        return [T.TextEdit(range=T.Range(start=T.Position(line=0, character=0), end=end),
                           new_text=text)]

    @server.feature(T.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def symbols(ls: PlanServer, params: T.DocumentSymbolParams):
        uri = params.text_document.uri
        index = ls.indexes.get(uri)
        if index is None or not ls.fresh(uri):
            return []
        program = ls.programs[uri]
        out = []
        for name, kind, pos in index.symbols(program.root):
            whole = ls.range(uri, pos.file, program, pos.line, pos.column, pos.end_line,
                             pos.end_column)
            first = ls.range(uri, pos.file, program, pos.line, pos.column, pos.line,
                             pos.column + 1)
            out.append(T.DocumentSymbol(name=name, kind=SYMBOL_KIND[kind], range=whole,
                                        selection_range=first))
        return out

    return server


def _includes(program, path: Path) -> bool:
    loaded = getattr(program, "loaded", None)
    if loaded is None:
        return False
    for edges in loaded.includes.values():
        for _item, target in edges:
            if (Path.cwd() / target).resolve() == path:
                return True
    return False
