"""Tests of wiping.viz.video: offscreen rendering to an H.264 MP4 (needs MUJOCO_GL=egl here)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from wiping.errors import ConfigError, WipingError
from wiping.viz.video import FREE_CAMERA, VideoRecorder, free_camera, resolve_camera

av = pytest.importorskip(
    "av", reason="the video encoder PyAV ('av', a declared dependency) is missing"
)

XML = """
<mujoco model="video_test">
  <option timestep="0.002"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.3 0.3 0.35 1"/>
    <body name="table" pos="0.55 0 0.1">
      <geom name="surface" type="box" size="0.3 0.3 0.1" rgba="0.8 0.8 0.7 1"/>
    </body>
    <body name="link1" pos="0 0 0.1">
      <joint name="joint1" type="hinge" axis="0 0 1" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.5 0 0.2" size="0.03" rgba="1 0.5 0 1"/>
      <site name="tool_tip" pos="0.55 0 0.1"/>
    </body>
    <body name="marker1" mocap="true" pos="0.5 0.2 0.3">
      <geom type="sphere" size="0.03" contype="0" conaffinity="0" rgba="0 1 0 1"/>
    </body>
  </worldbody>
  <actuator><motor joint="joint1"/></actuator>
  <keyframe><key name="home" qpos="0.3"/></keyframe>
</mujoco>
"""

WITH_CAMERA = XML.replace(
    '<light pos="0 0 3" dir="0 0 -1"/>',
    '<light pos="0 0 3" dir="0 0 -1"/>\n    <camera name="wrist" pos="0 0 1"/>\n'
    '    <camera name="overview" pos="2 -2 1.5" xyaxes="1 1 0 -0.3 0.3 1"/>',
)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def _renderer_or_skip(model: mujoco.MjModel, path: Path, **kw: object) -> VideoRecorder:
    try:
        return VideoRecorder(model, path, **kw)  # type: ignore[arg-type]
    except WipingError as exc:
        if "OpenGL" in str(exc):
            pytest.skip(f"no GL backend for offscreen rendering here: {exc}")
        raise


def _run(model: mujoco.MjModel, video: VideoRecorder, seconds: float) -> int:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.ctrl[0] = 0.5
    captured = 0
    while data.time < seconds - 1e-12:
        mujoco.mj_step(model, data)
        captured += video.capture(data.time, data)
    return captured


def test_renders_an_h264_mp4_with_one_frame_per_video_tick(
    model: mujoco.MjModel, tmp_path: Path
) -> None:
    path = tmp_path / "out" / "run.mp4"
    video = _renderer_or_skip(model, path, fps=20, width=160, height=120)
    captured = _run(model, video, 0.25)
    assert not path.exists()  # still being written under a temporary name
    assert video.close() == captured == video.frames
    # steps at 2 ms from t = 2 ms to 250 ms; frame grid k/20 s -> ticks 0, 50, ..., 250 ms
    assert captured == 6
    assert path.stat().st_size > 0
    assert not (tmp_path / "out" / "run.mp4.part").exists()
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert (stream.width, stream.height) == (160, 120)
        assert stream.average_rate == 20
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(frames) == captured
    # the scene is drawn (not a blank image) and the arm moves between first and last frame
    assert frames[0].std() > 5.0
    assert np.abs(frames[-1].astype(float) - frames[0].astype(float)).mean() > 0.1


def test_frame_larger_than_model_framebuffer_uses_a_copy(
    model: mujoco.MjModel, tmp_path: Path
) -> None:
    offwidth = model.vis.global_.offwidth
    width = offwidth + 64
    video = _renderer_or_skip(model, tmp_path / "big.mp4", fps=10, width=width, height=120)
    assert _run(model, video, 0.05) == 1
    assert video.close() == 1
    assert model.vis.global_.offwidth == offwidth
    with av.open(str(tmp_path / "big.mp4")) as container:
        assert container.streams.video[0].width == width


def test_no_frame_writes_no_file(model: mujoco.MjModel, tmp_path: Path) -> None:
    video = _renderer_or_skip(model, tmp_path / "empty.mp4", width=64, height=48)
    assert video.close() == 0
    assert list(tmp_path.iterdir()) == []
    assert video.close() == 0  # idempotent


def test_capture_after_close_is_an_error(model: mujoco.MjModel, tmp_path: Path) -> None:
    video = _renderer_or_skip(model, tmp_path / "c.mp4", width=64, height=48)
    with video:
        data = mujoco.MjData(model)
        assert video.capture(0.0, data)
    with pytest.raises(WipingError, match=r"is closed"):
        video.capture(1.0, data)
    assert (tmp_path / "c.mp4").stat().st_size > 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"path": "run.avi"}, "video path must end in .mp4, got 'run.avi'"),
        ({"path": "run"}, "video path must end in .mp4, got 'run'"),
        ({"fps": 0.0}, "fps must be > 0, got 0"),
        ({"width": 641}, "width must be even (H.264 yuv420p), got 641"),
        ({"height": 8}, "height must be in [16, 8192], got 8"),
        ({"camera": "nope"}, "camera must be a camera of the model (none), got 'nope'"),
        ({"crf": 60}, "crf must be in [0, 51], got 60"),
    ],
)
def test_bad_arguments_are_config_errors(
    model: mujoco.MjModel, tmp_path: Path, kwargs: dict, message: str
) -> None:
    args: dict = {"path": str(tmp_path / "v.mp4")} | kwargs
    with pytest.raises(ConfigError) as err:
        VideoRecorder(model, **args)
    assert str(err.value) == message
    assert list(tmp_path.iterdir()) == []


def test_default_camera_is_free_and_looks_at_the_tool_tip_at_home(model: mujoco.MjModel) -> None:
    cam = resolve_camera(model, None)
    assert isinstance(cam, mujoco.MjvCamera)
    assert cam.type == mujoco.mjtCamera.mjCAMERA_FREE
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(cam.lookat, data.site("tool_tip").xpos)
    assert (cam.distance, cam.azimuth, cam.elevation) == (
        FREE_CAMERA["distance"],
        FREE_CAMERA["azimuth"],
        FREE_CAMERA["elevation"],
    )


def test_free_camera_falls_back_to_the_work_point() -> None:
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
    np.testing.assert_allclose(free_camera(m).lookat, [0.55, 0.0, 0.2])


def test_named_cameras(tmp_path: Path) -> None:
    m = mujoco.MjModel.from_xml_string(WITH_CAMERA)
    assert resolve_camera(m, None) == 1  # the preferred name "overview", not the first camera
    assert resolve_camera(m, "wrist") == 0
    assert resolve_camera(m, 1) == 1
    with pytest.raises(ConfigError) as err:
        resolve_camera(m, "top")
    assert str(err.value) == "camera must be a camera of the model ('wrist', 'overview'), got 'top'"
    video = _renderer_or_skip(m, tmp_path / "named.mp4", width=64, height=48, camera="wrist")
    with video:
        assert video.capture(0.0, mujoco.MjData(m))


_NO_GL_SCRIPT = """
import mujoco
from wiping.errors import WipingError
from wiping.viz.video import VideoRecorder
try:
    VideoRecorder(mujoco.MjModel.from_xml_string("<mujoco/>"), {path!r}).close()
    print("RENDERED")
except WipingError as exc:
    print("WIPINGERROR", exc)
"""


def test_missing_gl_backend_is_a_wiping_error(tmp_path: Path) -> None:
    """GLFW with no display (a real failing backend, in a fresh process: MUJOCO_GL is read when
    mujoco is imported)."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    script = _NO_GL_SCRIPT.format(path=str(tmp_path / "x.mp4"))
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    if "RENDERED" in out.stdout:
        pytest.skip("GLFW rendered without a display here")
    assert out.stdout.startswith(
        "WIPINGERROR no OpenGL backend for offscreen rendering (MUJOCO_GL='glfw'): "
        "set MUJOCO_GL=egl (or osmesa) before mujoco is imported ("
    ), out.stdout + out.stderr
    assert list(tmp_path.iterdir()) == []
