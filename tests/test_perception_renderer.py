"""Offscreen RGB-D rendering of the cell's camera (wiping.perception.renderer), with MuJoCo's real
renderer (EGL here; skipped with the reason where no offscreen OpenGL exists)."""

from __future__ import annotations

import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from wiping.errors import WipingError
from wiping.perception.renderer import (
    CameraRenderer,
    gl_hint,
    loaded_backend,
    render_copy,
)
from wiping.perception.tracker import Intrinsics
from wiping.scene.builder import MARKER_BODIES, SceneParams, build_model
from wiping.scene.camera import CAMERA_NAME, CameraParams

from helpers import needs_gl


@pytest.fixture(scope="module")
def scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = build_model(SceneParams(markers=True, camera=CameraParams()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.mocap_pos[model.body_mocapid[model.body(MARKER_BODIES[0]).id]] = (0.70, 0.0, 0.40)
    mujoco.mj_forward(model, data)
    return model, data


def test_render_copy_changes_how_not_where() -> None:
    model = build_model(SceneParams(markers=True, camera=CameraParams()))
    copy_ = render_copy(model, 160, 120)
    np.testing.assert_array_equal(copy_.geom_pos, model.geom_pos)
    np.testing.assert_array_equal(copy_.geom_type, model.geom_type)
    floor = model.geom("floor").id
    assert model.geom_size[floor][0] == 0.0 and copy_.geom_size[floor][0] == 4.0
    assert copy_.vis.quality.offsamples == 0 and model.vis.quality.offsamples > 0
    assert (copy_.mat_texid[model.geom_matid[floor]] == -1).all()
    assert (model.mat_texid[model.geom_matid[floor]] >= 0).any()  # the caller's model is intact


@needs_gl
def test_a_marker_is_where_the_intrinsics_put_it_at_the_depth_of_its_front(
    scene: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    model, data = scene
    r = CameraRenderer(model)
    try:
        rgb, depth = r.render(data)
        assert rgb.shape == (120, 160, 3) and depth.shape == (120, 160)
        cid = model.camera(CAMERA_NAME).id
        K = Intrinsics.from_fovy(160, 120, float(model.cam_fovy[cid]))
        t, R = data.cam_xpos[cid], data.cam_xmat[cid].reshape(3, 3)
        centre = data.xpos[model.body(MARKER_BODIES[0]).id]
        u, v = K.project(centre, t, R)
        px = rgb[int(v), int(u)]
        assert px[0] > 150 and px[1] < 60 and px[2] < 60, px  # red, at the projected centre
        z_centre = -((centre - t) @ R)[2]
        # the surface facing the camera is about one radius in front of the centre
        assert z_centre - 0.021 < depth[int(v), int(u)] < z_centre - 0.015
        assert np.isfinite(depth).all() and depth.min() > 0.0
    finally:
        r.close()
        r.close()  # idempotent


def test_a_model_without_the_camera_is_a_one_line_error() -> None:
    with pytest.raises(WipingError, match=f"the scene has no camera '{CAMERA_NAME}'"):
        CameraRenderer(build_model(SceneParams()))


@pytest.mark.parametrize("backend", ["disable", "glx"])
def test_without_offscreen_gl_the_check_says_what_to_install(backend: str) -> None:
    """A broken backend (none at all, or GLX without a display) is one line naming the fix."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = backend
    code = (
        "from wiping.errors import WipingError\n"
        "from wiping.perception.renderer import check_offscreen_gl\n"
        "try:\n    check_offscreen_gl()\nexcept WipingError as e:\n    print(e)\n"
        "else:\n    print('rendered')\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 1, out
    assert lines[0].startswith(
        f"coaching.perception = 'camera' needs offscreen OpenGL (MUJOCO_GL={backend!r}): "
        "install Mesa's EGL (apt-get install libegl1 libgl1-mesa-dri)"
    ), lines[0]
    assert "coaching.perception = 'oracle'" in lines[0]


def test_gl_hint_names_the_backend_and_a_late_setting(monkeypatch: pytest.MonkeyPatch) -> None:
    """MUJOCO_GL counts only before mujoco is imported: the hint says so when it was changed
    afterwards (here the tests run with EGL)."""
    loaded = loaded_backend()
    monkeypatch.setenv("MUJOCO_GL", loaded)
    assert f"(MUJOCO_GL={loaded!r}): install" in gl_hint()
    other = "osmesa" if loaded != "osmesa" else "egl"
    monkeypatch.setenv("MUJOCO_GL", other)
    assert f"(MUJOCO_GL={other!r}, but MuJoCo was imported with the {loaded!r} backend" in gl_hint()
