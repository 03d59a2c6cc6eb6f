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

What it stands (docs/editors.md, "Robustness"): any framing (asaf_bdi/lsp/framing.py);
every request answered, with an LSP error code and no traceback (a request before
``initialize`` with ServerNotInitialized); checks debounced (CHECK_DELAY_S after the
last change) and run on a thread of their own, a check superseded by a newer version
dropped, so hovers and completions are answered while a large plan is checked; positions
from one line index per document version, so every answer is linear in the document;
and a document whose URI names no file it can read is checked on its own, never
stopping the others.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional

import sys
import threading

from urllib.parse import unquote

from lsprotocol import types as T
from pygls.lsp.server import LanguageServer
from pygls.protocol import LanguageServerProtocol
from pygls.uris import from_fs_path, to_fs_path

from .. import __version__
from ..lang.diagnostics import Diagnostic
from ..lang.loader import MAX_SOURCE_BYTES, read_source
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
# A document is checked this long after its last change at most; a document whose last
# check took less waits only that long, so a small plan is checked at once and a large
# one once the typing pauses.
CHECK_DELAY_S = 0.25
SERVER_NOT_INITIALIZED = -32002


class PlanProtocol(LanguageServerProtocol):
    """pygls's protocol, with the answers LSP asks for: a request before ``initialize``
    is refused with ServerNotInitialized, and an error never carries a traceback."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.asked_to_initialize = False

    def handle_message(self, message) -> None:
        method = getattr(message, "method", None)
        if method == T.INITIALIZE:
            self.asked_to_initialize = True
        elif not self.asked_to_initialize and method not in (None, T.EXIT):
            if getattr(message, "id", None) is not None:  # a request: answered
                self._send_response(message.id, error=T.ResponseError(
                    code=SERVER_NOT_INITIALIZED,
                    message=f"{method}: the server has not been initialized"))
            return  # a notification before initialize is dropped, as LSP says
        super().handle_message(message)

    def _send_response(self, msg_id, result=None, error=None) -> None:
        if error is not None and error.data is not None:  # pygls puts a traceback there
            error = T.ResponseError(code=error.code, message=error.message)
        super()._send_response(msg_id, result=result, error=error)


def _path_of(uri: str) -> Optional[Path]:
    """The file a ``file:`` URI names, or None for one that names none this process can
    use (another scheme, a NUL byte, an undecodable path)."""
    if not uri.startswith("file:"):
        return None
    try:
        path = to_fs_path(uri)
        if not path or "\x00" in path:
            return None
        return Path(path).resolve()
    except (ValueError, OSError):
        return None


class PlanServer(LanguageServer):
    """The server and what it knows: the registry plans are checked against, and for each
    open document its last check."""

    def __init__(self, registry) -> None:
        super().__init__("asaf-bdi", __version__, protocol_cls=PlanProtocol)
        self.registry = registry
        self.programs: dict[str, object] = {}  # uri -> Program of its last check
        self.indexes: dict[str, Index] = {}  # uri -> Index of its last check that parsed
        self.published: dict[str, set] = {}  # root uri -> uris it published diagnostics to
        self._lines: dict = {}  # uri -> (its version, its lines): one index a version
        self._pending: dict = {}  # uri -> the asyncio handle of its debounced check
        self._checking: set = set()  # uris a check thread is working on
        self._again: set = set()  # uris changed while their check ran: checked again after
        self._cost: dict = {}  # uri -> how long its last check took (s)

    # ---- the stdio loop: framing that no input can break (lsp/framing.py)
    def start_io(self, stdin=None, stdout=None) -> None:
        import asyncio
        from pygls.io_ import StdoutWriter

        from .framing import read_messages
        self._stop_event = threading.Event()
        self.protocol.set_writer(StdoutWriter(stdout or sys.stdout.buffer))

        def answer(msg_id, code: int, message: str) -> None:
            self.protocol._send_response(msg_id, error=T.ResponseError(code=code,
                                                                       message=message))

        def say(text: str) -> None:
            print(text, file=sys.stderr, flush=True)
        try:
            asyncio.run(read_messages(stdin or sys.stdin.buffer, self.protocol,
                                      self.thread_pool, self._stop_event, say, answer))
        except BrokenPipeError:
            pass
        except (KeyboardInterrupt, SystemExit):
            pass
        finally:
            self.shutdown()

    # ---- files and names
    def is_open(self, uri: str) -> bool:
        """Whether the editor has the document open (pygls keys them unquoted)."""
        return unquote(uri) in self.workspace.text_documents

    def open_paths(self) -> dict[Path, str]:
        out = {}
        for uri in list(self.workspace.text_documents):
            path = _path_of(uri)
            if path is not None:
                out[path] = uri
        return out

    def read(self, path: Path, root: Optional[Path] = None):
        """An open document's buffer, else the file on disk (confined to ``root``, as the
        loader reads it): (text, why)."""
        uri = self.open_paths().get(Path(path).resolve())
        if uri is not None:
            text = self.workspace.get_text_document(uri).source
            if len(text) > MAX_SOURCE_BYTES:  # as a file on disk is refused
                return None, f"is larger than {MAX_SOURCE_BYTES // 1_000_000} MB"
            return text, None
        return read_source(Path(path), root)

    def uri_of(self, file: str, root_uri: str) -> str:
        """The URI of a file as diagnostics name it (relative to the working folder)."""
        if file.startswith("<") or file == root_uri:
            return root_uri
        return from_fs_path(str((Path.cwd() / file).resolve()))

    def lines_of(self, uri: str, file: str, program) -> list[str]:
        """The lines of a document (its open buffer) or of a file a program loaded, split
        once per version of it: every position of an answer is found in them."""
        if self.is_open(uri):
            doc = self.workspace.get_text_document(uri)
            version = (doc.version, len(doc.source))
            known = self._lines.get(uri)
            if known is None or known[0] != version:
                known = self._lines[uri] = (version, doc.source.split("\n"))
            return known[1]
        if program is not None:
            return program.sources.text_lines(file)  # split once, as the file was loaded
        return []

    def _forget_lines(self, uri: str) -> None:
        self._lines.pop(uri, None)

    # ---- checking
    def analyse(self, uri: str, text: str):
        """(program, index or None) of a document's text: pure, run on a check thread."""
        from ..program import load, load_string
        path = _path_of(uri)
        if path is not None:
            program = load(path, self.registry, read=self.read)
        elif len(text) > MAX_SOURCE_BYTES:  # as a file that large is refused, unread
            program = load_string("", self.registry, file=uri)
            program.diagnostics.append(Diagnostic(
                "error", f"this document is larger than {MAX_SOURCE_BYTES // 1_000_000} MB: "
                "it is not checked", uri, 1, 1))
        else:  # an untitled buffer, or a URI that names no file: the text on its own
            program = load_string(text, self.registry, file=uri)
        index = Index(program, self.registry) \
            if program.loaded is not None and program.loaded.ok else None
        return program, index

    def adopt(self, uri: str, version, program, index) -> bool:
        """Take a check's result, unless the document has changed or closed since."""
        if not self.is_open(uri) or \
                self.workspace.get_text_document(uri).version != version:
            return False  # superseded: a newer check is on its way
        self.programs[uri] = program
        if index is not None:
            self.indexes[uri] = index
        self.publish(uri, program)
        return True

    def schedule(self, uri: str, delay: Optional[float] = None) -> None:
        """Check a document ``delay`` after its last change (default: as long as its last
        check took, at most CHECK_DELAY_S), on a thread of its own, and the open documents
        that include it after it; a change while a check of it runs has it checked again
        once that one ends (its result is dropped)."""
        import asyncio
        loop = asyncio.get_running_loop()
        if delay is None:
            delay = min(CHECK_DELAY_S, self._cost.get(uri, CHECK_DELAY_S))
        old = self._pending.pop(uri, None)
        if old is not None:
            old.cancel()
        self._pending[uri] = loop.call_later(delay, self._start_check, uri)

    def _start_check(self, uri: str) -> None:
        import asyncio
        self._pending.pop(uri, None)
        if not self.is_open(uri):
            return
        if uri in self._checking:
            self._again.add(uri)
            return
        doc = self.workspace.get_text_document(uri)
        version, text = doc.version, doc.source
        self._checking.add(uri)
        loop = asyncio.get_running_loop()

        def work() -> None:
            import time
            started = time.perf_counter()
            try:
                result = self.analyse(uri, text)
                failure = None
            except Exception as err:  # noqa: BLE001 - one document's failure is its own
                result, failure = None, err
            self._cost[uri] = time.perf_counter() - started
            loop.call_soon_threadsafe(self._finish_check, uri, version, result, failure)
        threading.Thread(target=work, name=f"check {uri[-40:]}", daemon=True).start()

    def _finish_check(self, uri: str, version, result, failure) -> None:
        self._checking.discard(uri)
        if failure is not None:
            print(f"asaf-bdi lsp: checking {uri} failed: {type(failure).__name__}: {failure}",
                  file=sys.stderr)
        elif self.adopt(uri, version, *result):
            self._check_includers(uri)
        if uri in self._again:
            self._again.discard(uri)
            self.schedule(uri, 0.0)

    def _check_includers(self, changed: str) -> None:
        """Check the open documents that include a document that changed."""
        path = _path_of(changed)
        if path is None:
            return
        for uri, program in list(self.programs.items()):
            if uri != changed and self.is_open(uri) and _includes(program, path):
                self.schedule(uri, 0.0)

    def publish(self, uri: str, program) -> None:
        root = program.root
        by_uri: dict[str, list] = {uri: []}
        elsewhere: dict[str, list] = {}  # file -> its diagnostics, for a file not the root
        for d in program.diagnostics:
            if d.file in (root, "<unknown>"):
                by_uri[uri].append(self.diagnostic(d, uri, d.file, program))
            else:
                elsewhere.setdefault(d.file, []).append(d)
        for file, diags in elsewhere.items():
            target = self.uri_of(file, uri)
            if not self.is_open(target):  # an open file shows its own check
                by_uri.setdefault(target, []).extend(
                    self.diagnostic(d, target, file, program) for d in diags)
        by_uri[uri] += self.include_summaries(program, elsewhere, uri)
        for stale in self.published.get(uri, set()) - set(by_uri):
            if not self.is_open(stale):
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
        ls.schedule(params.text_document.uri, 0.0)

    @server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: PlanServer, params: T.DidChangeTextDocumentParams):
        ls.schedule(params.text_document.uri)  # debounced by the cost of its last check

    @server.feature(T.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: PlanServer, params: T.DidSaveTextDocumentParams):
        ls.schedule(params.text_document.uri, 0.0)

    @server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: PlanServer, params: T.DidCloseTextDocumentParams):
        uri = params.text_document.uri
        pending = ls._pending.pop(uri, None)
        if pending is not None:
            pending.cancel()
        for target in ls.published.pop(uri, set()):
            if not ls.is_open(target) or target == uri:
                ls.send(target, [])
        ls.programs.pop(uri, None)
        ls.indexes.pop(uri, None)
        ls._cost.pop(uri, None)
        ls._forget_lines(uri)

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
            try:
                if (Path.cwd() / target).resolve() == path:
                    return True
            except (ValueError, OSError):
                continue
    return False
