"""A sweep's progress line on the client: samples done, feasible so far, an ETA.

    line = ProgressLine(total=1_000_000, stream=sys.stderr)
    line(done=20_000, feasible=2_113)   # "sweep: 20000/1000000 samples (2.0 %), 2113 feasible, ETA 1 min 38 s"
    line.close()                        # ends the line

``unit`` and ``found`` name what is counted (``ProgressLine(5000, unit="trials", found="hits")``:
"sweep: 500/5000 trials (10.0 %), 498 hits, ETA 9 s").

On a terminal the line is rewritten in place (``\\r``); otherwise (a log, a pipe) a line is
written at most every ``interval`` seconds, and always for the last chunk.
"""

from __future__ import annotations

import sys
import time

__all__ = ["ProgressLine", "format_eta"]


def format_eta(seconds: float) -> str:
    if not seconds == seconds or seconds == float("inf"):  # NaN or no rate yet
        return "?"
    seconds = max(0, round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes} min {seconds} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes} min"


class ProgressLine:
    """Callable ``(done, feasible)``: prints the sweep's progress to ``stream``; ``unit`` names
    the things done (samples), ``found`` the ones counted among them (feasible)."""

    def __init__(self, total: int, stream=None, interval: float = 2.0, clock=time.monotonic, *,
                 unit: str = "samples", found: str = "feasible"):
        self.total, self.stream, self.interval, self.clock = int(total), stream or sys.stderr, interval, clock
        self.unit, self.found = unit, found
        self.began = clock()
        self.last = None
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.open = False

    def text(self, done: int, feasible: int) -> str:
        elapsed = self.clock() - self.began
        rate = done / elapsed if elapsed > 0 and done else 0.0
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        share = 100.0 * done / self.total if self.total else 100.0
        return (f"sweep: {done}/{self.total} {self.unit} ({share:.1f} %), {feasible} {self.found}, "
                f"ETA {format_eta(eta) if done < self.total else '0 s'}")

    def __call__(self, done: int, feasible: int) -> None:
        now = self.clock()
        final = done >= self.total
        if not final and self.last is not None and now - self.last < (0.2 if self.tty else self.interval):
            return
        self.last = now
        if self.tty:
            self.stream.write("\r" + self.text(done, feasible) + "\x1b[K")
            self.open = True
        else:
            self.stream.write(self.text(done, feasible) + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False
