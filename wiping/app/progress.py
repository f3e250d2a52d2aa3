"""The progress bar of runs and sweeps, drawn by tqdm: ``label [#####-----]  42% 00:12``.

With ``eta=True`` it adds tqdm's estimate of the time left, ``ETA 00:17``, and any
:attr:`Progress.note` follows (``, 6/20 conditions``): ``wiping envelope`` and ``wiping sweep``
show conditions done/total there.

Redrawn in place at most ``max_rate_hz`` (10) times a second and finished with a newline on
:meth:`Progress.close`. By default it is shown only when the stream is a terminal, so logs and
pipes stay clean; ``quiet=True`` or ``enabled=False`` silences it (tqdm is then not drawn at all).
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TextIO

from tqdm import tqdm

from wiping.util.validation import check_int, check_nonnegative, check_positive


def _isatty(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


class Progress:
    """Progress of ``total`` units of work (steps, or simulated seconds).

    Args:
        total: amount of work at 100 % (``0`` shows 100 % at once).
        label: text in front of the bar.
        enabled: draw or not; ``None`` (default) draws only if ``stream`` is a TTY.
        quiet: if true, never draw (overrides ``enabled``).
        stream: where to draw; ``None`` means ``sys.stderr`` at construction time.
        width: number of bar cells.
        max_rate_hz: redraw at most this often; :meth:`close` always draws.
        eta: show tqdm's estimate of the time left.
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
        eta: bool = False,
    ) -> None:
        self.total = check_nonnegative("total", total)
        self.label = label
        self.width = check_int("width", width, 1)
        interval = 1.0 / check_positive("max_rate_hz", max_rate_hz)
        self.stream: TextIO = sys.stderr if stream is None else stream
        self.enabled = False if quiet else (_isatty(self.stream) if enabled is None else enabled)
        self.eta = eta
        self.count = 0.0
        self.closed = False
        self._note = ""
        timing = "{elapsed} ETA {remaining}" if eta else "{elapsed}"
        self._format = f"{{desc}} [{{bar:{self.width}}}] {{percentage:3.0f}}% {timing}{{postfix}}"
        self._start = time.monotonic()
        self._bar = tqdm(
            total=self.total if self.total > 0.0 else 1.0,
            initial=0.0 if self.total > 0.0 else 1.0,
            desc=label,
            file=self.stream,
            disable=not self.enabled,
            mininterval=interval,
            miniters=0,
            ascii="-#",
            bar_format=self._format,
            leave=True,
            delay=0.0,
        )

    @property
    def fraction(self) -> float:
        """Done fraction in [0, 1]."""
        if self.total <= 0.0:
            return 1.0
        return min(max(self.count / self.total, 0.0), 1.0)

    @property
    def note(self) -> str:
        """Text shown after the bar (e.g. ``3/20 conditions``)."""
        return self._note

    @note.setter
    def note(self, text: str) -> None:
        self._note = text
        self._bar.set_postfix_str(text, refresh=False)

    def render(self) -> str:
        """The bar line for the current state (without carriage return or newline), drawn or
        not."""
        total = self.total if self.total > 0.0 else 1.0
        done = min(max(self.count, 0.0), total) if self.total > 0.0 else 1.0
        line: str = tqdm.format_meter(
            done,
            total,
            time.monotonic() - self._start,
            prefix=self.label,
            ascii="-#",
            bar_format=self._format,
            postfix=self._note or None,
        )
        return line

    def update(self, n: float = 1) -> None:
        """Add ``n`` units of work done; tqdm redraws when enough time has passed."""
        self.count += n
        if not self.closed and self.total > 0.0:
            self._bar.update(n)

    def close(self) -> None:
        """Draw the final state and end the line (once; later calls do nothing)."""
        if self.closed:
            return
        self.closed = True
        self._bar.close()

    def __enter__(self) -> Progress:
        if self.enabled:
            self._bar.refresh()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
