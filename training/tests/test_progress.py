"""Progress reports: log lines off a terminal, a live bar on one, and the interval's checks."""

from __future__ import annotations

import fcntl
import logging
import os
import pty
import select
import struct
import termios
import time

import pytest

from tread_training.progress import Progress, _duration


class FileLike:
    """A stream that is not a terminal."""

    def __init__(self):
        self.text = ""

    def write(self, s):
        self.text += s

    def flush(self):
        pass

    def isatty(self):
        return False


def test_off_a_terminal_lines_come_at_the_interval(monkeypatch, caplog):
    monkeypatch.setenv("TREAD_PROGRESS_SECS", "0.05")
    with caplog.at_level(logging.INFO, logger="tread_training"):
        with Progress("work", 100, "items", stream=FileLike()) as p:
            for i in range(1, 101):
                p.update(i)
                if i == 50:
                    p.note(success=0.5, cost_s=2.25)
                time.sleep(0.002)
    msgs = [r.getMessage() for r in caplog.records]
    # ~0.2 s of work at 0.05 s: a few lines, then the closing one at 100%
    assert 3 <= len(msgs) <= 10, msgs
    assert msgs[-1].startswith("work: 100/100 items (100%)"), msgs[-1]
    assert "items/s" in msgs[-1] and "0 s left" in msgs[-1]
    assert "success 0.5, cost_s 2.25" in msgs[-1]


def test_on_a_terminal_a_bar(monkeypatch, caplog):
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a terminal of 100 columns
    with os.fdopen(slave, "w") as tty, caplog.at_level(logging.INFO, logger="tread_training"):
        with Progress("work", 10, "items", stream=tty) as p:
            for i in range(1, 11):
                p.update(i)
            p.note(success=1.0)
        tty.flush()
        shown = b""
        while select.select([master], [], [], 0.2)[0]:
            shown += os.read(master, 65536)
        shown = shown.decode(errors="replace")
    os.close(master)
    assert "work" in shown and "10/10" in shown and "success=1" in shown, shown
    assert not caplog.records, "on a terminal the bar replaces the log lines"


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "4000", "soon"])
def test_bad_interval_is_named(monkeypatch, value):
    monkeypatch.setenv("TREAD_PROGRESS_SECS", value)
    with pytest.raises(ValueError, match="TREAD_PROGRESS_SECS"):
        Progress("work", 10, stream=FileLike())


def test_total_must_be_positive():
    with pytest.raises(ValueError, match="total 0"):
        Progress("work", 0, stream=FileLike())


def test_durations_read_plainly():
    assert _duration(5) == "5 s"
    assert _duration(125) == "2 min 05 s"
    assert _duration(3 * 3600 + 61) == "3 h 01 min"
    assert _duration(float("inf")) == "?"
