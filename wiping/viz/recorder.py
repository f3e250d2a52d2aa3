"""Rerun recording of a MuJoCo run: geometry, body poses, contact force, DMP paths, plots.

One :class:`RerunRecorder` writes one recording (its own :class:`rerun.RecordingStream`; the
global stream is never used, so recorders in one process never mix). Its entity paths, the static
scene it logs on construction and its blueprint are :mod:`wiping.viz.layout`'s; the display
frames it logs per tick, :mod:`wiping.viz.frames`'s. Time is the duration timeline ``sim_time``
(simulated seconds); log time is not recorded, so the same run gives the same ``.rrd``.

Cost model. ``rr.log`` costs about 90 µs a call, far too much for a loop at 250 Hz or 1 kHz, so:

1. The recorder alone decides the display rate: :meth:`RerunRecorder.frame_due` is true for the
   first call at least ``1/rate_hz`` after the previous frame (at most ``rate_hz`` frames a
   second; with 250 Hz task ticks and the default 30 Hz that is every 9th tick, 27.8 Hz).
   Between frames the caller pays one comparison and skips gathering the frame's data.
2. :meth:`RerunRecorder.record_frame` copies the moving bodies' poses and the force arrow into
   preallocated NumPy buffers; full buffers (``buffer_frames``) go out as columns with
   ``send_columns``, one call per entity, not per frame (:class:`~wiping.viz.frames.DisplayFrames`
   does both).
3. Time series are sent whole, once, by :meth:`RerunRecorder.record_series` (one
   ``send_columns`` per series), and DMP paths with one ``rr.log`` each.

Measured on the iiwa cell (``flat_acquire``, 46 s simulated, 250 Hz ticks): importing the SDK
takes about 0.3 s, constructing the recorder (geometry, sink, static data) about 0.015 s, and
recording about 1.4 ms per simulated second (display frames about 0.9 ms, the series and paths
at the end about 0.5 ms). ``python -m wiping.viz.bench`` measures the recorder against stand-in
1 kHz loops; ``wiping run ... --rerun save`` prints the time it spent recording, SDK import
included.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import rerun as rr

from wiping.errors import ConfigError, WipingError
from wiping.viz.frames import DisplayFrames, frame_indices
from wiping.viz.geometry import body_path, entity_name, model_geometry, posed_bodies
from wiping.viz.layout import (
    CAMERA_DETECTIONS,
    CAMERA_IMAGE,
    CONTACT_FORCE,
    DIRT,
    DIRT_CLEAN_RGB,
    DIRT_DIRTY_RGB,
    DMP_PATH,
    ERROR,
    FORCE_MEASURED,
    FORCE_REFERENCE,
    FORCE_TRUE,
    MARKER_COLORS,
    MARKERS,
    NORMAL_ESTIMATE_ERROR,
    NORMAL_ESTIMATED,
    NORMAL_FORCE,
    NORMAL_TOOL_AXIS,
    NORMAL_TRUE,
    OMEGA_ESTIMATE,
    OMEGA_TRUE,
    PATCH,
    PATCH_HIGH_RGB,
    PATCH_LOW_RGB,
    PLOT_FORCE,
    PLOT_NORMAL_ANGLE,
    PLOT_OMEGA,
    SERIES,
    TIMELINE,
    TOOL_AXIS_ERROR,
    TOOL_HEIGHT,
    TUTOR_FORCE,
    blueprint,
    log_static_scene,
)
from wiping.viz.sink import MODES, RerunParams, check_can_spawn, open_recording


class RerunRecorder:
    """Records one MuJoCo run to Rerun.

    Construction opens the sink and logs everything static (geometry, the poses of the bodies
    welded to the world, series styles, the blueprint); then, per task tick::

        if rec.frame_due(t):                       # the display-rate throttle
            rec.record_frame(t, data, tip, force)  # poses + force arrow, buffered
        ...
        rec.record_series(t_all, force_measured=f, error=e, ...)  # whole arrays, once
        rec.record_path("period_3", points, t=t_end)
        rec.close()

    Args:
        model: The model; it fixes which bodies get poses (the moving ones with drawn geometry)
            and must be the model of every ``data`` passed to :meth:`record_frame`.
        params: Sink and rates.
        application_id: Rerun application id (recordings of one application share a blueprint).
        recording_id: Rerun recording id (default: a fresh UUID). The CLI uses the run's name;
            a streamed recording (``spawn``, ``serve``) also gets it as its name, which the viewer
            lists it by (a saved one is known by its file name).

    Raises:
        WipingError: ``spawn`` without a display.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        params: RerunParams,
        *,
        application_id: str = "wiping",
        recording_id: str | None = None,
    ) -> None:
        self.model = model
        self.params = params
        self._closed = False
        p = params
        if p.mode == "spawn":
            check_can_spawn()
        geoms = model_geometry(model, p.groups)
        bodies = posed_bodies(model, geoms)
        body_paths = [body_path(model, int(b)) for b in bodies]
        self._camera_layout = False
        self._normals_layout = False
        self.rec = open_recording(p, application_id, recording_id)
        self.frames = DisplayFrames(
            self.rec, bodies, body_paths, p.rate_hz, p.buffer_frames, p.force_scale
        )
        """The display frames: the throttle of :meth:`frame_due` and the buffer of
        :meth:`record_frame`."""
        log_static_scene(self.rec, model, geoms, bodies.tolist())

    # -- per tick --------------------------------------------------------------------------------

    def frame_due(self, t: float) -> bool:
        """Whether simulated time ``t`` starts a new display frame
        (:meth:`wiping.viz.frames.DisplayFrames.due`)."""
        return self.frames.due(t)

    @property
    def next_frame_t(self) -> float:
        """Earliest time of the next display frame (read by :meth:`frame_due`)."""
        return self.frames.next_t

    def record_frame(
        self,
        t: float,
        data: mujoco.MjData,
        force_origin: Sequence[float] | np.ndarray,
        force: Sequence[float] | np.ndarray,
    ) -> None:
        """Buffer one display frame: the moving bodies' world poses and the force arrow.

        Call it when :meth:`frame_due` said so; it does not check the rate itself.

        Args:
            t: Simulated time [s].
            data: The simulation state (``xpos``, ``xquat`` are read).
            force_origin: Where the arrow starts (the tool tip), world [m].
            force: The contact force, world [N]; drawn ``force_scale`` m per newton.
        """
        self.frames.add(t, data, force_origin, force)

    # -- whole series and paths ------------------------------------------------------------------

    def record_series(self, t: Sequence[float] | np.ndarray, **series: np.ndarray) -> None:
        """Send whole time series, one ``send_columns`` each.

        Args:
            t: Sample times [s], shape (n,).
            **series: Per series name (a key of :data:`SERIES`), its (n,) values.

        Raises:
            ConfigError: An unknown series name, or values whose length differs from ``t``'s.
        """
        tt = np.array(t, dtype=float).reshape(-1)
        checked: dict[str, np.ndarray] = {}
        for key, col in series.items():
            if key not in SERIES:
                raise ConfigError(f"series must be one of {', '.join(SERIES)}, got {key!r}")
            arr = np.array(col, dtype=float).reshape(-1)
            if arr.shape != tt.shape:
                raise ConfigError(f"{key} must have {tt.size} values like t, got {arr.size}")
            checked[key] = arr
        if tt.size == 0:
            return
        for key, arr in checked.items():
            self.rec.send_columns(
                SERIES[key],
                indexes=[rr.TimeColumn(TIMELINE, duration=tt)],
                columns=rr.Scalars.columns(scalars=np.ascontiguousarray(arr)),
            )

    def record_normals(
        self,
        t: Sequence[float] | np.ndarray,
        origin: np.ndarray,
        *,
        tool_axis: np.ndarray,
        estimated: np.ndarray,
        true: np.ndarray,
    ) -> None:
        """Send the tool axis and the estimated and true normals as arrows, one row per time,
        one ``send_columns`` each, and switch the blueprint to the one with the normal plots.

        Args:
            t: Times [s], shape (n,) (the caller picks the display frames).
            origin: Where the arrows start (the tool tip), (n, 3) world [m].
            tool_axis: The tool axis pointing out of the table (the flange-to-pad direction
                reversed), (n, 3) unit vectors.
            estimated: The estimated normal, (n, 3).
            true: The table's true normal, (n, 3).

        Raises:
            ConfigError: An array whose shape is not (n, 3).
        """
        tt = np.array(t, dtype=float).reshape(-1)
        arrays = {NORMAL_TOOL_AXIS: tool_axis, NORMAL_ESTIMATED: estimated, NORMAL_TRUE: true}
        o = np.asarray(origin, dtype=float)
        named = {"origin": o, "tool_axis": tool_axis, "estimated": estimated, "true": true}
        for name, arr in named.items():
            if np.shape(arr) != (tt.size, 3):
                raise ConfigError(f"{name} must have shape ({tt.size}, 3), got {np.shape(arr)}")
        if tt.size == 0:
            return
        length = self.params.normal_length
        for path, vectors in arrays.items():
            self.rec.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, duration=tt)],
                columns=rr.Arrows3D.columns(
                    origins=np.ascontiguousarray(o),
                    vectors=length * np.asarray(vectors, dtype=float),
                ),
            )
        self._normals_layout = True
        self.rec.send_blueprint(blueprint(self._normals_layout, self._camera_layout))

    def record_dirt(
        self, t: Sequence[float] | np.ndarray, cells: np.ndarray, frames: np.ndarray, cell_m: float
    ) -> None:
        """Send the dirt layer as an image on the table: the cells as points (``cells``, (m, 3)
        world, just above the top, static), their colours per display frame (``frames``, (n, m)
        dirt as uint8, 255 = untouched), one ``send_columns``.

        Raises:
            ConfigError: ``frames`` is not (len(t), m).
        """
        tt = np.array(t, dtype=float).reshape(-1)
        pts = np.asarray(cells, dtype=float)
        f = np.asarray(frames)
        if f.shape != (tt.size, pts.shape[0]):
            raise ConfigError(f"frames must have shape ({tt.size}, {pts.shape[0]}), got {f.shape}")
        self.rec.log(DIRT, rr.Points3D(pts, radii=0.5 * cell_m), static=True)
        if tt.size == 0:
            return
        share = f.astype(float)[..., None] / 255.0
        rgb = np.rint(DIRT_CLEAN_RGB + share * (DIRT_DIRTY_RGB - DIRT_CLEAN_RGB)).astype(np.uint8)
        colors = np.concatenate([rgb, np.full((*rgb.shape[:2], 1), 255, np.uint8)], axis=2)
        packed = colors.reshape(-1, 4)
        self.rec.send_columns(
            DIRT,
            indexes=[rr.TimeColumn(TIMELINE, duration=tt)],
            columns=rr.Points3D.columns(colors=packed).partition([pts.shape[0]] * tt.size),
        )

    def record_patch(
        self, t: Sequence[float] | np.ndarray, points: np.ndarray, forces: np.ndarray, radius: float
    ) -> None:
        """Send the flat pad's elements in contact per display frame, coloured by their normal
        force (:data:`~wiping.viz.layout.PATCH`), one ``send_columns``.

        Args:
            t: Times [s], shape (n,).
            points: The elements' centres, (n, e, 3) world [m].
            forces: Their normal forces, (n, e) [N]; those above zero are drawn.
            radius: The elements' radius [m].

        Raises:
            ConfigError: ``points`` is not (n, e, 3) or ``forces`` not (n, e).
        """
        tt = np.array(t, dtype=float).reshape(-1)
        pts, f = np.asarray(points, dtype=float), np.asarray(forces, dtype=float)
        if pts.ndim != 3 or pts.shape[::2] != (tt.size, 3) or f.shape != pts.shape[:2]:
            raise ConfigError(
                f"points must be ({tt.size}, e, 3) and forces ({tt.size}, e), "
                f"got {pts.shape} and {f.shape}"
            )
        if tt.size == 0:
            return
        on = f > 0.0
        share = (f[on] / max(float(f.max()), 1e-9))[:, None]
        rgb = np.rint(PATCH_LOW_RGB + share * (PATCH_HIGH_RGB - PATCH_LOW_RGB)).astype(np.uint8)
        self.rec.send_columns(
            PATCH,
            indexes=[rr.TimeColumn(TIMELINE, duration=tt)],
            columns=rr.Points3D.columns(
                positions=pts[on], colors=rgb, radii=np.full(rgb.shape[0], radius)
            ).partition(on.sum(axis=1).tolist()),
        )

    def record_path(
        self,
        name: str,
        points: Sequence[Sequence[float]] | np.ndarray,
        t: float,
        color: tuple[int, int, int] = (0, 160, 255),
    ) -> None:
        """Log a DMP target path as a line strip at ``world/dmp_path/<name>``.

        Args:
            name: The path's name (sanitised by :func:`~wiping.viz.geometry.entity_name`).
            points: (N, 3) world positions [m], N >= 2, finite.
            t: Simulated time [s] the path is shown from.
            color: RGB of the line.

        Raises:
            ConfigError: ``points`` is not a finite (N >= 2, 3) array.
        """
        arr = np.asarray(points, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 3 or not np.all(np.isfinite(arr)):
            raise ConfigError(f"points must be a finite (N, 3) array, got shape {arr.shape}")
        if arr.shape[0] < 2:
            raise ConfigError(f"points must have at least 2 rows, got {arr.shape[0]}")
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(
            f"{DMP_PATH}/{entity_name(name, 'path')}",
            rr.LineStrips3D([arr], colors=[color], radii=[0.002]),
        )

    def record_camera(
        self,
        t: float,
        rgb: np.ndarray,
        pixels: np.ndarray,
        boxes: np.ndarray,
        detected: np.ndarray,
        truth: np.ndarray,
    ) -> None:
        """Log one camera frame: the image, the detections on it, the markers in 3-D.

        The first call switches the layout to :func:`blueprint` with the camera's view.

        Args:
            t: The frame's exposure time [s].
            rgb: The image, (H, W, 3) uint8.
            pixels: (n, 2) pixel centroids of the markers, NaN rows for markers not detected
                (the boxes are drawn for the detected ones).
            boxes: (n, 4) their boxes (u_min, v_min, u_max, v_max), NaN rows likewise.
            detected: (n, 3) the markers' centres detected in this frame (NaN: not seen).
            truth: (n, 3) the markers' true centres.
        """
        rec = self.rec
        if not self._camera_layout:
            self._camera_layout = True
            rec.send_blueprint(blueprint(self._normals_layout, self._camera_layout))
        rec.set_time(TIMELINE, duration=t)
        rec.log(CAMERA_IMAGE, rr.Image(rgb))
        seen = np.flatnonzero(np.isfinite(pixels[:, 0]))
        colors = [MARKER_COLORS[i % 2] for i in seen]
        rec.log(
            CAMERA_DETECTIONS,
            rr.Boxes2D(
                array=boxes[seen],
                array_format=rr.Box2DFormat.XYXY,
                colors=colors,
                labels=[f"marker{i + 1}" for i in seen],
            ),
        )
        kept = np.flatnonzero(np.isfinite(detected[:, 0]))
        rec.log(
            MARKERS,
            rr.Points3D(
                np.concatenate([detected[kept], truth]),
                colors=[MARKER_COLORS[i % 2] for i in kept] + [(250, 250, 250)] * len(truth),
                radii=[0.006] * len(kept) + [0.003] * len(truth),
            ),
        )

    def close(self) -> None:
        """Send what is buffered, wait until the sink has it, and end the recording.

        Afterwards a ``save`` file is complete, and a server (``serve``) or viewer (``spawn``)
        holds the whole recording. Idempotent.

        Raises:
            WipingError: The data could not be delivered (e.g. the server went away).
        """
        if self._closed:
            return
        self._closed = True
        self.frames.send()
        try:
            self.rec.flush(timeout_sec=10.0)
        except RuntimeError as exc:
            where = self.params.url if self.params.mode == "serve" else self.params.mode
            raise WipingError(f"rerun: could not deliver the recording to {where} ({exc})") from exc
        self.rec.disconnect()


__all__ = [  # with the names of wiping.viz.layout and wiping.viz.frames, as before they moved
    "CAMERA_DETECTIONS",
    "CAMERA_IMAGE",
    "CONTACT_FORCE",
    "DIRT",
    "DIRT_CLEAN_RGB",
    "DIRT_DIRTY_RGB",
    "DMP_PATH",
    "ERROR",
    "FORCE_MEASURED",
    "FORCE_REFERENCE",
    "FORCE_TRUE",
    "MARKERS",
    "MARKER_COLORS",
    "MODES",
    "NORMAL_ESTIMATED",
    "NORMAL_ESTIMATE_ERROR",
    "NORMAL_FORCE",
    "NORMAL_TOOL_AXIS",
    "NORMAL_TRUE",
    "OMEGA_ESTIMATE",
    "OMEGA_TRUE",
    "PATCH",
    "PLOT_FORCE",
    "PLOT_NORMAL_ANGLE",
    "PLOT_OMEGA",
    "SERIES",
    "TIMELINE",
    "TOOL_AXIS_ERROR",
    "TOOL_HEIGHT",
    "TUTOR_FORCE",
    "RerunParams",
    "RerunRecorder",
    "blueprint",
    "check_can_spawn",
    "frame_indices",
]
