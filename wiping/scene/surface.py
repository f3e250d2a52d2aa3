"""The table surface: parameters and its analytic height and normal.

World frame: z up, the wiping stroke along x, centred at the work point ``(x_w, y_w)``; ``h`` is the
table-top height there. Five kinds:

* ``flat``:        ``z(x, y) = h``, normal ``n = (0, 0, 1)``.
* ``tilted``:      the flat top rotated by ``θ = tilt_deg`` about the world y axis through the
  work point. ``R_y(θ)`` maps the top's point ``(x_w + u, y, h)`` to
  ``(x_w + u cos θ, y, h − u sin θ)``, so ``z(x, y) = h − tan θ · (x − x_w)`` (the table falls
  toward +x for θ > 0) and
  ``n = R_y(θ) e_z = (sin θ, 0, cos θ)``.
* ``sinusoidal``:  ``z(x, y) = h + A sin(2π s / λ)`` with ``s = (x − x_w) cos ψ + (y − y_w) sin ψ``,
  ``ψ = direction_deg`` (ψ = 0: along +x). With ``g = (2π A / λ) cos(2π s / λ)`` the gradient is
  ``∇z = g (cos ψ, sin ψ)`` and ``n = (−g cos ψ, −g sin ψ, 1) / sqrt(1 + g²)``.
  In MuJoCo it is a height field sampled finely enough that its triangles stay within 0.05 mm of
  this formula (see :func:`hfield_spacing`).
* ``cylinder``:    convex, radius ``R = radius_m``, axis along y through ``(x_w, ·, h − R)``; with
  ``u = x − x_w``: ``z = h − R + sqrt(R² − u²)``, ``n = (u, 0, z − h + R) / R`` (for |u| < R; a
  MuJoCo cylinder primitive).
* ``bowl``:        concave spherical cap, radius R, centre ``c = (x_w, y_w, h + R)``; with
  ``ρ² = (x − x_w)² + (y − y_w)²``: ``z = h + R − sqrt(R² − ρ²)``, ``n = (c − p) / R`` (the normal
  points at the centre). Beyond ``ρ_c = R sin 35°`` (:data:`BOWL_RIM_DEG`) the top is a flat rim
  at the cap's height there (the table is wider than a shallow cap). A height field, like the
  sinusoid.

:func:`closest_point` gives the foot point of a point on the surface (where the normal through it
meets the surface: the contact point of a spherical pad centred there); the metrics use it.

All functions are pure and vectorized over numpy arrays (broadcasting ``x`` against ``y``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from wiping.errors import ConfigError
from wiping.util.validation import check_choice, check_finite, check_positive, check_range

SURFACE_KINDS: tuple[str, ...] = ("flat", "tilted", "sinusoidal", "cylinder", "bowl")
HFIELD_KINDS: tuple[str, ...] = ("sinusoidal", "bowl")
"""The kinds built as a MuJoCo height field (the others are a box or a cylinder primitive)."""

#: The steepest table the cell supports: tilt and the largest slope of a curved or wavy top, deg.
MAX_SLOPE_DEG: float = 25.0
#: Slope at which the bowl's cap turns into its flat rim, deg.
BOWL_RIM_DEG: float = 35.0

#: Default table-top height at the work point (robot base at z = 0), m.
TABLE_HEIGHT_M: float = 0.35
#: Default work point (centre of the stroke), m.
WORK_X_M: float = 0.55
WORK_Y_M: float = 0.0

#: Largest height-field grid spacing, m; the interpolation error tolerance of the height field, m.
HFIELD_MAX_SPACING_M: float = 0.005
HFIELD_TOLERANCE_M: float = 5e-5


@dataclass(frozen=True)
class SurfaceParams:
    """Shape and place of the table top; also the ``surface`` section of a scenario.

    The work point is the centre of the wiping stroke: the table is centred on it and tilts about
    it.

    Attributes:
        kind: ``"flat"``, ``"tilted"``, ``"sinusoidal"``, ``"cylinder"`` or ``"bowl"``.
        height_m: table-top height at the work point, m, in [0.25, 0.45] (reachable with the tool
            pointing down over the stroke; the robots' ``home`` assumes the default 0.35).
        tilt_deg: tilt about the world y axis, deg, in [0, 25] (used by ``"tilted"``;
            :data:`MAX_SLOPE_DEG`).
        amplitude_m: sinusoid amplitude A, m, in [0, 0.015] (> 0 for ``"sinusoidal"``), and for
            ``"sinusoidal"`` at most ``λ tan 25° / (2π)``: the steepest slope 2πA/λ of the wave
            within :data:`MAX_SLOPE_DEG`.
        wavelength_m: sinusoid wavelength λ, m, in [0.01, 100].
        radius_m: radius R of ``"cylinder"`` and ``"bowl"``, m, in (0, 2] (the scenario also
            bounds it from below by the stroke and the pad,
            :class:`wiping.config.scenario.Scenario`).
        direction_deg: direction ψ of the sinusoid's coordinate s in the x-y plane, deg from +x.
        work_x_m, work_y_m: the work point, m, x in [0.35, 0.75], y in [-0.2, 0.2] (in front of
            the robot base, within reach of a ±0.12 m stroke).
    """

    kind: str = "flat"
    height_m: float = TABLE_HEIGHT_M
    tilt_deg: float = 0.0
    amplitude_m: float = 0.005
    wavelength_m: float = 0.16
    direction_deg: float = 0.0
    radius_m: float = 0.3
    work_x_m: float = WORK_X_M
    work_y_m: float = WORK_Y_M

    def __post_init__(self) -> None:
        check_choice("kind", self.kind, SURFACE_KINDS)
        check_range("height_m", self.height_m, 0.25, 0.45)
        check_range("tilt_deg", self.tilt_deg, 0.0, MAX_SLOPE_DEG)
        check_range("amplitude_m", self.amplitude_m, 0.0, 0.015)
        if self.kind == "sinusoidal":
            check_positive("amplitude_m", self.amplitude_m)
        check_range("wavelength_m", self.wavelength_m, 0.01, 100.0)
        if self.kind == "sinusoidal":
            a_max = self.wavelength_m * math.tan(math.radians(MAX_SLOPE_DEG)) / (2.0 * math.pi)
            if self.amplitude_m > a_max:
                raise ConfigError(
                    f"amplitude_m must be in (0, {a_max:.6g}] for wavelength_m = "
                    f"{self.wavelength_m:g} (the steepest slope 2π amplitude_m / wavelength_m "
                    f"within tan {MAX_SLOPE_DEG:g}°), got {self.amplitude_m:g}"
                )
        check_range("radius_m", self.radius_m, 0.0, 2.0, lo_open=True)
        check_finite("direction_deg", self.direction_deg)
        check_range("work_x_m", self.work_x_m, 0.35, 0.75)
        check_range("work_y_m", self.work_y_m, -0.2, 0.2)

    @property
    def work_point(self) -> np.ndarray:
        """``(x_w, y_w, h)``: the work point on the surface, m."""
        return np.array([self.work_x_m, self.work_y_m, self.height_m])


def _phase(params: SurfaceParams, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``2π s / λ`` with ``s = (x − x_w) cos ψ + (y − y_w) sin ψ``."""
    psi = math.radians(params.direction_deg)
    s = (x - params.work_x_m) * math.cos(psi) + (y - params.work_y_m) * math.sin(psi)
    return cast(np.ndarray, (2.0 * math.pi / params.wavelength_m) * s)


def _cap(params: SurfaceParams) -> tuple[float, float]:
    """The bowl's rim radius ``ρ_c = R sin 35°`` and its height above ``h``, ``R (1 − cos 35°)``."""
    a = math.radians(BOWL_RIM_DEG)
    return params.radius_m * math.sin(a), params.radius_m * (1.0 - math.cos(a))


def surface_height(params: SurfaceParams, x: ArrayLike, y: ArrayLike) -> np.ndarray:
    """Height ``z(x, y)`` of the table top, m (formulas in the module docstring).

    ``x`` and ``y`` broadcast against each other; the result has the broadcast shape (a 0-d
    array for scalars). The cylinder's height beyond its axis' reach (|u| ≥ R) is that of the
    axis, ``h − R``.
    """
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    h, kind = params.height_m, params.kind
    if kind == "flat":
        return np.full(xa.shape, h)
    if kind == "tilted":
        slope = math.tan(math.radians(params.tilt_deg))
        return cast(np.ndarray, h - slope * (xa - params.work_x_m))
    if kind == "cylinder":
        r = params.radius_m
        u = xa - params.work_x_m
        return cast(np.ndarray, h - r + np.sqrt(np.maximum(r * r - u * u, 0.0)))
    if kind == "bowl":
        r = params.radius_m
        rho_c, _ = _cap(params)
        rho2 = np.minimum((xa - params.work_x_m) ** 2 + (ya - params.work_y_m) ** 2, rho_c**2)
        return cast(np.ndarray, h + r - np.sqrt(r * r - rho2))
    return cast(np.ndarray, h + params.amplitude_m * np.sin(_phase(params, xa, ya)))


def surface_normal(params: SurfaceParams, x: ArrayLike, y: ArrayLike) -> np.ndarray:
    """Unit upward normal ``n(x, y)`` of the table top, shape ``broadcast(x, y).shape + (3,)``."""
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    out = np.zeros((*xa.shape, 3))
    kind = params.kind
    if kind == "flat":
        out[..., 2] = 1.0
    elif kind == "tilted":
        theta = math.radians(params.tilt_deg)
        out[..., 0] = math.sin(theta)
        out[..., 2] = math.cos(theta)
    elif kind == "cylinder":
        r = params.radius_m
        u = np.clip(xa - params.work_x_m, -r, r)
        out[..., 0] = u / r
        out[..., 2] = np.sqrt(np.maximum(r * r - u * u, 0.0)) / r
    elif kind == "bowl":
        r = params.radius_m
        dx, dy = xa - params.work_x_m, ya - params.work_y_m
        inside = dx * dx + dy * dy < _cap(params)[0] ** 2
        out[..., 0] = np.where(inside, -dx / r, 0.0)
        out[..., 1] = np.where(inside, -dy / r, 0.0)
        out[..., 2] = np.where(inside, np.sqrt(np.maximum(r * r - dx * dx - dy * dy, 0.0)) / r, 1.0)
    else:
        psi = math.radians(params.direction_deg)
        g = (2.0 * math.pi * params.amplitude_m / params.wavelength_m) * np.cos(
            _phase(params, xa, ya)
        )
        inv = 1.0 / np.sqrt(1.0 + g * g)
        out[..., 0] = -g * math.cos(psi) * inv
        out[..., 1] = -g * math.sin(psi) * inv
        out[..., 2] = inv
    return out


def closest_point(params: SurfaceParams, p: ArrayLike, iterations: int = 8) -> np.ndarray:
    """The foot point on the table of each point ``p`` (shape (..., 3)) above it, m.

    The point where the surface normal through ``p`` meets the surface: for a spherical pad
    centred at ``p`` it is the contact point, and the normal there is the one the pad presses
    along. Exact for the flat, tilted, cylinder and bowl tops (a projection onto a plane, a
    cylinder or a sphere; on the bowl's rim straight down); for the sinusoid ``iterations``
    Newton steps on ``(s − s_p) + (z(s) − z_p) z′(s) = 0`` along the wave's coordinate s, which
    converge while the point lies closer to the surface than its smallest radius of curvature
    1 / (A (2π/λ)²) (the pad-fit check of the scenario guarantees that for the pad's centre).
    """
    pa = np.array(p, dtype=float)
    h, kind = params.height_m, params.kind
    xw, yw = params.work_x_m, params.work_y_m
    if kind == "flat":
        pa[..., 2] = h
        return pa
    if kind == "tilted":
        n = surface_normal(params, xw, yw)
        dist = (pa - np.array([xw, yw, h])) @ n
        return cast(np.ndarray, pa - dist[..., None] * n)
    r = params.radius_m
    if kind in ("cylinder", "bowl"):
        c = np.array([xw, yw, h - r if kind == "cylinder" else h + r])
        d = pa - c
        if kind == "cylinder":
            d[..., 1] = 0.0
        norm = np.linalg.norm(d, axis=-1, keepdims=True)
        foot = c + r * d / np.maximum(norm, 1e-12)
        if kind == "cylinder":
            foot[..., 1] = pa[..., 1]
            return cast(np.ndarray, foot)
        rho_c, rim = _cap(params)
        outside = np.hypot(pa[..., 0] - xw, pa[..., 1] - yw) >= rho_c
        on_cap = np.hypot(foot[..., 0] - xw, foot[..., 1] - yw) < rho_c
        flat = outside | ~on_cap
        foot[flat, 0], foot[flat, 1] = pa[flat, 0], pa[flat, 1]
        foot[flat, 2] = h + rim
        return cast(np.ndarray, foot)
    psi = math.radians(params.direction_deg)
    e = np.array([math.cos(psi), math.sin(psi)])
    k = 2.0 * math.pi / params.wavelength_m
    amp = params.amplitude_m
    s_p = (pa[..., 0] - xw) * e[0] + (pa[..., 1] - yw) * e[1]
    dz = pa[..., 2] - h
    s = s_p.copy()
    for _ in range(iterations):
        z, z1, z2 = amp * np.sin(k * s), amp * k * np.cos(k * s), -amp * k * k * np.sin(k * s)
        g = (s - s_p) + (z - dz) * z1
        s = s - g / (1.0 + z1 * z1 + (z - dz) * z2)
    foot = pa.copy()
    foot[..., 0] += (s - s_p) * e[0]
    foot[..., 1] += (s - s_p) * e[1]
    foot[..., 2] = h + amp * np.sin(k * s)
    return foot


def max_curvature(params: SurfaceParams) -> float:
    """The largest curvature of the top, 1/m: A (2π/λ)² for the sinusoid, 1/R for the cylinder
    and the bowl, 0 for the flat and tilted tops."""
    if params.kind == "sinusoidal":
        return params.amplitude_m * (2.0 * math.pi / params.wavelength_m) ** 2
    if params.kind in ("cylinder", "bowl"):
        return 1.0 / params.radius_m
    return 0.0


def hfield_spacing(params: SurfaceParams) -> float:
    """Grid spacing of a height-field top (sinusoid, bowl), m.

    Linear interpolation over a triangle with longest edge ``√2 δ`` (a grid cell's diagonal)
    misses a function with curvature bound ``κ`` (:func:`max_curvature`) by at most
    ``κ (√2 δ)² / 8``. Solving for a tolerance of :data:`HFIELD_TOLERANCE_M` gives
    ``δ = sqrt(4 tol / κ)``, capped at :data:`HFIELD_MAX_SPACING_M` and floored at 1 mm. For
    A = 5 mm, λ = 0.16 m the cap holds and the bound is κ (√2 · 5 mm)² / 8 = 0.048 mm (0.024 mm
    along x alone); for the bowl of R = 0.5 m (κ = 2 /m) the cap holds too.
    """
    kappa = max_curvature(params)
    if kappa <= 0.0:
        return HFIELD_MAX_SPACING_M
    return min(HFIELD_MAX_SPACING_M, max(1e-3, math.sqrt(4.0 * HFIELD_TOLERANCE_M / kappa)))
