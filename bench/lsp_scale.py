"""The language server on large documents, over stdio as an editor drives it:

- the outline (``documentSymbol``) of a plan of 8,000 beliefs (about 135 KB);
- the diagnostics of a plan with 8,000 checker errors, and of 10,000 include cycles;
- 20 keystrokes (whole-text changes) on a 500 KB plan with about 10,000 errors, then a
  hover: how long until the hover's answer, and until the last version's diagnostics;
- the server's peak memory (its VmHWM) after opening a 5 MB plan and its diagnostics.

    .venv/bin/python bench/lsp_scale.py

Each figure is one run on this machine; docs/performance.md keeps them with the date.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from lsp_latency import Link as _Link  # noqa: E402


class Link(_Link):
    """lsp_latency's link, its answers read on a thread of their own as an editor reads
    them: the server's writes never wait for this side to finish writing."""

    def __init__(self, folder: Path):
        import json
        import queue
        import threading
        super().__init__(folder)
        self.queue: queue.Queue = queue.Queue()

        def read() -> None:
            out = self.proc.stdout
            while True:
                length = 0
                while (line := out.readline().strip()):
                    if line.lower().startswith(b"content-length:"):
                        length = int(line.split(b":")[1])
                if not length:
                    return
                self.queue.put(json.loads(out.read(length)))
        threading.Thread(target=read, daemon=True).start()

    def receive(self, until) -> dict:
        while True:
            message = self.queue.get(timeout=600)
            if until(message):
                return message


def _session(folder: Path) -> Link:
    link = Link(folder)
    link.send({"id": 1, "method": "initialize", "params": {"capabilities": {}}})
    link.receive(lambda m: m.get("id") == 1)
    link.send({"method": "initialized", "params": {}})
    return link


def _published(uri: str):
    return lambda m: m.get("method") == "textDocument/publishDiagnostics" and \
        m["params"]["uri"] == uri


def _open(link: Link, path: Path, text: str) -> tuple[float, int]:
    uri = path.as_uri()
    start = time.perf_counter()
    link.send({"method": "textDocument/didOpen", "params": {"textDocument": {
        "uri": uri, "languageId": "asaf", "version": 1, "text": text}}})
    m = link.receive(_published(uri))
    return time.perf_counter() - start, len(m["params"]["diagnostics"])


def _close(link: Link) -> None:
    link.send({"id": 99, "method": "shutdown"})
    link.receive(lambda m: m.get("id") == 99)
    link.send({"method": "exit"})
    link.proc.wait(timeout=60)


def _peak_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return -1


def main() -> int:
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        link = _session(folder)
        beliefs = folder / "beliefs.plan"
        text = "".join(f"belief b{i}(x, y);\n" for i in range(8000))
        took, _ = _open(link, beliefs, text)
        start = time.perf_counter()
        link.send({"id": 2, "method": "textDocument/documentSymbol",
                   "params": {"textDocument": {"uri": beliefs.as_uri()}}})
        symbols = link.receive(lambda m: m.get("id") == 2)["result"]
        out.append(f"outline of 8,000 beliefs ({len(text) // 1000} KB): "
                   f"{(time.perf_counter() - start) * 1000:.0f} ms, {len(symbols)} symbols "
                   f"(open to diagnostics {took * 1000:.0f} ms)")
        errors = folder / "errors.plan"
        text = "".join(f"on +nope{i}(X) => nogoal{i}(X);\n" for i in range(4000))
        took, n = _open(link, errors, text)
        out.append(f"{n} checker diagnostics ({len(text) // 1000} KB): open to diagnostics "
                   f"{took:.2f} s")
        for i in range(10_000):
            (folder / f"c{i}.plan").write_text('include "cycles.plan";\n')
        root = folder / "cycles.plan"
        took, n = _open(link, root, "".join(f'include "c{i}.plan";\n' for i in range(10_000)))
        out.append(f"include cycles of 10,000 files: {n} diagnostics at the root in {took:.2f} s")
        big = folder / "big.plan"
        body = "".join(f"on +nope{i}(X) => nogoal{i}(X);\n" for i in range(16_000))
        took, n = _open(link, big, body)
        out.append(f"a {len(body) // 1000} KB plan with {n} diagnostics: open to diagnostics "
                   f"{took:.2f} s")
        start = time.perf_counter()
        for v in range(2, 22):
            link.send({"method": "textDocument/didChange", "params": {
                "textDocument": {"uri": big.as_uri(), "version": v},
                "contentChanges": [{"text": body + f"# keystroke {v}\n"}]}})
        link.send({"id": 3, "method": "textDocument/hover", "params": {
            "textDocument": {"uri": big.as_uri()}, "position": {"line": 0, "character": 4}}})
        link.receive(lambda m: m.get("id") == 3)
        hover = time.perf_counter() - start
        link.receive(lambda m: _published(big.as_uri())(m))
        settled = time.perf_counter() - start
        out.append(f"20 keystrokes on it, then a hover: answered after {hover:.2f} s; the "
                   f"diagnostics of a later version after {settled:.2f} s")
        _close(link)
        link = _session(folder)
        huge = folder / "huge.plan"
        text = "".join(f"belief h{i}(x);\nplan p{i} {{\n    +h{i}(1);\n}}\ngoal p{i};\n"
                       for i in range(110_000))
        took, n = _open(link, huge, text)
        out.append(f"a {len(text) / 1e6:.1f} MB plan: diagnostics ({n}) after {took:.1f} s; "
                   f"the server's peak memory {_peak_kb(link.proc.pid) / 1024:.0f} MB")
        _close(link)
    print("asaf-bdi lsp on large documents, one run each:")
    for line in out:
        print("  " + line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
