"""The dirt layer on the table and how much of it a run wipes off (scenario section ``coverage``).

A measurement of the world, like the true contact force: nothing here feeds the controller. It is
computed from the run's recorded ground truth (the pad's centre and the true contact force, every
task tick), after the run (:func:`replay`) or live, one tick at a time (:class:`DirtMap`, the
Rerun image).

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

**Metrics.** A cell is *clean* when its dirt is below :data:`CLEAN_LEVEL` (0.1). The target region
is the pattern's swept band (cells within :data:`BAND_SHARE` · r of the nominal path) or, with
``region = "rectangle"``, the rectangle ``rectangle_m`` around the work point.
``coverage_per_period`` is the clean share of the target at the end of each adaptation period,
``coverage_final`` at the end, ``dirt_remaining`` the target's mean dirt at the end and
``time_to_95pct_s`` the run time at which the clean share first reached 95 % (``None`` if never).

Each tick touches only the window of cells under the pad ((2r / cell_m + 1)² cells; vectorised
numpy), and the clean count is kept incrementally, so the cost is independent of the grid's size.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from wiping._validation import check_choice, check_range, check_vector
from wiping.errors import ConfigError
from wiping.patterns import pattern_path
from wiping.scene.surface import SurfaceParams, closest_point, surface_height, surface_normal

if TYPE_CHECKING:
    from wiping.demonstration import Demonstration
    from wiping.scenario import Scenario

CLEAN_LEVEL = 0.1
"""A cell is clean when its dirt is below this share of the initial dirt."""
BAND_SHARE = 0.8
"""The swept band: cells whose centre lies within this share of the pad radius of the path."""
COVERAGE_GOAL = 0.95
"""The clean share ``time_to_95pct_s`` waits for."""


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
        return ((u >= u0) & (u <= u1))[None, :] & ((v >= v0) & (v <= v1))[:, None]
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
        """A fresh (all-dirty) layer of the grid, target and law that :func:`replay` stored."""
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

    def target_coverage(self) -> float:
        """The clean share of the target, counted afresh (equals :attr:`coverage`)."""
        clean = (self.dirt < CLEAN_LEVEL) & self.target
        return float(clean.sum()) / self.n_target if self.n_target else 0.0


def contact_data(
    surface: SurfaceParams, pad_center: np.ndarray, force_true: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The contact points (the pad's foot points on the table, (n, 3)) and the normal forces
    F · n there ((n,), N, positive pressing), from the recorded ground truth."""
    foot = closest_point(surface, pad_center)
    normal = surface_normal(surface, foot[:, 0], foot[:, 1]).reshape(-1, 3)
    return foot, np.sum(force_true * normal, axis=1)


@dataclass
class Replay:
    """What :func:`replay` returns: the series' arrays and the metrics."""

    arrays: dict[str, np.ndarray]
    metrics: dict[str, Any]


def replay(
    dirt: DirtMap,
    t: np.ndarray,
    period: np.ndarray,
    contact: np.ndarray,
    normal_force: np.ndarray,
    frame_ticks: np.ndarray | None = None,
) -> Replay:
    """Wipe ``dirt`` with a run's ticks: run time ``t``, ``period``, the contact points
    (n, 3) and normal forces (n,) of :func:`contact_data`; returns the maps and the metrics.

    Arrays: ``dirt_maps`` (K, ny, nx), the map at the end of adaptation periods 1..K;
    ``dirt_final`` (ny, nx); ``dirt_target`` (the region's mask); ``dirt_x``, ``dirt_y`` (cell
    centres, m); ``dirt_params`` (cell_m, min_force_n, wear_m_per_n, pad radius: what
    :meth:`DirtMap.from_arrays` needs); ``coverage`` (n,), the clean share after every tick.
    ``frame_ticks`` (tick indices) add ``dirt_frames`` (len, ny, nx), the map after each of
    those ticks as uint8 (255 = untouched).
    """
    t0 = time.perf_counter()
    n = t.size
    cov = np.zeros(n)
    maps: list[np.ndarray] = []
    frames: list[np.ndarray] = []
    want = np.zeros(n, dtype=bool)
    if frame_ticks is not None:
        want[np.asarray(frame_ticks, dtype=np.intp)] = True
    # the last tick of each adaptation period (periods never decrease; adaptation counts from 1)
    ends = np.zeros(n, dtype=bool)
    ends[:-1] = period[1:] > period[:-1]
    ends[-1:] = True
    ends &= period >= 1
    step = dirt.step
    for i, (c, f, end, frame) in enumerate(
        zip(contact, normal_force.tolist(), ends.tolist(), want.tolist(), strict=True)
    ):
        step(c, f)
        cov[i] = dirt.n_clean
        if end:
            maps.append(dirt.dirt.copy())
        if frame:
            frames.append(np.rint(255.0 * dirt.dirt).astype(np.uint8))
    cov /= max(dirt.n_target, 1)
    g, p = dirt.grid, dirt.params
    shape = (0, g.ny, g.nx)
    arrays = {
        "dirt_maps": np.stack(maps) if maps else np.zeros(shape),
        "dirt_final": dirt.dirt.copy(),
        "dirt_target": dirt.target.copy(),
        "dirt_x": g.x.copy(),
        "dirt_y": g.y.copy(),
        "dirt_params": np.array([p.cell_m, p.min_force_n, p.wear_m_per_n, dirt.radius]),
        "coverage": cov,
    }
    if frame_ticks is not None:
        arrays["dirt_frames"] = np.stack(frames) if frames else np.zeros(shape, dtype=np.uint8)
    metrics = coverage_metrics(arrays, t)
    metrics["coverage_seconds"] = time.perf_counter() - t0
    return Replay(arrays, metrics)


def replay_series(series: dict[str, np.ndarray], frame_ticks: np.ndarray) -> np.ndarray:
    """The dirt after each of ``frame_ticks`` (uint8 maps, :func:`replay`) of a run whose series
    holds the dirt layer (:func:`wipe`): a fresh layer of the same grid, target and law, wiped
    again from the recorded ``contact_point`` and ``normal_force``."""
    out = replay(
        DirtMap.from_arrays(series),
        series["t"],
        series["period"],
        series["contact_point"],
        series["normal_force"],
        frame_ticks,
    )
    return out.arrays["dirt_frames"]


def coverage_metrics(arrays: dict[str, np.ndarray], t: np.ndarray) -> dict[str, Any]:
    """``coverage_per_period``, ``coverage_final``, ``dirt_remaining``, ``time_to_95pct_s`` and
    ``coverage_cells`` (the target's cell count) from :func:`replay`'s arrays (a run's series
    after :func:`wipe`), ``t`` the run time of each tick."""
    target = arrays["dirt_target"].astype(bool)
    n_target = int(target.sum())
    per_period = [
        float(np.mean(m[target] < CLEAN_LEVEL)) if n_target else 0.0 for m in arrays["dirt_maps"]
    ]
    final = arrays["dirt_final"]
    cov = arrays["coverage"]
    reached = np.flatnonzero(cov >= COVERAGE_GOAL)
    return {
        "coverage_per_period": per_period,
        "coverage_final": float(np.mean(final[target] < CLEAN_LEVEL)) if n_target else 0.0,
        "dirt_remaining": float(np.mean(final[target])) if n_target else 1.0,
        "time_to_95pct_s": float(t[reached[0]]) if reached.size else None,
        "coverage_cells": n_target,
    }


def dirt_map(scenario: Scenario, demo: Demonstration) -> DirtMap:
    """The fresh dirt layer of a run of ``scenario`` (it must have a ``coverage`` section)."""
    assert scenario.coverage is not None
    s = scenario.surface
    work = np.array([s.work_x_m, s.work_y_m])
    return DirtMap(scenario.coverage, scenario.tool.pad_radius_m, pattern_path(demo), work)


def wipe(scenario: Scenario, demo: Demonstration, series: dict[str, np.ndarray]) -> float:
    """Replay a finished run's ``series`` over a fresh dirt layer and add :func:`replay`'s arrays
    to it (the metrics then find them, :func:`wiping.metrics.run_metrics`) with its inputs,
    ``contact_point`` (n, 3) and ``normal_force`` (n,), and the table's height at the cells,
    ``dirt_z`` (ny, nx); returns the replay's wall time, s."""
    with np.errstate(all="ignore"):  # a diverged run's last samples may be huge or NaN
        contact, fn = contact_data(scenario.surface, series["pad_center"], series["force_true"])
    out = replay(dirt_map(scenario, demo), series["t"], series["period"], contact, fn)
    series.update(out.arrays)
    series["contact_point"], series["normal_force"] = contact, fn
    x, y = np.meshgrid(series["dirt_x"], series["dirt_y"])
    series["dirt_z"] = surface_height(scenario.surface, x, y)
    return float(out.metrics["coverage_seconds"])
