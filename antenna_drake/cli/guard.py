"""How every command behaves as a process: signals at any moment, one-line errors, exit statuses.

:func:`antenna_drake.cli.main` installs :class:`Guard` before it imports
anything heavy (numpy, Drake), so a signal is handled the same way whether it
arrives while Python imports pydrake, while a command computes or while it
writes its outputs:

* While a compiled extension module (pydrake, numpy, scipy) initialises, a
  signal waits until it has returned
  (:class:`antenna_drake.outputs.signals.HeldExtensionImports`): interrupted there,
  those libraries print tracebacks and logs of their own.
* SIGINT and SIGTERM raise ``KeyboardInterrupt`` at once (SIGTERM takes the
  same path as Ctrl-C); ``finally`` blocks and the staged outputs of
  :mod:`antenna_drake.outputs` clean up, so earlier results stay intact. Further
  signals during that clean-up are held back (a fourth one ends the process
  at once). A signal that was ignored when the process started (``nohup``, a
  background job of a non-interactive shell) stays ignored.
* The process then exits with 128 + the signal number (130 for SIGINT, 143
  for SIGTERM) after one line on stderr, even when the interruption surfaced
  as another exception (pydrake turns a ``KeyboardInterrupt`` during its
  import into ``ImportError``).

Exit statuses: 0 done; 1 an unexpected internal error, reported as one line
that points to ``--debug`` (which prints the traceback), or the system
refused something mid-run (permissions, no space) outside the outputs; 2 a
usage error (one line naming the option or field and its allowed range),
including an ``--out`` that turned out not to be writable (a full disk
while writing: nothing was replaced); 3 the run
stopped or the analysis failed for a physical reason (a health check, no
static equilibrium, a calibration that does not fit); 128 + N signal N;
141 stdout closed by its reader (a broken pipe).

This module imports only the standard library (and :mod:`antenna_drake.outputs.signals`, which does too).
"""

from __future__ import annotations

import errno
import os
import signal
import sys
import threading
import traceback

from antenna_drake.outputs.signals import HeldExtensionImports

EXIT_INTERNAL_ERROR = 1
EXIT_USAGE = 2
EXIT_FAILED = 3
#: OSError numbers that mean "the environment refused the write" rather than a defect.
_ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO,
                       errno.EMFILE, errno.ENFILE, errno.ENAMETOOLONG}


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return text if len(text) <= 400 else text[:397] + "..."


class Guard:
    """Signal handlers and the mapping of exceptions to one line and an exit status (module docstring).

    Parameters
    ----------
    argv : the command line (without the program name), used to find ``--debug`` and the command name
        before parsing.
    entry_point : True when this is the process's entry point (``main()`` without arguments): the
        handlers then stay installed after :meth:`finish` and end the process at once, so a late
        signal never prints a traceback; otherwise (tests, library callers) the previous handlers
        are restored.
    """

    def __init__(self, argv: list[str], entry_point: bool):
        self.debug = "--debug" in argv[: argv.index("--") if "--" in argv else len(argv)]
        self.command = next((a for a in argv if not a.startswith("-")), "")
        self.entry_point = entry_point
        self.signum: int | None = None
        self.count = 0
        self.finished = False
        self.completed = False  # set once the command's outputs are written and its result printed
        self._previous: dict = {}

        self._imports = HeldExtensionImports()

    # -- signals --------------------------------------------------------
    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        self._imports.install()
        for s in (signal.SIGINT, signal.SIGTERM):
            previous = signal.getsignal(s)
            if previous is signal.SIG_IGN:
                continue
            self._previous[s] = previous
            signal.signal(s, self._handler)

    def _handler(self, signum, frame):
        self.count += 1
        if self.signum is None:
            self.signum = signum
        if self.finished:  # after the command: end at once
            self._say(f"interrupted by {signal.Signals(signum).name} after the command had finished; its outputs "
                      f"are complete")
            self._flush()
            os._exit(128 + signum)
        if self.count == 1:
            raise KeyboardInterrupt(signal.Signals(signum).name)
        if self.count > 3:
            self._flush()
            os._exit(128 + self.signum)

    @staticmethod
    def _flush() -> None:
        for f in (sys.stdout, sys.stderr):
            try:
                f.flush()
            except Exception:  # noqa: BLE001 - flushing a closed stream at exit
                pass

    def finish(self) -> None:
        """After the command: restore the previous handlers (library use) or keep ours (entry point)."""
        self.finished = True
        if self.entry_point:
            return
        self._imports.remove()
        for s, h in self._previous.items():
            signal.signal(s, h)
        self._previous.clear()

    # -- errors ---------------------------------------------------------
    def _say(self, text: str) -> None:
        prog = f"antenna-drake {self.command}".rstrip()
        try:
            print(f"{prog}: {text}", file=sys.stderr, flush=True)
        except Exception:  # noqa: BLE001 - stderr gone: nothing left to tell
            pass

    def interrupted(self, signum: int | None = None) -> int:
        signum = signum or self.signum or signal.SIGINT
        name = signal.Signals(signum).name
        if self.completed:
            self._say(f"interrupted by {name} after the command had finished; its outputs are complete")
        else:
            self._say(f"interrupted by {name}; unfinished outputs were not written, earlier results are unchanged")
        return 128 + signum

    def run(self, body, *args) -> int:
        """``body(*args)`` with every exception mapped to one line on stderr and an exit status."""
        try:
            return self._run(body, *args)
        except KeyboardInterrupt:  # the first signal arrived while an error was being reported
            return self.interrupted()

    def _run(self, body, *args) -> int:
        try:
            code = body(*args)
        except SystemExit as e:  # argparse's usage errors and the commands' own statuses pass through
            if self.signum is not None and e.code not in (0, None, 128 + self.signum):
                raise SystemExit(self.interrupted()) from None
            raise
        except KeyboardInterrupt:
            return self.interrupted()
        except BrokenPipeError:
            try:  # stdout's reader went away (``| head``): no traceback at exit either
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            return 128 + signal.SIGPIPE
        except BaseException as e:  # noqa: BLE001 - the one place that turns every error into one line
            if self.signum is not None:
                return self.interrupted()
            return self._failure(e)
        if self.signum is not None:  # a signal was swallowed somewhere and the command went on
            self.completed = True
            return self.interrupted()
        return code

    def _failure(self, e: BaseException) -> int:
        usage, failed = _error_classes()
        if isinstance(e, usage):
            self._say(f"error: {_one_line(e)}")
            return EXIT_USAGE
        if isinstance(e, failed):
            self._say(f"error: {_one_line(e)}")
            return EXIT_FAILED
        if self.debug:
            traceback.print_exception(e, file=sys.stderr)
        if isinstance(e, OSError) and e.errno in _ENVIRONMENT_ERRNOS:
            where = f" ({e.filename})" if getattr(e, "filename", None) else ""
            self._say(f"error: {e.strerror}{where}")
            return EXIT_INTERNAL_ERROR
        if isinstance(e, MemoryError):
            self._say("error: out of memory (the request needs more memory than this machine has; reduce the "
                      "grid, the duration or the number of frequencies)")
            return EXIT_INTERNAL_ERROR
        hint = "" if self.debug else "; run again with --debug for the traceback"
        self._say(f"internal error: {type(e).__name__}: {_one_line(e) or '(no message)'}{hint}")
        return EXIT_INTERNAL_ERROR


def _error_classes() -> tuple[tuple, tuple]:
    """(usage error types -> exit 2, physical failure types -> exit 3), imported lazily."""
    usage: list[type] = []
    failed: list[type] = []
    try:
        from antenna_drake.cli.common import UsageError, usage_error_types

        usage += [UsageError, *usage_error_types()]
    except Exception:  # noqa: BLE001 - the package itself failed to import: report that as internal
        pass
    try:
        from antenna_drake.analysis.equilibrium import EquilibriumError

        failed.append(EquilibriumError)
    except Exception:  # noqa: BLE001
        pass
    return tuple(usage), tuple(failed)
