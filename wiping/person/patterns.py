"""Two-dimensional wiping patterns: the demonstrations of area wiping (``task.pattern``).

Besides the human-like left–right stroke (``"line"``,
:class:`~wiping.person.demonstration.Demonstration`)
a person wiping a region draws a closed path over it. Every pattern here is one sinusoid per axis
of the table's chart, in the one phase φ = Ω t that all DMP DOFs share::

    u(φ) = A sin(a φ + α),     v(φ) = B sin(b φ + β)

with A = ``task.stroke_m`` (half extent along x), B = ``task.width_m`` (half extent along y),
and (x, y) = (x_w + u, y_w + v) around the work point; the DMP's normal DOF and the force law put
the pad on the table there (on a curved top the pattern is the table's chart: the point of the
table above (x, y), so its normal-following DOFs carry it over the curvature).

=============  =====  =====  ======  ==================
pattern          a      b      α       β
=============  =====  =====  ======  ==================
``ellipse``      1      1      0       π/2
``figure8``      1      2      0       0
``lissajous``    a      b      0       π / (2 a)
=============  =====  =====  ======  ==================

A Lissajous path with the frequency ratio a:b (``task.ratio``, coprime) closes after one period
and, for a ≠ b, crosses the rectangle [−A, A] × [−B, B] along a net of 2(a + b) slanted passes;
the offset β = π/(2a) keeps it from folding back on itself (with β = 0 and a, b of different
parity the path runs back along its own track in the second half period). Velocities and
accelerations are exact: u̇ = a A θ̇ cos(aθ + α), ü = −a² A θ̇² sin(aθ + α) + a A θ̈ cos(aθ + α).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wiping.person.demonstration import Demonstration
from wiping.util.validation import check_choice, check_int, check_positive

PATTERNS: tuple[str, ...] = ("line", "ellipse", "figure8", "lissajous")
"""The values of ``task.pattern``; ``"line"`` is the stroke of
:mod:`wiping.person.demonstration`."""
MAX_RATIO = 20
"""Largest entry of ``task.ratio`` (a path of 2(a + b) passes; more would outrun the DMP)."""


def harmonics(kind: str, ratio: tuple[int, int] = (3, 2)) -> tuple[int, int, float, float]:
    """``(a, b, α, β)`` of a 2-D pattern (module docstring)."""
    if kind == "ellipse":
        return 1, 1, 0.0, 0.5 * math.pi
    if kind == "figure8":
        return 1, 2, 0.0, 0.0
    a, b = ratio
    return a, b, 0.0, 0.5 * math.pi / a


@dataclass(frozen=True)
class PatternDemonstration(Demonstration):
    """A 2-D pattern as a demonstration (module docstring); ``stroke_m`` is A, ``width_m`` B.

    It answers what the runner asks a :class:`~wiping.person.demonstration.Demonstration`:
    :meth:`sample`, :meth:`at_phase` and :meth:`nominal_x`. The amplitude variation of the
    stroke (``variability``) is not applied.
    """

    kind: str = "ellipse"
    width_m: float = 0.05
    ratio: tuple[int, int] = (3, 2)

    def __post_init__(self) -> None:
        super().__post_init__()
        check_choice("kind", self.kind, PATTERNS[1:])
        check_positive("width_m", self.width_m)
        for r in self.ratio:
            check_int("ratio", r, 1, MAX_RATIO)

    def _terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Amplitudes, frequencies and phase offsets of (u, v), each shape (2,)."""
        a, b, alpha, beta = harmonics(self.kind, self.ratio)
        return (
            np.array([self.stroke_m, self.width_m]),
            np.array([float(a), float(b)]),
            np.array([alpha, beta]),
        )

    def _at(
        self, theta: np.ndarray, rate: np.ndarray | float, accel: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        amp, freq, offset = self._terms()
        th = np.asarray(theta, dtype=float)[..., None]
        arg = freq * th + offset
        s, c = np.sin(arg), np.cos(arg)
        w = np.asarray(rate, dtype=float)[..., None]
        acc_phase = np.asarray(accel, dtype=float)[..., None]
        center = np.array(self.center, dtype=float)
        shape = th.shape[:-1] + (3,)
        pos, vel, acc = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        pos[..., :2] = center + amp * s
        vel[..., :2] = amp * freq * c * w
        acc[..., :2] = -amp * freq * freq * s * w * w + amp * freq * c * acc_phase
        return pos, vel, acc

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at time(s) ``t`` (φ = Ω t); each (..., 3), z = 0."""
        t = np.asarray(t, dtype=float)
        w = self.omega
        return self._at(w * t, np.full(t.shape, w), np.zeros(t.shape))

    def at_phase(
        self, theta: float, theta_dot: float, theta_ddot: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration (each (3,)) at phase θ moving at θ̇, θ̈."""
        return self._at(np.asarray(float(theta)), float(theta_dot), float(theta_ddot))

    def nominal_x(self, theta: np.ndarray) -> np.ndarray:
        """x(θ) of the pattern, m."""
        return self._at(np.asarray(theta, dtype=float), 0.0, 0.0)[0][..., 0]

    def path(self, n: int = 4096) -> np.ndarray:
        """``n`` points of the closed path over one period, world (x, y), shape (n, 2)."""
        theta = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
        return self._at(theta, 0.0, 0.0)[0][:, :2]


def pattern_path(demo: Demonstration, n: int = 4096) -> np.ndarray:
    """The nominal closed path of any demonstration (a pattern or the line), (n, 2), m."""
    if isinstance(demo, PatternDemonstration):
        return demo.path(n)
    theta = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    pos = demo.sample(theta / demo.omega)[0]
    return np.asarray(pos[:, :2])
