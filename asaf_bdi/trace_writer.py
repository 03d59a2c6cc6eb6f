"""JSON lines of trace records, formatted and written by a process of their own.

:class:`JsonLinesProcess` is a trace sink (core/trace.py) for a stream with a file
descriptor: a file, a pipe, the terminal. The run keeps each cycle's record raw and
sends them to a helper process (asaf_bdi/helper.py) BATCH at a time, or SEND_S after
the first of them, pickled; the helper makes each record's dict, encodes it (orjson when
installed, as JsonLinesWriter does) and writes the lines to the stream's descriptor.
The run's cycle so pays for keeping its records and pickling them, not for formatting
them: building a record's dicts in Python costs more than the cycle that made it.

The lines are the ones :class:`~asaf_bdi.core.trace.JsonLinesWriter` writes in the
run's process, in the same order. A batch that pickle cannot take (a value a plugin put
in an action's arguments that is not plain data) is formatted in the run's process and
sent as text, so no record is lost. The helper ignores Ctrl-C (the run stops on it and
closes the sink, which writes what came); it answers ``error ERRNO TEXT`` as soon as a
write fails (the reader went away, the disk is full) and ``done N`` when the run
closes it. :func:`json_lines` gives this sink where the platform can start the helper
and the stream has a descriptor, else a JsonLinesWriter.
"""

from __future__ import annotations

import errno as _errno
import os
import pickle
import select
import signal
import struct

from . import helper
from .core.trace import CycleTrace, HeldInBatches, JsonLinesWriter, _dumps

RECORDS = b"R"  # a pickled list of (agent, cycle, time, entries)
TEXT = b"T"  # JSON lines already made
END = b"E"  # write what came, answer ``done N`` and end


class TraceWriteError(OSError):
    """The trace's lines could not all be written."""


class JsonLinesProcess(HeldInBatches):
    """A trace sink that has a helper process write each record as one line of JSON to
    ``stream``'s file descriptor. :meth:`close` (or leaving a ``with`` block) writes
    what is left, waits for the helper and raises :class:`TraceWriteError` if a line
    could not be written (BrokenPipeError when the reader went away)."""

    lazy_trace = True
    # A message every BATCH records: one write to the socket and one wake-up of the
    # helper per 64 records, not per record. SEND_S: what a slow run makes still reaches
    # the stream within a fifth of a second.
    SEND_S = 0.2

    def __init__(self, stream):
        stream.flush()  # what the run wrote before comes first
        fd = stream.fileno()
        self._conn, self._wait = helper.spawn("asaf_bdi.trace_writer", [str(fd)],
                                              pass_fds=(fd,))
        # the run's end written without blocking (_write), so that Ctrl-C is let through
        # while a slow reader of the stream keeps the helper from reading
        self._sock = self._conn.fileno()
        self._readable = helper.readable(self._conn)
        os.set_blocking(self._sock, False)
        self._buf: list = []
        self._torn = False  # an interrupt stopped a message part-way
        self.closed = False

    @property
    def pid(self) -> int:
        """The helper's process id."""
        return self._wait.pid

    def __call__(self, rec: CycleTrace) -> None:
        buf = self._buf
        buf.append(rec)
        if self._due(len(buf), self.SEND_S):
            self._send()

    def _send(self) -> None:
        buf = self._buf
        try:
            message = RECORDS + pickle.dumps([(r.agent, r.cycle, r.time, r.entries)
                                              for r in buf], pickle.HIGHEST_PROTOCOL)
        except Exception:  # noqa: BLE001 - a value pickle cannot take: formatted here
            dumps = _dumps()
            message = TEXT + "".join([dumps(r.to_dict()) + "\n" for r in buf]).encode()
        self._write(message)
        self._buf = []
        if self._readable(0):  # the helper speaks only when a write failed, or at the end
            self._answer()

    def _write(self, message: bytes) -> None:
        """One message, framed as multiprocessing's Connection frames it (the helper
        reads it with one). The socket does not block: while it is full, the run waits
        in select, where Ctrl-C stops it; a message an interrupt stopped part-way is
        torn, and the helper then gets no more (close)."""
        if self._torn:
            raise TraceWriteError(_errno.EPIPE, "an interrupt stopped a message to the "
                                  "trace's writer part-way; no more records can be written")
        if self.closed:
            raise TraceWriteError(_errno.EPIPE, "the trace's sink is closed")
        data = memoryview(struct.pack("!i", len(message)) + message)
        sent, fd = 0, self._sock
        try:
            while sent < len(data):
                try:
                    sent += os.write(fd, data[sent:])
                except BlockingIOError:
                    select.select([], [fd], [], 0.5)
        except OSError:
            self._gone()
        except BaseException:
            self._torn = sent > 0
            raise

    def _gone(self):
        self._shut()
        raise TraceWriteError(_errno.EPIPE, "the trace's writer process stopped before "
                              "every record was written")

    def _answer(self) -> int:
        """The helper's answer: the number of lines it wrote, or its error raised."""
        conn, readable = self._conn, self._readable
        try:
            while not readable(0.5):  # waited for with Ctrl-C let through
                pass
            with helper.HeldSignals():
                text = conn.recv_bytes().decode("utf-8", "replace")
        except (EOFError, OSError):
            self._gone()
        status, _, rest = text.partition(" ")
        if status == "done":
            return int(rest)
        self._shut()
        code, _, detail = rest.partition(" ")
        code = int(code) if code.isdigit() else 0
        if code == _errno.EPIPE:
            raise BrokenPipeError(code, f"the trace's reader went away: {detail}")
        raise TraceWriteError(code or _errno.EIO, f"the trace could not be written: {detail}")

    def close(self) -> None:
        """Write what is left, wait until every line is written, end the helper. After
        an interrupt tore a message, the helper writes every whole one it got, and the
        records of the torn one and after are not written."""
        if self.closed:
            return
        if self._torn:
            self._shut()
            return
        try:
            if self._buf:
                self._send()
            self._write(END)
            self._answer()
        finally:
            self._shut()

    def _shut(self) -> None:
        if not self.closed:
            self.closed = True
            self._buf = []
            self._conn.close()
            self._wait(5.0)


def json_lines(stream):
    """A trace sink writing JSON lines to ``stream``: a :class:`JsonLinesProcess` where
    the platform can start its helper and the stream has a file descriptor, else (or when
    the helper cannot be started) a JsonLinesWriter in the run's process. Close it when
    the run ends."""
    if helper.can_spawn():
        try:
            stream.fileno()
        except (AttributeError, OSError, ValueError):
            pass  # io.StringIO and the like: no descriptor to hand on
        else:
            try:
                return JsonLinesProcess(stream)
            except OSError:  # no process to be had (too many open, say): written here
                pass
    return JsonLinesWriter(stream)


def main(argv: list) -> None:
    """The helper interpreter's entry: ``SOCKET_FD OUT_FD``."""
    from multiprocessing.connection import Connection
    serve(Connection(int(argv[0])), int(argv[1]))


def serve(conn, fd: int) -> None:
    """Write the records that come over ``conn`` to ``fd`` as JSON lines until END, or
    until the run's end of the socket closes (the run was killed: what came is written)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the run stops on Ctrl-C and closes us
    try:
        os.nice(helper.NICE)
    except (AttributeError, OSError):
        pass
    encode = _dumps(text=False)
    written, failed = 0, None
    while True:
        try:
            message = conn.recv_bytes()
        except (EOFError, OSError):
            message = END  # the run is gone: what came is written
        kind, body = message[:1], message[1:]
        if kind == END:
            break
        if failed is not None:
            continue  # a write failed: the rest is read and dropped until the run ends
        try:
            if kind == RECORDS:
                # one memo of literal texts for the batch, which stays alive meanwhile: a
                # reading's argument tuple is shown again by the next cycle's records (the
                # belief it replaces), 123.8k instead of 130.6k instructions a percept
                # for the peer benchmark's records (callgrind)
                lines, memo = [], {}
                batch = pickle.loads(body)
                for agent, cycle, t, entries in batch:
                    rec = CycleTrace(agent, cycle, t)
                    rec.entries = entries
                    lines.append(encode(rec.to_dict(memo)))
                lines.append(b"")
                _write_all(fd, b"\n".join(lines))
                written += len(lines) - 1
            else:
                _write_all(fd, body)
                written += body.count(b"\n")
        except OSError as err:
            failed = f"error {err.errno or 0} {err.strerror or err}"
        except Exception as err:  # noqa: BLE001 - a message that cannot be read or shown
            failed = f"error {_errno.EIO} {type(err).__name__}: {err}"
        if failed is not None:  # said at once; the run reads it at its next send
            try:
                conn.send_bytes(failed.encode("utf-8"))
            except OSError:
                return
    if failed is None:  # a failure was said already, and the run has read nothing since
        try:
            conn.send_bytes(f"done {written}".encode("utf-8"))
        except OSError:
            pass


def _write_all(fd: int, data: bytes) -> None:
    view, n = memoryview(data), 0
    while n < len(view):
        n += os.write(fd, view[n:])
