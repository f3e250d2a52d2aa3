"""Text progress bar: silent off a terminal or when quiet, throttled, final line on close."""

from __future__ import annotations

import io

import pytest

from wiping import ConfigError
from wiping.app.progress import Progress


class FakeClock:
    """A settable clock, so the bar's elapsed time and throttle are deterministic."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class TTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_when_stream_is_not_a_tty() -> None:
    s = io.StringIO()
    with Progress(10, "run", stream=s) as bar:
        bar.update(10)
    assert not bar.enabled and s.getvalue() == ""


def test_silent_when_quiet_even_on_tty_or_forced() -> None:
    s = TTY()
    with Progress(10, "run", stream=s, quiet=True) as bar:
        bar.update(5)
    with Progress(10, "run", stream=s, quiet=True, enabled=True) as bar:
        bar.update(5)
    with Progress(10, "run", stream=s, enabled=False) as bar:
        bar.update(5)
    assert s.getvalue() == ""


def test_enabled_by_default_on_a_tty() -> None:
    s = TTY()
    with Progress(4, "run", stream=s) as bar:
        bar.update(4)
    assert bar.enabled and s.getvalue().endswith("\n")


def test_render_format() -> None:
    clock = FakeClock()
    bar = Progress(100, "flat_acquire", enabled=True, stream=io.StringIO(), width=10, clock=clock)
    bar.update(42)
    clock.t = 12.34
    assert bar.render() == "flat_acquire [####------]  42% 12.3 s"
    bar.update(100)
    assert bar.render() == "flat_acquire [##########] 100% 12.3 s"


def test_forced_on_draws_throttled_and_final_line() -> None:
    s = io.StringIO()
    clock = FakeClock()
    with Progress(1000, "r", enabled=True, stream=s, width=4, clock=clock) as bar:
        for _ in range(999):
            clock.t += 0.001  # 1 kHz updates, 0.999 s in all
            bar.update()
        clock.t += 0.001
        bar.update()
    out = s.getvalue()
    frames = out.split("\r")[1:]
    # initial frame + one per 0.1 s (10 Hz) + the 100 % frame + the closing line
    assert 10 <= len(frames) <= 13
    assert frames[0] == "r [----]   0% 0.0 s"
    assert frames[-1] == "r [####] 100% 1.0 s\n"
    assert out.count("\n") == 1


def test_close_is_idempotent_and_shows_partial_progress() -> None:
    s = io.StringIO()
    bar = Progress(10, "r", enabled=True, stream=s, width=10, clock=FakeClock())
    bar.update(3)
    bar.close()
    bar.close()
    bar.update(5)
    assert s.getvalue().split("\r")[-1] == "r [###-------]  30% 0.0 s\n"


def test_zero_total_and_float_units() -> None:
    assert Progress(0, "r", enabled=False).fraction == 1.0
    bar = Progress(2.0, "sim", enabled=False)
    bar.update(0.5)
    assert bar.fraction == 0.25


def test_shorter_line_overwrites_longer_one() -> None:
    s = io.StringIO()
    clock = FakeClock()
    bar = Progress(10, "long label", enabled=True, stream=s, width=2, clock=clock)
    bar.update(1)
    bar.label = "r"  # the next line is 9 characters shorter: blank out the rest
    clock.t = 0.5
    bar.update(1)
    assert s.getvalue().split("\r")[-1] == "r [--]  20% 0.5 s" + " " * 9


def test_invalid_arguments() -> None:
    with pytest.raises(ConfigError, match=r"^total must be >= 0, got -1$"):
        Progress(-1, "r")
    with pytest.raises(ConfigError, match=r"^width must be >= 1, got 0$"):
        Progress(1, "r", width=0)


def test_eta_and_note() -> None:
    clock = FakeClock()
    bar = Progress(
        100, "envelope", enabled=True, stream=io.StringIO(), width=10, clock=clock, eta=True
    )
    assert bar.render() == "envelope [----------]   0% 0.0 s, ETA ?"
    bar.note = "1/4 conditions"
    bar.update(25)
    clock.t = 30.0
    assert bar.render() == "envelope [##--------]  25% 30.0 s, ETA 1 min 30 s | 1/4 conditions"
    bar.update(75)
    assert bar.render() == "envelope [##########] 100% 30.0 s | 1/4 conditions"
