"""SIGINT and SIGTERM held back where an interruption would do harm (standard library only).

:func:`signals_held` defers the two signals for a block of code: the
renames that put an output folder in place, the clean-up after a failure.

:class:`HeldExtensionImports` defers them while a compiled extension module
initialises. An interruption there is not a clean ``KeyboardInterrupt``:
pydrake's C++ start-up logs "Could not initialize pydrake: KeyboardInterrupt"
with 50 lines of frames, numpy's ``import_array`` in a C extension prints a
traceback of its own, and pybind11 turns the rest into ``ImportError:
initialization failed``. With the finder installed (by
:mod:`antenna_drake.cli.guard`), the signal waits until the extension's
initialisation has returned (a few hundred milliseconds for pydrake at most)
and then interrupts the Python code that imported it.
"""

from __future__ import annotations

import contextlib
import importlib.abc
import importlib.machinery
import signal
import sys
import threading

HELD_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def signals_held():
    """SIGINT and SIGTERM held back in the main thread: recorded, then raised again when the block ends.

    The Python-level handlers are swapped for one that only records (a
    process-directed signal may arrive through any thread, e.g. a BLAS
    worker, so masking the main thread alone would not be enough); at the end
    the previous handlers come back and each recorded signal is raised again,
    so it takes its usual course (a ``KeyboardInterrupt``, Python's default
    action) just after the block. Blocks may nest. Outside the main thread
    this does nothing.

    Examples
    --------
    >>> import os
    >>> try:
    ...     with signals_held():
    ...         os.kill(os.getpid(), signal.SIGINT)  # waits for the end of the block
    ...         print("the block ends")
    ... except KeyboardInterrupt:
    ...     print("then the interruption")
    the block ends
    then the interruption
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def record(signum, frame):
        pending.append(signum)

    previous = {s: signal.signal(s, record) for s in HELD_SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, signal.SIG_DFL if h is None else h)
        for signum in dict.fromkeys(pending):
            signal.raise_signal(signum)


class _HeldExtensionLoader(importlib.machinery.ExtensionFileLoader):
    """An extension module's loader whose initialisation runs with the signals held."""

    def create_module(self, spec):
        with signals_held():
            return super().create_module(spec)

    def exec_module(self, module):
        with signals_held():
            super().exec_module(module)


class HeldExtensionImports(importlib.abc.MetaPathFinder):
    """A ``sys.meta_path`` finder: compiled extension modules imported in the main thread initialise with
    SIGINT/SIGTERM held (module docstring). Use :meth:`install` and :meth:`remove`."""

    def find_spec(self, name, path, target=None):
        if threading.current_thread() is not threading.main_thread():
            return None
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            if finder is self or find is None:
                continue
            spec = find(name, path, target)
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        if type(loader) is importlib.machinery.ExtensionFileLoader:
            spec.loader = _HeldExtensionLoader(loader.name, loader.path)
        return spec

    def install(self) -> None:
        if self not in sys.meta_path:
            sys.meta_path.insert(0, self)

    def remove(self) -> None:
        while self in sys.meta_path:
            sys.meta_path.remove(self)
