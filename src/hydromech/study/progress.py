"""A one-line progress bar on stderr, shown only when stderr is a terminal."""
from __future__ import annotations

import sys
import time


class Progress:
    """``done/total`` with failures, elapsed time and an estimate of the time left, redrawn
    at most 5 times a second.  enabled: None shows it when stderr is a TTY."""

    def __init__(self, total, *, initial=0, enabled=None, stream=None, width=30):
        self.stream = stream or sys.stderr
        if enabled is None:
            enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.enabled = bool(enabled) and total > 0
        self.total, self.done, self.failed = total, initial, 0
        self.skipped = initial
        self.width = width
        self.t0 = time.perf_counter()
        self.last = 0.0
        if self.enabled:
            self._draw()

    def update(self, failed=False):
        self.done += 1
        self.failed += bool(failed)
        if self.enabled and (time.perf_counter() - self.last > 0.2 or self.done == self.total):
            self._draw()

    def _draw(self):
        self.last = time.perf_counter()
        frac = self.done / self.total
        n = int(round(frac * self.width))
        elapsed = self.last - self.t0
        ran = self.done - self.skipped
        left = (self.total - self.done) * elapsed / ran if ran else float("nan")
        eta = _hms(left) if left == left else "--:--"
        fails = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\r[{'#' * n}{'.' * (self.width - n)}] {self.done}/{self.total}"
                          f"{fails}  {_hms(elapsed)} elapsed, {eta} left ")
        self.stream.flush()

    def close(self):
        if self.enabled:
            self._draw()
            self.stream.write("\n")
            self.stream.flush()
            self.enabled = False


def _hms(seconds):
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"
