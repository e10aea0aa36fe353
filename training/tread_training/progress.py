"""Progress of long steps: a live bar on a terminal, plain log lines otherwise.

Training, the evaluation protocol and the planning check take minutes. On a terminal a tqdm bar
shows the count, the rate, the time left and the latest figures (an evaluation's success and
cost, say). When the output is not a terminal (a log file, CI), the same is written as a log line
of the ``tread_training`` logger at most every ``TREAD_PROGRESS_SECS`` seconds (default 15) and
once at the end, so a slow run can always be told from a hung one.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from typing import TextIO

log = logging.getLogger("tread_training")

DEFAULT_EVERY_S = 15.0


def _every_s() -> float:
    raw = os.environ.get("TREAD_PROGRESS_SECS")
    if raw is None:
        return DEFAULT_EVERY_S
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"TREAD_PROGRESS_SECS: {raw!r} is not a number of seconds") from None
    if not math.isfinite(value) or value <= 0 or value > 3600:
        raise ValueError(f"TREAD_PROGRESS_SECS: {raw!r} is not in (0, 3600] seconds")
    return value


def _duration(secs: float) -> str:
    if not math.isfinite(secs):
        return "?"
    secs = int(round(secs))
    if secs >= 3600:
        return f"{secs // 3600} h {secs % 3600 // 60:02d} min"
    if secs >= 60:
        return f"{secs // 60} min {secs % 60:02d} s"
    return f"{secs} s"


class Progress:
    """Progress toward ``total`` units of ``what`` (for example ``"sac on my_robot"``, steps).

    ``update(done)`` sets the count (absolute, not an increment); ``note(**figures)`` sets the
    figures shown beside it (the latest evaluation's, say); ``close()`` ends the bar or writes the
    last line. Use it as a context manager. ``stream`` decides terminal or not (default stderr).
    """

    def __init__(self, what: str, total: int, unit: str = "steps", stream: TextIO | None = None):
        if total <= 0:
            raise ValueError(f"progress of {what}: total {total} is not positive")
        self.what, self.total, self.unit = what, int(total), unit
        self.stream = stream if stream is not None else sys.stderr
        self.every_s = _every_s()
        self.done = 0
        self.figures: dict[str, str] = {}
        self.t0 = time.monotonic()
        self.last_line = self.t0
        self.bar = None
        self.closed = False
        if getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, desc=what, unit=f" {unit}", file=self.stream, dynamic_ncols=True,
                            smoothing=0.05)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def rate(self) -> float:
        """Units per second since the start."""
        elapsed = time.monotonic() - self.t0
        return self.done / elapsed if elapsed > 0 else 0.0

    def line(self) -> str:
        """The plain progress line: count, share, rate, time left and the figures."""
        rate = self.rate()
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        text = (f"{self.what}: {self.done}/{self.total} {self.unit} ({100.0 * self.done / self.total:.0f}%), "
                f"{rate:.1f} {self.unit}/s, {_duration(time.monotonic() - self.t0)} elapsed, "
                f"{_duration(left)} left")
        if self.figures:
            text += "; " + ", ".join(f"{k} {v}" for k, v in self.figures.items())
        return text

    def update(self, done: int) -> None:
        done = min(int(done), self.total)
        if self.bar is not None:
            self.bar.update(done - self.done)
            self.done = done
            return
        self.done = done
        now = time.monotonic()
        if now - self.last_line >= self.every_s:
            self.last_line = now
            log.info("%s", self.line())

    def note(self, **figures: float | str) -> None:
        self.figures.update({k: (f"{v:.3g}" if isinstance(v, float) else str(v)) for k, v in figures.items()})
        if self.bar is not None:
            self.bar.set_postfix(self.figures, refresh=True)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        else:
            log.info("%s", self.line())
