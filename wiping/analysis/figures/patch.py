"""The figure of the flat pad's contact (``tool.pad = "flat"``; matplotlib, Agg backend).

:func:`fig_contact_patch` shows, for the runs of a scenario, per adaptation period the mean share
of the face in contact (``contact_area_fraction_per_period``) and the mean distance of the centre
of pressure from the face's centre (``cop_offset_mm_per_period``, and the sensor's CoP against it,
``cop_sensor_error_mm_per_period``), and, per run, the pressure over the face at four phases of
the last period (each element's normal force over an equal tile of the face,
:func:`element_pressure`: tiles for the rectangle, :func:`pressure_grid`, the elements' dots for
the disc; the series ``patch_forces``), with the centre of pressure from the contacts (×) and
from the sensor (+).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator

from wiping.analysis.figures.normal import _color
from wiping.scene.dirt import FaceFootprint
from wiping.scene.face import element_xy

if TYPE_CHECKING:
    from wiping.runner import RunResult

PHASES = (0.125, 0.375, 0.625, 0.875)
"""Where in the last period the pressure maps are taken (shares of its ticks)."""


def element_pressure(forces: np.ndarray, face: FaceFootprint) -> np.ndarray:
    """The pressure over the face (kPa) as equal tiles, one per element: its normal force over
    the face's area / the number of elements. (Equal tiles, not the elements' parts of the face:
    the elements are equal springs, so a face bearing uniformly shows one colour.)"""
    f = np.asarray(forces, dtype=float)
    out: np.ndarray = 1e-3 * f * f.size / float(face.areas.sum())
    return out


def pressure_grid(forces: np.ndarray, face: FaceFootprint) -> np.ndarray:
    """:func:`element_pressure` of the rectangular face on its grid: shape (ny, nx), row 0 at
    the face's −y (``imshow`` with ``origin="lower"``)."""
    grid: np.ndarray = element_pressure(forces, face)[face.lookup].reshape(face.ny, face.nx)
    return grid


def footprint_of(run: RunResult) -> FaceFootprint:
    """The face of a flat-pad run (its series ``face_params``; the rectangle without)."""
    params = run.series.get("face_params")
    return FaceFootprint(element_xy()) if params is None else FaceFootprint.from_params(params)


def _extent_mm(face: FaceFootprint) -> tuple[float, float, float, float]:
    """The face's outline, (x0, x1, y0, y1), mm."""
    return (-1e3 * face.hx, 1e3 * face.hx, -1e3 * face.hy, 1e3 * face.hy)


def _draw_pressure(ax: Axes, forces: np.ndarray, face: FaceFootprint, vmax: float) -> Any:
    """The pressure map of one tick: tiles for the rectangle, the elements' dots for the disc."""
    if face.shape != "disc":
        grid = pressure_grid(forces, face)
        ext = _extent_mm(face)
        return ax.imshow(grid, origin="lower", extent=ext, vmin=0.0, vmax=vmax, cmap="magma")
    ax.add_patch(Circle((0.0, 0.0), 1e3 * face.hx, fill=False, color="0.5", lw=0.8))
    xy = 1e3 * face.xy
    p = element_pressure(forces, face)
    return ax.scatter(xy[:, 0], xy[:, 1], c=p, s=60, vmin=0.0, vmax=vmax, cmap="magma")


def last_period_ticks(period: np.ndarray, shares: tuple[float, ...] = PHASES) -> np.ndarray:
    """The tick indices at ``shares`` of the last adaptation period's ticks."""
    idx = np.flatnonzero(period == period.max(initial=0))
    if idx.size == 0:
        return idx
    picked: np.ndarray = idx[
        np.minimum((np.asarray(shares) * idx.size).astype(np.intp), idx.size - 1)
    ]
    return picked


def _per_period(ax1: Axes, ax2: Axes, runs: Mapping[str, RunResult]) -> None:
    for name, run in runs.items():
        m, c = run.metrics, _color(name)
        area = m.get("contact_area_fraction_per_period", [])
        ax1.plot(np.arange(1, len(area) + 1), area, "o-", ms=3, color=c, label=name)
        cop = m.get("cop_offset_mm_per_period", [])
        ax2.plot(np.arange(1, len(cop) + 1), cop, "o-", ms=3, color=c, label=f"{name}: CoP")
        err = m.get("cop_sensor_error_mm_per_period", [])
        ax2.plot(np.arange(1, len(err) + 1), err, "--", color=c, label=f"{name}: sensor − contacts")
    ax1.set_ylim(0.0, 1.05)
    ax1.set_ylabel("share of the face in contact")
    ax1.set_title("contact area")
    ax2.set_ylabel("mm")
    ax2.set_title("centre of pressure: offset from the face's centre")
    for ax in (ax1, ax2):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("period")
        ax.legend(fontsize=7)


def _pressure_maps(fig: Figure, axes: list[Axes], name: str, run: RunResult, vmax: float) -> None:
    s, face = run.series, footprint_of(run)
    extent = _extent_mm(face)
    image = None
    for ax, i in zip(axes, last_period_ticks(s["period"]), strict=False):
        image = _draw_pressure(ax, s["patch_forces"][i], face, vmax)
        ax.plot(1e3 * s["cop_face_x"][i], 1e3 * s["cop_face_y"][i], "x", color="tab:cyan")
        ax.plot(1e3 * s["cop_sensed_x"][i], 1e3 * s["cop_sensed_y"][i], "+", color="tab:green")
        share = s["contact_area_fraction"][i]
        ax.set_title(f"{name}: t = {s['t'][i]:.2f} s, area {share:.2f}", fontsize=8)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_xlabel("face x (mm)", fontsize=8)
    axes[0].set_ylabel("face y (mm)", fontsize=8)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.8, label="pressure (kPa)")


def fig_contact_patch(runs: Mapping[str, RunResult]) -> Figure:
    """Contact area and CoP offset per period, and the pressure over the face at four phases of
    the last period, one row per run (module docstring)."""
    shown = {k: r for k, r in runs.items() if "patch_forces" in r.series}
    fig = plt.figure(figsize=(15, 3.6 + 2.2 * len(shown)), constrained_layout=True)
    grid = fig.add_gridspec(1 + len(shown), len(PHASES), height_ratios=[1.6] + [1.0] * len(shown))
    _per_period(fig.add_subplot(grid[0, :2]), fig.add_subplot(grid[0, 2:]), runs)
    vmax = 1e-3  # one colour scale: the highest pressure of the maps shown
    for run in shown.values():
        face = footprint_of(run)
        for i in last_period_ticks(run.series["period"]):
            vmax = max(vmax, float(element_pressure(run.series["patch_forces"][i], face).max()))
    for row, (name, run) in enumerate(shown.items(), start=1):
        axes = [fig.add_subplot(grid[row, j]) for j in range(len(PHASES))]
        _pressure_maps(fig, axes, name, run, vmax)
    return fig


__all__ = [
    "PHASES",
    "element_pressure",
    "fig_contact_patch",
    "footprint_of",
    "last_period_ticks",
    "pressure_grid",
]
