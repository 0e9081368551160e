"""The errors of writing outputs (standard library only)."""

from __future__ import annotations


class OutputExistsError(FileExistsError):
    """An output path that must not or cannot be written; refused before any work (exit status 2)."""


class OutputBusyError(OutputExistsError):
    """Another antenna-drake run holds the lock of the output."""


class OutputWriteError(OSError):
    """Writing an output failed part-way (a full disk, an I/O error); nothing was put in place.

    ``str()`` is the one-line message; ``errno`` is the error of the failed write.
    """

    def __init__(self, message: str, errno_: int | None = None):
        super().__init__(message)
        self.errno = errno_


class InputFileError(ValueError):
    """An input file (a model, a scenario, a store file) that is not a regular file or cannot be read (exit 2)."""


def why(e: OSError) -> str:
    """The system's reason of an OSError, in words."""
    return e.strerror or type(e).__name__
