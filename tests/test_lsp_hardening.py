"""The language server against what no editor should send, raw JSON-RPC over its stdin:
bad framing, requests before initialize, params of the wrong shape, a URI that names no
file, an expression too deep. It never exits, never goes deaf and answers every request
id with an LSP error code, no traceback."""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("pygls")
from pygls.uris import from_fs_path  # noqa: E402


class Raw:
    """``asaf-bdi lsp`` in a process of its own, spoken to byte by byte."""

    def __init__(self, folder):
        self.proc = subprocess.Popen([sys.executable, "-m", "asaf_bdi", "lsp"], cwd=folder,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE)
        self.messages: queue.Queue = queue.Queue()
        self.err: list = []
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=lambda: self.err.extend(self.proc.stderr), daemon=True).start()

    def _read(self) -> None:
        out = self.proc.stdout
        while True:
            length = None
            while True:
                line = out.readline()
                if not line:
                    return
                if not line.strip():
                    break
                if line.lower().startswith(b"content-length:"):
                    length = int(line.split(b":")[1])
            self.messages.put(json.loads(out.read(length)))

    def bytes(self, data: bytes) -> None:
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def send(self, message: dict) -> None:
        body = json.dumps(message).encode()
        self.bytes(b"Content-Length: %d\r\n\r\n" % len(body) + body)

    def request(self, msg_id, method: str, params=None) -> None:
        self.send({"jsonrpc": "2.0", "id": msg_id, "method": method, "params": params or {}})

    def notify(self, method: str, params=None) -> None:
        self.send({"jsonrpc": "2.0", "method": method, "params": params or {}})

    def wait(self, match, timeout: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"no such message in {timeout} s; stderr: "
                                     f"{b''.join(self.err)[-2000:]!r}")
            try:
                m = self.messages.get(timeout=left)
            except queue.Empty:
                continue
            if match(m):
                return m

    def answer(self, msg_id, timeout: float = 60.0) -> dict:
        return self.wait(lambda m: m.get("id") == msg_id and "method" not in m, timeout)

    def initialize(self, folder) -> None:
        self.request(0, "initialize", {"processId": None, "rootUri": from_fs_path(str(folder)),
                                       "capabilities": {}})
        assert "result" in self.answer(0)
        self.notify("initialized")

    def open(self, uri: str, text: str) -> None:
        self.notify("textDocument/didOpen", {"textDocument": {
            "uri": uri, "languageId": "asaf", "version": 1, "text": text}})

    def close(self) -> None:
        if self.proc.poll() is None:
            self.request(999_999, "shutdown")
            self.notify("exit")
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


@pytest.fixture
def raw(tmp_path):
    r = Raw(tmp_path)
    yield r
    r.close()


def _diagnostics_of(raw: Raw, uri: str) -> list:
    return raw.wait(lambda m: m.get("method") == "textDocument/publishDiagnostics"
                    and m["params"]["uri"] == uri)["params"]["diagnostics"]


def test_a_request_before_initialize_is_refused_with_its_code(raw, tmp_path):
    raw.request(1, "textDocument/hover", {"textDocument": {"uri": "file:///x.plan"},
                                          "position": {"line": 0, "character": 0}})
    a = raw.answer(1)
    assert a["error"]["code"] == -32002 and "data" not in a["error"]
    raw.initialize(tmp_path)  # and the server goes on


@pytest.mark.parametrize("frame", [
    b"Content-Length: 30000000000\r\n\r\n",
    b"Content-Length: abc\r\n\r\n{}",
    b"Content-Length: -5\r\n\r\n{\"jsonrpc\": \"2.0\"}",
    b"Content-Type: application/json\r\n\r\n{\"jsonrpc\": \"2.0\", \"id\": 5}",
    b"Content-Length: 4\r\n\r\n{\"jsonrpc\": \"2.0\", \"id\": 5, \"method\": \"shutdown\"}",
    b"X-" + b"a" * 100_000 + b"\r\n\r\n",
], ids=["huge", "abc", "negative", "missing", "too-small", "long-header"])
def test_any_framing_is_skipped_and_the_server_goes_on(raw, tmp_path, frame):
    raw.initialize(tmp_path)
    raw.bytes(frame)
    raw.request(7, "textDocument/documentSymbol", {"textDocument": {"uri": "file:///n.plan"}})
    assert raw.answer(7)["result"] == []  # heard and answered after it
    assert raw.proc.poll() is None


def test_every_request_is_answered_with_an_lsp_error_and_no_traceback(raw, tmp_path):
    raw.initialize(tmp_path)
    uri = from_fs_path(str(tmp_path / "a.plan"))
    raw.open(uri, "goal g;\n")
    _diagnostics_of(raw, uri)
    raw.request(3, "textDocument/definition", {"textDocument": {"uri": uri},
                                               "position": {"line": 0, "character": -5}})
    a = raw.answer(3)
    assert a["error"]["code"] == -32602 and "data" not in a["error"]
    raw.bytes(b"Content-Length: 9\r\n\r\n{not json")
    assert raw.answer(None)["error"]["code"] == -32700
    raw.request(4, "no/such/method")
    assert raw.answer(4)["error"]["code"] == -32601
    raw.request(5, "textDocument/hover", {"textDocument": {"uri": uri}})  # no position
    assert raw.answer(5)["error"]["code"] == -32602


def test_a_document_that_names_no_file_is_checked_on_its_own(raw, tmp_path):
    raw.initialize(tmp_path)
    bad = "file:///tmp/a%00b.plan"
    raw.open(bad, "goal g;\nbelief b(x);\n")
    _diagnostics_of(raw, bad)
    good = from_fs_path(str(tmp_path / "good.plan"))
    raw.open(good, "goal g;\nplan g {\n    nothere.act();\n}\n")
    assert any("nothere.act" in d["message"] for d in _diagnostics_of(raw, good))
    raw.notify("textDocument/didChange", {"textDocument": {"uri": bad, "version": 2},
                                          "contentChanges": [{"text": "goal h;\n"}]})
    raw.notify("textDocument/didChange", {"textDocument": {"uri": good, "version": 2},
                                          "contentChanges": [{"text": "belief b(x);\n"}]})
    assert _diagnostics_of(raw, good) == []  # the other documents go on being checked


def test_a_chain_of_thousands_of_operators_is_checked_and_outlined(raw, tmp_path):
    """A 2,000-term sum (once a RecursionError and no diagnostics) is checked like any
    other expression: here a param must be a literal, and the server says so."""
    raw.initialize(tmp_path)
    uri = from_fs_path(str(tmp_path / "deep.plan"))
    raw.open(uri, "param prediction_horizon = " + " + ".join(["1"] * 2000) + ";\n"
             "goal g(V);\nplan g(V) {\n    let W = " + " + ".join(["V"] * 2000) + ";\n}\n")
    found = _diagnostics_of(raw, uri)
    assert any(d["message"].startswith("param prediction_horizon must be a whole number")
               for d in found)
    assert not any("Error" in d["message"] for d in found)
    raw.request(6, "textDocument/documentSymbol", {"textDocument": {"uri": uri}})
    assert "result" in raw.answer(6)


def test_typing_fast_in_a_large_plan_is_checked_once_it_settles(raw, tmp_path):
    """Changes come faster than a check: a hover is answered meanwhile, and the
    diagnostics published are those of the last version."""
    raw.initialize(tmp_path)
    uri = from_fs_path(str(tmp_path / "big.plan"))
    lines = [f"belief b{i}(x);" for i in range(4000)]
    raw.open(uri, "\n".join(lines) + "\nplan p {\n    undeclared.act();\n}\ngoal p;\n")
    _diagnostics_of(raw, uri)
    for v in range(2, 22):
        raw.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": v},
                                              "contentChanges": [{"text": "\n".join(lines)
                                                                  + f"\ngoal last{v};\n"}]})
    raw.request(11, "textDocument/hover", {"textDocument": {"uri": uri},
                                           "position": {"line": 1, "character": 8}})
    assert "error" not in raw.answer(11, timeout=30)
    seen = [_diagnostics_of(raw, uri)]
    while not any("last21" in d["message"] for d in seen[-1]):
        seen.append(_diagnostics_of(raw, uri))
    assert [d["message"].split("\n")[0] for d in seen[-1]] == ["no plan achieves goal last21/0"]
    assert len(seen) <= 2  # checks of superseded versions were dropped, not published


def test_positions_come_from_one_line_index_per_version():
    from unittest import mock

    from asaf_bdi.lsp import server as srv
    from asaf_bdi.plugins.discovery import build_registry
    ls = srv.build(build_registry(bind=False))

    class Doc:
        version, source = 3, "a\nb\nc"
    with mock.patch.object(type(ls), "workspace", new_callable=mock.PropertyMock) as ws:
        ws.return_value.text_documents = {"file:///d.plan": Doc}
        ws.return_value.get_text_document.return_value = Doc
        first = ls.lines_of("file:///d.plan", "d.plan", None)
        assert ls.lines_of("file:///d.plan", "d.plan", None) is first  # split once
        Doc.version, Doc.source = 4, "a\nb"
        assert ls.lines_of("file:///d.plan", "d.plan", None) == ["a", "b"]
        assert len(ls._lines) == 1  # the old version's index is replaced


def test_a_document_over_the_size_bound_is_not_checked_and_says_so(raw, tmp_path):
    raw.initialize(tmp_path)
    for uri in (from_fs_path(str(tmp_path / "huge.plan")), "untitled:huge"):
        raw.open(uri, "# " + "x" * 10_500_000 + "\n")
        found = _diagnostics_of(raw, uri)
        assert any("larger than 10 MB" in d["message"] for d in found), found
    raw.request(8, "textDocument/documentSymbol",
                {"textDocument": {"uri": from_fs_path(str(tmp_path / "huge.plan"))}})
    assert raw.answer(8)["result"] == []
