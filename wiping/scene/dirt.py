"""The dirt layer on the table and its wear law (scenario section ``coverage``).

A part of the world, like the table under it: nothing here feeds the controller. The runner
wipes it with a run's recorded ground truth (:mod:`wiping.runner.dirt`: the pad's centre and the
true contact force, every task tick), the Gym environment live, one tick at a time, and the
coverage metrics read the maps it leaves (:mod:`wiping.analysis.coverage`).

**Grid.** Square cells of side ``cell_m`` in the table's chart (u, v) = (x − x_w, y − y_w), each
holding dirt d ∈ [0, 1] (1: as dirty as at the start). On a curved top the cell is the patch of
the table above it.

**Wear law (Preston-like).** Preston's law of abrasive wear says that the depth removed grows
with pressure times sliding distance, dh = k_P p ds. Here the removed *share* of a cell's dirt
grows so, which integrates to an exponential over any number of passes::

    d ← d · exp(−k p Δs),    p = F_n / (π r²)          (cells whose centre lies within r)

for every task tick in which the normal force F_n (the true contact force along the table's
normal at the contact point) is at least ``min_force_n``; Δs is the contact point's sliding
distance over the tick, r the pad radius (the wiping face is taken as a disk of the pad's radius
around the contact point, pressed uniformly) and k = ``wear_m_per_n`` the one parameter of the
law. The default k = 0.015 m/N removes 90 % of a cell's dirt in one pass through the pad's centre
at 6 N (p = 3056 Pa, k p 2r = 2.3: it leaves 0.101, a hair above the clean level), and about
75 % along a chord at 0.8 r (k p 1.2 r = 1.4): cells need more than one pass, and where contact
is lost or the force drops below ``min_force_n`` the dirt stays.

A cell is *clean* when its dirt is below :data:`CLEAN_LEVEL` (0.1). The target region is the
pattern's swept band (cells within :data:`BAND_SHARE` · r of the nominal path) or, with
``region = "rectangle"``, the rectangle ``rectangle_m`` around the work point.

**The flat pad** (``tool.pad = "flat"``, :class:`FaceFootprint`): the wiped region is the
face's contact patch, not a disk: the parts of the 12 × 5 cm face nearest to the elements in the
recorded patch (``contact_patch``), turned by the face's recorded heading (``face_yaw``), pressed
uniformly at p = F_n / (their area) (:meth:`DirtMap.step_face`).

Each tick touches only the window of cells under the pad ((2r / cell_m + 1)² cells; vectorised
numpy), and the clean count is kept incrementally, so the cost is independent of the grid's size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Literal

import numpy as np

from wiping.errors import ConfigError
from wiping.scene.face import element_xy, grid_xy
from wiping.scene.surface import SurfaceParams, closest_point, surface_normal
from wiping.util.validation import check_choice, check_range, check_vector

CLEAN_LEVEL = 0.1
"""A cell is clean when its dirt is below this share of the initial dirt."""
BAND_SHARE = 0.8
"""The swept band: cells whose centre lies within this share of the pad radius of the path."""


@dataclass(frozen=True)
class CoverageParams:
    """The dirt layer and its wear law (module docstring); the ``coverage`` section.

    Attributes:
        cell_m: side of a cell, m, in [0.001, 0.04] and at most ``tool.pad_radius_m``.
        min_force_n: below this normal force nothing is removed, N, in [0, 50].
        wear_m_per_n: the wear coefficient k of d ← d exp(−k p Δs), m/N, in (0, 1].
        region: the target region, ``"band"`` (the pattern's swept band) or ``"rectangle"``.
        rectangle_m: (u_min, u_max, v_min, v_max) of the rectangle around the work point, m,
            u in [−0.25, 0.25] and v in [−0.35, 0.35] (on every table: a board is ± 0.25 m
            along its slope, a height field ± 0.3 m), min < max.
    """

    cell_m: float = 0.005
    min_force_n: float = 1.0
    wear_m_per_n: float = 0.015
    region: Literal["band", "rectangle"] = "band"
    rectangle_m: tuple[float, float, float, float] = (-0.12, 0.12, -0.08, 0.08)

    def __post_init__(self) -> None:
        check_range("cell_m", self.cell_m, 0.001, 0.04)
        check_range("min_force_n", self.min_force_n, 0.0, 50.0)
        check_range("wear_m_per_n", self.wear_m_per_n, 0.0, 1.0, lo_open=True)
        check_choice("region", self.region, ("band", "rectangle"))
        u0, u1, v0, v1 = check_vector("rectangle_m", self.rectangle_m, 4)
        for u in (u0, u1):
            check_range("rectangle_m", u, -0.25, 0.25)
        for v in (v0, v1):
            check_range("rectangle_m", v, -0.35, 0.35)
        if not (u0 < u1 and v0 < v1):
            raise ConfigError(
                f"rectangle_m must be (u_min, u_max, v_min, v_max) with min < max, got "
                f"{tuple(float(x) for x in self.rectangle_m)}"
            )


class Grid:
    """Cell centres of the dirt map over ``extent`` = (x_min, x_max, y_min, y_max), world, m."""

    def __init__(self, extent: tuple[float, float, float, float], cell_m: float) -> None:
        x0, x1, y0, y1 = extent
        self.cell = cell_m
        self.nx = max(1, math.ceil((x1 - x0) / cell_m))
        self.ny = max(1, math.ceil((y1 - y0) / cell_m))
        self.x0, self.y0 = x0, y0
        self.x = x0 + (np.arange(self.nx) + 0.5) * cell_m
        self.y = y0 + (np.arange(self.ny) + 0.5) * cell_m

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the cells' edges, m."""
        c = self.cell
        return (self.x0, self.x0 + self.nx * c, self.y0, self.y0 + self.ny * c)

    def near(self, points: np.ndarray, radius: float) -> np.ndarray:
        """Mask (ny, nx) of the cells whose centre lies within ``radius`` of any of ``points``
        (n, 2)."""
        mask = np.zeros((self.ny, self.nx), dtype=bool)
        r2 = radius * radius
        for p in points:
            i0, i1, j0, j1 = self.window(p, radius)
            d2 = (self.x[i0:i1] - p[0])[None, :] ** 2 + (self.y[j0:j1] - p[1])[:, None] ** 2
            mask[j0:j1, i0:i1] |= d2 <= r2
        return mask

    def window(self, p: Sequence[float] | np.ndarray, radius: float) -> tuple[int, int, int, int]:
        """Index ranges [i0, i1) × [j0, j1) of the cells that a disk at ``p`` may cover."""
        c = self.cell
        i0 = max(0, math.floor((p[0] - radius - self.x0) / c))
        i1 = min(self.nx, math.ceil((p[0] + radius - self.x0) / c) + 1)
        j0 = max(0, math.floor((p[1] - radius - self.y0) / c))
        j1 = min(self.ny, math.ceil((p[1] + radius - self.y0) / c) + 1)
        return i0, max(i0, i1), j0, max(j0, j1)


def target_mask(
    params: CoverageParams, grid: Grid, path: np.ndarray, pad_radius: float, work: np.ndarray
) -> np.ndarray:
    """The target region's cells (ny, nx): the band within :data:`BAND_SHARE` · r of ``path``
    (n, 2, world x, y), or the rectangle around the work point (``work``: x_w, y_w)."""
    if params.region == "rectangle":
        u0, u1, v0, v1 = params.rectangle_m
        u = grid.x - work[0]
        v = grid.y - work[1]
        ret: np.ndarray = ((u >= u0) & (u <= u1))[None, :] & ((v >= v0) & (v <= v1))[:, None]
        return ret
    return grid.near(path, BAND_SHARE * pad_radius)


def map_extent(
    params: CoverageParams, path: np.ndarray, pad_radius: float, work: np.ndarray
) -> tuple[float, float, float, float]:
    """The grid's extent: the path (and the rectangle) widened by the pad and two cells, m."""
    pts = path
    if params.region == "rectangle":
        u0, u1, v0, v1 = params.rectangle_m
        corners = np.array([[u0, v0], [u1, v1]]) + work[:2]
        pts = np.vstack([path, corners])
    m = pad_radius + 2.0 * params.cell_m
    lo, hi = pts.min(axis=0) - m, pts.max(axis=0) + m
    return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))


class DirtMap:
    """The dirt layer of one run, wiped tick by tick (module docstring).

    Args:
        params: the ``coverage`` section.
        pad_radius: the pad radius r, m (the wiped disk).
        path: the nominal path, (n, 2) world x, y, m (the band and the grid's extent).
        work: the work point (x_w, y_w), m.
    """

    def __init__(
        self, params: CoverageParams, pad_radius: float, path: np.ndarray, work: np.ndarray
    ) -> None:
        self.params, self.radius = params, pad_radius
        self.grid = Grid(map_extent(params, path, pad_radius, work), params.cell_m)
        self.dirt = np.ones((self.grid.ny, self.grid.nx))
        self.target = target_mask(params, self.grid, path, pad_radius, work)
        self.n_target = int(self.target.sum())
        self.n_clean = 0
        self._k = params.wear_m_per_n / (math.pi * pad_radius * pad_radius)
        self._prev: tuple[float, float, float] | None = None

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> DirtMap:
        """A fresh (all-dirty) layer of the grid, target and law that
        :func:`wiping.runner.dirt.replay` stored."""
        cell, min_force, wear, radius = (float(v) for v in arrays["dirt_params"])
        params = CoverageParams(cell_m=cell, min_force_n=min_force, wear_m_per_n=wear)
        x, y = arrays["dirt_x"], arrays["dirt_y"]
        self = cls.__new__(cls)
        self.params, self.radius = params, radius
        self.grid = Grid(
            (x[0] - cell / 2, x[-1] + cell / 2, y[0] - cell / 2, y[-1] + cell / 2), cell
        )
        self.grid.nx, self.grid.ny, self.grid.x, self.grid.y = x.size, y.size, x.copy(), y.copy()
        self.dirt = np.ones((y.size, x.size))
        self.target = np.array(arrays["dirt_target"], dtype=bool)
        self.n_target = int(self.target.sum())
        self.n_clean = 0
        self._k = wear / (math.pi * radius * radius)
        self._prev = None
        return self

    @property
    def coverage(self) -> float:
        """The clean share of the target region now."""
        return self.n_clean / self.n_target if self.n_target else 0.0

    def step(self, contact: np.ndarray, normal_force: float) -> None:
        """One tick: the contact point (world, m, a float array (3,)) moved here from the last one
        pressing with ``normal_force`` (N); the cells under the disk at the segment's midpoint
        lose 1 − exp(−k p Δs) of their dirt."""
        c0, c1, c2 = contact.tolist()  # Python floats: no numpy warnings, fewer calls
        prev, self._prev = self._prev, (c0, c1, c2)
        if prev is None or not normal_force >= max(self.params.min_force_n, 0.0):
            return  # also a NaN force (a diverged run's last ticks)
        p0, p1, p2 = prev
        ds = math.hypot(c0 - p0, c1 - p1, c2 - p2)
        if not 0.0 < ds < 1.0:  # not moving, or a jump no tick makes (a diverged run)
            return
        mx, my = 0.5 * (c0 + p0), 0.5 * (c1 + p1)
        g, r = self.grid, self.radius
        i0, i1, j0, j1 = g.window((mx, my), r)
        dx, dy = g.x[i0:i1] - mx, g.y[j0:j1] - my
        under = np.add.outer(dy * dy, dx * dx) <= r * r
        block = self.dirt[j0:j1, i0:i1]
        sub = block[under]
        new = sub * math.exp(-self._k * normal_force * ds)
        block[under] = new
        # cells of the target that this tick made clean (dirt never grows back)
        crossed = (new < CLEAN_LEVEL) & (sub >= CLEAN_LEVEL)
        if crossed.any():
            self.n_clean += int(np.count_nonzero(crossed & self.target[j0:j1, i0:i1][under]))

    def step_face(
        self, face: FaceFootprint, contact: np.ndarray, force: float, yaw: float, mask: int
    ) -> None:
        """:meth:`step` for the flat pad: the parts of the face (``face``) whose elements are in
        the patch ``mask``, the face's x axis at ``yaw`` (rad, world, from the world's x) and its
        centre's foot point at the segment's midpoint, lose 1 − exp(−k p Δs) with
        p = F_n / (the patch's area)."""
        c0, c1, c2 = contact.tolist()
        prev, self._prev = self._prev, (c0, c1, c2)
        if prev is None or not force >= max(self.params.min_force_n, 0.0) or mask <= 0:
            return
        p0, p1, p2 = prev
        ds = math.hypot(c0 - p0, c1 - p1, c2 - p2)
        if not 0.0 < ds < 1.0:
            return
        bits = (int(mask) >> np.arange(face.n)) & 1 == 1
        area = float(face.areas[bits].sum())
        if area <= 0.0:
            return
        mx, my = 0.5 * (c0 + p0), 0.5 * (c1 + p1)
        g = self.grid
        i0, i1, j0, j1 = g.window((mx, my), face.reach)
        dx, dy = g.x[i0:i1] - mx, g.y[j0:j1] - my
        c, s = math.cos(yaw), math.sin(yaw)
        u = c * dx[None, :] + s * dy[:, None]  # along the face's x
        v = s * dx[None, :] - c * dy[:, None]  # along the face's y (the tool's -y)
        elem = face.elements(u, v)
        under = (elem >= 0) & bits[np.maximum(elem, 0)]
        block = self.dirt[j0:j1, i0:i1]
        sub = block[under]
        new = sub * math.exp(-self.params.wear_m_per_n * force * ds / area)
        block[under] = new
        crossed = (new < CLEAN_LEVEL) & (sub >= CLEAN_LEVEL)
        if crossed.any():
            self.n_clean += int(np.count_nonzero(crossed & self.target[j0:j1, i0:i1][under]))

    def target_coverage(self) -> float:
        """The clean share of the target, counted afresh (equals :attr:`coverage`)."""
        clean = (self.dirt < CLEAN_LEVEL) & self.target
        return float(clean.sum()) / self.n_target if self.n_target else 0.0


class FaceFootprint:
    """The flat pad's face on the dirt map (``tool.pad = "flat"``, :mod:`wiping.scene.face`),
    split into the parts nearest to each element; a tick wipes the parts of the elements in the
    recorded patch (``contact_patch``, bit i: element i) at the uniform pressure
    F_n / (their area).

    The rectangle (``shape="rectangle"``): the ``2 hx × 2 hy`` rectangle around the face
    centre's foot point, its elements on a regular grid whose outer centres lie on its edges (edge
    and corner parts are half and quarter the inner ones, exactly). The disc (``shape="disc"``):
    the disc of radius ``hx`` = ``hy`` (the outermost elements' radius), each point to its nearest
    element, the parts' areas counted on a 401 × 401 raster of the disc's square.

    Args:
        element_xy: the elements' centres in the face plane (n, 2), face frame, m.
        shape: ``"rectangle"`` or ``"disc"`` (:data:`wiping.scene.face.FACE_SHAPES`).
    """

    RASTER = 401

    def __init__(self, element_xy: np.ndarray, shape: str = "rectangle") -> None:
        self.xy = np.asarray(element_xy, dtype=float)
        self.shape = shape
        self.n = len(self.xy)
        if shape == "disc":
            self._disc()
            return
        xs, ys = np.unique(self.xy[:, 0]), np.unique(self.xy[:, 1])
        self.hx, self.hy = float(xs[-1]), float(ys[-1])
        self.nx, self.ny = xs.size, ys.size
        self.dx = 2.0 * self.hx / max(self.nx - 1, 1)
        self.dy = 2.0 * self.hy / max(self.ny - 1, 1)
        self.reach = math.hypot(self.hx, self.hy)
        ix = np.rint((self.xy[:, 0] + self.hx) / self.dx).astype(np.intp)
        iy = np.rint((self.xy[:, 1] + self.hy) / self.dy).astype(np.intp)
        self.lookup = np.zeros(self.ny * self.nx, dtype=np.intp)
        self.lookup[iy * self.nx + ix] = np.arange(self.n)
        wx = np.where((ix == 0) | (ix == self.nx - 1), 0.5, 1.0) * self.dx
        wy = np.where((iy == 0) | (iy == self.ny - 1), 0.5, 1.0) * self.dy
        self.areas = wx * wy
        """Each element's part of the face, m²."""

    def _disc(self) -> None:
        """The disc's radius and the parts' areas (class docstring)."""
        r = float(np.max(np.hypot(self.xy[:, 0], self.xy[:, 1])))
        self.hx = self.hy = self.reach = r
        self.nx, self.ny = -1, self.n  # params(): a disc
        side = np.linspace(-r, r, self.RASTER)
        u, v = np.meshgrid(side, side)
        elem = self.elements(u, v)
        counts = np.bincount(elem[elem >= 0], minlength=self.n).astype(float)
        self.areas = counts * (math.pi * r * r / counts.sum())  # the raster's shares of πr²

    def params(self) -> np.ndarray:
        """``(hx, hy, nx, ny)`` (the rectangle) or ``(r, r, −1, n)`` (the disc): what
        :meth:`from_params` needs (the runner stores it)."""
        return np.array([self.hx, self.hy, self.nx, self.ny], dtype=float)

    @classmethod
    def from_params(cls, params: np.ndarray) -> FaceFootprint:
        """The footprint of :meth:`params`, elements in :func:`wiping.scene.face.element_xy`'s
        order (the middle one first, then row by row, or ring by ring)."""
        hx, hy, nx, ny = (float(v) for v in params)
        if nx >= 0:
            return cls(grid_xy(hx, hy, int(nx), int(ny)))
        disc = face_footprint("disc")
        if int(ny) != disc.n or not math.isclose(hx, disc.hx):
            raise ConfigError(
                f"face_params describe a disc of {int(ny)} elements, radius {hx:g} m; this "
                f"version's disc has {disc.n}, radius {disc.hx:g} m (run it again)"
            )
        return disc

    def elements(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The element whose part holds each face-frame point (u, v), −1 off the face."""
        if self.shape == "disc":
            d2 = (u[..., None] - self.xy[:, 0]) ** 2 + (v[..., None] - self.xy[:, 1]) ** 2
            on = u * u + v * v <= self.hx * self.hx * (1.0 + 1e-12)
            return np.where(on, np.argmin(d2, axis=-1), -1)
        ix = np.rint((u + self.hx) / self.dx).astype(np.intp)
        iy = np.rint((v + self.hy) / self.dy).astype(np.intp)
        on = (np.abs(u) <= self.hx) & (np.abs(v) <= self.hy)
        k = np.clip(iy, 0, self.ny - 1) * self.nx + np.clip(ix, 0, self.nx - 1)
        return np.where(on, self.lookup[k], -1)


@cache
def face_footprint(shape: str) -> FaceFootprint:
    """The footprint of the face ``shape`` (:func:`wiping.scene.face.element_xy`), once per
    process (the disc's raster takes 0.1 s; treat it as read-only)."""
    return FaceFootprint(element_xy(shape), shape)


def contact_data(
    surface: SurfaceParams, pad_center: np.ndarray, force_true: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The contact points (the pad's foot points on the table, (n, 3)) and the normal forces
    F · n there ((n,), N, positive pressing), from the recorded ground truth."""
    foot = closest_point(surface, pad_center)
    normal = surface_normal(surface, foot[:, 0], foot[:, 1]).reshape(-1, 3)
    return foot, np.sum(force_true * normal, axis=1)
