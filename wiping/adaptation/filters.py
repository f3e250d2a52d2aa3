"""Small discrete filters used by the laws (no allocation, scalar state)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from wiping._validation import check_positive


@dataclass
class StateVariableFilter:
    """Critically damped second-order low-pass that also yields the first two derivatives.

    Continuous model (ω = 2π·cutoff_hz, ζ = 1)::

        ẍ_f = ω² (u − x_f) − 2 ζ ω ẋ_f

    integrated with semi-implicit Euler, so ``value``, ``rate`` and ``accel`` are a
    smooth estimate of u, u̇ and ü (delayed by about 2/ω). The Diff method uses it for
    ε̇ and ε̈ in eq. (16).
    """

    cutoff_hz: float
    value: float = 0.0
    rate: float = 0.0
    accel: float = 0.0
    _omega: float = field(default=0.0, init=False, repr=False)

    def __post_init__(self) -> None:
        check_positive("cutoff_hz", self.cutoff_hz)
        self._omega = 2.0 * math.pi * self.cutoff_hz

    def reset(self, value: float) -> None:
        """Start at rest at ``value``."""
        self.value, self.rate, self.accel = value, 0.0, 0.0

    def update(self, u: float, dt: float) -> float:
        """Advance by ``dt`` with input ``u``; returns the filtered value."""
        w = self._omega
        self.accel = w * w * (u - self.value) - 2.0 * w * self.rate
        self.rate += dt * self.accel
        self.value += dt * self.rate
        return self.value
