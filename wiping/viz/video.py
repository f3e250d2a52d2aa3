"""Offscreen MP4 (H.264) video of a MuJoCo run.

Rendering uses :class:`mujoco.Renderer`, which needs an OpenGL backend chosen by the environment
variable ``MUJOCO_GL`` *before* ``mujoco`` is first imported; headless machines use
``MUJOCO_GL=egl`` (the Makefile and the CLI set it; ``osmesa`` is the software fallback). Without a
working backend :class:`VideoRecorder` raises :class:`~wiping.errors.WipingError`.

Encoding uses PyAV (``av``), whose PyPI wheels bundle FFmpeg with libx264: no system ffmpeg is
needed. Frames are encoded as they are captured (nothing piles up in memory) into
``<path>.part``, which :meth:`VideoRecorder.close` renames to ``path``: an interrupted run never
leaves a half-written ``.mp4`` under the final name.

Cost: one 640×480 frame takes ~0.1–0.25 s to render here (software EGL), so a 30 fps video of
a 60 s run adds a few minutes; lower ``fps`` or the size for quick looks.
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
from fractions import Fraction
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from wiping.errors import ConfigError, WipingError
from wiping.util.validation import check_int, check_positive

#: Fallback look-at point of the default free camera: the work point (x = 0.55 m, y = 0).
WORK_POINT = (0.55, 0.0, 0.2)
#: Site whose position at keyframe 0 (the ``home`` pose) is the default look-at point if present.
LOOKAT_SITE = "tool_tip"
#: Model cameras used by default, in this order of preference, when ``camera`` is None.
DEFAULT_CAMERAS = ("video", "overview", "front")
#: Free-camera placement: distance [m], azimuth and elevation [deg] (MuJoCo conventions: azimuth
#: 125° puts the camera in front of the robot, +x, and to its side, -y, looking back at it, so a
#: stroke along x crosses the image diagonally).
FREE_CAMERA = {"distance": 1.5, "azimuth": 125.0, "elevation": -25.0}


def free_camera(model: mujoco.MjModel) -> mujoco.MjvCamera:
    """A free camera looking at the work point from the front side: at the :data:`LOOKAT_SITE`
    position at keyframe 0 if the model has that site (and a keyframe), else at
    :data:`WORK_POINT`."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    lookat = np.array(WORK_POINT, dtype=float)
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, LOOKAT_SITE)
    if sid >= 0:
        data = mujoco.MjData(model)
        if model.nkey > 0:
            mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_kinematics(model, data)
        lookat = np.array(data.site_xpos[sid], dtype=float)
    cam.lookat[:] = lookat
    cam.distance = FREE_CAMERA["distance"]
    cam.azimuth = FREE_CAMERA["azimuth"]
    cam.elevation = FREE_CAMERA["elevation"]
    return cam


def resolve_camera(
    model: mujoco.MjModel, camera: str | int | mujoco.MjvCamera | None
) -> int | mujoco.MjvCamera:
    """The camera argument of :meth:`mujoco.Renderer.update_scene`: a model camera id (from a
    name or id), the given :class:`mujoco.MjvCamera`, or for None the first of
    :data:`DEFAULT_CAMERAS` the model has, else :func:`free_camera`."""
    if isinstance(camera, mujoco.MjvCamera):
        return camera
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera is None:
        for name in DEFAULT_CAMERAS:
            if name in names:
                return names.index(name)
        return free_camera(model)
    if isinstance(camera, str):
        if camera not in names:
            have = ", ".join(repr(n) for n in names if n) or "none"
            raise ConfigError(f"camera must be a camera of the model ({have}), got {camera!r}")
        return names.index(camera)
    cid = check_int("camera", camera, 0, model.ncam - 1) if model.ncam > 0 else None
    if cid is None:
        raise ConfigError(f"camera must be None or a name: the model has no camera, got {camera!r}")
    return cid


def offscreen_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A :class:`mujoco.Renderer` of ``width`` × ``height`` for ``model``: when that exceeds the
    model's offscreen framebuffer (``<visual><global offwidth offheight>``) it works on a copy of
    the model with a larger one (the caller's model is not modified). Without a working OpenGL
    backend it raises :class:`~wiping.errors.WipingError` (module docstring)."""
    vis = model.vis.global_
    if width > vis.offwidth or height > vis.offheight:
        model = copy.copy(model)
        model.vis.global_.offwidth = max(width, vis.offwidth)
        model.vis.global_.offheight = max(height, vis.offheight)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        backend = os.environ.get("MUJOCO_GL", "")
        raise WipingError(
            f"no OpenGL backend for offscreen rendering (MUJOCO_GL={backend!r}): set "
            f"MUJOCO_GL=egl (or osmesa) before mujoco is imported ({exc})"
        ) from exc


class VideoRecorder:
    """Render frames of a run offscreen at ``fps`` and write them to an MP4 (H.264) file.

    ``capture(t, data)`` is meant to be called every physics step: it renders only when ``t``
    reaches the next frame time ``k / fps`` (one comparison otherwise). ``close()`` finishes the
    file. Frame size ``width`` × ``height`` must be even (yuv420p); when it exceeds the model's
    offscreen framebuffer (``<visual><global offwidth offheight>``) the renderer works on a copy
    of the model with a larger framebuffer (the caller's model is not modified).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | os.PathLike[str],
        fps: float = 30.0,
        width: int = 640,
        height: int = 480,
        camera: str | int | mujoco.MjvCamera | None = None,
        *,
        crf: int = 20,
    ) -> None:
        self.path = Path(path)
        if self.path.suffix.lower() != ".mp4":
            raise ConfigError(f"video path must end in .mp4, got {str(path)!r}")
        self.fps = check_positive("fps", fps)
        self.width = check_int("width", width, 16, 8192)
        self.height = check_int("height", height, 16, 8192)
        for name, v in (("width", self.width), ("height", self.height)):
            if v % 2:
                raise ConfigError(f"{name} must be even (H.264 yuv420p), got {v}")
        check_int("crf", crf, 0, 51)
        try:
            import av
        except ImportError as exc:  # pragma: no cover - av is a declared dependency
            raise WipingError(f"video needs the PyAV package ('pip install av'): {exc}") from exc
        self._av = av
        self._camera = resolve_camera(model, camera)
        self._renderer = offscreen_renderer(model, self.width, self.height)
        self._rgb = np.zeros((self.height, self.width, 3), dtype=np.uint8)
        self.frames = 0
        self._next_t = -math.inf
        self._closed = False
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(self.path.name + ".part")
        rate = Fraction(self.fps).limit_denominator(1001)
        self._container: Any = av.open(str(self._tmp), mode="w", format="mp4")
        stream: Any = self._container.add_stream("libx264", rate=rate)
        stream.width = self.width
        stream.height = self.height
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": str(crf), "preset": "veryfast"}
        self._stream = stream
        self._time_base = Fraction(1, 1) / rate

    def capture(self, t: float, data: mujoco.MjData) -> bool:
        """Render and encode a frame if ``t`` reached the next frame time; return whether it did."""
        if t < self._next_t:
            return False
        if self._closed:
            raise WipingError(f"video {str(self.path)!r} is closed")
        self._next_t = (math.floor(t * self.fps + 1e-9) + 1.0) / self.fps - 1e-9
        self._renderer.update_scene(data, camera=self._camera)
        self._renderer.render(out=self._rgb)
        frame = self._av.VideoFrame.from_ndarray(self._rgb, format="rgb24")
        frame.pts = self.frames
        frame.time_base = self._time_base
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.frames += 1
        return True

    def close(self) -> int:
        """Flush the encoder, finish the MP4 and move it to ``path``; returns the number of frames.
        With no frame captured nothing is written. Idempotent."""
        if self._closed:
            return self.frames
        self._closed = True
        try:
            if self.frames > 0:
                for packet in self._stream.encode():
                    self._container.mux(packet)
        finally:
            self._container.close()
            self._renderer.close()
        if self.frames > 0:
            os.replace(self._tmp, self.path)
        else:
            with contextlib.suppress(FileNotFoundError):
                self._tmp.unlink()
        return self.frames

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
