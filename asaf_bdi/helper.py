"""Helper processes of a run: the database's writer (asaf_bdi/db_writer.py) and the
trace's JSON lines writer (asaf_bdi/trace_writer.py). Each is a fresh interpreter
joined to the run by a socket, and each crossing of that socket holds Ctrl-C until the
message is whole (:class:`HeldSignals`).

A helper is a fresh interpreter, not a fork of the run: a forked child shares the run's
memory pages, and every page the run then writes is copied once. On this machine that
was about 1,900 page faults, some 50 ms, per run: twice the cycle's own time on a 3 s
run sampled every 10 ms. It starts without ``site``, with the run's import path, and
imports only its own module and what unpickling a message needs, in about 40 ms.
"""

from __future__ import annotations

import os
import sys

NICE = 10  # a helper's scheduling priority below the run's: the run's cycle comes first

# how a helper's interpreter starts: without site, on the run's import path (the
# package's folder first), then its module's main() with the rest of its arguments
_BOOT = ("import sys; sys.path[:0] = sys.argv[1].split(sys.argv[2]); "
         "import importlib; importlib.import_module(sys.argv[3]).main(sys.argv[4:])")


def can_spawn() -> bool:
    """Whether this platform can hand a fresh interpreter a socket (POSIX)."""
    return os.name == "posix" and bool(sys.executable)


def spawn(module: str, args: list, pass_fds: tuple = ()):
    """Start ``module``'s ``main(argv)`` in a fresh interpreter, its argv the socket's
    file descriptor and then ``args``: (the run's end of the socket, as a
    multiprocessing Connection; ``wait(timeout_s)``, which returns once the helper has
    ended, killing it if it outlasts ``timeout_s``; its ``pid``). ``pass_fds``: more file
    descriptors the helper inherits (a stream it writes to). POSIX only (can_spawn)."""
    import socket
    import subprocess
    from multiprocessing.connection import Connection
    ours, theirs = socket.socketpair()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    path = [root] + [p for p in sys.path if p and os.path.isdir(p)]
    try:
        proc = subprocess.Popen(
            [sys.executable, "-S", "-c", _BOOT, os.pathsep.join(path), os.pathsep, module,
             str(theirs.fileno()), *args],
            pass_fds=(theirs.fileno(), *pass_fds), stdin=subprocess.DEVNULL)
    except BaseException:
        ours.close()
        raise
    finally:
        theirs.close()

    return Connection(ours.detach()), _Waiter(proc)


class _Waiter:
    """``wait(timeout_s)`` for a helper: returns once it has ended, killing it if it
    outlasts ``timeout_s``. ``pid``: its process id."""

    def __init__(self, proc):
        self.proc, self.pid = proc, proc.pid

    def __call__(self, timeout: float) -> None:
        import subprocess
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def readable(conn):
    """``readable(timeout_s)`` for the run's or the helper's end of a socket or pipe
    (a multiprocessing Connection): whether a message, or the other end's close, is
    there to read within ``timeout_s``. One ``select.poll`` of its descriptor, made
    once, where the platform has it: 0.35 against 3.5 us a call for the Connection's
    own poll, which builds a selector each time (each side asks after every message it
    sends, the database writer every millisecond while it waits); else that poll."""
    import select
    try:
        fd = conn.fileno()
        poller = select.poll()
    except (AttributeError, OSError, ValueError):
        return conn.poll
    poller.register(fd, select.POLLIN)
    wait = poller.poll
    return lambda timeout_s: bool(wait(int(timeout_s * 1000)))


class HeldSignals:
    """Ctrl-C and SIGTERM held while a message crosses the socket to or from a helper,
    and let through once it is whole: an interrupt in the middle of one would leave
    neither side able to read the other's next. Only the main thread can set handlers;
    elsewhere nothing is held (and ``Database._stop_writer`` copes with a torn message)."""

    NAMES = ("SIGINT", "SIGTERM")
    # The handlers are swapped with the signal module's C functions (_signal): its Python
    # wrappers turn every handler into an enum member and back, 19 us a message here
    # against about 1 us. Their handlers are the same objects, SIG_DFL and SIG_IGN plain
    # numbers.
    try:
        import _signal as _raw
    except ImportError:  # an interpreter without it: the wrappers do the same
        import signal as _raw

    def __enter__(self):
        import threading
        self.held: list = []
        self.saved: list = []
        if threading.current_thread() is threading.main_thread():
            raw = self._raw
            for name in self.NAMES:
                signum = getattr(raw, name, None)
                if signum is None:
                    continue
                before = raw.getsignal(signum)
                if before is None:  # a handler set outside Python: left alone
                    continue
                raw.signal(signum, self._hold)
                self.saved.append((signum, before))
        return self

    def _hold(self, signum, frame) -> None:
        self.held.append((signum, frame))

    def __exit__(self, *exc) -> None:
        import signal
        raw = self._raw
        for signum, before in self.saved:
            raw.signal(signum, before)
        handlers = dict(self.saved)
        for signum, frame in self.held:
            handler = handlers[signum]
            if callable(handler):
                handler(signum, frame)  # Ctrl-C: KeyboardInterrupt, from here
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)
