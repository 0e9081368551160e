"""A local worker process: reads chunk tasks from a pipe, writes chunk results back.

Started by :class:`antenna_drake.sweep.executors.LocalProcesses`, either
forked from the sweep's process (Linux: the imports and warmed modules are
inherited, start-up about 10 ms) or as a fresh interpreter running
:func:`main` with the parent's PID as argument (tasks on stdin, results on
stdout). Frames are an 8-byte
little-endian length followed by a pickle.

A worker never outlives its parent: it exits when its task pipe reaches end of
file (the parent closed it or died) and a watchdog thread ends it within
:data:`PARENT_POLL_S` when its parent process is gone (``os.getppid()``
changes), even in the middle of a chunk. It ignores SIGINT (Ctrl-C in a
terminal reaches the whole process group; the parent decides) and ends
quietly on SIGTERM.
"""

from __future__ import annotations

import os
import signal
import struct
import sys
import threading
import time

from antenna_drake.sweep.chunks import run_chunk

#: How often a worker checks that its parent is alive (s).
PARENT_POLL_S = 0.2
_HEADER = struct.Struct("<Q")


def read_frame(fd: int) -> bytes | None:
    """One frame from file descriptor ``fd``; None at end of file (also mid-frame)."""
    head = _read_exact(fd, _HEADER.size)
    if head is None:
        return None
    return _read_exact(fd, _HEADER.unpack(head)[0])


def _read_exact(fd: int, n: int) -> bytes | None:
    parts, got = [], 0
    while got < n:
        b = os.read(fd, min(n - got, 1 << 20))
        if not b:
            return None
        parts.append(b)
        got += len(b)
    return b"".join(parts)


def write_frame(fd: int, payload: bytes) -> None:
    data = memoryview(_HEADER.pack(len(payload)) + payload)
    while data:
        n = os.write(fd, data)
        data = data[n:]


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(0)
        time.sleep(PARENT_POLL_S)


def serve(rfd: int, wfd: int, parent_pid: int) -> None:
    """The worker loop (never returns): run every task read from ``rfd``, answer on ``wfd``."""
    import pickle

    import cloudpickle

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True, name="watch-parent").start()
    while True:
        frame = read_frame(rfd)
        if frame is None:
            os._exit(0)
        try:
            task = pickle.loads(frame)
            answer: tuple = ("ok", run_chunk(task))
        except Exception as e:  # a task that cannot be loaded or run: the parent reports it
            answer = ("error", f"{type(e).__name__}: {e}")
        try:
            write_frame(wfd, cloudpickle.dumps(answer))
        except OSError:  # the parent is gone
            os._exit(0)


def main() -> None:  # pragma: no cover - runs in a spawned process
    parent = int(sys.argv[1])
    rfd, wfd = os.dup(0), os.dup(1)
    os.dup2(2, 1)  # whatever a metric prints goes to stderr, never into the result pipe
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    init = read_frame(rfd)
    if init is None:
        os._exit(0)
    import pickle

    sys.path[:] = pickle.loads(init)
    serve(rfd, wfd, parent)


if __name__ == "__main__":  # pragma: no cover
    main()
