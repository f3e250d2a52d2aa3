"""The demonstrated wiping stroke: a periodic left–right motion with a human-like shape.

A person wiping moves fastest mid-stroke, lingers a little at the turning points, is
not perfectly symmetric and lets the hand drift sideways a little. In phase
φ = Ω t the demonstration is::

    x(φ) = x_c + A · ( sin φ + a2 sin 2φ + a3 sin 3φ ) / n
    y(φ) = y_c + B · sin 2φ

where n normalises the bracket to a peak of 1 (so x stays within x_c ± A) and the
defaults a2 = 0.12 (asymmetry), a3 = −0.08 (flatter turning points), B = 0.01 m. A slow,
seeded amplitude variation of ``variability`` (relative) makes successive periods of the
demonstration differ slightly, as a human's do. Velocities and accelerations are exact.

:meth:`Demonstration.sample` gives the stroke at the constant tempo φ = Ω t;
:meth:`Demonstration.at_phase` gives it along any phase θ(t) with its rate θ̇ and θ̈ (a person
who changes tempo): ẋ = x'(θ) θ̇, ẍ = x''(θ) θ̇² + x'(θ) θ̈.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wiping.util.validation import check_nonnegative, check_positive, check_range


@dataclass(frozen=True)
class Demonstration:
    """Parameters of the demonstrated stroke (see module docstring)."""

    period_s: float = 2.0
    stroke_m: float = 0.12
    center: tuple[float, float] = (0.55, 0.0)
    a2: float = 0.12
    a3: float = -0.08
    lateral_m: float = 0.01
    variability: float = 0.0
    seed: int = 0
    _norm: float = field(default=1.0, init=False, repr=False)
    _mod: tuple[float, float] = field(default=(0.0, 0.0), init=False, repr=False)

    def __post_init__(self) -> None:
        check_positive("period_s", self.period_s)
        check_positive("stroke_m", self.stroke_m)
        check_range("a2", self.a2, -0.5, 0.5)
        check_range("a3", self.a3, -0.5, 0.5)
        check_nonnegative("lateral_m", self.lateral_m)
        check_range("variability", self.variability, 0.0, 0.2)
        phi = np.linspace(0.0, 2 * math.pi, 4097)
        shape = np.sin(phi) + self.a2 * np.sin(2 * phi) + self.a3 * np.sin(3 * phi)
        object.__setattr__(self, "_norm", float(np.max(np.abs(shape))))
        rng = np.random.default_rng(self.seed)
        # slow modulation: frequency 0.2–0.4 of the stroke's, random phase
        mod = (float(rng.uniform(0.2, 0.4)), float(rng.uniform(0.0, 2 * math.pi)))
        object.__setattr__(self, "_mod", mod)

    @property
    def omega(self) -> float:
        """Ω = 2π / T (rad/s)."""
        return 2.0 * math.pi / self.period_s

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at time(s) ``t``; each shape (..., 3), z = 0."""
        t = np.asarray(t, dtype=float)
        w = self.omega
        phi = w * t
        A = self.stroke_m / self._norm
        # shape s(φ) and its φ-derivatives
        s = np.sin(phi) + self.a2 * np.sin(2 * phi) + self.a3 * np.sin(3 * phi)
        s1 = np.cos(phi) + 2 * self.a2 * np.cos(2 * phi) + 3 * self.a3 * np.cos(3 * phi)
        s2 = -np.sin(phi) - 4 * self.a2 * np.sin(2 * phi) - 9 * self.a3 * np.sin(3 * phi)
        # amplitude modulation m(t) = 1 + v sin(k Ω t + ψ)
        k, psi = self._mod
        v = self.variability
        m = 1.0 + v * np.sin(k * phi + psi)
        m1 = v * k * w * np.cos(k * phi + psi)
        m2 = -v * (k * w) ** 2 * np.sin(k * phi + psi)
        x = self.center[0] + A * m * s
        xd = A * (m1 * s + m * w * s1)
        xdd = A * (m2 * s + 2 * m1 * w * s1 + m * w * w * s2)
        B = self.lateral_m
        y = self.center[1] + B * np.sin(2 * phi)
        yd = 2 * w * B * np.cos(2 * phi)
        ydd = -4 * w * w * B * np.sin(2 * phi)
        zero = np.zeros_like(x)
        pos = np.stack([x, y, zero], axis=-1)
        vel = np.stack([xd, yd, zero], axis=-1)
        acc = np.stack([xdd, ydd, zero], axis=-1)
        return pos, vel, acc

    def at_phase(
        self, theta: float, theta_dot: float, theta_ddot: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration (each shape (3,), z = 0) at stroke phase ``theta``
        moving at ``theta_dot`` rad/s and accelerating at ``theta_ddot`` rad/s².

        The shape is that of :meth:`sample` (whose phase is θ = Ω t, with the amplitude
        modulation a function of θ), differentiated along θ(t) by the chain rule.
        """
        th, w, a = float(theta), float(theta_dot), float(theta_ddot)
        A = self.stroke_m / self._norm
        s = math.sin(th) + self.a2 * math.sin(2 * th) + self.a3 * math.sin(3 * th)
        s1 = math.cos(th) + 2 * self.a2 * math.cos(2 * th) + 3 * self.a3 * math.cos(3 * th)
        s2 = -math.sin(th) - 4 * self.a2 * math.sin(2 * th) - 9 * self.a3 * math.sin(3 * th)
        k, psi = self._mod
        v = self.variability
        m = 1.0 + v * math.sin(k * th + psi)
        m1 = v * k * math.cos(k * th + psi)
        m2 = -v * k * k * math.sin(k * th + psi)
        x1 = A * (m1 * s + m * s1)  # dx/dθ
        x2 = A * (m2 * s + 2 * m1 * s1 + m * s2)  # d²x/dθ²
        B = self.lateral_m
        y1, y2 = 2 * B * math.cos(2 * th), -4 * B * math.sin(2 * th)
        pos = np.array([self.center[0] + A * m * s, self.center[1] + B * math.sin(2 * th), 0.0])
        vel = np.array([x1 * w, y1 * w, 0.0])
        acc = np.array([x2 * w * w + x1 * a, y2 * w * w + y1 * a, 0.0])
        return pos, vel, acc

    def nominal_x(self, theta: np.ndarray) -> np.ndarray:
        """x(θ) of the stroke without the amplitude variation: x_c + A s(θ) / n (m)."""
        th = np.asarray(theta, dtype=float)
        A = self.stroke_m / self._norm
        s = np.sin(th) + self.a2 * np.sin(2 * th) + self.a3 * np.sin(3 * th)
        return np.asarray(self.center[0] + A * s)
