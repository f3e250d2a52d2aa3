"""Benchmark of the camera: what rendering and tracking cost in a gesture-coaching run.

``run()`` runs ``coaching_gesture`` (12 periods, the camera at 30 Hz, 160 × 120 RGB-D: 720
frames) with ``coaching.perception = "camera"`` and with ``"oracle"``, alternating, ``repeats``
times each, and reports the fastest of each (the least disturbed on a shared machine):

* ``camera_share_of_run``: the wall time spent rendering and detecting (the pipeline's own
  clock, :attr:`wiping.perception.Perception.seconds`) over the camera run's wall time (the
  acceptance figure, target ≤ 0.30);
* ``camera_overhead_of_run``: (wall with camera − wall with the oracle) / wall with camera, which
  also counts the ground truth kept for scoring and the frame bookkeeping;
* ``camera_frame_ms`` (rendering + detection per frame), ``camera_render_ms`` and
  ``camera_detect_ms`` (the two parts, measured on the cell's last state), ``camera_truth_ms``
  (the ground-truth rays per frame), ``camera_frames``, and the two walls
  ``run_wall_camera_s``, ``run_wall_oracle_s``.
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np

from wiping.app.experiment import run_method
from wiping.config.load import load_scenario
from wiping.perception.tracker import COLOUR_CHANNELS, detect, planes
from wiping.runner import assemble
from wiping.util.resources import data_file

SCENARIO = data_file("scenarios", "coaching_gesture.toml")


def _run(perception: str, periods: int | None) -> tuple[float, Any]:
    sets = [f"coaching.perception={perception}"]
    if periods is not None:
        sets.append(f"task.periods={periods}")
    sc = load_scenario(SCENARIO, sets)
    t0 = time.perf_counter()
    r = run_method(sc, "diff")
    return time.perf_counter() - t0, r


def _parts_ms(frames: int = 60) -> tuple[float, float, float]:
    """Render and detect times per frame (ms) on one state of the cell with the hand held."""
    sc = load_scenario(SCENARIO, ["task.periods=3"])
    parts = assemble(sc, "diff")
    p = parts.perception
    assert p is not None
    cell = parts.cell
    hold = parts.tutor.markers
    assert hold is not None
    mk = hold.positions(hold.first_period)
    cell.set_marker(0, mk[0])
    cell.set_marker(1, mk[1])
    data = cell.data
    mujoco.mj_forward(cell.model, data)  # the markers' and the camera's poses
    pos, R = np.array(data.cam_xpos[p.camera_id]), np.array(data.cam_xmat[p.camera_id])
    R = R.reshape(3, 3)
    rgb, depth = p.renderer.render(data)
    t0 = time.perf_counter()
    for _ in range(frames):
        rgb, depth = p.renderer.render(data)
    t1 = time.perf_counter()
    for _ in range(frames):
        img = planes(rgb)
        for ch, rho in zip(COLOUR_CHANNELS, p.radius, strict=False):
            detect(img, depth, ch, p.K, pos, R, rho, p.params)
    t2 = time.perf_counter()
    for _ in range(frames):
        p.visibility.visible(data, pos, R)
    t3 = time.perf_counter()
    p.close()
    return (t1 - t0) / frames * 1e3, (t2 - t1) / frames * 1e3, (t3 - t2) / frames * 1e3


def run(repeats: int = 2, periods: int | None = None) -> dict[str, float]:
    """The figures of the module docstring (about half a minute on 2 cores).

    Args:
        repeats: runs of each kind (the fastest counts).
        periods: adaptation periods of the runs (default: the scenario's 12).
    """
    cam: list[tuple[float, Any]] = []
    ora: list[float] = []
    for _ in range(repeats):
        cam.append(_run("camera", periods))
        ora.append(_run("oracle", periods)[0])
    wall_c, best = min(cam, key=lambda x: x[0])
    wall_o = min(ora)
    frames = int(best.series["camera_t"].size)
    render_ms, detect_ms, truth_ms = _parts_ms()
    return {
        "camera_share_of_run": best.camera_seconds / wall_c,
        "camera_overhead_of_run": (wall_c - wall_o) / wall_c,
        "camera_frame_ms": best.camera_seconds / frames * 1e3,
        "camera_render_ms": render_ms,
        "camera_detect_ms": detect_ms,
        "camera_truth_ms": truth_ms,
        "camera_frames": float(frames),
        "run_wall_camera_s": wall_c,
        "run_wall_oracle_s": wall_o,
    }
