"""The sweep's progress display: :class:`antenna_drake.progress.Progress` counting samples and chunks."""

from __future__ import annotations

from antenna_drake.progress import Progress as _Bar


class Progress:
    """Samples and chunks of a sweep on stderr (never stdout), with rate and time left.

    ``enabled``: None shows the bar on a terminal only, True also as lines on a file or pipe, False never.
    Notes (:meth:`note`: a resumed run, a damaged chunk, a lost worker) are always shown.
    """

    def __init__(self, total_chunks: int, total_samples: int, enabled: bool | None = True, stream=None):
        self.total_chunks, self.total_samples = total_chunks, total_samples
        self.bar = _Bar(total_samples, "sweep", enabled=enabled, stream=stream, unit="samples")
        self.enabled, self.stream, self.tty = self.bar.enabled, self.bar.stream, self.bar.tty
        self.chunks = self.samples = self.reused = 0

    def _detail(self) -> str:
        return f"{self.chunks}/{self.total_chunks} chunks, {self.reused} resumed"

    def update(self, samples: int, reused: bool = False, force: bool = False) -> None:
        self.chunks += 1
        self.samples += samples
        self.reused += int(reused)
        self.bar.set(self.samples, detail=self._detail(), force=force)
        if self.chunks >= self.total_chunks:
            self.bar.close()

    def start(self, reused_chunks: int, reused_samples: int) -> None:
        self.chunks, self.samples, self.reused = reused_chunks, reused_samples, reused_chunks
        self.bar.skip(reused_samples)
        self.bar.detail = self._detail()
        if reused_chunks:
            self.note(f"resuming, {reused_chunks} of {self.total_chunks} chunks already done")

    def note(self, message: str) -> None:
        """One line about the run (a damaged chunk, a lost worker ...), shown even without the bar."""
        self.bar.note(f"sweep: {message}")

    def close(self) -> None:
        self.bar.close()
