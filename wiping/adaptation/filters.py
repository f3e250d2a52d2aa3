"""Small discrete filters used by the laws (no allocation, scalar state)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from wiping.util.validation import check_positive


@dataclass
class StateVariableFilter:
    """Critically damped second-order low-pass that also yields the first two derivatives.

    Continuous model (ω = 2π·cutoff_hz, ζ = 1)::

        ẍ_f = ω² (u − x_f) − 2 ω ẋ_f

    discretised exactly for an input held over the step (zero-order hold), so it is stable
    for every ``dt`` and cutoff. With d = x_f − u and the repeated pole −ω::

        d(t+dt) = e^(−ω dt) ( (1 + ω dt) d + dt ẋ_f )
        ẋ_f(t+dt) = e^(−ω dt) ( −ω² dt d + (1 − ω dt) ẋ_f )

    ``value``, ``rate`` and ``accel`` (the mean of ẍ_f over the last step) are a smooth
    estimate of u, u̇ and ü (delayed by about 2/ω). The Diff method uses them for ε̇ and ε̈
    in eq. (16).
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
        wdt = w * dt
        decay = math.exp(-wdt)
        d = self.value - u
        r = self.rate
        self.value = u + decay * ((1.0 + wdt) * d + dt * r)
        self.rate = decay * (-w * wdt * d + (1.0 - wdt) * r)
        # the mean acceleration over the step (the instantaneous one at its end would be
        # biased by ω² dt / 2 times the input's slope, the held input lagging the signal)
        self.accel = (self.rate - r) / dt
        return self.value
