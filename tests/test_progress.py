"""Live progress (taichi_dem.progress): a tqdm bar in a pseudo-terminal, plain lines elsewhere."""
import fcntl
import io
import os
import pty
import re
import struct
import termios

import pytest

from taichi_dem import progress as prog
from taichi_dem.progress import Progress, SampleProgress, eta_text


@pytest.fixture
def clock(monkeypatch):
    """A progress clock that advances one second per call."""
    t = [100.0]

    def tick():
        t[0] += 1.0
        return t[0]
    monkeypatch.setattr(prog, "_clock", tick)
    return t


def _preparation(p, n=12):
    """A confinement whose criterion falls by a constant factor per call (exponential)."""
    for i in range(1, n + 1):
        p("confinement", 250 * i, engine=object(), targets={"stress_error": 0.01, "criterion": 1e-4},
          stress_error=0.5 * 0.8 ** i, criterion=0.2 * 0.7 ** i)
    p("confinement", 250 * n, targets={"criterion": 1e-4}, final=True, stress_error=0.01,
      criterion=1e-4)


def _test(p, total=1000, steps=10):
    for i in range(1, steps + 1):
        done = total * i // steps
        p("E2 (y-loading)", done, targets={"axial_strain": 0.01}, total=total, final=done >= total,
          axial_strain=0.01 * done / total, q=5e4 * done / total)


def _read_pty(master):
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    return b"".join(chunks).decode("utf-8", "replace")


def test_bar_in_a_pseudo_terminal_shows_phase_rate_target_and_eta(clock):
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 160, 0, 0))   # 160 columns
    os.set_blocking(master, False)
    stream = os.fdopen(slave, "w", buffering=1)
    p = Progress(stream=stream, interval=0.0)
    assert p.bar                              # a terminal: the bar is chosen by itself
    _preparation(p)
    _test(p)
    p.close()
    stream.flush()
    text = _read_pty(master)
    stream.close()
    os.close(master)
    assert "confinement" in text and "E2 (y-loading)" in text
    assert "cycle/s" in text                  # cycles per second
    assert re.search(r"criterion [0-9.e-]+/0\.0001", text)          # criterion against its target
    assert re.search(r"axial_strain [0-9.e-]+/0\.01", text)         # strain against its target
    # an estimated time left: from the trend in the preparation, from the cycles in the test
    prep = text[:text.index("E2 (y-loading)")]
    assert re.search(r"ETA \d+:\d\d", prep)
    assert re.search(r"E2 \(y-loading\):\s+\d+%\|.*ETA \d+:\d\d", text)
    assert "100%" in text and "1.00k/1.00k cycles" in text
    assert "[confinement] cycle" not in text  # not the plain lines


def test_a_stream_that_is_not_a_terminal_gets_todays_plain_lines(clock):
    out = io.StringIO()
    p = Progress(stream=out, interval=0.0)
    assert not p.bar
    _preparation(p, n=3)
    _test(p, steps=2)
    p.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == "[confinement] cycle 250 stress_error=0.4 criterion=0.14"
    assert len(lines) == 3 + 2     # one per call; the closing call that repeats the last adds none
    assert lines[-1] == "[E2 (y-loading)] cycle 1000 axial_strain=0.01 q=5e+04"
    assert "\r" not in out.getvalue() and "ETA" not in out.getvalue()


def test_plain_lines_keep_their_interval(monkeypatch):
    t = [0.0]
    monkeypatch.setattr(prog, "_clock", lambda: t[0])
    out = io.StringIO()
    p = Progress(stream=out, interval=2.0)
    for i in range(10):
        t[0] = 1000.0 + 0.5 * (i + 1)          # a call every half second for 5 s
        p("confinement", i, stress_error=1.0)
    assert len(out.getvalue().splitlines()) == 3   # at 0.5, 2.5, 4.5 s


@pytest.mark.parametrize("terminal", [False, True])
def test_quiet_prints_nothing(clock, terminal):
    out = io.StringIO()
    p = Progress(enabled=False, stream=out, bar=terminal)
    _preparation(p, n=4)
    _test(p)
    p.close()
    assert out.getvalue() == ""


def test_samples_done_running_left_and_time_left_from_finished_samples():
    out = io.StringIO()
    s = SampleProgress(5, workers=1, stream=out)
    for name in ("a", "b", "c"):
        s.started(name)
    assert s.eta() is None and s.left == 2
    s.finished("a", 10.0)
    s.finished("b", 30.0)
    # mean 20 s x (2 left + 0.5 x 1 running) / 1 worker = 50 s
    assert s.eta() == pytest.approx(50.0)
    lines = out.getvalue().splitlines()
    assert lines[0] == "  [1/5] a: done in 10.0 s; samples 1 done, 2 running, 2 left, ETA 0:30"
    assert lines[1] == "  [2/5] b: done in 30.0 s; samples 2 done, 1 running, 2 left, ETA 0:50"
    s.finished("c", 5.0, ok=False)
    assert "1 failed" in out.getvalue().splitlines()[-1]


def test_eta_text():
    assert eta_text(None) == "ETA ?"
    assert eta_text(float("inf")) == "ETA ?"
    assert eta_text(65) == "ETA 1:05"
    assert eta_text(3725) == "ETA 1:02:05"
