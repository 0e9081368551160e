"""Progress on stderr for every long command: counts, rate and time left, never on stdout.

One implementation for all commands (``sweep``, ``predict``, ``loop``, ``reproduce``, ``simulate`` ...)::

    from antenna_drake.progress import progress, stages

    with progress(64, "predict: Monte Carlo", enabled=None, unit="draws") as p:
        for draw in draws:
            ...
            p.update(1)

    with stages(["model", "margins"], "loop", enabled=None) as st:
        with st.stage("model"):
            ...
        with st.stage("margins", total=6) as p:   # a stage with its own count
            for leg in range(6):
                ...
                p.update(1)

``enabled`` is three-valued:

* ``None`` (automatic, what the commands use by default): a bar redrawn in place when the stream is a terminal,
  nothing otherwise;
* ``True`` (forced, ``--progress``): the bar on a terminal, plain lines (at most one every ``line_interval_s``)
  on a file or pipe;
* ``False`` (``--no-progress``, and ``--json`` without ``--progress``): nothing.

Notes (:meth:`Progress.note`: a resumed run, a damaged chunk, a lost worker) are one line each and are shown
whatever ``enabled`` is; a bar on screen is cleared first and redrawn after.

The bar reads ``LABEL [#####-----] DONE/TOTAL UNIT, RATE UNIT/s, ELAPSED s, ETA REMAINING s``; the time left is
the remaining count over the rate since the start (work reused from an earlier run left out of the rate).
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator, Sequence

#: Width of the bar in characters.
BAR_WIDTH = 24
#: Least time between two redraws of a bar on a terminal, s.
REDRAW_INTERVAL_S = 0.1
#: Least time between two lines on a file or pipe (forced progress), s.
LINE_INTERVAL_S = 5.0


def _is_tty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


def _fmt_s(seconds: float) -> str:
    """A duration as '12.3 s', '4 min 05 s' or '1 h 02 min'."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    if seconds < 3600:
        m, s = divmod(int(round(seconds)), 60)
        return f"{m} min {s:02d} s"
    h, m = divmod(int(round(seconds / 60)), 60)
    return f"{h} h {m:02d} min"


def _fmt_count(x: float) -> str:
    return f"{x:.0f}" if float(x).is_integer() else f"{x:.3g}"


class Progress:
    """A progress display of one count on a stream (stderr by default).

    Parameters
    ----------
    total : how much work there is (samples, draws, seconds of simulated time ...); None when unknown (the bar
        then shows the count and the rate, no time left).
    label : what is shown first on the line, e.g. ``"predict: Monte Carlo"``.
    enabled : None (automatic: on a terminal only), True (forced: lines on a file or pipe too) or False (off).
    stream : where it writes (default ``sys.stderr``, looked up when the bar is made); never stdout.
    unit : the unit of the count, e.g. ``"draws"``; ``""`` for none.
    line_interval_s : least time between two plain lines when the stream is not a terminal (forced), s;
        0 writes one line per update.
    """

    def __init__(self, total: float | None, label: str, *, enabled: bool | None = None, stream=None, unit: str = "",
                 line_interval_s: float = LINE_INTERVAL_S):
        self.total = None if total is None else float(total)
        self.label = label
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.tty = _is_tty(self.stream)
        self.enabled = (self.tty if enabled is None else bool(enabled)) and self.stream is not None
        self.line_interval_s = float(line_interval_s)
        self.done = 0.0
        self.detail = ""
        self.t0 = time.perf_counter()
        self._skipped = 0.0  # work reused from an earlier run: counted as done, left out of the rate
        self._last_draw = -float("inf")
        self._drawn = False  # a bar line is on screen (terminal)
        self._last_state: tuple | None = None
        self.closed = False
        self.show_count = True  # False: the bar and the detail without the count and rate (stages)

    # -- counting --------------------------------------------------------------------------------------------
    def update(self, n: float = 1, *, detail: str | None = None) -> None:
        """Count ``n`` more units of work done (and optionally change the detail shown after the count)."""
        self.set(self.done + n, detail=detail)

    def set(self, done: float, *, detail: str | None = None, force: bool = False) -> None:
        """Set the count of work done to ``done``."""
        self.done = float(done)
        if detail is not None:
            self.detail = detail
        self._maybe_draw(force)

    def skip(self, n: float) -> None:
        """Count ``n`` units as already done by an earlier run (left out of the rate and the time left)."""
        self._skipped += n
        self.done += n

    # -- what is shown ---------------------------------------------------------------------------------------
    @property
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.t0

    def rate(self) -> float:
        """Units of work per second since the start (reused work left out)."""
        return (self.done - self._skipped) / max(self.elapsed_s, 1e-9)

    def eta_s(self) -> float | None:
        """Seconds left at the rate so far; None when unknown (no total, nothing done yet)."""
        r = self.rate()
        if self.total is None or r <= 0:
            return None
        return max(self.total - self.done, 0.0) / r

    def line(self) -> str:
        """The progress line as shown (without carriage return or newline)."""
        parts = [self.label]
        u = f" {self.unit}" if self.unit else ""
        if self.total is not None and self.total > 0:
            count = f" {_fmt_count(self.done)}/{_fmt_count(self.total)}{u}" if self.show_count else ""
            frac = min(max(self.done / self.total, 0.0), 1.0)
            k = int(round(BAR_WIDTH * frac))
            parts.append(f"[{'#' * k}{'-' * (BAR_WIDTH - k)}]{count}")
        elif self.show_count:
            parts.append(f"{_fmt_count(self.done)}{u}")
        if self.detail:
            parts.append(f"({self.detail})" if self.show_count else self.detail)
        el = self.elapsed_s
        tail = []
        r = self.rate()
        if self.show_count and self.done - self._skipped > 0 and el > 0:
            tail.append(f"{r:.3g}{u}/s" if u else f"{r:.3g}/s")
        tail.append(_fmt_s(el))
        eta = self.eta_s()
        if eta is not None and not self.finished:
            tail.append(f"ETA {_fmt_s(eta)}")
        return " ".join(parts) + ", " + ", ".join(tail)

    @property
    def finished(self) -> bool:
        return self.total is not None and self.done >= self.total

    def _maybe_draw(self, force: bool = False) -> None:
        if not self.enabled or self.closed:
            return
        now = time.perf_counter()
        interval = REDRAW_INTERVAL_S if self.tty else self.line_interval_s
        if not (force or self.finished or now - self._last_draw >= interval):
            return
        self._last_draw = now
        self._write_line()

    def _write_line(self, *, unless_same: bool = False) -> None:
        state = (self.done, self.detail)
        if unless_same and state == self._last_state:  # the close after a last update shown already
            return
        self._last_state = state
        text = self.line()
        try:
            if self.tty:
                self.stream.write("\r" + text + "\x1b[K")
                self._drawn = True
            else:
                self.stream.write(text + "\n")
            self.stream.flush()
        except (OSError, ValueError):  # a closed or broken stderr never stops the work
            self.enabled = False

    def note(self, message: str) -> None:
        """One line about the run, shown even when the bar is off (a bar on screen is redrawn under it)."""
        if self.stream is None:  # started without stderr
            return
        try:
            if self._drawn:
                self.stream.write("\r\x1b[K")
            self.stream.write(message.rstrip("\n") + "\n")
            if self._drawn and not self.closed:
                self.stream.write(self.line() + "\x1b[K")
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def close(self) -> None:
        """Draw the last state and end the line (a terminal keeps the final bar)."""
        if self.closed:
            return
        if self.enabled and (self.done > 0 or self._drawn):
            self._write_line(unless_same=True)
        if self._drawn:
            try:
                self.stream.write("\n")
                self.stream.flush()
            except (OSError, ValueError):
                pass
        self._drawn = False
        self.closed = True

    def __enter__(self) -> Progress:
        self._maybe_draw(force=True)
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@contextlib.contextmanager
def progress(total: float | None, label: str, enabled: bool | None = None, *, stream=None, unit: str = "",
             line_interval_s: float = LINE_INTERVAL_S) -> Iterator[Progress]:
    """``with progress(total, label, enabled) as p: ... p.update(n)``: a :class:`Progress`, closed at the end."""
    p = Progress(total, label, enabled=enabled, stream=stream, unit=unit, line_interval_s=line_interval_s)
    with p:
        yield p


class _StageCount:
    """The count inside one stage of :class:`Stages`; moves the stages' bar by the stage's share."""

    def __init__(self, parent: Stages, index: int, name: str, total: float | None):
        self.parent, self.index, self.name = parent, index, name
        self.total = None if total is None else float(total)
        self.done = 0.0

    def update(self, n: float = 1, *, detail: str | None = None) -> None:
        self.set(self.done + n, detail=detail)

    def set(self, done: float, *, detail: str | None = None) -> None:
        self.done = float(done)
        self.parent._show(self, detail)

    def note(self, message: str) -> None:
        self.parent.bar.note(message)


class Stages:
    """Progress of a command made of named stages (``reproduce``'s studies, ``loop``'s model and analysis).

    The bar counts stages (weighted by ``weights``, each stage's expected share of the time, when given), a
    stage with a ``total`` moves it smoothly; the line names the running stage as ``k/n name``.
    """

    def __init__(self, names: Sequence[str], label: str, enabled: bool | None = None, *, stream=None,
                 weights: Sequence[float] | None = None, line_interval_s: float = 0.0):
        self.names = list(names)
        w = [1.0] * len(self.names) if weights is None else [float(x) for x in weights]
        if len(w) != len(self.names) or any(x < 0 for x in w):
            raise ValueError("Stages: one non-negative weight per stage")
        self.weights = dict(zip(self.names, w))
        self._before = {}
        acc = 0.0
        for n in self.names:
            self._before[n] = acc
            acc += self.weights[n]
        self.bar = Progress(acc, label, enabled=enabled, stream=stream, unit="", line_interval_s=line_interval_s)
        self.bar.show_count = False
        self.times_s: dict[str, float] = {}

    def _show(self, st: _StageCount, detail: str | None) -> None:
        frac = 0.0 if not st.total else min(st.done / st.total, 1.0)
        where = f"stage {st.index + 1}/{len(self.names)} {st.name}"
        if st.total:
            where += f" {_fmt_count(st.done)}/{_fmt_count(st.total)}"
        if detail:
            where += f" {detail}"
        self.bar.set(self._before[st.name] + frac * self.weights[st.name], detail=where, force=st.done == 0)

    @contextlib.contextmanager
    def stage(self, name: str, total: float | None = None) -> Iterator[_StageCount]:
        """Run one stage (``name`` one of the names given); yields a count with ``update(n)`` for ``total``."""
        if name not in self.weights:
            raise ValueError(f"Stages: unknown stage {name!r}; stages are {self.names}")
        st = _StageCount(self, self.names.index(name), name, total)
        t0 = time.perf_counter()
        self._show(st, None)
        yield st
        self.times_s[name] = time.perf_counter() - t0
        self.bar.set(self._before[name] + self.weights[name],
                     detail=f"stage {st.index + 1}/{len(self.names)} {name} done in {_fmt_s(self.times_s[name])}",
                     force=True)

    def note(self, message: str) -> None:
        self.bar.note(message)

    def close(self) -> None:
        self.bar.close()

    def __enter__(self) -> Stages:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def stages(names: Sequence[str], label: str, enabled: bool | None = None, *, stream=None,
           weights: Sequence[float] | None = None, line_interval_s: float = 0.0) -> Stages:
    """``with stages(names, label, enabled) as st: with st.stage(name, total) as p: p.update(n)``."""
    return Stages(names, label, enabled, stream=stream, weights=weights, line_interval_s=line_interval_s)


# -- command-line options --------------------------------------------------------------------------------------
def add_progress_arguments(parser, *, progress_help: str | None = None) -> None:
    """``--progress`` / ``--no-progress`` on a command (dest ``progress``: None automatic, True, False)."""
    parser.add_argument("--progress", dest="progress", action="store_true", default=None,
                        help=progress_help or "show progress on stderr even when it is not a terminal (default: "
                                              "a bar with counts, rate and time left on a terminal, unless --json)")
    parser.add_argument("--no-progress", dest="progress", action="store_false",
                        help="no progress on stderr")


def progress_enabled(args) -> bool | None:
    """The ``enabled`` value of a command's progress from its options: ``--progress`` True, ``--no-progress``
    False, ``--json`` alone False (one JSON object and no chatter), otherwise None (a terminal decides)."""
    setting = getattr(args, "progress", None)
    if setting is not None:
        return bool(setting)
    if getattr(args, "json", False):
        return False
    return None


class SimulatedTimeProgress(Progress):
    """Progress of a simulation in simulated seconds: ``simulate: t = 0.400 s of 2.000 s ...``.

    :meth:`update_time` has the signature of the simulators' ``progress(t_s, duration_s)`` callback (called
    every 0.1 s of simulated time); the rate is simulated time per wall-clock second ("x real time"), measured
    from the first call (model building is not simulation). On a file or pipe (forced) one line per call.
    """

    def __init__(self, duration_s: float | None, label: str = "simulate", *, enabled: bool | None = None, stream=None,
                 line_interval_s: float = 0.0):
        super().__init__(duration_s, label, enabled=enabled, stream=stream, unit="s",
                         line_interval_s=line_interval_s)
        self._started = False

    def update_time(self, t_s: float, duration_s: float | None = None) -> None:
        if not self._started:
            self._started = True
            self.t0 = time.perf_counter()
        if duration_s is not None:
            self.total = float(duration_s)
        self.set(float(t_s))

    def line(self) -> str:
        total = "?" if self.total is None else f"{self.total:.3f}"
        parts = [f"{self.label}: t = {self.done:.3f} s of {total} s"]
        if self.tty and self.total:
            k = int(round(BAR_WIDTH * min(max(self.done / self.total, 0.0), 1.0)))
            parts[0] += f" [{'#' * k}{'-' * (BAR_WIDTH - k)}]"
        el = self.elapsed_s
        parts.append(f"{_fmt_s(el)} elapsed")
        if self.done > 0 and el > 0:
            parts.append(f"{self.rate():.3g}x real time")
        eta = self.eta_s()
        if eta is not None and not self.finished:
            parts.append(f"ETA {_fmt_s(eta)}")
        return ", ".join(parts)
