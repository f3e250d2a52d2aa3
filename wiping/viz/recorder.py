"""Rerun recording of a MuJoCo run: geometry, body poses, contact force, DMP paths, plots.

One :class:`RerunRecorder` writes one recording (its own :class:`rerun.RecordingStream`; the
global stream is never used, so recorders in one process never mix). Entity paths::

    world                         ViewCoordinates RIGHT_HAND_Z_UP (static)
    world/bodies/<body>           Transform3D of the body in the world: static for bodies welded
                                  to the world, one row per display frame for moving bodies
    world/bodies/<body>/<geom>    static Transform3D of the geom in its body and its shape
                                  (see :mod:`wiping.viz.geometry`)
    world/contact_force           Arrows3D: the contact force at the tool tip, per display frame
    world/dmp_path/<name>         LineStrips3D: a DMP target path (the tap logs one per period,
                                  ``period_<k>``, at the period's last time)
    plots/force/measured          Scalars (series ``force_measured``)
    plots/force/reference         Scalars (``force_reference``)
    plots/force/true              Scalars (``force_true``)
    plots/error                   Scalars (``error``: the adaptation law's error signal)
    plots/tool_height             Scalars (``tool_height``)
    plots/tutor_force             Scalars (``tutor_force``)
    camera/image                  Image: the cell camera's frame (gesture coaching with
                                  ``coaching.perception = "camera"``), at the camera's rate
    camera/image/detections       Boxes2D: the detected markers' pixel boxes, labelled, per frame
    world/markers                 Points3D: the marker centres detected in the frame (coloured)
                                  and the true ones (white, smaller), per camera frame
    plots/omega/estimate          Scalars (``omega_estimate``: the DMP's Ω, the oscillator's Ω̂)
    plots/omega/true              Scalars (``omega_true``: the person's frequency)

and, for a run with an estimated surface normal (:meth:`RerunRecorder.record_normals`)::

    world/normals/tool_axis       Arrows3D: the tool axis (reversed, so that it points out of the
                                  table like the normals) at the tool tip, per display frame
    world/normals/estimated       Arrows3D: the estimated normal n̂, per display frame
    world/normals/true            Arrows3D: the table's true normal under the pad, per frame
    plots/normal_force            Scalars (``normal_force``: the true force along the normal)
    plots/normal_angle/tool_axis  Scalars (``tool_axis_error``: tool axis to normal, deg)
    plots/normal_angle/estimate   Scalars (``normal_estimate_error``: n̂ to normal, deg)

and, for a run with a dirt layer (area wiping, :meth:`RerunRecorder.record_dirt`)::

    world/dirt                    Points3D: one point per dirt cell just above the table (static),
                                  its colour per display frame (brown: untouched, light: clean),
                                  all frames in one ``send_columns``

Time is the duration timeline ``sim_time`` (simulated seconds); log time is not recorded, so the
same run gives the same ``.rrd``. The blueprint puts the 3-D view of ``world`` beside a column of
five plots (force, error, tool height, tutor force, Ω).

Cost model. ``rr.log`` costs about 90 µs a call, far too much for a loop at 250 Hz or 1 kHz, so:

1. The recorder alone decides the display rate: :meth:`RerunRecorder.frame_due` is true for the
   first call at least ``1/rate_hz`` after the previous frame (at most ``rate_hz`` frames a
   second; with 250 Hz task ticks and the default 30 Hz that is every 9th tick, 27.8 Hz).
   Between frames the caller pays one comparison and skips gathering the frame's data.
2. :meth:`RerunRecorder.record_frame` copies the moving bodies' poses and the force arrow into
   preallocated NumPy buffers; full buffers (``buffer_frames``) go out as columns with
   ``send_columns``, one call per entity, not per frame.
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

import os
import sys
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from wiping.errors import ConfigError, WipingError
from wiping.util.validation import check_choice, check_int, check_positive
from wiping.viz.geometry import (
    WORLD,
    GeomEntity,
    body_path,
    entity_name,
    model_geometry,
    posed_bodies,
    wxyz_to_xyzw,
)

TIMELINE = "sim_time"
CONTACT_FORCE = "world/contact_force"
DMP_PATH = "world/dmp_path"
PLOT_FORCE = "plots/force"
FORCE_MEASURED = "plots/force/measured"
FORCE_REFERENCE = "plots/force/reference"
FORCE_TRUE = "plots/force/true"
ERROR = "plots/error"
TOOL_HEIGHT = "plots/tool_height"
TUTOR_FORCE = "plots/tutor_force"
CAMERA_IMAGE = "camera/image"
CAMERA_DETECTIONS = "camera/image/detections"
MARKERS = "world/markers"
MARKER_COLORS = ((230, 40, 40), (40, 90, 230))
"""Drawing colours of ``marker1`` and ``marker2``."""
PLOT_OMEGA = "plots/omega"
OMEGA_ESTIMATE = "plots/omega/estimate"
OMEGA_TRUE = "plots/omega/true"
NORMAL_TOOL_AXIS = "world/normals/tool_axis"
NORMAL_ESTIMATED = "world/normals/estimated"
NORMAL_TRUE = "world/normals/true"
NORMAL_FORCE = "plots/normal_force"
PLOT_NORMAL_ANGLE = "plots/normal_angle"
TOOL_AXIS_ERROR = "plots/normal_angle/tool_axis"
NORMAL_ESTIMATE_ERROR = "plots/normal_angle/estimate"
DIRT = "world/dirt"
"""The dirt layer on the table (area wiping, :mod:`wiping.scene.dirt`): one coloured point per
cell, its colour per display frame."""
DIRT_CLEAN_RGB = np.array([235.0, 235.0, 225.0])
DIRT_DIRTY_RGB = np.array([120.0, 80.0, 40.0])
"""The colours of a clean and of an untouched cell (linear in the dirt between them)."""

#: Series name (keyword of :meth:`RerunRecorder.record_series`) -> entity path.
SERIES: dict[str, str] = {
    "force_measured": FORCE_MEASURED,
    "force_reference": FORCE_REFERENCE,
    "force_true": FORCE_TRUE,
    "error": ERROR,
    "tool_height": TOOL_HEIGHT,
    "tutor_force": TUTOR_FORCE,
    "omega_estimate": OMEGA_ESTIMATE,
    "omega_true": OMEGA_TRUE,
    "normal_force": NORMAL_FORCE,
    "tool_axis_error": TOOL_AXIS_ERROR,
    "normal_estimate_error": NORMAL_ESTIMATE_ERROR,
}

# Legend name and colour of each series.
_SERIES_STYLE: dict[str, tuple[str, tuple[int, int, int]]] = {
    FORCE_MEASURED: ("measured", (31, 119, 180)),
    FORCE_REFERENCE: ("reference", (214, 39, 40)),
    FORCE_TRUE: ("true", (44, 160, 44)),
    ERROR: ("error signal", (148, 103, 189)),
    TOOL_HEIGHT: ("tool height", (255, 127, 14)),
    TUTOR_FORCE: ("tutor force", (140, 86, 75)),
    OMEGA_ESTIMATE: ("DMP's Ω̂", (31, 119, 180)),
    OMEGA_TRUE: ("person's Ω", (60, 60, 60)),
    NORMAL_FORCE: ("normal force", (44, 160, 44)),
    TOOL_AXIS_ERROR: ("tool axis", (255, 127, 14)),
    NORMAL_ESTIMATE_ERROR: ("estimate", (31, 119, 180)),
}

#: Entity path -> colour of the normal arrows.
_NORMAL_ARROWS: dict[str, tuple[int, int, int]] = {
    NORMAL_TOOL_AXIS: (255, 127, 14),
    NORMAL_ESTIMATED: (31, 119, 180),
    NORMAL_TRUE: (40, 40, 40),
}

#: Where a recording goes: an ``.rrd`` file, a native viewer started for it, or a running server.
MODES = ("save", "spawn", "serve")

_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


@dataclass(frozen=True)
class RerunParams:
    """Options of :class:`RerunRecorder`, validated on construction.

    Attributes:
        mode: ``save`` (write ``path``), ``spawn`` (start a native viewer on ``port``; needs a
            display) or ``serve`` (stream to the running server at ``url``, e.g.
            :attr:`wiping.viz.server.RerunServer.url`).
        path: ``save``: the ``.rrd`` file to write (its folder is created).
        url: ``serve``: the server's ``rerun+http://HOST:PORT/proxy`` address.
        port: ``spawn``: the port the native viewer listens on.
        rate_hz: Display rate of body poses and the force arrow [Hz] (an upper bound; see the
            module's cost model).
        force_scale: Length of the force arrow per newton [m/N].
        normal_length: Length of the normal and tool-axis arrows [m].
        groups: MuJoCo geom groups to draw (3, collision-only by convention, is left out).
        buffer_frames: Display frames buffered before they are sent.

    Raises:
        ConfigError: A value is out of range, ``save`` has no ``.rrd`` path or ``serve`` no
            server address.
    """

    mode: str = "save"
    path: str | os.PathLike[str] | None = None
    url: str | None = None
    port: int = 9876
    rate_hz: float = 30.0
    force_scale: float = 0.01
    normal_length: float = 0.08
    groups: tuple[int, ...] = (0, 1, 2)
    buffer_frames: int = 256

    def __post_init__(self) -> None:
        check_choice("mode", self.mode, MODES)
        if self.mode == "save" and (self.path is None or not os.fspath(self.path).endswith(".rrd")):
            raise ConfigError(f"path must be a file name ending in .rrd, got {self.path!r}")
        if self.mode == "serve" and not (self.url or "").startswith(_URL_SCHEMES):
            raise ConfigError(
                f"url must be a running server's rerun+http://HOST:PORT/proxy address, "
                f"got {self.url!r}"
            )
        check_int("port", self.port, 1, 65535)
        check_positive("rate_hz", self.rate_hz)
        check_positive("force_scale", self.force_scale)
        check_positive("normal_length", self.normal_length)
        check_int("buffer_frames", self.buffer_frames, 1)


def frame_indices(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """The indices of the samples at times ``t`` that :meth:`RerunRecorder.frame_due` would take
    as display frames (the first, then the first at least ``1/rate_hz`` after the previous).

    Args:
        t: Non-decreasing times [s].
        rate_hz: The display rate [Hz].

    Returns:
        The indices, in order.
    """
    out, next_t, period = [], -np.inf, 1.0 / rate_hz
    for i, ti in enumerate(np.asarray(t, dtype=float)):
        if ti >= next_t:
            out.append(i)
            next_t = ti + period - 1e-9
    return np.array(out, dtype=np.intp)


def blueprint(normals: bool = False, camera: bool = False) -> rrb.Blueprint:
    """The layout a recording opens with.

    Args:
        normals: add the plots of surface-normal following (normal force, angles).
        camera: add the camera's image (with the detections) at the top of the plot column.

    Returns:
        The 3-D view of ``world`` (3/5 of the width) beside a column of plots: force (measured,
        reference, true), error signal, tool height, tutor force, Ω (the DMP's and the
        person's), and with ``normals`` the normal force and the tool-axis and estimate errors.
    """
    plots: list[rrb.View] = [
        rrb.TimeSeriesView(origin=PLOT_FORCE, name="Force [N]"),
        rrb.TimeSeriesView(origin=ERROR, name="Error signal"),
        rrb.TimeSeriesView(origin=TOOL_HEIGHT, name="Tool height [m]"),
        rrb.TimeSeriesView(origin=TUTOR_FORCE, name="Tutor force [N]"),
        rrb.TimeSeriesView(origin=PLOT_OMEGA, name="Ω [rad/s]"),
    ]
    if normals:
        plots += [
            rrb.TimeSeriesView(origin=NORMAL_FORCE, name="Normal force [N]"),
            rrb.TimeSeriesView(origin=PLOT_NORMAL_ANGLE, name="Angle to the normal [deg]"),
        ]
    if camera:
        plots.insert(0, rrb.Spatial2DView(origin=CAMERA_IMAGE, name="Camera"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin=WORLD, name="Scene"),
            rrb.Vertical(*plots),
            column_shares=[3, 2],
        ),
    )


def check_can_spawn() -> None:
    """Check that ``spawn`` can open a native viewer window.

    Raises:
        WipingError: On Linux without a display (neither DISPLAY nor WAYLAND_DISPLAY is set).
    """
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if sys.platform.startswith("linux") and not has_display:
        raise WipingError(
            "rerun mode 'spawn' needs a display (no DISPLAY/WAYLAND_DISPLAY); "
            "use mode 'save' or 'serve'"
        )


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
        self._bodies = posed_bodies(model, geoms)
        self._body_paths = [body_path(model, int(b)) for b in self._bodies]
        nb, nf = len(self._bodies), p.buffer_frames
        self._period = 1.0 / p.rate_hz
        self.next_frame_t = -np.inf
        """Earliest time of the next display frame (read by :meth:`frame_due`)."""
        self._t = np.zeros(nf)
        self._pos = np.zeros((nf, nb, 3))
        self._quat = np.zeros((nf, nb, 4))
        self._arrow_o = np.zeros((nf, 3))
        self._arrow_v = np.zeros((nf, 3))
        self._n = 0
        self._camera_layout = False
        self._normals_layout = False
        self.rec = rr.RecordingStream(
            application_id, recording_id=recording_id or str(uuid.uuid4())
        )
        self.rec.set_log_time_enabled(False)
        if p.mode == "save":
            assert p.path is not None
            path = Path(p.path)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(path)
        elif p.mode == "spawn":
            self.rec.spawn(port=p.port)
        else:
            assert p.url is not None
            self.rec.connect_grpc(p.url)
        if p.mode != "save" and recording_id is not None:
            # a streamed recording has no file name: the viewer lists it by this name
            self.rec.send_recording_name(recording_id)
        self._log_static(geoms)

    def _log_static(self, geoms: list[GeomEntity]) -> None:
        rec, model = self.rec, self.model
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        moving = set(self._bodies.tolist())
        for b in sorted({ge.body for ge in geoms} - moving):
            rec.log(
                body_path(model, b),
                rr.Transform3D(
                    translation=np.array(data.xpos[b]),
                    quaternion=rr.Quaternion(xyzw=wxyz_to_xyzw(data.xquat[b])),
                ),
                static=True,
            )
        for ge in geoms:
            rec.log(ge.path, ge.transform, static=True)
            rec.log(ge.path, ge.shape, static=True)
        for path, (name, color) in _SERIES_STYLE.items():
            rec.log(path, rr.SeriesLines(names=[name], colors=[color]), static=True)
        rec.log(
            CONTACT_FORCE,
            rr.Arrows3D.from_fields(colors=[(230, 30, 30)], radii=[0.004]),
            static=True,
        )
        for path, color in _NORMAL_ARROWS.items():
            rec.log(path, rr.Arrows3D.from_fields(colors=[color], radii=[0.0025]), static=True)
        rec.send_blueprint(blueprint())

    # -- per tick --------------------------------------------------------------------------------

    def frame_due(self, t: float) -> bool:
        """Whether time ``t`` starts a new display frame; if so, the next one is due ``1/rate_hz``
        later.

        Args:
            t: Simulated time [s], non-decreasing from call to call.

        Returns:
            True for the first call and then for the first call at least ``1/rate_hz`` after the
            previous frame (minus 1 ns, against rounding).
        """
        if t < self.next_frame_t:
            return False
        self.next_frame_t = t + self._period - 1e-9
        return True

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
        i = self._n
        self._t[i] = t
        np.take(data.xpos, self._bodies, axis=0, out=self._pos[i])
        np.take(data.xquat, self._bodies, axis=0, out=self._quat[i])
        self._arrow_o[i] = force_origin
        np.multiply(force, self.params.force_scale, out=self._arrow_v[i])
        self._n = i + 1
        if self._n == self.params.buffer_frames:
            self._send_frames()

    def _send_frames(self) -> None:
        n = self._n
        if n == 0:
            return
        times = [rr.TimeColumn(TIMELINE, duration=self._t[:n].copy())]
        quat = self._quat[:n][..., [1, 2, 3, 0]]
        for j, path in enumerate(self._body_paths):
            self.rec.send_columns(
                path,
                indexes=times,
                columns=rr.Transform3D.columns(
                    translation=self._pos[:n, j].copy(), quaternion=quat[:, j].copy()
                ),
            )
        self.rec.send_columns(
            CONTACT_FORCE,
            indexes=[rr.TimeColumn(TIMELINE, duration=self._t[:n].copy())],
            columns=rr.Arrows3D.columns(
                origins=self._arrow_o[:n].copy(), vectors=self._arrow_v[:n].copy()
            ),
        )
        self._n = 0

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
        self._send_frames()
        try:
            self.rec.flush(timeout_sec=10.0)
        except RuntimeError as exc:
            where = self.params.url if self.params.mode == "serve" else self.params.mode
            raise WipingError(f"rerun: could not deliver the recording to {where} ({exc})") from exc
        self.rec.disconnect()
