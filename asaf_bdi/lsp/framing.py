"""The language server's stdio framing: ``Content-Length`` headers and JSON-RPC bodies,
read so that no input can end the server or leave it deaf.

pygls's own loop reads a body of whatever length a header says (a huge
``Content-Length`` is a MemoryError and the end of the server) and, after a header it
cannot read, waits for ever for a length that never comes. Here:

- a header line is read up to MAX_HEADER_LINE bytes; a longer one is skipped;
- a ``Content-Length`` that is not a whole number of bytes (``abc``, ``-5``), a message
  without one, or one larger than MAX_MESSAGE_BYTES is a skipped message, said on stderr;
  its body, if it comes, is read as header lines (each bounded, none kept) until the next
  ``Content-Length`` header, so nothing is held and the next message is found;
- a body that is not JSON gets a ``ParseError`` answer, a request whose params do not fit
  its method an ``InvalidParams`` answer with its id, and any other failure to read one an
  ``InternalError``: every request id is answered, with an LSP error code and no
  traceback;
- after a body that was too short, the rest of it runs into the next header line: a
  header is looked for inside such a line, so one message is lost at most.
"""

from __future__ import annotations

import asyncio
import json
import sys
from typing import Callable, Optional

MAX_HEADER_LINE = 8192  # bytes of one header line
MAX_MESSAGE_BYTES = 64 * 1024 * 1024  # a body larger than this is skipped, not read
HEADER = b"content-length:"

PARSE_ERROR, INVALID_REQUEST, INVALID_PARAMS, INTERNAL_ERROR = -32700, -32600, -32602, -32603


def _length(line: bytes):
    """The Content-Length a header line gives: an int, None when the line is another
    header, or a string saying why the length cannot be read."""
    low = line.lower()
    at = low.find(HEADER)
    if at < 0:
        return None
    value = line[at + len(HEADER):].strip()
    if not value.isdigit() or len(value) > 15:
        return f"Content-Length {value[:40].decode('latin-1')!r} is not a number of bytes"
    return int(value)


async def read_messages(stdin, protocol, executor, stop, say: Callable[[str], None],
                        answer: Callable[[object, int, str], None]) -> None:
    """Read framed messages from ``stdin`` (a binary file) until it ends or ``stop`` is set,
    handing each to ``protocol`` (pygls's JsonRPCProtocol). ``say`` tells a person what was
    skipped (stderr); ``answer(id, code, message)`` sends an error response."""
    loop = asyncio.get_running_loop()

    def read(fn, *args):
        return loop.run_in_executor(executor, fn, *args)
    length: Optional[int] = None
    problem: Optional[str] = None
    while not stop.is_set():
        line = await read(stdin.readline, MAX_HEADER_LINE)
        if not line:
            return
        if not line.endswith(b"\n"):  # longer than a header line can be: skip the rest;
            # its end may hold the next message's header, after a body that ran into it
            while line and not line.endswith(b"\n"):
                tail = line[-len(HEADER) - 24:]
                line = await read(stdin.readline, MAX_HEADER_LINE)
            got = _length(tail + line) if line else None
            if isinstance(got, int):
                length, problem = got, None
            else:
                length, problem = None, f"a header line longer than {MAX_HEADER_LINE} bytes"
            continue
        if line.strip():  # a header
            got = _length(line)
            if isinstance(got, int):
                length, problem = got, None
            elif got is not None:
                length, problem = None, got
            continue
        # the blank line that ends the headers
        if length is None:
            say(f"asaf-bdi lsp: skipped a message: {problem or 'it has no Content-Length'}")
            problem = None
            continue
        if length > MAX_MESSAGE_BYTES:  # not read by its length: what follows is read as
            # header lines (bounded, dropped) until the next header, as after a bad one
            say(f"asaf-bdi lsp: skipped a message of {length} bytes: a message has at most "
                f"{MAX_MESSAGE_BYTES} bytes")
            length = None
            continue
        want, length = length, None
        body = await read(stdin.read, want)
        if len(body) < want:  # the stream ended inside the body
            return
        handle(body, protocol, say, answer)


def handle(body: bytes, protocol, say: Callable[[str], None],
           answer: Callable[[object, int, str], None]) -> None:
    """One message's body: parsed, made into pygls's message object and handled; what
    cannot be is answered (a request) or said (a notification)."""
    try:
        data = json.loads(body)
    except (ValueError, RecursionError) as err:
        say(f"asaf-bdi lsp: a message that is not JSON: {err}")
        answer(None, PARSE_ERROR, f"the message is not JSON: {err}")
        return
    msg_id = data.get("id") if isinstance(data, dict) else None
    if not isinstance(data, dict) or "jsonrpc" not in data:
        answer(msg_id, INVALID_REQUEST, "a JSON-RPC 2.0 message is an object with jsonrpc")
        return
    try:
        message = protocol.structure_message(data)
    except Exception as err:  # noqa: BLE001 - pygls raises its own and cattrs' errors
        code = getattr(err, "code", None)
        code = code if isinstance(code, int) else INTERNAL_ERROR
        if code == INTERNAL_ERROR and "params" in data:
            code = INVALID_PARAMS  # the params do not have the shape the method takes
        why = f"{data.get('method', 'the message')}: its params are not valid" \
            if code == INVALID_PARAMS else f"the message could not be read ({type(err).__name__})"
        if msg_id is not None and "method" in data:
            answer(msg_id, code, why)
        else:
            say(f"asaf-bdi lsp: {why}")
        return
    try:
        protocol.handle_message(message)
    except Exception as err:  # noqa: BLE001 - a handler's failure is answered, not fatal
        print(f"asaf-bdi lsp: {type(err).__name__}: {err}", file=sys.stderr)
        if msg_id is not None and "method" in data:
            answer(msg_id, INTERNAL_ERROR, f"{type(err).__name__}: {err}")
