"""The table surface: parameters and its analytic height and normal.

World frame: z up, the wiping stroke along x, centred at the work point ``(x_w, y_w)``; ``h`` is the
table-top height there. Three kinds:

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

All functions are pure and vectorized over numpy arrays (broadcasting ``x`` against ``y``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wiping._validation import check_choice, check_finite, check_positive, check_range

SURFACE_KINDS: tuple[str, ...] = ("flat", "tilted", "sinusoidal")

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
        kind: ``"flat"``, ``"tilted"`` or ``"sinusoidal"``.
        height_m: table-top height at the work point, m, in [0.25, 0.45] (reachable with the tool
            pointing down over the stroke; the robots' ``home`` assumes the default 0.35).
        tilt_deg: tilt about the world y axis, deg, in [0, 45) (used by ``"tilted"``).
        amplitude_m: sinusoid amplitude A, m, in [0, 0.02] (> 0 for ``"sinusoidal"``).
        wavelength_m: sinusoid wavelength λ, m, in [0.01, 100].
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
    work_x_m: float = WORK_X_M
    work_y_m: float = WORK_Y_M

    def __post_init__(self) -> None:
        check_choice("kind", self.kind, SURFACE_KINDS)
        check_range("height_m", self.height_m, 0.25, 0.45)
        check_range("tilt_deg", self.tilt_deg, 0.0, 45.0, hi_open=True)
        check_range("amplitude_m", self.amplitude_m, 0.0, 0.02)
        if self.kind == "sinusoidal":
            check_positive("amplitude_m", self.amplitude_m)
        check_range("wavelength_m", self.wavelength_m, 0.01, 100.0)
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
    return (2.0 * math.pi / params.wavelength_m) * s


def surface_height(params: SurfaceParams, x: ArrayLike, y: ArrayLike) -> np.ndarray:
    """Height ``z(x, y)`` of the table top, m (formulas in the module docstring).

    ``x`` and ``y`` broadcast against each other; the result has the broadcast shape (a 0-d
    array for scalars).
    """
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    if params.kind == "flat":
        return np.full(xa.shape, params.height_m)
    if params.kind == "tilted":
        slope = math.tan(math.radians(params.tilt_deg))
        return params.height_m - slope * (xa - params.work_x_m)
    return params.height_m + params.amplitude_m * np.sin(_phase(params, xa, ya))


def surface_normal(params: SurfaceParams, x: ArrayLike, y: ArrayLike) -> np.ndarray:
    """Unit upward normal ``n(x, y)`` of the table top, shape ``broadcast(x, y).shape + (3,)``."""
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    out = np.zeros((*xa.shape, 3))
    if params.kind == "flat":
        out[..., 2] = 1.0
    elif params.kind == "tilted":
        theta = math.radians(params.tilt_deg)
        out[..., 0] = math.sin(theta)
        out[..., 2] = math.cos(theta)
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


def hfield_spacing(params: SurfaceParams) -> float:
    """Grid spacing of the sinusoid's height field, m.

    Linear interpolation over a triangle with longest edge ``√2 δ`` (a grid cell's diagonal)
    misses a function with curvature bound ``κ = A (2π/λ)²`` by at most ``κ (√2 δ)² / 8``.
    Solving for a tolerance of :data:`HFIELD_TOLERANCE_M` gives ``δ = sqrt(4 tol / κ)``, capped at
    :data:`HFIELD_MAX_SPACING_M` and floored at 1 mm. For A = 5 mm, λ = 0.16 m the cap holds and the
    bound is κ (√2 · 5 mm)² / 8 = 0.048 mm (0.024 mm along x alone).
    """
    kappa = params.amplitude_m * (2.0 * math.pi / params.wavelength_m) ** 2
    if kappa <= 0.0:
        return HFIELD_MAX_SPACING_M
    return min(HFIELD_MAX_SPACING_M, max(1e-3, math.sqrt(4.0 * HFIELD_TOLERANCE_M / kappa)))
