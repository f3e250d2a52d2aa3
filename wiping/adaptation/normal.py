"""The surface normal from sensing only, and the tool tilt that points along it.

The controller never reads the true surface: it estimates the unit normal n̂ from the F/T
sensor's contact force and the tool's measured motion. The table's force on a spherical pad is
its normal reaction plus Coulomb friction against the sliding velocity v_s; removing the force's
component along the sliding direction leaves the normal::

    F   = N n − μ N v_s / |v_s|                                            (20)
    u   = v_s / |v_s|,   only while sliding: |v_s − (v_s · n̂) n̂| ≥ v_min and |u · n̂| ≤ sin 30°
    F_n = F − (F · u) u                                                    (21)
    n̂  ← normalise( n̂ + w α (F_n / |F_n| − n̂) ),  α = 1 − exp(−2π f_n dt)  (22)
    w   = min( (F_n · n̂ − F_min) / F_min, 1 )                            (22a)

The estimate is held while the pad does not slide or does not press (F_n · n̂ < F_min). The
force is the sensor's, compensated for the tool's inertia (eq. 26,
:mod:`wiping.runner.surface_frame`).

The tilt DOFs of the DMP are the rotation vector of the smallest rotation R(r) taking world z
to n (no twist about the normal)::

    θ = atan2(√(n_x² + n_y²), n_z),   (r_x, r_y) = θ / sin θ · (−n_y, n_x)            (23)
    n(r) = ( r_y sin θ / θ,  −r_x sin θ / θ,  cos θ ),   θ = |r|                    (23a)

Why the measured sliding direction and not its projection, the assumptions (a one-point
contact, Coulomb friction, a weight-compensated estimate) and the residuals measured:
``docs/method.md``, section 13, "The normal from the force and the motion" and "The tilt as
DOFs of the DMP".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from wiping.errors import ConfigError
from wiping.util.validation import check_choice, check_range
from wiping.util.vec3 import cross

NORMAL_SOURCES: tuple[str, ...] = ("z", "estimated")
PLACEMENTS: tuple[str, ...] = ("normal", "column")
_SIN2_STEEPEST = math.sin(math.radians(30.0)) ** 2
"""sin² of the steepest angle between a sliding direction and the estimated tangent plane."""


@dataclass(frozen=True)
class OrientationParams:
    """Surface-normal following; also the scenario's ``orientation`` section.

    Attributes:
        normal: the direction the force law controls and its DOF moves along: ``"z"`` (world z,
            the paper's experiments) or ``"estimated"`` (the estimated normal n̂; the DMP gets
            the two tilt DOFs, learned from n̂, and the normal DOF becomes an offset along the
            learned normal).
        follow: the tool axis follows the learned normal (the tilt DOFs' orientation is the IK's
            orientation target); ``False`` keeps the tool pointing straight down. Needs
            ``normal = "estimated"``.
        compare: also run every method with ``follow = false`` (run ``<method>_fixed``). Needs
            ``follow = true``.
        filter_hz: cut-off f_n of the estimate's low-pass (22), Hz, in [0.1, 100].
        reference_hz: cut-off of the state-variable filter that gives the tilt reference and its
            derivatives for the DMP's learning (6), Hz, in [0.1, 100].
        min_force_n: F_min: the estimate is updated only while the pad presses with at least
            this along n̂ (otherwise it is held: contact loss), fully from 2 F_min on, N, in
            (0, 20].
        min_speed_m_s: below this tangential speed the pad does not slide and the estimate is
            held, m/s, in (0, 1].
        max_tilt_deg: the largest tilt of n̂ (and of the tilt reference) from world z, deg, in
            (0, 60].
        max_tilt_rate_deg_s: rate limit ρ of the tilt reference the DMP learns, deg/s, in
            (0, 2000] (:mod:`wiping.adaptation.tilt`).
        cop_weight: with the flat pad (``tool.pad = "flat"``), the weight β of the normal the
            sensed centre of pressure gives (eqs. (29)–(30), ``docs/method.md`` section 16)
            against the force's direction, in [0, 1]; 0: the force's direction only (the
            sphere never uses it).
        lag_compensation: predict the tilt reference ahead by the estimate's delay behind the
            surface (the sensor's and the two filters' group delays; :func:`estimate_delay`)
            before the DMP learns it, so that the learned profile is in phase with the table
            (:mod:`wiping.adaptation.tilt`).
        placement: where the normal DOF's offset puts the tool tip
            (:mod:`wiping.runner.surface_frame`): ``"normal"`` (eq. (25), the default: along the
            learned normal from (x, y, h0), which draws the stroke's ends inward on a curved or
            tilted table) or ``"column"`` (eq. (25c): on the vertical through the demonstrated
            (x, y), so the stroke on the table keeps the demonstrated extent; the curved tables'
            scenarios use it).
    """

    normal: Literal["z", "estimated"] = "z"
    follow: bool = False
    compare: bool = False
    filter_hz: float = 5.0
    reference_hz: float = 5.0
    min_force_n: float = 2.0
    min_speed_m_s: float = 0.05
    max_tilt_deg: float = 35.0
    max_tilt_rate_deg_s: float = 120.0
    lag_compensation: bool = True
    cop_weight: float = 0.5
    placement: Literal["normal", "column"] = "normal"

    def __post_init__(self) -> None:
        check_choice("normal", self.normal, NORMAL_SOURCES)
        check_choice("placement", self.placement, PLACEMENTS)
        for name in ("follow", "compare", "lag_compensation"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if self.follow and self.normal != "estimated":
            raise ConfigError(
                f"follow must be false with normal = {self.normal!r} (the tool follows the "
                "estimated normal: normal = 'estimated'), got true"
            )
        if self.compare and not self.follow:
            raise ConfigError(
                "compare must be false with follow = false (it adds the runs without "
                "following), got true"
            )
        check_range("filter_hz", self.filter_hz, 0.1, 100.0)
        check_range("reference_hz", self.reference_hz, 0.1, 100.0)
        check_range("min_force_n", self.min_force_n, 0.0, 20.0, lo_open=True)
        check_range("min_speed_m_s", self.min_speed_m_s, 0.0, 1.0, lo_open=True)
        check_range("max_tilt_deg", self.max_tilt_deg, 0.0, 60.0, lo_open=True)
        check_range("max_tilt_rate_deg_s", self.max_tilt_rate_deg_s, 0.0, 2000.0, lo_open=True)
        check_range("cop_weight", self.cop_weight, 0.0, 1.0)

    @property
    def estimated(self) -> bool:
        """Whether the normal is estimated (the DMP has the tilt DOFs)."""
        return self.normal == "estimated"


def estimate_delay(params: OrientationParams, sensor_filter_hz: float | None) -> float:
    """The delay of the tilt reference behind the surface, s: the group delays at low frequency
    of the sensor's first-order filter 1/(2π f_s), the estimate's 1/(2π f_n) and the reference's
    critically damped state-variable filter 2/(2π f_r). ``sensor_filter_hz`` ``None``: no sensor
    filter."""
    tau = 1.0 / (2.0 * math.pi * params.filter_hz) + 2.0 / (2.0 * math.pi * params.reference_hz)
    if sensor_filter_hz is not None:
        tau += 1.0 / (2.0 * math.pi * sensor_filter_hz)
    return tau


def tilt_from_normal(n: ArrayLike) -> tuple[float, float]:
    """(r_x, r_y) of eq. (23) for a unit vector ``n`` with n_z > −1 (rad)."""
    nx, ny, nz = np.asarray(n, dtype=float).reshape(3).tolist()
    s = math.hypot(nx, ny)
    theta = math.atan2(s, nz)
    k = theta / s if s > 1e-12 else 1.0
    return -ny * k, nx * k


def _sinc(theta: float) -> tuple[float, float]:
    """sin θ / θ and its derivative with respect to θ (series near 0)."""
    if theta < 1e-4:
        return 1.0 - theta * theta / 6.0, -theta / 3.0
    s, c = math.sin(theta), math.cos(theta)
    return s / theta, (theta * c - s) / (theta * theta)


def normal_from_tilt(rx: float, ry: float, out: np.ndarray | None = None) -> np.ndarray:
    """n(r) of eq. (23a): the unit vector R(r) e_z (a new array unless ``out`` is given)."""
    theta = math.hypot(rx, ry)
    k, _ = _sinc(theta)
    n = np.empty(3) if out is None else out
    n[0], n[1], n[2] = ry * k, -rx * k, math.cos(theta)
    return n


def normal_rate(rx: float, ry: float, rxd: float, ryd: float) -> np.ndarray:
    """dn/dt of eq. (23a) for the tilt (r_x, r_y) moving at (ṙ_x, ṙ_y), 1/s."""
    theta = math.hypot(rx, ry)
    k, dk = _sinc(theta)
    thd = (rx * rxd + ry * ryd) / theta if theta > 1e-12 else 0.0
    kd = dk * thd
    return np.array([ryd * k + ry * kd, -rxd * k - rx * kd, -math.sin(theta) * thd])


def tilt_quat(rx: float, ry: float) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of the rotation vector (r_x, r_y, 0)."""
    theta = math.hypot(rx, ry)
    half = 0.5 * theta
    k = math.sin(half) / theta if theta > 1e-12 else 0.5
    return np.array([math.cos(half), rx * k, ry * k, 0.0])


def contact_velocity(
    point_vel: np.ndarray, omega: np.ndarray, lever: np.ndarray, normal: np.ndarray, radius: float
) -> np.ndarray:
    """Velocity of the pad's contact point, m/s: a rigid point of the tool moving at
    ``point_vel`` with the tool's angular velocity ``omega``, plus ω × (lever − r n), with
    ``lever`` the pad centre relative to that point and the contact point r n below the centre."""
    ret: np.ndarray = point_vel + cross(omega, lever - radius * normal)
    return ret


class NormalEstimator:
    """Eqs. (20)–(22) at the task rate (see the module docstring).

    Args:
        params: the ``orientation`` settings.
        dt: the task step, s.
    """

    def __init__(self, params: OrientationParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * params.filter_hz * dt)
        self._cos_max = math.cos(math.radians(params.max_tilt_deg))
        self.normal = np.array([0.0, 0.0, 1.0])
        """The estimate n̂ (unit, world)."""
        self.in_contact = False
        """Whether the pad pressed at the last update (F · n̂ ≥ ``min_force_n``)."""
        self._u = np.zeros(3)
        self._fn = np.zeros(3)

    def reset(self, normal: ArrayLike = (0.0, 0.0, 1.0)) -> None:
        """Start from ``normal`` (default world z), not in contact."""
        n = np.asarray(normal, dtype=float).reshape(3)
        self.normal[:] = n / np.linalg.norm(n)
        self.in_contact = False

    def update(
        self, force: np.ndarray, slide_vel: np.ndarray, cop_normal: np.ndarray | None = None
    ) -> np.ndarray:
        """One tick: the measured contact force (world, N) and the measured velocity of the
        pad's contact point (world, m/s), with the flat pad the normal its sensed centre of
        pressure gives (``cop_normal``, eq. (29), unit, world); returns n̂ (the live array)."""
        n, p = self.normal, self.params
        vn = float(slide_vel @ n)
        speed2 = float(slide_vel @ slide_vel)
        tangential2 = speed2 - vn * vn
        fn = self._fn
        pressing = float(force @ n)
        self.in_contact = pressing >= p.min_force_n
        if cop_normal is not None and self.in_contact and p.cop_weight > 0.0:  # (30)
            weight = min((pressing - p.min_force_n) / p.min_force_n, 1.0)
            n += (p.cop_weight * weight * self._alpha) * (cop_normal - n)
            self._limit(n)
        sliding = tangential2 >= p.min_speed_m_s**2 and vn * vn <= _SIN2_STEEPEST * speed2
        if not (self.in_contact and sliding):
            return n
        u = self._u
        np.multiply(slide_vel, 1.0 / math.sqrt(speed2), out=u)
        np.subtract(force, float(force @ u) * u, out=fn)  # (21)
        pressing = float(fn @ n)
        if pressing < p.min_force_n:
            return n
        m = fn / math.sqrt(float(fn @ fn))
        weight = min((pressing - p.min_force_n) / p.min_force_n, 1.0)  # (22a)
        beta = p.cop_weight if cop_normal is not None else 0.0
        n += ((1.0 - beta) * weight * self._alpha) * (m - n)  # (22)
        self._limit(n)
        return n

    def _limit(self, n: np.ndarray) -> None:
        """Normalise ``n`` and limit its tilt to ``max_tilt_deg``, in place."""
        n /= math.sqrt(float(n @ n))
        if n[2] < self._cos_max:  # limit the tilt
            s = math.hypot(n[0], n[1])
            k = math.sin(math.acos(self._cos_max)) / s
            n[0] *= k
            n[1] *= k
            n[2] = self._cos_max


__all__ = [
    "NORMAL_SOURCES",
    "NormalEstimator",
    "OrientationParams",
    "contact_velocity",
    "estimate_delay",
    "normal_from_tilt",
    "normal_rate",
    "tilt_from_normal",
    "tilt_quat",
]
