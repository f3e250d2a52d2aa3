"""What a run produces: its time series at the task rate, per-period DMP snapshots and metrics.

``RunResult.series`` holds, one row per task tick of the demonstration and adaptation stages:

* 3-vectors (world frame, SI units; :data:`SERIES_3D`): ``tool_pos``, ``tool_vel`` (tool tip),
  ``target``, ``target_vel`` (the DMP's target), ``force_meas`` (F/T estimate), ``force_true``
  (the pad's contact sensor), ``push_force`` (the tutor's push), ``dmp_pos`` (the DMP's own output
  y at the tick's phase, before its step: the target but while the person leads the tool),
  ``tool_axis`` (unit, flange toward the pad), ``pad_center``, ``normal_est`` (the force laws'
  direction: the estimated normal, or world z), ``normal_dmp`` (the DMP's learned normal n(r),
  eq. (25); world z without tilt DOFs), ``normal_true`` (the table's normal at the pad's contact
  point, from the surface's formulas: metrics only);
* scalars (:data:`SERIES_1D`): ``t`` (the run's clock, 0 at the first recorded tick), ``phase``,
  ``force_ref`` (F0(φ)), ``signal`` (the force law's error signal), ``error`` (its DMP error),
  ``coach_error`` (x) and ``coach_error_y`` (y), ``surface_z`` (the table under the tool),
  ``marker_dist`` (tool to the nearest true marker), ``markers_seen`` (1 when gesture coaching had
  both markers at that tick: always with the oracle, while the camera's tracker holds them),
  ``omega`` (the DMP's Ω at the tick, rad/s: constant, or the oscillator's estimate Ω̂),
  ``omega_true`` (the person's frequency, :meth:`wiping.person.tempo.PersonTempo.omega_true`; never
  shown to the robot), ``joint_speed_ratio`` (the arm's fastest joint against its rated speed,
  the largest over the tick's physics steps, :meth:`wiping.cell.WipingCell.tick_speed_ratio`),
  ``torque_saturated`` (the fraction of the tick's physics steps in which any actuator's torque
  saturated, :meth:`wiping.cell.WipingCell.tick_saturated_steps`), ``phase_rate_scale`` (s, the
  share of Ω the phase was executed at, :mod:`wiping.control.governor`; 1 where not slowed);
* ``period`` (int): the DMP period, from 1 in adaptation (demonstration periods are ≤ 0),
  counted by the wraps of the DMP's phase;

with the camera (``coaching.perception = "camera"``), one row per camera frame
(:data:`wiping.perception.LOG_KEYS`): ``camera_t``, ``camera_truth``, ``camera_detected``,
``camera_visible``, ``camera_pixel``, ``camera_box``, ``camera_pixels``;
with the flat pad (``tool.pad = "flat"``), ``patch_forces`` (n, elements): each element's normal
force per row (:class:`wiping.cell.patch.ContactPatch`; the figure and the Rerun patch),
``face_params`` (4,): the face's outline (:meth:`wiping.scene.dirt.FaceFootprint.params`), and
``normal_face`` (unit 3-vectors): the table's normal as the face sees it, the least-squares plane
under it (:func:`wiping.scene.face.face_plane_normal`; metrics only);
and, once per period, snapshots at the end of each adaptation period: ``weights`` and ``P``
(shape (K, n_dofs, N)) and ``weights_period`` (K,), the first (period 0) being the state
adaptation starts from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wiping.scene.face import face_plane_normal
from wiping.scene.surface import SurfaceParams, closest_point, surface_height, surface_normal

SERIES_3D = (
    "tool_pos",
    "tool_vel",
    "target",
    "target_vel",
    "force_meas",
    "force_true",
    "push_force",
    "dmp_pos",
    "tool_axis",
    "pad_center",
    "normal_est",
    "normal_dmp",
    "normal_true",
)
SERIES_1D = (
    "t",
    "phase",
    "force_ref",
    "signal",
    "error",
    "coach_error",
    "coach_error_y",
    "surface_z",
    "marker_dist",
    "markers_seen",
    "omega",
    "omega_true",
    "joint_speed_ratio",
    "torque_saturated",
    "phase_rate_scale",
    "contact_area_fraction",
    "cop_face_x",
    "cop_face_y",
    "contact_patch",
    "cop_sensed_x",
    "cop_sensed_y",
    "face_yaw",
)
PATCH_SERIES = SERIES_1D[-7:]
"""The flat pad's contact per tick (:mod:`wiping.cell.patch`), 0 with the sphere: the share of
the face in contact, the centre of pressure from the contacts (face frame, m), the patch as a bit
mask of the face's elements, the centre of pressure the sensor gives (eq. (28), with an
estimated normal), and the face's heading (its x axis from the world's x about z, rad: the dirt
map turns the face by it, :mod:`wiping.scene.dirt`)."""


@dataclass
class RunResult:
    """One run: its time series (task rate), per-period weights and metrics (module docstring)."""

    name: str
    method: str
    status: str = "ok"
    """``"ok"``, ``"diverged"`` or ``"joint_speed_limit"`` (the joint-speed monitor stopped it;
    :mod:`wiping.runner.run`); the two last keep the series recorded until then."""
    reason: str | None = None
    series: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    coached_periods: tuple[int, ...] = ()
    camera_seconds: float = 0.0
    """Wall time the camera's set-up, rendering and tracking took (s; 0 without a camera)."""
    dirt_seconds: float | None = None
    """Wall time of wiping the dirt layer after the run (s; ``None`` without one)."""
    wall_seconds: float = 0.0
    """Wall time of the whole run, assembly to metrics (s)."""
    normal_estimated: bool = False
    """Whether the run estimated the surface normal (``orientation.normal = "estimated"``)."""

    def summary(self) -> dict[str, Any]:
        """The run's entry in ``metrics.json``."""
        return {"method": self.method, "status": self.status, "reason": self.reason, **self.metrics}


ROW_3D = (
    "tool_pos",
    "tool_axis",
    "pad_center",
    "tool_omega",
    "tool_vel",
    "force_meas",
    "force_true",
    "target",
    "target_vel",
    "push_force",
    "dmp_pos",
    "normal_est",
    "normal_dmp",
    "normal_true",
)
"""The 3-vectors of a recorded row, in its order: first the cell's state as
:meth:`wiping.cell.WipingCell.state_into` writes it (``tool_omega``, the tool tip's angular
velocity, is written with ``tool_vel`` and not kept), then the loop's."""
STATE_SIZE = 21
"""The entries of the cell's state at the head of a row (seven 3-vectors)."""


class Series:
    """Preallocated task-rate time series of one run, filled row by row.

    ``n`` rows are allocated first (the nominal length of the run); :meth:`make_room` doubles
    the buffers when a run with a varying Ω needs more.

    Every float series is a column (or three) of one block of rows: a tick fills :attr:`row`
    through views of it (:meth:`field`; the cell's state, :attr:`state`, in one call) and
    :meth:`commit` stores it as row :attr:`n` in one copy. :attr:`data` holds, per series name, the
    column views of the block (``period``, the one integer series, its own array), so writing
    ``data[name][i]`` still works; :meth:`finish` returns contiguous copies.
    """

    def __init__(self, n: int) -> None:
        self.n = 0
        keys = [*ROW_3D, *SERIES_1D]
        self._cols: dict[str, slice | int] = {}
        col = 0
        for k in keys:
            if k in SERIES_1D:
                self._cols[k] = col
                col += 1
            else:
                self._cols[k] = slice(col, col + 3)
                col += 3
        self.row = np.zeros(col)
        """The row being recorded (the loop writes it through :meth:`field` views)."""
        self.state = self.row[:STATE_SIZE]
        """The cell's state, the head of :attr:`row` (:meth:`wiping.cell.WipingCell.state_into`)."""
        self._block = np.zeros((n, col))
        self._period = np.zeros(n, dtype=np.int64)
        self.data: dict[str, np.ndarray] = {}
        self._snapshots: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._bind()

    def _bind(self) -> None:
        block = self._block
        self.data = {k: block[:, self._cols[k]] for k in (*SERIES_3D, *SERIES_1D)}
        self.data["period"] = self._period

    def field(self, key: str) -> np.ndarray:
        """The view of :attr:`row` that series ``key`` is recorded from: shape (3,) or ()."""
        col = self._cols[key]
        return self.row[col] if isinstance(col, slice) else self.row[col : col + 1].reshape(())

    def column(self, key: str) -> int:
        """The index in :attr:`row` of scalar series ``key`` (or the first entry of a 3-vector)."""
        col = self._cols[key]
        return col.start if isinstance(col, slice) else col

    def make_room(self) -> None:
        """Make sure that row :attr:`n` exists (doubling every buffer when it does not)."""
        size = self._period.shape[0]
        if self.n < size:
            return
        new = max(2 * size, 1)
        block = np.zeros((new, self._block.shape[1]))
        block[:size] = self._block
        period = np.zeros(new, dtype=np.int64)
        period[:size] = self._period
        self._block, self._period = block, period
        self._bind()

    def commit(self, period: int) -> None:
        """Store :attr:`row` and ``period`` as row :attr:`n` (made room for) and count it."""
        i = self.n
        if i >= self._period.shape[0]:
            self.make_room()
        self._block[i] = self.row
        self._period[i] = period
        self.n = i + 1

    def snapshot(self, period: int, weights: np.ndarray, P: np.ndarray) -> None:
        """Keep a copy of the DMP's weights and covariances at the end of ``period``."""
        self._snapshots.append((period, np.array(weights), np.array(P)))

    def finish(self, surface: SurfaceParams, face: str | None = None) -> dict[str, np.ndarray]:
        """The recorded rows (copies), the surface height under the tool and the snapshots;
        ``face`` (the flat pad's face shape) adds ``normal_face``, the table's normal as it sees it
        (:func:`~wiping.scene.face.face_plane_normal`: its elements projected along z from the
        face centre, the tool tip, at the face's heading)."""
        out = {k: v[: self.n].copy() for k, v in self.data.items()}
        tool = out["tool_pos"]
        out["surface_z"] = np.asarray(surface_height(surface, tool[:, 0], tool[:, 1]))
        foot = closest_point(surface, out["pad_center"])
        out["normal_true"] = surface_normal(surface, foot[:, 0], foot[:, 1]).reshape(-1, 3)
        if face is not None:
            out["normal_face"] = face_plane_normal(surface, tool[:, :2], out["face_yaw"], face)
        if self._snapshots:
            out["weights_period"] = np.array([k for k, _, _ in self._snapshots], dtype=np.int64)
            out["weights"] = np.stack([w for _, w, _ in self._snapshots])
            out["P"] = np.stack([p for _, _, p in self._snapshots])
        return out
