"""The ``antenna-drake`` command line.

Every command lives in its own module of this package and provides
``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> CommandResult``.
Conventions shared by all commands:

* ``--scenario NAME_OR_PATH``: a shipped scenario by name or a YAML file
  (default: the paper's mechanism with leg stiffness K1, ``paper_k1``).
* ``--json``: print exactly one JSON object on stdout and nothing else there.
* Usage errors (bad arguments, bad scenario, infeasible pose, refused output
  folder) print one line ``antenna-drake <command>: error: ...`` on stderr
  and exit with status 2, without a traceback.
* ``--progress`` / ``--no-progress``: progress on stderr (counts, rate, time left) is shown on a terminal
  unless ``--json``; ``--progress`` shows it on a file or pipe too, ``--no-progress`` never
  (:mod:`antenna_drake.progress`).
* ``--debug`` (before or after the command): print the traceback of an
  unexpected internal error (exit status 1), which otherwise is one line.
* SIGINT and SIGTERM at any moment, start-up included, exit with status 130 /
  143 after one line; earlier results stay intact
  (:mod:`antenna_drake.cli.guard` has every exit status).
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Standard library only up to here: main() installs the signal handlers before numpy, pydrake and the command
# are imported (in _run), so an interruption during start-up is handled too.
from antenna_drake import __version__
from antenna_drake.cli.guard import Guard
from antenna_drake.progress import add_progress_arguments

# Module names (in this package) of the commands, in help order; the command's name is the module's with "-"
# for "_". A new command is one module (NAME, HELP, add_arguments, run) and one entry here.
COMMAND_MODULES = [
    "info",
    "reproduce",
    "calibrate",
    "export_sdf",
    "simulate",
    "loop",
    "linearize",
    "predict",
    "sweep",
    "forces",
    "modal",
    "frf",
    "size",
    "track",
]


def command_name(module: str) -> str:
    """The command a module of :data:`COMMAND_MODULES` provides (``export_sdf`` -> ``export-sdf``)."""
    return module.replace("_", "-")


def _command_module(name: str):
    """The module of command ``name`` (imported now: a command's module is imported only when it is needed)."""
    return importlib.import_module(f"{__name__}.{name.replace('-', '_')}")


def _load_commands():
    return [_command_module(m) for m in COMMAND_MODULES]


def command_in(argv: list[str] | None) -> str | None:
    """The command ``argv`` runs (its first word that is not an option), or None where the parser needs every
    command: no command, an unknown one, or ``--help`` before it (the overview lists each command's help)."""
    names = {command_name(m) for m in COMMAND_MODULES}
    for word in sys.argv[1:] if argv is None else argv:
        if word in ("-h", "--help") or word.startswith("--version"):
            return None
        if not word.startswith("-"):
            return word if word in names else None
    return None


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line on stderr (``PROG: error: ...``), exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        # an argument may hold line breaks: escaped, so the error stays one line
        message = str(message).replace("\r", "\\r").replace("\n", "\\n")
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


_DEBUG_HELP = "print the traceback of an unexpected internal error (normally one line)"


def make_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser: every command's, or with ``command`` only that one's module imported (the
    others are listed by name, so that ``antenna-drake simulate`` loads nothing of ``sweep``)."""
    parser = _Parser(
        prog="antenna-drake",
        description="Model, analyse and control a 6-UPS Stewart-platform antenna mount (Drake).",
    )
    parser.add_argument("--version", action="version", version=f"antenna-drake {__version__}")
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for m in COMMAND_MODULES:
        if command is not None and command_name(m) != command:
            sub.add_parser(command_name(m))
            continue
        mod = _command_module(m)
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        if "--no-progress" not in p._option_string_actions:  # every command takes --progress/--no-progress
            add_progress_arguments(p)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=_DEBUG_HELP)
        p.set_defaults(_module=mod, _parser=p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns its exit status (see :mod:`antenna_drake.cli.guard`).

    Usage errors found by argparse, ``--help`` and ``--version`` raise
    ``SystemExit`` as argparse does. ``main()`` without arguments is the
    process's entry point (``sys.argv``); the signal handlers are installed
    before anything else is imported.
    """
    guard = Guard(list(sys.argv[1:] if argv is None else argv), entry_point=argv is None)
    guard.install()
    try:
        code = guard.run(_run, argv, guard)
    except SystemExit as e:
        # a command's own signal handler (simulate's during the run) ends with SystemExit(128 + N)
        if not (guard.entry_point and (guard.signum is not None or e.code in _SIGNAL_EXITS)):
            raise
        code = e.code if isinstance(e.code, int) else 1
    finally:
        guard.finish()
    if guard.entry_point and (guard.signum is not None or code in _SIGNAL_EXITS):
        _exit_after_signal(code)
    if guard.entry_point:
        _exit_after_signal(code)  # no interpreter teardown, during which a signal would end the process unreported
    return code


# Exit statuses of an interruption by SIGINT or SIGTERM.
_SIGNAL_EXITS = (130, 143)


def _exit_after_signal(code: int) -> None:
    """End the process with ``code`` itself (every entry-point run, interrupted or not).

    After the result is printed the signal handlers stay installed, but CPython's own teardown (modules,
    pydrake's C++ objects) restores the default handlers first, so a signal then would end the process with
    -2/-15 and no message; ending here, after the exit functions and a flush, leaves no such window: a signal
    arriving now gives 128 + N and its one line.

    A SIGINT/SIGTERM that arrives during start-up (while pydrake is imported) can leave CPython's flag
    ``_Py_UnhandledKeyboardInterrupt`` set although antenna-drake handled the interruption; CPython would then
    end the process by re-raising SIGINT (exit -2 instead of 143). The same holds when the signal reached a
    command's own handler (simulate's), which ends with ``SystemExit(143)``; the fault-injection tests
    (``tests/test_reliability_faults.py``) send signals at random moments and check the status.
    The exit functions still run.
    """
    import atexit
    import os

    atexit._run_exitfuncs()
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except Exception:  # noqa: BLE001 - a closed stream at exit
            pass
    os._exit(code)


def _run(argv: list[str] | None, guard) -> int:
    # imported here, after the signal handlers (main): cli.common loads numpy
    from antenna_drake.cli.common import emit
    from antenna_drake.cli.outputs import release_output_claims
    from antenna_drake.outputs.signals import signals_held

    if sys.stdout is None:  # started with stdout closed (``>&-``): say so before any work, not after it
        from antenna_drake.cli.common import UsageError

        raise UsageError("standard output is closed; give the command somewhere to write (e.g. >/dev/null)")
    args = make_parser(command_in(argv)).parse_args(argv)
    guard.command = args.command
    if getattr(args, "force", False) is True and "out" in vars(args) and args.out is None:
        from antenna_drake.cli.common import UsageError

        raise UsageError("--force replaces an --out that antenna-drake wrote; without --out nothing is written "
                         "(give --out too, or leave --force out)")
    guard.debug = guard.debug or bool(getattr(args, "debug", False))
    ok = False
    try:
        code = emit(args, args._module.run(args))
        ok = guard.completed = True
        return code
    finally:
        with signals_held():
            release_output_claims(failed=not ok)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
