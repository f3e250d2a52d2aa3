"""The tempo governor: the DMP's phase runs slower where its path would ask the arm for more joint
speed than the robot is rated for (temporal coupling of a periodic DMP).

A periodic DMP (:mod:`wiping.dmp.primitive`) is a path in phase: with ξ(φ) = d(task)/dφ — the
tool tip's position and orientation per radian of phase, ``[dp/dφ; dθ/dφ]`` — its task velocity
at the phase rate φ̇ = s Ω is ``ξ s Ω``, and the joint velocity that realises it is, to first
order and with the least joint motion::

    q̇(φ) = J⁺(q) ξ(φ) s Ω,          J⁺ = Jᵀ (J Jᵀ + μ² I)⁻¹                          (G1)

(J the 6 × n Jacobian of the IK's frame site, μ a small damping). The joint speed ratio the path
asks for at the nominal rate is ρ(φ) = max_i |(J⁺ ξ)_i| Ω / q̇max,i, so a phase-rate scale

    s(φ) ≤ s_req(φ) = min(1, m / ρ(φ))                                                   (G2)

keeps every joint within the share m (``control.speed_margin``) of its rating. Two things make a
smooth schedule of (G2), since the path ahead is the one the DMP drew a period ago:

* a **phase table** of s_req over B bins, each bin overwritten when the phase passes it: what lies
  ahead of φ is the last period's s_req there (the DMP's path changes little in a period);
* an **erosion, then two means**, each over ±w rad of phase (``control.speed_window_rad``)::

      e(φ) = min_{|φ' − φ| ≤ 2w} s_req(φ'),   s(φ) = (B_w ∗ B_w ∗ e)(φ)                 (G3)

  with B_w the mean over ±w, evaluated at the bins' starts and linear in between (the erosion
  reaches one bin further for that). s(φ) is a weighted mean of e over ±2w, and every e there is
  at most s_req(φ): s ≤ s_req wherever the table is right. Two means of a step make a C¹ ramp,
  so s(φ) has a continuous slope of at most 1 / (2w) per radian (to the bins' resolution: linear
  between them, its slope steps by a small amount at each): the executed velocity s Ω z is
  continuous and the acceleration ṡ Ω z + s² Ω² dz/dφ nearly so (a bounded jerk). s
  starts to slow up to 4w ahead of a demanding stretch and returns to 1 where the path allows.
  Where the current s_req is below the schedule (a path that changed since the last period) s
  follows s_req at once: the ratings first.

(G1) is a model: the IK's posture task moves the joints more than the least-norm J⁺ ξ, and the
arm's tracking and an external push add their own motion. What the joints actually do corrects
it: with the fastest joint measured at a share a of its rating while the phase runs at s,

    s_req(φ) ≤ s · m / a                                                                (G4)

the scale at which a joint speed proportional to the rate would have been m. It enters the same
table, so it acts from the next period on at that phase (and at once through the current s_req).

A demand the table cannot foresee (the path of the first periods, while the tilt DOFs are
still learning the table's shape) is caught by a brake: with the measured ratio a rising by Δa a
tick for two ticks in a row (Δa the smaller rise: a one-tick spike of a contact does not count),
the current scale is at most

    s ≤ s · m / (a + L Δa)     where a + L Δa > 1 (L = 3 ticks)                      (G5)

for this tick only, so that a joint speeding up toward its rating is slowed before it gets there;
in a steady, governed period a stays near m and the brake is idle.

s is bounded below by :data:`MIN_SCALE`. The governor changes only the rate at which the phase is
executed: the DMP's weights, its Ω and an oscillator's Ω̂ are untouched, and the laws see the
executed phase and the executed rate s Ω (``docs/method.md``, section 15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.lib.stride_tricks import as_strided
from numpy.typing import NDArray

from wiping.util.validation import check_int, check_range

FloatArray = NDArray[np.float64]
TWO_PI = 2.0 * math.pi
MIN_SCALE = 0.1
"""The slowest the governor runs the phase (a tenth of Ω): a path that needs less would be one
the arm cannot wipe at any useful speed."""
BRAKE_TICKS = 3
"""The look-ahead of (G5), task ticks: the measured speed ratio extrapolated this far at its
last rise."""
DAMPING = 1e-3
"""μ of (G1): bounds |J⁺ ξ| near a singularity (m, rad)."""


@dataclass(frozen=True)
class GovernorParams:
    """The governor's settings (the ``control`` section's ``speed_*`` keys).

    Attributes:
        margin: m of (G2), the share of every joint's rated speed the path may ask for, in
            (0, 1].
        window_rad: w of (G3), rad, in [0.01, 1].
        bins: B, the phase table's bins, in [16, 4096].
    """

    margin: float = 0.95
    window_rad: float = 0.3
    bins: int = 256

    def __post_init__(self) -> None:
        check_range("speed_margin", self.margin, 0.0, 1.0, lo_open=True)
        check_range("speed_window_rad", self.window_rad, 0.01, 1.0)
        check_int("speed_bins", self.bins, 16, 4096)


def required_ratio(jac: FloatArray, xi: FloatArray, omega: float, inv_qd_max: FloatArray) -> float:
    """ρ = max_i |(J⁺ ξ)_i| Ω / q̇max,i of (G1): the fastest joint against its rating that the
    task velocity ``ξ Ω`` asks for (``jac`` 6 × n, ``xi`` 6, ``inv_qd_max`` n: 1 / q̇max)."""
    a = jac @ jac.T
    a.flat[::7] += DAMPING * DAMPING
    mujoco.mju_cholFactor(a, 0.0)  # J Jᵀ + μ² I is positive definite: MuJoCo's 6 × 6 Cholesky
    x = np.empty(6)
    mujoco.mju_cholSolve(x, a, np.ascontiguousarray(xi, dtype=float))
    qd = jac.T @ x
    np.abs(qd, out=qd)
    np.multiply(qd, inv_qd_max, out=qd)
    return float(qd.max()) * omega


class TempoGovernor:
    """(G2)–(G4) of one run (module docstring). Each tick: when the phase has entered a new bin
    (:meth:`due`) the caller computes the model's ratio of (G1) and hands it to :meth:`observe`,
    with the measured speed every tick; then :meth:`scale` gives the scale to execute. The model
    and the schedule are evaluated once per bin (0.4 times a tick at the nominal rate of a 2 s
    stroke, more often when slowed), the measured correction every tick."""

    def __init__(self, params: GovernorParams) -> None:
        self.params = params
        b = params.bins
        self._table = np.ones(b)
        self._bin_rad = TWO_PI / b
        w = self._w = max(1, round(params.window_rad / self._bin_rad))
        self._span = np.arange(-4 * w - 1, 4 * w + 3)  # bins b and b + 1, eroded over ±(2w + 1)
        box = np.full(2 * w + 1, 1.0 / (2 * w + 1))
        self._kernel = np.convolve(box, box)  # B_w ∗ B_w, 4w + 1 weights
        self._required = 1.0
        self._actual = math.inf  # the last measured speed ratio (none yet: no rise)
        self._rise = 0.0  # its last rise
        self._bin = -1  # the bin of the last observation
        self._schedule = (-1, 1.0, 1.0)  # (bin, s at its start, s at the next bin's start)

    @property
    def table(self) -> FloatArray:
        """s_req per phase bin (a copy)."""
        return self._table.copy()

    def bin(self, phase: float) -> int:
        """The table's bin of ``phase`` (rad, any real)."""
        return int(phase % TWO_PI / self._bin_rad) % self.params.bins

    def due(self, phase: float) -> bool:
        """Whether ``phase`` is in another bin than the last observation's (the model's ratio is
        then wanted)."""
        return self.bin(phase) != self._bin

    def observe(
        self, phase: float, ratio: float | None, actual: float = 0.0, rate: float = 1.0
    ) -> None:
        """s_req of (G2) for the bin of ``phase``: with a ``ratio`` ρ (the model's, on entering
        the bin) it overwrites the bin with min(1, m / ρ); and, the arm's fastest joint measured
        at ``actual`` of its rating while the phase runs at ``rate``, the bin keeps at most
        ``rate · m / actual`` (G4): the scale that would have brought it to m, were its speed
        proportional to the rate."""
        m = self.params.margin
        b = self.bin(phase)
        if ratio is None:
            s = float(self._table[b])
        else:
            s = 1.0 if not ratio > m else m / ratio
            self._bin = b
        if actual > m * rate:
            s = min(s, rate * m / actual)
        s = max(s, MIN_SCALE)
        self._table[b] = s
        # (G5): a joint speeding up toward its rating where the table foresaw nothing (a path the
        # last period did not have) is braked before it gets there, this tick only
        rise = actual - self._actual
        ahead = actual + BRAKE_TICKS * max(min(rise, self._rise), 0.0)  # two rises in a row
        self._actual, self._rise = actual, rise
        self._required = min(s, rate * m / ahead) if ahead > 1.0 else s

    def scale(self, phase: float) -> float:
        """s of (G3) at ``phase`` — linear between the values at the starts of its bin and the
        next (evaluated on entering the bin), so that it is continuous in phase — and never
        above the current s_req."""
        x = phase % TWO_PI / self._bin_rad
        b = int(x)
        cached, s0, s1 = self._schedule
        if b != cached:
            s0, s1 = self._at_bin(b)
            self._schedule = (b, s0, s1)
        smooth = s0 + (x - b) * (s1 - s0) if s0 < 1.0 or s1 < 1.0 else 1.0
        return max(min(smooth, self._required), MIN_SCALE)

    def _at_bin(self, b: int) -> tuple[float, float]:
        """(G3) at the starts of bins b and b + 1."""
        vals = self._table.take(self._span + b, mode="wrap")
        if vals.min() >= 1.0:
            return 1.0, 1.0
        # the min over every window of ±(2w + 1) bins (sliding_window_view's, without its checks)
        width = 4 * self._w + 3
        step = vals.strides[0]
        windows = as_strided(vals, (len(vals) - width + 1, width), (step, step), writeable=False)
        eroded = windows.min(axis=1)
        k = self._kernel
        return float(k @ eroded[:-1]), float(k @ eroded[1:])
