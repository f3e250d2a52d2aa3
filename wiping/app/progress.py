"""A dependency-free text progress bar: ``label [#####-----] 42% 12.3 s``.

With ``eta=True`` it adds the estimated time left from the rate so far,
``label [#####-----] 42% 12.3 s, ETA 17 s``, and any :attr:`Progress.note` follows
(``| 6/20 conditions``): ``wiping envelope`` and ``wiping sweep`` show conditions done/total there.

Drawn in place with a carriage return, at most ``max_rate_hz`` (10) redraws a second, and finished
with a newline on :meth:`Progress.close`. By default it is shown only when the stream is a
terminal, so logs and pipes stay clean; ``quiet=True`` or ``enabled=False`` silences it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import TextIO

from wiping.util.validation import check_int, check_nonnegative, check_positive


def _isatty(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def _duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s`` or ``2 h 07 min``."""
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """Progress of ``total`` units of work (steps, or simulated seconds).

    Args:
        total: amount of work at 100 % (``0`` shows 100 % at once).
        label: text in front of the bar.
        enabled: draw or not; ``None`` (default) draws only if ``stream`` is a TTY.
        quiet: if true, never draw (overrides ``enabled``).
        stream: where to draw; ``None`` means ``sys.stderr`` at construction time.
        width: number of bar cells.
        max_rate_hz: redraw at most this often; 100 % and :meth:`close` always draw.
        clock: seconds source for the elapsed time and the throttle (injectable for tests).
        eta: show the time left, elapsed · (1 − f) / f at fraction f (``ETA ?`` before any work).
    """

    def __init__(
        self,
        total: float,
        label: str,
        *,
        enabled: bool | None = None,
        quiet: bool = False,
        stream: TextIO | None = None,
        width: int = 30,
        max_rate_hz: float = 10.0,
        clock: Callable[[], float] = time.monotonic,
        eta: bool = False,
    ) -> None:
        self.total = check_nonnegative("total", total)
        self.label = label
        self.width = check_int("width", width, 1)
        self._min_interval = 1.0 / check_positive("max_rate_hz", max_rate_hz)
        self.stream: TextIO = sys.stderr if stream is None else stream
        self.enabled = False if quiet else (_isatty(self.stream) if enabled is None else enabled)
        self._clock = clock
        self._start = clock()
        self._last_draw = -float("inf")
        self._last_len = 0
        self._drew_full = False
        self.count = 0.0
        self.closed = False
        self.eta = eta
        self.note = ""
        """Text shown after the bar (e.g. ``3/20 conditions``)."""

    @property
    def fraction(self) -> float:
        """Done fraction in [0, 1]."""
        if self.total <= 0.0:
            return 1.0
        return min(max(self.count / self.total, 0.0), 1.0)

    def render(self) -> str:
        """The bar line for the current state (without carriage return or newline)."""
        frac = self.fraction
        filled = int(frac * self.width + 1e-9)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = self._clock() - self._start
        line = f"{self.label} [{bar}] {int(frac * 100 + 1e-9):3d}% {elapsed:.1f} s"
        if self.eta and frac < 1.0:
            line += f", ETA {_duration(elapsed * (1.0 - frac) / frac) if frac > 0.0 else '?'}"
        return f"{line} | {self.note}" if self.note else line

    def update(self, n: float = 1) -> None:
        """Add ``n`` units of work done; redraws if enough time has passed or at 100 %."""
        self.count += n
        if not self.enabled or self.closed:
            return
        now = self._clock()
        full = self.count >= self.total
        if now - self._last_draw >= self._min_interval or (full and not self._drew_full):
            self._drew_full = full
            self._draw(now)

    def _draw(self, now: float, end: str = "") -> None:
        line = self.render()
        pad = " " * max(self._last_len - len(line), 0)
        self.stream.write("\r" + line + pad + end)
        self.stream.flush()
        self._last_len = len(line)
        self._last_draw = now

    def close(self) -> None:
        """Draw the final state and end the line (once; later calls do nothing)."""
        if self.closed:
            return
        self.closed = True
        if self.enabled:
            self._draw(self._clock(), end="\n")

    def __enter__(self) -> Progress:
        if self.enabled:
            self._draw(self._clock())
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
