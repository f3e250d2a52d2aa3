"""The progress bar (tqdm): silent off a terminal or when quiet, a final line on close."""

from __future__ import annotations

import io
import re

import pytest

from wiping import ConfigError
from wiping.app.progress import Progress


class TTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_when_stream_is_not_a_tty() -> None:
    s = io.StringIO()
    with Progress(10, "run", stream=s) as bar:
        bar.update(10)
    assert s.getvalue() == ""
    assert not bar.enabled


def test_silent_when_quiet_even_on_tty_or_forced() -> None:
    for kwargs in ({"quiet": True}, {"quiet": True, "enabled": True}, {"enabled": False}):
        s = TTY()
        with Progress(10, "run", stream=s, **kwargs) as bar:
            bar.update(10)
        assert s.getvalue() == "", kwargs


def test_enabled_by_default_on_a_tty_and_ends_with_a_newline() -> None:
    s = TTY()
    with Progress(4, "run", stream=s) as bar:
        for _ in range(4):
            bar.update()
    assert bar.enabled
    out = s.getvalue()
    assert out.endswith("\n")
    assert out.rstrip("\n").split("\r")[-1].startswith("run [####################")
    assert "100%" in out.split("\r")[-1]


def test_render_format() -> None:
    bar = Progress(100, "flat_acquire", enabled=True, stream=io.StringIO(), width=10)
    assert re.fullmatch(r"flat_acquire \[-{10}\]   0% 00:00", bar.render())
    bar.update(42)
    assert re.fullmatch(r"flat_acquire \[####-{6}\]  42% 00:00", bar.render())
    bar.close()


def test_a_silent_bar_renders_the_same_line() -> None:
    bar = Progress(10, "run", quiet=True, width=10)
    bar.note = "2/5 conditions"
    bar.update(3)
    assert re.fullmatch(r"run \[###-{7}\]  30% 00:00, 2/5 conditions", bar.render())


def test_eta_and_note() -> None:
    bar = Progress(100, "envelope", enabled=True, stream=io.StringIO(), width=10, eta=True)
    bar.note = "1/4 conditions"
    bar.update(25)
    line = bar.render()
    assert re.fullmatch(r"envelope \[##-{8}\]  25% 00:00 ETA \S+, 1/4 conditions", line), line
    assert bar.note == "1/4 conditions"
    bar.close()


def test_close_is_idempotent_and_shows_partial_progress() -> None:
    s = TTY()
    bar = Progress(10, "r", stream=s, width=10)
    bar.update(3)
    bar.close()
    bar.close()
    bar.update(5)  # after close: counted, not drawn
    out = s.getvalue()
    assert out.count("\n") == 1
    assert " 30%" in out.split("\r")[-1]
    assert bar.count == 8


def test_zero_total_and_float_units() -> None:
    assert Progress(0, "r", enabled=False).fraction == 1.0
    s = TTY()
    with Progress(0, "r", stream=s):
        pass
    assert "100%" in s.getvalue()
    bar = Progress(2.0, "sim", enabled=False)
    bar.update(0.5)
    assert bar.fraction == 0.25


def test_invalid_arguments() -> None:
    with pytest.raises(ConfigError, match=r"^total must be >= 0, got -1$"):
        Progress(-1, "r")
    with pytest.raises(ConfigError, match=r"^width must be >= 1, got 0$"):
        Progress(1, "r", width=0)
    with pytest.raises(ConfigError, match=r"^max_rate_hz must be > 0, got 0$"):
        Progress(1, "r", max_rate_hz=0)
