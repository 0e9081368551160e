"""The sweep's errors: each names the library field it is about, never a command-line flag.

:class:`SweepSpecError` carries ``field`` (e.g. ``"grid axis"``,
``"samples"``, ``"harmonic.damping_ratio"``) and ``detail`` (the rest of the
message), so ``antenna-drake sweep`` can print the same message with its flag
name in place of the field (:meth:`SweepSpecError.message_for`).

Examples
--------
>>> e = SweepSpecError("grid axis", " roll_deg: COUNT = 0 must be >= 1")
>>> str(e)
'grid axis roll_deg: COUNT = 0 must be >= 1'
>>> e.message_for({"grid axis": "--grid"})
'--grid roll_deg: COUNT = 0 must be >= 1'
"""

from __future__ import annotations

from collections.abc import Mapping

from antenna_drake.config.validation import ConfigError
from antenna_drake.outputs.errors import OutputExistsError


def _renamed(field: str, detail: str, names: Mapping[str, str]) -> str:
    return names.get(field, field) + detail


class SweepSpecError(ConfigError):
    """A sweep input outside its allowed range (a :class:`ConfigError`: exit 2 on the command line).

    Parameters
    ----------
    field : the library name of the input (``"grid axis"``, ``"samples"``, ``"workers"``,
        ``"dynamic_forces.swing_rate_deg_s"`` ...).
    detail : the rest of the message, starting with a space or a colon.
    """

    def __init__(self, field: str, detail: str = ""):
        self.field, self.detail = str(field), str(detail)
        super().__init__(self.field + self.detail)

    def __reduce__(self):
        return (type(self), (self.field, self.detail))

    def message_for(self, names: Mapping[str, str]) -> str:
        """The message with ``field`` replaced by ``names[field]`` (e.g. a flag) when it is there."""
        return _renamed(self.field, self.detail, names)


class SweepOutputError(OutputExistsError):
    """An output path that the sweep must not or cannot write (exit 2, before any work).

    Like :class:`SweepSpecError` it carries ``field`` (``"out"``) and ``detail``.
    """

    def __init__(self, field: str, detail: str = ""):
        self.field, self.detail = str(field), str(detail)
        super().__init__(self.field + self.detail)

    def __str__(self) -> str:
        return self.field + self.detail

    def __reduce__(self):
        return (type(self), (self.field, self.detail))

    def message_for(self, names: Mapping[str, str]) -> str:
        """The message with ``field`` replaced by ``names[field]`` (e.g. a flag) when it is there."""
        return _renamed(self.field, self.detail, names)


class SweepFailed(RuntimeError):
    """The sweep could not finish (no worker left, scheduler lost); finished chunks are kept (exit 3)."""


class SweepWriteError(OSError):
    """Writing a result failed while the sweep ran (a full disk ...); finished chunks are kept (exit 1)."""
