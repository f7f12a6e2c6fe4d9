"""A dependency-free text progress bar on stderr (quiet when stderr is not a terminal,
except for one line per step so that CI logs show where a long run is)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    def __init__(self, total: int, label: str = "", stream=None, width: int = 30):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.done = 0
        self.start = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def step(self, what: str = "") -> None:
        self.done = min(self.done + 1, self.total)
        filled = int(self.width * self.done / self.total)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = time.perf_counter() - self.start
        text = f"{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.1f}s {what}"
        if self.tty:
            self.stream.write("\r" + text.ljust(100))
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def __call__(self, what: str = "") -> None:
        self.step(what)

    def note(self, what: str) -> None:
        """A line saying what is under way, without a step (at the start of a long run)."""
        elapsed = time.perf_counter() - self.start
        self.stream.write(f"{self.label}: {what} ({elapsed:.1f}s)\n")
        self.stream.flush()
