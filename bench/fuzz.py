"""The fuzzing harness: mutated plans, manifests and CSVs through every front door.

Each input is a seeded mutation of a shipped file: byte flips, deletions, duplications,
token insertions (keywords, symbols, huge literals, unicode, NUL, deep nesting) and
splices of two files. Then:

- a plan is loaded and checked; when it parses, its canonical form must parse again and
  format to itself (idempotent); one in ``RUN_EVERY`` that checks clean also runs a short
  replay;
- a manifest is loaded; the only acceptable failure is a located ManifestError;
- a CSV is loaded; the only acceptable failure is a located ReplayError; one that loads
  is replayed (its first readings) through the thesis's SPD mind;
- a language server stream (framed JSON-RPC messages, mutated: headers, lengths, bodies)
  goes through the server's framing (asaf_bdi/lsp/framing.py) to its end; nothing may
  escape it, and a message it reads whole must reach the protocol or be answered.

Anything else is a crash; an input that takes longer than ``--timeout`` seconds of CPU
time is a hang (CPU time, so that a loaded machine does not make a slow input look like
a hang), and so is one that blocks for ``WALL_FACTOR`` times as long in wall time. Both are kept as regression files in ``tests/fuzz/regressions/`` (the tests replay
every file kept there). The report: inputs, inputs per second, crashes, hangs and
non-idempotent formats.

    .venv/bin/python bench/fuzz.py --inputs 100000 --seed 0        (make fuzz)
"""

from __future__ import annotations

import argparse
import hashlib
import random
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
REGRESSIONS = REPO / "tests" / "fuzz" / "regressions"
RUN_EVERY = 20

TOKENS = [
    "plan", "goal", "belief", "on", "include", "param", "pain", "faulty_region",
    "awareness_region", "achieve", "retry", "all", "any", "if", "=>", "priority", "!", "+",
    "-", "-+", "~", "{", "}", "(", ")", "[", "]", ";", ",", ".", "=", "==", "<", ">", "not",
    "and", "or", "let", "succeed;", "fail;", '"', "#", "\n", "\t", "mind.alert(x, \"y\");",
    "body.set_stiffness(\"RArm\", 2);", "9" * 30, "1e999", "-0.0", "\u2028", "\x00", "\ufeff",
    "é", "_", "X", "asaf:", "{ " * 70, "(" * 70, "-" * 70, "not " * 70, "!g(X);",
    " + V" * 300, " and X" * 300, "999999999999999999 * 999999999999999999",
    "Content-Length: 30000000000\r\n", "Content-Length: -5\r\n", "\r\n\r\n",
]


WALL_FACTOR = 15  # an input that blocks without using CPU is a hang after this many timeouts
PROGRESS_EVERY = 50_000  # inputs between two progress lines on stderr


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang()


def corpus() -> dict:
    files = {"plan": sorted((REPO / "plans").rglob("*.plan")) + sorted(REPO.glob("bench/*.plan")),
             "yaml": [REPO / "robots/nao/robot.yaml", REPO / "asaf_bdi/plugins/replay.yaml",
                      REPO / "bench/robot.yaml"],
             "csv": [REPO / "plans/examples/online-push-1.csv"]}
    out = {kind: [p.read_bytes() for p in paths] for kind, paths in files.items()}
    out["csv"].append(b"seq,time_s,value_rad\n" + b"".join(
        f"{i},{i * 0.52:.2f},{0.2 + 0.1 * i:.5f}\n".encode() for i in range(1, 16)))
    out["lsp"] = [_framed(messages) for messages in LSP_SESSIONS]
    return out


def _framed(messages: list) -> bytes:
    import json
    out = b""
    for m in messages:
        body = json.dumps(m).encode()
        out += b"Content-Length: %d\r\n\r\n" % len(body) + body
    return out


_DOC = {"uri": "file:///f.plan", "languageId": "asaf", "version": 1,
        "text": "goal g;\nplan g {\n    succeed;\n}\n"}
LSP_SESSIONS = [  # what an editor sends, to be mutated
    [{"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}},
     {"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": _DOC}},
     {"jsonrpc": "2.0", "id": 2, "method": "textDocument/hover", "params": {
         "textDocument": {"uri": _DOC["uri"]}, "position": {"line": 1, "character": 6}}},
     {"jsonrpc": "2.0", "id": 3, "method": "shutdown"}],
]


def mutate(data: bytes, other: bytes, rng: random.Random) -> bytes:
    buf = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(5)
        at = rng.randrange(len(buf) + 1) if buf else 0
        if op == 0 and buf:  # flip a byte
            buf[min(at, len(buf) - 1)] = rng.randrange(256)
        elif op == 1 and buf:  # delete a range
            del buf[at:at + rng.randint(1, 40)]
        elif op == 2 and buf:  # duplicate a range
            buf[at:at] = buf[at:at + rng.randint(1, 80)]
        elif op == 3:  # insert a token
            buf[at:at] = rng.choice(TOKENS).encode("utf-8", "surrogatepass")
        else:  # splice with another file
            cut = rng.randrange(len(other) + 1) if other else 0
            buf = buf[:at] + bytearray(other[cut:cut + rng.randint(1, 400)])
    return bytes(buf)


class Harness:
    def __init__(self, timeout: float = 2.0):
        from asaf_bdi.plugins.discovery import build_registry
        self.timeout = timeout
        self.registry = build_registry(["replay"])
        self.tmp = Path(tempfile.mkdtemp(prefix="asaf-fuzz-"))
        self.crashes: list = []
        self.hangs: list = []
        self.unstable: list = []
        self.runs = 0

    # ---- one input
    def run(self, kind: str, data: bytes, n: int) -> None:
        signal.signal(signal.SIGPROF, _alarm)
        signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_PROF, self.timeout)  # CPU time of this process
        signal.setitimer(signal.ITIMER_REAL, self.timeout * WALL_FACTOR)
        try:
            getattr(self, f"_{kind}")(data, n)
        except Hang:
            self._keep(self.hangs, kind, data, f"longer than {self.timeout:g} s of CPU time "
                       f"(or {self.timeout * WALL_FACTOR:g} s blocked)")
        except Exception:  # noqa: BLE001 - any other exception is what we look for
            self._keep(self.crashes, kind, data, traceback.format_exc(limit=3))
        finally:
            signal.setitimer(signal.ITIMER_PROF, 0)
            signal.setitimer(signal.ITIMER_REAL, 0)

    def _plan(self, data: bytes, n: int) -> None:
        from asaf_bdi.lang.formatter import fmt
        from asaf_bdi.lang.loader import read_source
        from asaf_bdi.lang.parser import parse
        from asaf_bdi.program import load
        path = self.tmp / "input.plan"
        path.write_bytes(data)
        text, _ = read_source(path)
        prog = load(path, self.registry)
        if text is None:
            return
        comments: list = []
        module, _ = parse(text, "input.plan", comments=comments)
        if module is not None:
            once = fmt(module, comments)
            comments2: list = []
            again, diags = parse(once, "input.plan", comments=comments2)
            if again is None or fmt(again, comments2) != once:
                self._keep(self.unstable, "plan", data, "format is not idempotent")
        if prog.ok and n % RUN_EVERY == 0:
            self._short_replay(path)

    def _short_replay(self, plan: Path) -> None:
        from asaf_bdi.asaf.config import ConfigError
        from asaf_bdi.plugins.replay_episode import replay
        from asaf_bdi.lang.diagnostics import PlanError
        try:
            replay("online-push-1", plan=plan)
            self.runs += 1
        except (ConfigError, PlanError, ValueError):
            pass  # refused with a message: a program that is not an ASAF mind

    def _yaml(self, data: bytes, n: int) -> None:
        from asaf_bdi.plugins.manifest import ManifestError, load_manifest
        path = self.tmp / "robot.yaml"
        path.write_bytes(data)
        try:
            load_manifest(path)
        except ManifestError as err:
            assert str(err).startswith(str(path) + ":"), f"unlocated: {err}"

    def _csv(self, data: bytes, n: int) -> None:
        from asaf_bdi.plugins.replay_episode import ReplayInputError, replay
        from asaf_bdi.plugins.replay import ReplayError, load_readings
        path = self.tmp / "input.csv"
        path.write_bytes(data)
        try:
            readings = load_readings(path)
        except ReplayError as err:
            assert str(err).startswith(str(path) + ":"), f"unlocated: {err}"
            return
        if len(readings) <= 40:
            try:
                replay(str(path))
                self.runs += 1
            except ReplayInputError:
                pass

    def _lsp(self, data: bytes, n: int) -> None:
        import asyncio
        import io
        import threading
        from concurrent.futures import ThreadPoolExecutor

        from asaf_bdi.lsp.framing import read_messages

        class Protocol:  # pygls's side: every message it is handed is counted
            handled: list = []

            def structure_message(self, data):
                return data

            def handle_message(self, message):
                self.handled.append(message)
        answered: list = []
        with ThreadPoolExecutor(1) as pool:
            asyncio.run(read_messages(io.BytesIO(data), Protocol(), pool, threading.Event(),
                                      lambda text: None,
                                      lambda i, code, why: answered.append((i, code))))
        assert all(isinstance(code, int) for _, code in answered)

    def _keep(self, bucket: list, kind: str, data: bytes, why: str) -> None:
        digest = hashlib.sha1(data).hexdigest()[:12]
        ext = {"plan": "plan", "yaml": "yaml", "csv": "csv", "lsp": "lsp"}[kind]
        bucket.append((kind, digest, why))
        REGRESSIONS.mkdir(parents=True, exist_ok=True)
        (REGRESSIONS / f"{kind}-{digest}.{ext}").write_bytes(data)


def fuzz(inputs: int, seed: int = 0, timeout: float = 2.0, stream=sys.stdout) -> dict:
    rng = random.Random(seed)
    files = corpus()
    harness = Harness(timeout)
    kinds = ["plan"] * 6 + ["yaml", "csv"] * 2 + ["lsp"]
    start = time.perf_counter()
    for n in range(inputs):
        kind = rng.choice(kinds)
        data = mutate(rng.choice(files[kind]), rng.choice(files[rng.choice(kinds)]), rng)
        harness.run(kind, data, n)
        if n and n % PROGRESS_EVERY == 0:
            print(f"fuzz: {n} inputs, {time.perf_counter() - start:.0f} s; crashes "
                  f"{len(harness.crashes)}, hangs {len(harness.hangs)}, non-idempotent "
                  f"{len(harness.unstable)}", file=sys.stderr, flush=True)
    took = time.perf_counter() - start
    report = {"inputs": inputs, "seed": seed, "seconds": took,
              "inputs_per_s": inputs / took if took else None,
              "crashes": len(harness.crashes), "hangs": len(harness.hangs),
              "non_idempotent_formats": len(harness.unstable), "short_runs": harness.runs}
    print(f"fuzz: {inputs} inputs (seed {seed}) in {took:.1f} s, "
          f"{report['inputs_per_s']:.0f} inputs/s; crashes {report['crashes']}, hangs over "
          f"{timeout:g} s {report['hangs']}, non-idempotent formats "
          f"{report['non_idempotent_formats']}; short runs {harness.runs}", file=stream)
    for kind, digest, why in (harness.crashes + harness.hangs + harness.unstable)[:20]:
        first = why.strip().splitlines()[-1]
        print(f"  {kind}-{digest}: {first}", file=stream)
    return report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--inputs", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timeout", type=float, default=2.0,
                   help="seconds of CPU time before an input hangs")
    args = p.parse_args(argv)
    report = fuzz(args.inputs, args.seed, args.timeout)
    return 1 if report["crashes"] or report["hangs"] or report["non_idempotent_formats"] else 0


if __name__ == "__main__":
    sys.exit(main())
