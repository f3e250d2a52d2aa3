"""The cell's fixed RGB-D camera: where it is, where it looks, its intrinsics and its timing.

The camera is a MuJoCo ``<camera>`` named :data:`CAMERA_NAME` in the world body, so its pose and
intrinsics live in the model and whatever reads images (:mod:`wiping.perception`) takes them from
there: position ``model.cam_pos``, orientation ``model.cam_quat`` (after ``mj_kinematics``:
``data.cam_xpos``, ``data.cam_xmat``), vertical field of view ``model.cam_fovy`` and image size
``model.cam_resolution``. MuJoCo cameras look along their −z axis with +y up in the image and +x
to the right; the pose is written as a look-at: the camera at ``position_m`` looks at
``look_at_m`` with world +z up in the image.

With square pixels the pinhole intrinsics of a W × H image are::

    f = (H / 2) / tan(fovy / 2)     (pixels; the same horizontally)
    c_u = W / 2,  c_v = H / 2        (the principal point, at the image centre)

The default looks over the robot's right shoulder at the +x end of the stroke, where the tutor's
hand is held in ``coaching_gesture``: close enough that a 4 cm marker is about 12 pixels across at
160 × 120, and placed so that the arm's forearm and wrist pass in front of the markers while the
tool is near that end (the occlusions the tracker has to bridge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from wiping.errors import ConfigError
from wiping.util.validation import check_int, check_range, check_vector

CAMERA_NAME = "work_camera"
"""The camera's name in the model."""


@dataclass(frozen=True)
class CameraParams:
    """The fixed camera; also the scenario's ``coaching.camera`` section.

    Attributes:
        position_m: camera centre, world, m, each coordinate in [-10, 10].
        look_at_m: the point on the optical axis it looks at, world, m, each coordinate in
            [-10, 10] (at least 0.1 m from ``position_m``; not straight up or down).
        fovy_deg: vertical field of view, deg, in [5, 120].
        width_px: image width, pixels, in [16, 1280], even.
        height_px: image height, pixels, in [16, 720], even.
        rate_hz: frame rate, Hz, in (0, 250] (at most the task rate, ``control.task_hz``).
        latency_s: time from exposure to the detection being available, s, in [0, 1].
    """

    position_m: tuple[float, float, float] = (0.25, -0.35, 1.10)
    look_at_m: tuple[float, float, float] = (0.66, 0.0, 0.36)
    fovy_deg: float = 25.0
    width_px: int = 160
    height_px: int = 120
    rate_hz: float = 30.0
    latency_s: float = 0.033

    def __post_init__(self) -> None:
        pos = check_vector("position_m", self.position_m, 3)
        at = check_vector("look_at_m", self.look_at_m, 3)
        for name, v in (("position_m", pos), ("look_at_m", at)):
            for x in v:
                check_range(name, float(x), -10.0, 10.0)
        dist = float(np.linalg.norm(at - pos))
        if dist < 0.1:
            raise ConfigError(f"look_at_m must be at least 0.1 m from position_m, got {dist:.3g} m")
        if abs(at[2] - pos[2]) / dist > 0.999:
            raise ConfigError("look_at_m must not be straight above or below position_m")
        check_range("fovy_deg", self.fovy_deg, 5.0, 120.0)
        for name, value, hi in (
            ("width_px", self.width_px, 1280),
            ("height_px", self.height_px, 720),
        ):
            check_int(name, value, 16, hi)
            if value % 2:
                raise ConfigError(f"{name} must be even, got {value}")
        check_range("rate_hz", self.rate_hz, 0.0, 250.0, lo_open=True)
        check_range("latency_s", self.latency_s, 0.0, 1.0)

    def rotation(self) -> np.ndarray:
        """World-from-camera rotation, columns the camera's x (right), y (up), z (backwards)."""
        pos = np.asarray(self.position_m, dtype=float)
        forward = np.asarray(self.look_at_m, dtype=float) - pos
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, (0.0, 0.0, 1.0))
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return np.column_stack([right, up, -forward])

    def quat(self) -> np.ndarray:
        """The camera's orientation as a unit quaternion (w, x, y, z)."""
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(self.rotation()).reshape(9))
        return q

    def focal_px(self) -> float:
        """f = (H / 2) / tan(fovy / 2), pixels."""
        return 0.5 * self.height_px / math.tan(math.radians(self.fovy_deg) / 2.0)


def add_camera(spec: mujoco.MjSpec, params: CameraParams) -> None:
    """Add the fixed camera :data:`CAMERA_NAME` to the world body of ``spec``."""
    spec.worldbody.add_camera(
        name=CAMERA_NAME,
        pos=list(params.position_m),
        quat=params.quat().tolist(),
        fovy=params.fovy_deg,
        resolution=[params.width_px, params.height_px],
    )
