"""The camera pipeline of one run: expose at the frame rate, detect, deliver after the latency.

:class:`Perception` runs on the run's clock. :meth:`Perception.step` is called once per task tick
with the cell's data (kinematics current): when the next frame is due (every 1 / ``rate_hz``, on
the clock k / rate) it renders the camera (:class:`~wiping.perception.renderer.CameraRenderer`;
the frame is *exposed* — the scene copied, the ground truth taken — then *developed*: read back,
both markers detected with :func:`~wiping.perception.tracker.detect`, the detections queued);
then it returns the tracker's output for this tick
(:class:`~wiping.perception.tracker.MarkerTracker`: detections ``latency_s`` old, held for
``hold_s`` while a marker is not seen, then dropped). That
output is what gesture coaching, eq. (19), sees in ``coaching.perception = "camera"``.

For scoring, every frame also records the markers' true centres (the rendered geoms' positions)
and whether each was visible (:mod:`wiping.perception.visibility`); :meth:`Perception.log` returns
the per-frame arrays that the run keeps (``camera_*`` in the series) and
:func:`wiping.analysis.metrics.perception_metrics` scores. :attr:`Perception.seconds` is the wall
time
spent setting up, rendering and detecting (what the camera costs),
:attr:`Perception.truth_seconds` that of the ground truth.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from wiping.perception.renderer import CameraRenderer
from wiping.perception.tracker import (
    COLOUR_CHANNELS,
    Detection,
    Intrinsics,
    MarkerTracker,
    TrackerParams,
    detect,
    planes,
    search_window,
)
from wiping.perception.visibility import Visibility
from wiping.scene.builder import MARKER_BODIES
from wiping.scene.camera import CameraParams


@dataclass
class CameraFrame:
    """One exposed frame, as handed to observers (the image buffers are overwritten by the next
    frame: copy what you keep).

    Attributes:
        t: exposure time on the run's clock, s.
        rgb: the colour image, (H, W, 3) uint8, row 0 at the top.
        detections: one :class:`~wiping.perception.tracker.Detection` per marker.
        truth: the markers' true centres, (n, 3), m.
        visible: whether each marker was visible (ground truth).
    """

    t: float
    rgb: np.ndarray
    detections: list[Detection]
    truth: np.ndarray
    visible: np.ndarray


FrameObserver = Callable[[CameraFrame], None]

LOG_KEYS = (
    "camera_t",
    "camera_truth",
    "camera_detected",
    "camera_visible",
    "camera_pixel",
    "camera_box",
    "camera_pixels",
)
"""Per-frame arrays of :meth:`Perception.log`: exposure time (F,), true and detected centres
(F, n, 3; NaN: not detected), visible (F, n), pixel centroid (F, n, 2), box (F, n, 4), pixel count
(F, n)."""


class Perception:
    """Camera, detector and tracker of one run (module docstring).

    Args:
        model: the cell's model, with the camera and the markers.
        camera: the camera's timing (rate, latency); pose and intrinsics are read from the model.
        tracker: the tracker's settings.
        markers: the marker bodies, in the order of the colour channels.
        on_frame: called with every :class:`CameraFrame`.

    Raises:
        WipingError: no offscreen OpenGL, or no camera in the model (one line).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: CameraParams,
        tracker: TrackerParams,
        markers: Sequence[str] = MARKER_BODIES,
        on_frame: FrameObserver | None = None,
    ) -> None:
        self.camera, self.params, self.on_frame = camera, tracker, on_frame
        t0 = time.perf_counter()
        self.renderer = CameraRenderer(model)
        self.setup_seconds = time.perf_counter() - t0
        """Wall time of making the OpenGL and render contexts (s; counted in :attr:`seconds`)."""
        cid = self.renderer.camera_id
        self.camera_id = cid
        self.K = Intrinsics.from_fovy(
            self.renderer.width, self.renderer.height, float(model.cam_fovy[cid])
        )
        self.geoms = [
            int(np.flatnonzero(model.geom_bodyid == model.body(b).id)[0]) for b in markers
        ]
        self.radius = [float(model.geom_size[g][0]) for g in self.geoms]
        self.tracker = MarkerTracker(len(self.geoms), camera.latency_s, tracker.hold_s)
        self.visibility = Visibility(model, self.geoms, self.K)
        self.seconds = self.setup_seconds
        self.truth_seconds = 0.0
        self.frames = 0
        self._next = -math.inf
        self._boxes = [np.full(4, math.nan) for _ in self.geoms]
        self._pending: tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._log: dict[str, list[np.ndarray]] = {k: [] for k in LOG_KEYS}

    def step(self, t: float, data: mujoco.MjData) -> np.ndarray:
        """Expose and develop a frame if one is due at ``t``, then return the tracked marker
        positions (n, 3; NaN rows: dropped) available at ``t`` (detections are delivered
        ``latency_s`` after their frame's exposure)."""
        if t >= self._next:
            self._expose(t, data)
            self._develop()
            rate = self.camera.rate_hz
            self._next = (math.floor(t * rate + 1e-6) + 1.0) / rate - 1e-9
        return self.tracker.update(t)

    def _expose(self, t: float, data: mujoco.MjData) -> None:
        """Start the frame of ``data`` at ``t``; take its ground truth (positions, visibility)."""
        t0 = time.perf_counter()
        self.renderer.submit(data)
        pos = np.array(data.cam_xpos[self.camera_id])
        R = np.array(data.cam_xmat[self.camera_id]).reshape(3, 3)
        t1 = time.perf_counter()
        truth = np.array(data.geom_xpos[self.geoms])
        visible = self.visibility.visible(data, pos, R)
        self.truth_seconds += time.perf_counter() - t1
        self.seconds += t1 - t0
        self._pending = (t, pos, R, truth, visible)

    def _develop(self) -> None:
        """Read the pending frame back, detect the markers, queue the detections, log."""
        assert self._pending is not None
        t, pos, R, truth, visible = self._pending
        self._pending = None
        t0 = time.perf_counter()
        rgb, depth = self.renderer.read()
        img = planes(rgb)
        dets = [self._detect(k, img, depth, pos, R) for k in range(len(self.geoms))]
        self._boxes = [d.box for d in dets]
        self.tracker.add_frame(t, np.stack([d.position for d in dets]))
        self.seconds += time.perf_counter() - t0
        self.frames += 1
        log = self._log
        log["camera_t"].append(np.array(t))
        log["camera_truth"].append(truth)
        log["camera_detected"].append(np.stack([d.position for d in dets]))
        log["camera_visible"].append(visible)
        log["camera_pixel"].append(np.stack([d.pixel for d in dets]))
        log["camera_box"].append(np.stack([d.box for d in dets]))
        log["camera_pixels"].append(np.array([d.pixels for d in dets]))
        if self.on_frame is not None:
            self.on_frame(CameraFrame(t, rgb, dets, truth, visible))

    def _detect(
        self, k: int, img: np.ndarray, depth: np.ndarray, pos: np.ndarray, R: np.ndarray
    ) -> Detection:
        """Marker ``k``: in the search window around its last box first, else everywhere."""
        ch, rho, K = COLOUR_CHANNELS[k], self.radius[k], self.K
        window = search_window(self._boxes[k], K.width, K.height)
        if window is not None:
            found = detect(img, depth, ch, K, pos, R, rho, self.params, window)
            if found.found:
                return found
        return detect(img, depth, ch, K, pos, R, rho, self.params)

    def log(self) -> dict[str, np.ndarray]:
        """The per-frame arrays (:data:`LOG_KEYS`), one row per exposed frame (a frame still
        pending is developed first)."""
        if self._pending is not None and not self.renderer.closed:
            self._develop()
        n = len(self.geoms)
        empty = {
            "camera_t": (0,),
            "camera_truth": (0, n, 3),
            "camera_detected": (0, n, 3),
            "camera_visible": (0, n),
            "camera_pixel": (0, n, 2),
            "camera_box": (0, n, 4),
            "camera_pixels": (0, n),
        }
        return {
            k: np.stack(v)
            if v
            else np.zeros(empty[k], dtype=bool if k == "camera_visible" else float)
            for k, v in self._log.items()
        }

    def close(self) -> None:
        """Develop a pending frame, then release the renderer (idempotent)."""
        if self._pending is not None and not self.renderer.closed:
            self._develop()
        self.renderer.close()
