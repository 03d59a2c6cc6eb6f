"""How long the language server takes from an edit to its diagnostics, over stdio.

Starts ``asaf-bdi lsp`` as an editor does, opens a shipped plan, then sends N edits (the
whole text each time, every other one with a mistake in it) and times each one from the
moment ``didChange`` is written to the moment its ``publishDiagnostics`` has been read.

    python bench/lsp_latency.py [--plan plans/protective_spd.plan] [--edits 200]

Each edit must be checked: the broken text's diagnostics hold an error and the clean
text's none, or the benchmark stops with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path


class Link:
    def __init__(self, folder: Path):
        self.proc = subprocess.Popen([sys.executable, "-m", "asaf_bdi", "lsp"], cwd=folder,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)

    def send(self, message: dict) -> None:
        body = json.dumps(dict(message, jsonrpc="2.0")).encode()
        self.proc.stdin.write(b"Content-Length: %d\r\n\r\n%s" % (len(body), body))
        self.proc.stdin.flush()

    def receive(self, until) -> dict:
        while True:
            length = 0
            while (line := self.proc.stdout.readline().strip()):
                if line.lower().startswith(b"content-length:"):
                    length = int(line.split(b":")[1])
            message = json.loads(self.proc.stdout.read(length))
            if until(message):
                return message


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plan", default="plans/protective_spd.plan")
    ap.add_argument("--edits", type=int, default=200)
    args = ap.parse_args()
    path = Path(args.plan).resolve()
    text = path.read_text()
    broken = text + "\nplan nowhere { mind.alert(1, 2, 3); }\n"
    link = Link(path.parent)
    link.send({"id": 1, "method": "initialize", "params": {"capabilities": {}}})
    link.receive(lambda m: m.get("id") == 1)
    link.send({"method": "initialized", "params": {}})
    uri = path.as_uri()

    def published(m):
        return m.get("method") == "textDocument/publishDiagnostics" and \
            m["params"]["uri"] == uri
    start = time.perf_counter()
    link.send({"method": "textDocument/didOpen", "params": {"textDocument": {
        "uri": uri, "languageId": "asaf", "version": 1, "text": text}}})
    link.receive(published)
    first = time.perf_counter() - start
    times, counts = [], set()
    for i in range(args.edits):
        new = broken if i % 2 == 0 else text
        start = time.perf_counter()
        link.send({"method": "textDocument/didChange", "params": {
            "textDocument": {"uri": uri, "version": i + 2},
            "contentChanges": [{"text": new}]}})
        message = link.receive(published)
        times.append(time.perf_counter() - start)
        diagnostics = message["params"]["diagnostics"]
        counts.add(len(diagnostics))
        errors = sum(1 for d in diagnostics if d.get("severity") == 1)
        if (errors == 0) == (new is broken):  # each edit must be checked, not timed only
            print(f"edit {i + 1}: {errors} errors published for the "
                  f"{'broken' if new is broken else 'clean'} text", file=sys.stderr)
            return 2
    link.send({"id": 2, "method": "shutdown"})
    link.receive(lambda m: m.get("id") == 2)
    link.send({"method": "exit"})
    link.proc.wait(timeout=30)
    ms = sorted(t * 1000 for t in times)
    p95 = ms[int(0.95 * (len(ms) - 1))]
    print(f"asaf-bdi lsp, {path.name} and its includes, {args.edits} edits (whole text each):")
    print(f"  open to first diagnostics: {first * 1000:.1f} ms")
    print(f"  edit to diagnostics: median {statistics.median(ms):.1f} ms, p95 {p95:.1f} ms, "
          f"max {ms[-1]:.1f} ms")
    print(f"  diagnostics per publication seen: {sorted(counts)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
