"""A simulated tutor: pushes on the tool and a pointing hand seen as two markers.

The tutor is part of the simulated world, not of the method: the runner applies its
push to the tool body below the F/T sensor (so the sensor measures it, as it would a
human hand) and moves the mocap markers that gesture coaching observes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wiping.errors import ConfigError
from wiping.util.validation import (
    check_int,
    check_positive,
    check_range,
    check_vector,
)

MAX_PUSH_N = 200.0
"""The strongest push a tutor gives, N (a firm human push is a few tens of newtons)."""


def wrap_angle(a: float) -> float:
    """Wrap an angle to (−π, π]."""
    return math.atan2(math.sin(a), math.cos(a))


@dataclass(frozen=True)
class Push:
    """One push: raised-cosine force profile centred on phase ``phase_rad`` of period ``period``.

    The force is ``peak_n · cos²(π s) · direction`` for ``|s| ≤ 1/2`` with
    ``s = wrap(φ − phase_rad) / (Ω · duration_s)``, zero otherwise. Being defined in
    phase, the push lands at the same place on the path whatever the period. ``period`` >= 1,
    ``phase_rad`` in [0, 2π), ``peak_n`` in [0, 200] N (:data:`MAX_PUSH_N`), ``duration_s`` in
    (0, 10] s, ``direction`` a unit vector.
    """

    period: int
    phase_rad: float = math.pi / 2
    peak_n: float = 12.0
    duration_s: float = 0.3
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_int("period", self.period, 1)
        check_range("phase_rad", self.phase_rad, 0.0, 2 * math.pi, hi_open=True)
        check_range("peak_n", self.peak_n, 0.0, MAX_PUSH_N)
        check_range("duration_s", self.duration_s, 0.0, 10.0, lo_open=True)
        direction = check_vector("direction", self.direction, 3)
        if not math.isclose(math.hypot(*direction), 1.0, rel_tol=1e-6):
            raise ConfigError(f"direction must be a unit vector, got {list(self.direction)}")

    def magnitude(self, period: int, phase: float, omega: float) -> float:
        """Push magnitude (N) at ``period`` and wrapped ``phase``."""
        if period != self.period:
            return 0.0
        s = wrap_angle(phase - self.phase_rad) / (omega * self.duration_s)
        if abs(s) > 0.5:
            return 0.0
        return self.peak_n * math.cos(math.pi * s) ** 2


@dataclass(frozen=True)
class MarkerHold:
    """Two markers (a pointing hand) held at a fixed place during some periods.

    ``position`` is the closest marker's position; the second marker sits ``spacing_m``
    above it (``up = False``: the hand points down, eq. (19)'s negative branch) or below it
    (``up = True``). Outside ``[first_period, last_period]`` both are parked far away.
    """

    position: tuple[float, float, float]
    first_period: int
    last_period: int
    up: bool = False
    spacing_m: float = 0.02
    parked: tuple[float, float, float] = (0.0, 1.0, 1.5)

    def __post_init__(self) -> None:
        check_int("first_period", self.first_period, 1)
        check_int("last_period", self.last_period, self.first_period)
        check_positive("spacing_m", self.spacing_m)

    def positions(self, period: int) -> np.ndarray:
        """Marker positions, shape (2, 3): row 0 is ``marker1``, row 1 ``marker2``."""
        if not self.first_period <= period <= self.last_period:
            p = np.array(self.parked)
            return np.stack([p, p + (0.0, 0.0, self.spacing_m)])
        near = np.array(self.position, dtype=float)
        other = near + (0.0, 0.0, -self.spacing_m if self.up else self.spacing_m)
        # marker1 is the near one; it is the higher one (p1z > p2z) when ``up``.
        return np.stack([near, other])

    def hand_position(self, period: int, offset: tuple[float, float, float]) -> np.ndarray:
        """Where the hand holding the markers is: ``offset`` (m, world) from the upper marker."""
        mk = self.positions(period)
        ret: np.ndarray = mk[int(np.argmax(mk[:, 2]))] + np.asarray(offset, dtype=float)
        return ret


@dataclass(frozen=True)
class Tutor:
    """All of a scenario's tutor actions."""

    pushes: tuple[Push, ...] = ()
    markers: MarkerHold | None = None

    def push_force(self, period: int, phase: float, omega: float, out: np.ndarray) -> np.ndarray:
        """Sum of the pushes at this instant, written into ``out`` (world frame, N)."""
        out[:] = 0.0
        for p in self.pushes:
            m = p.magnitude(period, phase, omega)
            if m:
                out += m * np.asarray(p.direction)
        return out

    @property
    def pushed_periods(self) -> tuple[int, ...]:
        return tuple(sorted({p.period for p in self.pushes}))
