"""The camera of one run (wiping.perception.pipeline): frames on the run's clock, detections from
real renders, latency, hold and drop, the per-frame log and the observer."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.perception import CameraFrame, Perception, TrackerParams
from wiping.scene.builder import MARKER_BODIES, SceneParams, build_model
from wiping.scene.camera import CameraParams

from helpers import needs_gl

pytestmark = needs_gl

HELD = (np.array([0.72, 0.0, 0.37]), np.array([0.72, 0.0, 0.41]))
AWAY = np.array([0.0, 1.0, 1.5])  # out of the camera's view


def _scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = build_model(SceneParams(markers=True, camera=CameraParams()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    return model, data


def _place(model: mujoco.MjModel, data: mujoco.MjData, positions: tuple[np.ndarray, ...]) -> None:
    for name, pos in zip(MARKER_BODIES, positions, strict=True):
        data.mocap_pos[model.body_mocapid[model.body(name).id]] = pos
    mujoco.mj_forward(model, data)


def test_frames_latency_hold_and_drop_on_the_run_clock() -> None:
    model, data = _scene()
    frames: list[CameraFrame] = []
    p = Perception(
        model, CameraParams(), TrackerParams(hold_s=0.2), on_frame=lambda f: frames.append(f)
    )
    try:
        _place(model, data, HELD)
        outputs = []
        dt = 0.004
        for k in range(250):  # 1 s at the task rate; the hand leaves after 0.5 s
            t = k * dt
            if k == 125:
                _place(model, data, (AWAY, AWAY))
            outputs.append(p.step(t, data).copy())
        out = np.array(outputs)
        log = p.log()
        n = log["camera_t"].size
        assert n == 30 == p.frames == len(frames)
        np.testing.assert_allclose(np.diff(log["camera_t"]), 1 / 30, atol=dt)
        assert np.isnan(out[:8]).all()  # nothing before the first frame's 33 ms latency
        first = int(np.argmax(np.isfinite(out[:, 0, 0])))
        assert first == 9  # 0.036 s: the first tick at or after 0.033 s
        for i in range(2):
            np.testing.assert_allclose(
                out[first:125, i], np.broadcast_to(HELD[i], (125 - first, 3)), atol=4e-3
            )
        # last seen in the frame of 0.4667 s; held 0.2 s, i.e. through the frame of 0.6667 s,
        # dropped by the frame of 0.7 s, which is delivered 33 ms later
        t_drop = (21 / 30) + 0.033
        k_drop = math.ceil(t_drop / dt - 1e-6)
        assert np.isfinite(out[k_drop - 1]).all() and np.isnan(out[k_drop]).all()
        assert log["camera_visible"][:15].all() and not log["camera_visible"][16:].any()
        err = np.linalg.norm(log["camera_detected"][:15] - log["camera_truth"][:15], axis=2)
        assert err.max() < 4e-3
        assert (log["camera_pixels"][:15] > 30).all()
        assert frames[0].rgb.shape == (120, 160, 3) and frames[0].detections[0].found
        assert p.seconds > 0.0 and p.truth_seconds > 0.0
    finally:
        p.close()


def test_empty_log_has_the_shapes() -> None:
    model, _ = _scene()
    p = Perception(model, CameraParams(), TrackerParams())
    try:
        log = p.log()
        assert log["camera_detected"].shape == (0, 2, 3)
        assert log["camera_visible"].dtype == bool
    finally:
        p.close()


@pytest.mark.parametrize("below", [True, False])
def test_a_marker_under_the_table_is_neither_visible_nor_detected(below: bool) -> None:
    model, data = _scene()
    p = Perception(model, CameraParams(), TrackerParams())
    try:
        z = 0.30 if below else 0.37  # the table top is at 0.35 m
        _place(model, data, (np.array([0.70, 0.05, z]), AWAY))
        p.step(0.0, data)
        log = p.log()
        assert bool(log["camera_visible"][0, 0]) is not below
        assert bool(np.isfinite(log["camera_detected"][0, 0, 0])) is not below
    finally:
        p.close()
