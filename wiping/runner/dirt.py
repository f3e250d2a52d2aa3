"""The runner wipes the table's dirt layer (:mod:`wiping.scene.dirt`) with a run's ticks.

After a run, :func:`wipe` replays the recorded ground truth (the pad's foot point on the table
and the true normal force, every task tick) over a fresh layer and adds the maps to the run's
series: ``dirt_maps`` at the end of every adaptation period, ``dirt_final``, the target region
and the clean share after every tick (``coverage``). It is computed from the recorded truth, so
it never feeds the controller; :mod:`wiping.analysis.coverage` turns the maps into metrics.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wiping.person.patterns import pattern_path
from wiping.scene.dirt import DirtMap, FaceFootprint, contact_data, face_footprint
from wiping.scene.surface import surface_height

if TYPE_CHECKING:
    from wiping.config.scenario import Scenario
    from wiping.person.demonstration import Demonstration


@dataclass
class Replay:
    """What :func:`replay` returns: the series' arrays and the replay's wall time."""

    arrays: dict[str, np.ndarray]
    seconds: float
    """The replay's wall time, s."""


def replay(
    dirt: DirtMap,
    t: np.ndarray,
    period: np.ndarray,
    contact: np.ndarray,
    normal_force: np.ndarray,
    frame_ticks: np.ndarray | None = None,
    face: tuple[FaceFootprint, np.ndarray, np.ndarray] | None = None,
) -> Replay:
    """Wipe ``dirt`` with a run's ticks: run time ``t``, ``period``, the contact points
    (n, 3) and normal forces (n,) of :func:`contact_data`; returns the maps.

    Arrays: ``dirt_maps`` (K, ny, nx), the map at the end of adaptation periods 1..K;
    ``dirt_final`` (ny, nx); ``dirt_target`` (the region's mask); ``dirt_x``, ``dirt_y`` (cell
    centres, m); ``dirt_params`` (cell_m, min_force_n, wear_m_per_n, pad radius: what
    :meth:`DirtMap.from_arrays` needs); ``coverage`` (n,), the clean share after every tick.
    ``frame_ticks`` (tick indices) add ``dirt_frames`` (len, ny, nx), the map after each of
    those ticks as uint8 (255 = untouched). ``face``: the flat pad's footprint with its heading
    ``face_yaw`` (n,) and patch ``contact_patch`` (n,) per tick (:meth:`DirtMap.step_face`;
    ``None``: the sphere's disk, :meth:`DirtMap.step`).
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
    step = dirt.step if face is None else _face_step(dirt, face)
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
    return Replay(arrays, time.perf_counter() - t0)


def _face_step(
    dirt: DirtMap, face: tuple[FaceFootprint, np.ndarray, np.ndarray]
) -> Callable[[np.ndarray, float], None]:
    """:meth:`DirtMap.step_face` as a ``step(contact, force)`` that walks the ticks' headings
    and patches."""
    footprint, yaw, mask = face
    ticks = iter(zip(yaw.tolist(), np.asarray(mask).astype(np.int64).tolist(), strict=True))

    def step(contact: np.ndarray, force: float) -> None:
        heading, patch = next(ticks)
        dirt.step_face(footprint, contact, force, heading, patch)

    return step


def _face(series: dict[str, np.ndarray]) -> tuple[FaceFootprint, np.ndarray, np.ndarray] | None:
    """The flat pad's ``face`` argument of :func:`replay` from a series with ``dirt_face``."""
    if "dirt_face" not in series:
        return None
    footprint = FaceFootprint.from_params(series["dirt_face"])
    return footprint, series["face_yaw"], series["contact_patch"]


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
        _face(series),
    )
    return out.arrays["dirt_frames"]


def dirt_map(scenario: Scenario, demo: Demonstration) -> DirtMap:
    """The fresh dirt layer of a run of ``scenario`` (it must have a ``coverage`` section)."""
    assert scenario.coverage is not None
    s = scenario.surface
    work = np.array([s.work_x_m, s.work_y_m])
    return DirtMap(scenario.coverage, scenario.tool.pad_radius_m, pattern_path(demo), work)


def wipe(scenario: Scenario, demo: Demonstration, series: dict[str, np.ndarray]) -> float:
    """Replay a finished run's ``series`` over a fresh dirt layer and add :func:`replay`'s arrays
    to it (the coverage metrics read them, :mod:`wiping.analysis.coverage`) with its inputs,
    ``contact_point`` (n, 3) and ``normal_force`` (n,), and the table's height at the cells,
    ``dirt_z`` (ny, nx), with the flat pad ``dirt_face`` (:meth:`FaceFootprint.params`); returns the
    replay's wall time, s."""
    with np.errstate(all="ignore"):  # a diverged run's last samples may be huge or NaN
        contact, fn = contact_data(scenario.surface, series["pad_center"], series["force_true"])
    face = None
    if scenario.tool.pad == "flat":  # the face's patch, not the sphere's disk
        footprint = face_footprint(scenario.tool.face_shape)
        series["dirt_face"] = footprint.params()
        face = _face(series)
    out = replay(dirt_map(scenario, demo), series["t"], series["period"], contact, fn, None, face)
    series.update(out.arrays)
    series["contact_point"], series["normal_force"] = contact, fn
    x, y = np.meshgrid(series["dirt_x"], series["dirt_y"])
    series["dirt_z"] = surface_height(scenario.surface, x, y)
    return out.seconds
